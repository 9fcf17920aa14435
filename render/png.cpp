#include "render/png.h"

#include <zlib.h>

#include <vector>

#include "sim/error.h"

namespace unscene {
namespace {

void put_u32(std::string& out, uint32_t v) {
  for (int shift = 24; shift >= 0; shift -= 8) out.push_back(static_cast<char>((v >> shift) & 255));
}

// A chunk: length, type, data, and the CRC of type and data.
void put_chunk(std::string& out, const char type[4], const std::string& data) {
  put_u32(out, static_cast<uint32_t>(data.size()));
  const size_t start = out.size();
  out.append(type, 4);
  out += data;
  const auto* bytes = reinterpret_cast<const Bytef*>(out.data() + start);
  put_u32(out, static_cast<uint32_t>(crc32(0, bytes, static_cast<uInt>(out.size() - start))));
}

}  // namespace

std::string encode_png_rgb(const uint8_t* rgb, int width, int height) {
  require(width > 0 && height > 0, "cannot encode an empty image as PNG");
  constexpr uint8_t kNone = 0, kUp = 2;  // PNG filter types
  const size_t row_bytes = static_cast<size_t>(width) * 3;
  // Row by row through small buffers: a whole filtered frame (3.4 MB at 1280 x 874) and a
  // compressBound-sized output, fresh for every frame, cost more in page faults (22 ms)
  // than the deflate itself (8 ms).
  struct Deflater {
    z_stream z{};
    Deflater() {
      if (deflateInit(&z, 1) != Z_OK) throw Error("cannot encode a PNG: deflate failed to start");
    }
    ~Deflater() { deflateEnd(&z); }
  } deflater;
  z_stream& z = deflater.z;
  std::vector<uint8_t> row_out(row_bytes + 1);
  std::string packed;
  char chunk[1 << 16];
  auto drain = [&](int flush) {
    int status;
    do {
      z.next_out = reinterpret_cast<Bytef*>(chunk);
      z.avail_out = sizeof chunk;
      status = deflate(&z, flush);
      if (status == Z_STREAM_ERROR) throw Error("cannot encode a PNG: deflate failed");
      packed.append(chunk, sizeof chunk - z.avail_out);
    } while (z.avail_out == 0 || (flush == Z_FINISH && status != Z_STREAM_END));
  };
  for (int y = 0; y < height; ++y) {
    const uint8_t* row = rgb + static_cast<size_t>(y) * row_bytes;
    row_out[0] = y == 0 ? kNone : kUp;
    if (y == 0) {
      std::copy(row, row + row_bytes, row_out.begin() + 1);
    } else {
      const uint8_t* above = row - row_bytes;
      for (size_t i = 0; i < row_bytes; ++i) row_out[1 + i] = row[i] - above[i];
    }
    z.next_in = row_out.data();
    z.avail_in = static_cast<uInt>(row_out.size());
    drain(y + 1 == height ? Z_FINISH : Z_NO_FLUSH);
  }

  std::string header;
  put_u32(header, static_cast<uint32_t>(width));
  put_u32(header, static_cast<uint32_t>(height));
  // 8 bits a channel, colour type 2 (RGB), deflate, adaptive filtering, no interlace.
  header += std::string("\x08\x02\x00\x00\x00", 5);
  std::string png("\x89PNG\r\n\x1a\n", 8);
  png.reserve(packed.size() + 64);
  put_chunk(png, "IHDR", header);
  put_chunk(png, "IDAT", packed);
  put_chunk(png, "IEND", "");
  return png;
}

}  // namespace unscene
