// A PNG encoder for the viewer's frames, written for speed: 8-bit RGB, every row filtered
// by "Up" (the difference to the row above), compressed by the run-length deflater of
// run_deflate.h. A composed frame is flat colours and text, mostly repeated from row to row:
// on a 1280 x 874 frame this takes 3.5 ms for 94-103 KB, where zlib at level 1 took 6.5-7 ms
// for 106-116 KB and libpng through OpenCV at its fastest level 24 ms for 120-129 KB (its
// default filtering tries several filters on every row; docs/performance.md).
#pragma once

#include <cstdint>
#include <string>

namespace unscene {

// The PNG bytes of a width x height image of interleaved RGB bytes, row after row.
std::string encode_png_rgb(const uint8_t* rgb, int width, int height);

}  // namespace unscene
