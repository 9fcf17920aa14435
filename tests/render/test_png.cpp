// The viewer's own PNG encoder: any decoder (here libpng through OpenCV) reads back the
// exact pixels, for images of flat colour and of noise, of odd sizes and of one pixel.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include <cstdint>
#include <vector>

#include "render/png.h"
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

TEST(Png, AnEmptyImageIsAnError) { EXPECT_THROW(encode_png_rgb(nullptr, 0, 5), Error); }

}  // namespace
}  // namespace unscene
