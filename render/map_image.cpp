#include "render/map_image.h"

#include <opencv2/imgproc.hpp>

#include <cmath>

#include "render/png.h"
#include "render/room_palette.h"
#include "sim/error.h"
#include "sim/io.h"

namespace unscene {
namespace {

cv::Mat to_mat(Image& image) {
  return cv::Mat(image.height, image.width, CV_8UC3, image.rgb.data());
}

Image blank(int width, int height, uint8_t value) {
  Image image;
  image.width = width, image.height = height;
  image.rgb.assign(static_cast<size_t>(width) * height * 3, value);
  return image;
}

cv::Scalar rgb(Rgb8 c) { return cv::Scalar(c.r, c.g, c.b); }  // the Mat holds RGB

void draw_agent(cv::Mat& m, cv::Point2d centre, double heading_x, double heading_y, double size,
                bool cone) {
  const cv::Point2d f(heading_x, heading_y), r(-heading_y, heading_x);
  if (cone) {
    const double reach = 5.0 * size;
    const cv::Point2d a = centre + reach * 0.7071 * (f - r);  // the 90 degree field of view
    const cv::Point2d b = centre + reach * 0.7071 * (f + r);
    cv::line(m, centre, a, cv::Scalar(0, 90, 200), 1, cv::LINE_AA);
    cv::line(m, centre, b, cv::Scalar(0, 90, 200), 1, cv::LINE_AA);
  }
  std::vector<cv::Point> arrow = {centre + size * f, centre - 0.6 * size * f + 0.6 * size * r,
                                  centre - 0.3 * size * f,
                                  centre - 0.6 * size * f - 0.6 * size * r};
  cv::fillPoly(m, std::vector<std::vector<cv::Point>>{arrow}, cv::Scalar(0, 60, 220),
               cv::LINE_AA);  // concave: a notch at the back
  cv::polylines(m, std::vector<std::vector<cv::Point>>{arrow}, true, cv::Scalar(255, 255, 255), 1,
                cv::LINE_AA);
}

}  // namespace

std::string encode_png(const Image& image) {
  return encode_png_rgb(image.rgb.data(), image.width, image.height);
}

void write_png(const Image& image, const std::filesystem::path& path) {
  write_file_atomic(path, encode_png(image));
}

Image rgb_image(const Frame& frame) { return Image{frame.width, frame.height, frame.rgb}; }

Image depth_image(const Frame& frame) {
  Image image = blank(frame.width, frame.height, 0);
  for (size_t i = 0; i < frame.depth.size(); ++i) {
    const auto v =
        static_cast<uint8_t>(std::lround(255.0f * std::clamp(frame.depth[i], 0.0f, 1.0f)));
    image.rgb[3 * i] = image.rgb[3 * i + 1] = image.rgb[3 * i + 2] = v;
  }
  return image;
}

Image topdown_image(const TopDownMaps& maps, const Pose& pose, const std::vector<uint8_t>* seen,
                    int ppc) {
  const MapGrid& g = maps.grid;
  Image image = blank(g.cols * ppc, g.rows * ppc, 255);
  for (int row = 0; row < g.rows; ++row)
    for (int col = 0; col < g.cols; ++col) {
      const int i = g.index({row, col});
      std::array<int, 3> c = {255, 255, 255};
      if (maps.room[i] >= 0) {
        const Rgb8 t = room_color(maps.room_types[maps.room[i]]);
        c = maps.navigable[i]
                ? std::array<int, 3>{(t.r + 255) / 2, (t.g + 255) / 2, (t.b + 255) / 2}
                : std::array<int, 3>{t.r / 3 + 40, t.g / 3 + 40, t.b / 3 + 40};
      }
      if (seen && !(*seen)[i]) c = {c[0] / 2, c[1] / 2, c[2] / 2};
      for (int y = 0; y < ppc; ++y)
        for (int x = 0; x < ppc; ++x) {
          uint8_t* p =
              &image.rgb[3 * (static_cast<size_t>(row * ppc + y) * image.width + col * ppc + x)];
          p[0] = static_cast<uint8_t>(c[0]), p[1] = static_cast<uint8_t>(c[1]),
          p[2] = static_cast<uint8_t>(c[2]);
        }
    }
  cv::Mat m = to_mat(image);
  const double px = (pose.position.x() - g.origin_x) / g.metres_per_cell * ppc;
  const double py = (pose.position.z() - g.origin_z) / g.metres_per_cell * ppc;
  const Vec3 f = pose.forward();
  draw_agent(m, {px, py}, f.x(), f.z(), 0.6 / g.metres_per_cell * ppc, true);
  return image;
}

Image crop_image(const std::vector<uint8_t>& crop, int cells, RoomType type) {
  const Rgb8 colors[3] = {{250, 250, 250}, {150, 150, 150}, room_color(type)};
  Image image = blank(cells, cells, 255);
  for (int i = 0; i < cells * cells; ++i) {
    const Rgb8 c = colors[crop[i]];
    image.rgb[3 * i] = c.r, image.rgb[3 * i + 1] = c.g, image.rgb[3 * i + 2] = c.b;
  }
  return image;
}

Image crops_image(const std::array<std::vector<uint8_t>, kNumTargetTypes>& crops, int cells,
                  int scale) {
  const int tile = cells * scale, gap = 8, label = 18;
  Image image =
      blank(kNumTargetTypes * tile + (kNumTargetTypes + 1) * gap, tile + 2 * gap + label, 255);
  cv::Mat m = to_mat(image);
  for (int t = 0; t < kNumTargetTypes; ++t) {
    const int x0 = gap + t * (tile + gap), y0 = gap;
    const Rgb8 type = room_color(static_cast<RoomType>(t));
    for (int row = 0; row < cells; ++row)
      for (int col = 0; col < cells; ++col) {
        const uint8_t k = crops[t][static_cast<size_t>(row) * cells + col];
        const cv::Scalar c = k == kInsideTarget  ? rgb(type)
                             : k == kInsideOther ? cv::Scalar(150, 150, 150)
                                                 : cv::Scalar(250, 250, 250);
        cv::rectangle(m, cv::Rect(x0 + col * scale, y0 + row * scale, scale, scale), c, cv::FILLED);
      }
    cv::rectangle(m, cv::Rect(x0 - 1, y0 - 1, tile + 2, tile + 2), cv::Scalar(60, 60, 60), 1);
    draw_agent(m, {x0 + tile / 2.0, y0 + tile / 2.0}, 0, -1, 1.2 * scale, false);
    cv::putText(m, std::string(name_of(static_cast<RoomType>(t))), {x0, y0 + tile + 15},
                cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  return image;
}

}  // namespace unscene
