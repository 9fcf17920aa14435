// A PNG encoder for the viewer's frames, written for speed: 8-bit RGB, every row filtered
// by "Up" (the difference to the row above), deflate at level 1. A composed frame is flat
// colours and text, mostly repeated from row to row: on a 1280 x 874 frame this takes 7 ms
// for 131 KB, where libpng through OpenCV at its fastest level took 24 ms for 120-129 KB
// (its default filtering tries several filters on every row) and was two thirds of the
// web viewer's cost of a frame (docs/performance.md).
#pragma once

#include <cstdint>
#include <string>

namespace unscene {

// The PNG bytes of a width x height image of interleaved RGB bytes, row after row.
std::string encode_png_rgb(const uint8_t* rgb, int width, int height);

}  // namespace unscene
