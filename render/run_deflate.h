// A deflate (RFC 1951) compressor inside a zlib stream (RFC 1950), written for the viewer's
// filtered PNG rows rather than for text. After the "Up" filter a composed frame is mostly
// runs: 93% zero bytes (areas that repeat the row above) and, on an edge, one colour
// difference repeated across the row. zlib at its fastest level searches a hash chain at every
// byte and took 5.5 of a frame's 8 ms of PNG time; this compressor looks for two kinds of
// match only, a run of one byte (distance 1) and of one pixel (distance 3), found with 8-byte
// compares, and codes them with a Huffman code fitted to each block. Any inflater reads it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace unscene {

class RunDeflater {
 public:
  RunDeflater();

  // Appends bytes to the stream. Matches never reach back across calls, so a caller that
  // passes whole rows (as PNG does) gets rows compressed independently of each other.
  void add(const uint8_t* bytes, size_t size);
  // Ends the stream: the zlib header, the deflate blocks and the Adler-32 of every byte added.
  // The deflater is spent afterwards.
  std::string finish();

 private:
  // A token is a literal byte (0-255) or a match (256 + length, length 3-258) of distance 1
  // or 3; the distance rides in bit 16.
  void flush_block(bool last);
  void put_bits(uint64_t bits, int count);

  std::vector<uint32_t> tokens_;
  std::string out_;
  uint64_t bit_buffer_ = 0;
  int bit_count_ = 0;
  uint32_t adler_ = 1;
};

}  // namespace unscene
