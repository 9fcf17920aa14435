#include "viewer/rasterizer.h"

#include <opencv2/freetype.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <filesystem>

#include "sim/error.h"

namespace unscene {
namespace {

const char* kRegular = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";
const char* kBold = "/usr/share/fonts/truetype/dejavu/DejaVuSans-Bold.ttf";

cv::Scalar scalar(Color c) { return cv::Scalar(c.r, c.g, c.b); }  // the canvas holds RGB
cv::Point point(const Eigen::Vector2d& p) { return cv::Point(static_cast<int>(std::lround(p.x())), static_cast<int>(std::lround(p.y()))); }

}  // namespace

struct Rasterizer::Fonts {
  cv::Ptr<cv::freetype::FreeType2> regular = cv::freetype::createFreeType2();
  cv::Ptr<cv::freetype::FreeType2> bold = cv::freetype::createFreeType2();
};

Rasterizer::Rasterizer() : fonts_(new Fonts) {
  for (const char* font : {kRegular, kBold})
    if (!std::filesystem::exists(font)) throw Error(std::string(font) + ": font missing (install fonts-dejavu-core)");
  fonts_->regular->loadFontData(kRegular, 0);
  fonts_->bold->loadFontData(kBold, 0);
}

Rasterizer::~Rasterizer() = default;

Image Rasterizer::draw(const FrameDescription& f) {
  Image out;
  out.width = f.width, out.height = f.height;
  out.rgb.resize(static_cast<size_t>(f.width) * f.height * 3);
  cv::Mat canvas(f.height, f.width, CV_8UC3, out.rgb.data());
  canvas.setTo(scalar(f.background));
  for (const ImageLayer& layer : f.images) {
    if (layer.image.width == 0 || layer.area.width <= 0 || layer.area.height <= 0) continue;
    const cv::Mat source(layer.image.height, layer.image.width, CV_8UC3, const_cast<uint8_t*>(layer.image.rgb.data()));
    const cv::Rect area(layer.area.x, layer.area.y, layer.area.width, layer.area.height);
    cv::Mat target = canvas(area);
    if (source.size() == target.size()) {
      source.copyTo(target);
    } else {
      cv::resize(source, target, target.size(), 0, 0, layer.smooth ? cv::INTER_AREA : cv::INTER_NEAREST);
    }
  }
  for (const RectangleShape& r : f.rectangles) {
    const cv::Rect box(r.box.x, r.box.y, r.box.width, r.box.height);
    if (r.alpha >= 1) {
      cv::rectangle(canvas, box, scalar(r.color), r.line_width > 0 ? r.line_width : cv::FILLED);
      continue;
    }
    cv::Mat overlay = canvas.clone();
    cv::rectangle(overlay, box, scalar(r.color), r.line_width > 0 ? r.line_width : cv::FILLED);
    cv::addWeighted(overlay, r.alpha, canvas, 1 - r.alpha, 0, canvas);
  }
  for (const Polyline& line : f.lines) {
    const int width = std::max(1, static_cast<int>(std::lround(line.width)));
    const cv::Rect clip(line.clip.x, line.clip.y, line.clip.width, line.clip.height);
    cv::Mat panel = canvas(clip & cv::Rect(0, 0, canvas.cols, canvas.rows));
    const cv::Point offset(clip.x, clip.y);
    for (size_t i = 1; i < line.points.size(); ++i) {
      const Color c = line.colors.size() >= line.points.size() - 1 ? line.colors[i - 1]
                      : line.colors.empty()                        ? Color{}
                                                                   : line.colors[0];
      // Drawing into the panel's sub-image clips the line to the panel.
      cv::line(panel, point(line.points[i - 1]) - offset, point(line.points[i]) - offset, scalar(c), width, cv::LINE_AA);
    }
  }
  for (const Marker& m : f.markers) {
    const cv::Point at = point(m.at);
    if (m.clip.width > 0 && !cv::Rect(m.clip.x, m.clip.y, m.clip.width, m.clip.height).contains(at)) continue;
    const int size = std::max(2, static_cast<int>(std::lround(m.size)));
    switch (m.shape) {
      case MarkerShape::circle:
        cv::circle(canvas, at, size, scalar(m.color), cv::FILLED, cv::LINE_AA);
        cv::circle(canvas, at, size, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
        break;
      case MarkerShape::square:
        cv::rectangle(canvas, cv::Rect(at.x - size, at.y - size, 2 * size, 2 * size), scalar(m.color), cv::FILLED);
        cv::rectangle(canvas, cv::Rect(at.x - size, at.y - size, 2 * size, 2 * size), cv::Scalar(255, 255, 255), 1);
        break;
      case MarkerShape::cross:
        cv::line(canvas, at - cv::Point(size, size), at + cv::Point(size, size), scalar(m.color), 2, cv::LINE_AA);
        cv::line(canvas, at - cv::Point(size, -size), at + cv::Point(size, -size), scalar(m.color), 2, cv::LINE_AA);
        break;
      case MarkerShape::arrow: {
        const Eigen::Vector2d d(std::cos(m.heading), std::sin(m.heading)), n(-d.y(), d.x());
        const Eigen::Vector2d c = m.at;
        std::vector<cv::Point> arrow = {point(c + 1.4 * m.size * d), point(c - m.size * d + 0.9 * m.size * n),
                                        point(c - 0.4 * m.size * d), point(c - m.size * d - 0.9 * m.size * n)};
        cv::fillPoly(canvas, std::vector<std::vector<cv::Point>>{arrow}, scalar(m.color), cv::LINE_AA);
        cv::polylines(canvas, std::vector<std::vector<cv::Point>>{arrow}, true, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
        break;
      }
    }
  }
  for (const Label& l : f.labels) {
    auto& font = l.bold ? fonts_->bold : fonts_->regular;
    const int height = std::max(6, static_cast<int>(std::lround(l.height)));
    font->putText(canvas, l.text, point(l.at), height, scalar(l.color), -1, cv::LINE_AA, false);
  }
  return out;
}

}  // namespace unscene
