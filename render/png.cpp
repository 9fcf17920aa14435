#include "render/png.h"

#include <zlib.h>

#include <vector>

#include "render/run_deflate.h"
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
  RunDeflater deflater;
  std::vector<uint8_t> filtered(row_bytes + 1);
  for (int y = 0; y < height; ++y) {
    const uint8_t* row = rgb + static_cast<size_t>(y) * row_bytes;
    filtered[0] = y == 0 ? kNone : kUp;
    if (y == 0) {
      std::copy(row, row + row_bytes, filtered.begin() + 1);
    } else {
      const uint8_t* above = row - row_bytes;
      for (size_t i = 0; i < row_bytes; ++i) filtered[1 + i] = row[i] - above[i];
    }
    deflater.add(filtered.data(), filtered.size());
  }
  const std::string packed = deflater.finish();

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
