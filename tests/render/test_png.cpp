// The viewer's own PNG encoder: any decoder (here libpng through OpenCV) reads back the
// exact pixels, for images of flat colour and of noise, of odd sizes and of one pixel; and
// its deflater, which zlib's inflate reads back byte for byte.
#include <gtest/gtest.h>

#include <zlib.h>
#include <opencv2/imgcodecs.hpp>

#include <cstdint>
#include <vector>

#include "render/png.h"
#include "render/run_deflate.h"
#include "sim/error.h"
#include "sim/random.h"

namespace unscene {
namespace {

// Decodes PNG bytes with OpenCV into RGB rows; fails the test unless it decodes.
std::vector<uint8_t> decoded_rgb(const std::string& png, int width, int height) {
  const std::vector<uint8_t> bytes(png.begin(), png.end());
  const cv::Mat bgr = cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
  EXPECT_FALSE(bgr.empty()) << "libpng cannot read the PNG";
  if (bgr.empty()) return {};
  EXPECT_EQ(bgr.cols, width);
  EXPECT_EQ(bgr.rows, height);
  EXPECT_EQ(bgr.channels(), 3);
  std::vector<uint8_t> rgb;
  for (int y = 0; y < bgr.rows; ++y)
    for (int x = 0; x < bgr.cols; ++x) {
      const cv::Vec3b p = bgr.at<cv::Vec3b>(y, x);
      rgb.insert(rgb.end(), {p[2], p[1], p[0]});
    }
  return rgb;
}

TEST(Png, AnyDecoderReadsBackTheExactPixels) {
  Rng rng(9);
  for (const auto& [width, height] : std::vector<std::pair<int, int>>{{1, 1}, {7, 3}, {640, 437}}) {
    std::vector<uint8_t> rgb(static_cast<size_t>(width) * height * 3);
    // Left half noise, right half flat bands: both kinds of content a frame holds.
    for (int y = 0; y < height; ++y)
      for (int x = 0; x < width; ++x)
        for (int c = 0; c < 3; ++c)
          rgb[(static_cast<size_t>(y) * width + x) * 3 + c] =
              x < width / 2 ? static_cast<uint8_t>(rng.next() & 255)
                            : static_cast<uint8_t>(40 * (y / 16 % 5) + 17 * c);
    const std::string png = encode_png_rgb(rgb.data(), width, height);
    EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
    EXPECT_EQ(decoded_rgb(png, width, height), rgb) << width << " x " << height;
  }
}

TEST(Png, FlatImagesCompressFarBelowTheirRawSize) {
  const int width = 1280, height = 874;
  std::vector<uint8_t> rgb(static_cast<size_t>(width) * height * 3, 200);
  const std::string png = encode_png_rgb(rgb.data(), width, height);
  EXPECT_LT(png.size(), rgb.size() / 100);
  EXPECT_EQ(decoded_rgb(png, width, height), rgb);
}

// zlib's inflate of the stream, which must end exactly where the stream does.
std::vector<uint8_t> inflated(const std::string& stream, size_t expected_size) {
  std::vector<uint8_t> out(expected_size + 1);
  uLongf size = out.size();
  EXPECT_EQ(uncompress(out.data(), &size, reinterpret_cast<const Bytef*>(stream.data()),
                       static_cast<uLong>(stream.size())),
            Z_OK);
  out.resize(size);
  return out;
}

TEST(RunDeflate, ZlibInflatesEveryKindOfInputBackExactly) {
  Rng rng(4);
  std::vector<std::vector<uint8_t>> inputs = {{}, {7}, {0, 0}, std::vector<uint8_t>(259, 0)};
  // Noise, byte runs and pixel runs of every length around the match limits (3 and 258),
  // in pieces of many sizes, past one block's 32,768 tokens.
  std::vector<uint8_t> mixed;
  while (mixed.size() < 400000) {
    const int length = rng.uniform_int(1, 300);
    switch (rng.uniform_int(0, 2)) {
      case 0:
        for (int i = 0; i < length; ++i) mixed.push_back(static_cast<uint8_t>(rng.next() & 255));
        break;
      case 1: mixed.insert(mixed.end(), length, static_cast<uint8_t>(rng.uniform_int(0, 3))); break;
      default: {
        const uint8_t pixel[3] = {static_cast<uint8_t>(rng.next() & 255), 0, 9};
        for (int i = 0; i < length; ++i) mixed.push_back(pixel[i % 3]);
      }
    }
  }
  inputs.push_back(mixed);
  std::vector<uint8_t> noise(100000);
  for (uint8_t& v : noise) v = static_cast<uint8_t>(rng.next() & 255);
  inputs.push_back(noise);
  // 21 literals counted as the Fibonacci numbers 1, 2, 3, 5, ... (with the end-of-block
  // symbol's 1, the two smallest weights), in one block and in an order without byte or pixel
  // runs: their optimal code is 17 bits deep, past the 15 that deflate can say.
  std::vector<int> left;
  for (int symbol = 0, a = 1, b = 2; symbol < 21; ++symbol, b = a + b, a = b - a) left.push_back(a);
  std::vector<uint8_t> skewed;
  for (;;) {
    int pick = -1;
    for (int symbol = 0; symbol < 21; ++symbol) {
      const auto value = static_cast<uint8_t>(10 * symbol);
      const size_t n = skewed.size();
      const bool repeats = (n >= 1 && skewed[n - 1] == value) || (n >= 3 && skewed[n - 3] == value);
      if (left[symbol] > 0 && !repeats && (pick < 0 || left[symbol] > left[pick])) pick = symbol;
    }
    if (pick < 0) break;
    --left[pick];
    skewed.push_back(static_cast<uint8_t>(10 * pick));
  }
  ASSERT_GT(skewed.size(), 28000u);
  inputs.push_back(skewed);
  for (const auto& input : inputs) {
    RunDeflater whole, pieces;
    whole.add(input.data(), input.size());
    for (size_t at = 0; at < input.size();) {
      const size_t n = std::min<size_t>(input.size() - at, rng.uniform_int(1, 5000));
      pieces.add(input.data() + at, n);
      at += n;
    }
    const std::string a = whole.finish(), b = pieces.finish();
    EXPECT_EQ(inflated(a, input.size()), input) << input.size() << " bytes";
    EXPECT_EQ(inflated(b, input.size()), input) << input.size() << " bytes in pieces";
    if (input.size() == mixed.size()) {
      EXPECT_LT(a.size(), input.size() / 2);
    }
  }
}

TEST(Png, AnEmptyImageIsAnError) { EXPECT_THROW(encode_png_rgb(nullptr, 0, 5), Error); }

}  // namespace
}  // namespace unscene
