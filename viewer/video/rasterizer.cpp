#include "viewer/video/rasterizer.h"

#include <opencv2/freetype.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <filesystem>
#include <map>
#include <tuple>
#include <vector>

#include "sim/error.h"

namespace unscene {
namespace {

const char* kRegular = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";
const char* kBold = "/usr/share/fonts/truetype/dejavu/DejaVuSans-Bold.ttf";

cv::Scalar scalar(Color c) { return cv::Scalar(c.r, c.g, c.b); }  // the canvas holds RGB
cv::Point point(const Eigen::Vector2d& p) {
  return cv::Point(static_cast<int>(std::lround(p.x())), static_cast<int>(std::lround(p.y())));
}

}  // namespace

// Freetype is the slowest part of a frame, and most labels repeat from frame to frame, so
// each (text, size, weight) is drawn once into a coverage mask and blended from then on.
struct Rasterizer::Fonts {
  cv::Ptr<cv::freetype::FreeType2> regular = cv::freetype::createFreeType2();
  cv::Ptr<cv::freetype::FreeType2> bold = cv::freetype::createFreeType2();
  struct Glyphs {
    cv::Mat coverage;  // 8-bit, 255 inside the text
    cv::Point origin;  // where the label's anchor falls in the mask
  };
  std::map<std::tuple<std::string, int, bool>, Glyphs> cache;
  static constexpr size_t kMaxCached = 4096;

  const Glyphs& glyphs(const std::string& text, int height, bool is_bold) {
    const auto key = std::make_tuple(text, height, is_bold);
    auto it = cache.find(key);
    if (it != cache.end()) return it->second;
    if (cache.size() >= kMaxCached) cache.clear();
    auto& font = is_bold ? bold : regular;
    int baseline = 0;
    const cv::Size size = font->getTextSize(text, height, -1, &baseline);
    const int pad = height;
    cv::Mat canvas = cv::Mat::zeros(3 * height + baseline + 2 * pad, size.width + 2 * pad, CV_8UC3);
    const cv::Point origin(pad, pad + height);
    font->putText(canvas, text, origin, height, cv::Scalar(255, 255, 255), -1, cv::LINE_AA, false);
    Glyphs g;
    cv::extractChannel(canvas, g.coverage, 0);
    g.origin = origin;
    return cache.emplace(key, std::move(g)).first->second;
  }
};

Rasterizer::Rasterizer() : fonts_(new Fonts) {
  for (const char* font : {kRegular, kBold})
    if (!std::filesystem::exists(font))
      throw Error(std::string(font) + ": font missing (install fonts-dejavu-core)");
  fonts_->regular->loadFontData(kRegular, 0);
  fonts_->bold->loadFontData(kBold, 0);
}

Rasterizer::~Rasterizer() = default;

Image Rasterizer::draw(const FrameDescription& f) {
  Image out;
  draw(f, out);
  return out;
}

void Rasterizer::draw(const FrameDescription& f, Image& out) {
  out.width = f.width, out.height = f.height;
  const size_t bytes = static_cast<size_t>(f.width) * f.height * 3;
  const Color ground = f.background;
  if (ground.r == ground.g && ground.g == ground.b) {
    out.rgb.assign(bytes, ground.r);  // one pass, no zeroing first
  } else {
    out.rgb.resize(bytes);
    cv::Mat(f.height, f.width, CV_8UC3, out.rgb.data()).setTo(scalar(ground));
  }
  cv::Mat canvas(f.height, f.width, CV_8UC3, out.rgb.data());
  for (const ImageLayer& layer : f.images) {
    if (layer.image.width == 0 || layer.area.width <= 0 || layer.area.height <= 0) continue;
    const cv::Mat source(layer.image.height, layer.image.width, CV_8UC3,
                         const_cast<uint8_t*>(layer.image.rgb.data()));
    const cv::Rect area(layer.area.x, layer.area.y, layer.area.width, layer.area.height);
    cv::Mat target = canvas(area);
    if (source.size() == target.size()) {
      source.copyTo(target);
    } else {
      cv::resize(source, target, target.size(), 0, 0,
                 layer.smooth ? cv::INTER_AREA : cv::INTER_NEAREST);
    }
  }
  for (const RectangleShape& r : f.rectangles) {
    const cv::Rect box(r.box.x, r.box.y, r.box.width, r.box.height);
    if (r.alpha >= 1) {
      cv::rectangle(canvas, box, scalar(r.color), r.line_width > 0 ? r.line_width : cv::FILLED);
      continue;
    }
    // Blended where the rectangle draws only: a filled one in its box; an outline in four
    // strips along its edges, as wide as its line reaches (a collision's border spans the
    // whole frame, whose middle the outline leaves alone).
    const int reach = r.line_width > 0 ? r.line_width + 1 : 0;
    const cv::Rect frame(0, 0, canvas.cols, canvas.rows);
    const cv::Rect outer(box.x - reach, box.y - reach, box.width + 2 * reach,
                         box.height + 2 * reach);
    std::vector<cv::Rect> parts;
    if (r.line_width <= 0 || outer.width <= 4 * reach || outer.height <= 4 * reach) {
      parts = {outer};
    } else {
      const int band = 2 * reach;  // from outside the line to inside it
      parts = {cv::Rect(outer.x, outer.y, outer.width, band),
               cv::Rect(outer.x, outer.br().y - band, outer.width, band),
               cv::Rect(outer.x, outer.y + band, band, outer.height - 2 * band),
               cv::Rect(outer.br().x - band, outer.y + band, band, outer.height - 2 * band)};
    }
    for (const cv::Rect& part : parts) {
      const cv::Rect roi = part & frame;
      if (roi.empty()) continue;
      cv::Mat target = canvas(roi);
      cv::Mat overlay = target.clone();
      cv::rectangle(overlay, box - roi.tl(), scalar(r.color),
                    r.line_width > 0 ? r.line_width : cv::FILLED);
      cv::addWeighted(overlay, r.alpha, target, 1 - r.alpha, 0, target);
    }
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
      cv::line(panel, point(line.points[i - 1]) - offset, point(line.points[i]) - offset, scalar(c),
               width, cv::LINE_AA);
    }
  }
  for (const Marker& m : f.markers) {
    const cv::Point at = point(m.at);
    if (m.clip.width > 0 && !cv::Rect(m.clip.x, m.clip.y, m.clip.width, m.clip.height).contains(at))
      continue;
    const int size = std::max(2, static_cast<int>(std::lround(m.size)));
    switch (m.shape) {
      case MarkerShape::circle:
        cv::circle(canvas, at, size, scalar(m.color), cv::FILLED, cv::LINE_AA);
        cv::circle(canvas, at, size, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
        break;
      case MarkerShape::square:
        cv::rectangle(canvas, cv::Rect(at.x - size, at.y - size, 2 * size, 2 * size),
                      scalar(m.color), cv::FILLED);
        cv::rectangle(canvas, cv::Rect(at.x - size, at.y - size, 2 * size, 2 * size),
                      cv::Scalar(255, 255, 255), 1);
        break;
      case MarkerShape::cross:
        cv::line(canvas, at - cv::Point(size, size), at + cv::Point(size, size), scalar(m.color), 2,
                 cv::LINE_AA);
        cv::line(canvas, at - cv::Point(size, -size), at + cv::Point(size, -size), scalar(m.color),
                 2, cv::LINE_AA);
        break;
      case MarkerShape::arrow: {
        const Eigen::Vector2d d(std::cos(m.heading), std::sin(m.heading)), n(-d.y(), d.x());
        const Eigen::Vector2d c = m.at;
        std::vector<cv::Point> arrow = {
            point(c + 1.4 * m.size * d), point(c - m.size * d + 0.9 * m.size * n),
            point(c - 0.4 * m.size * d), point(c - m.size * d - 0.9 * m.size * n)};
        cv::fillPoly(canvas, std::vector<std::vector<cv::Point>>{arrow}, scalar(m.color),
                     cv::LINE_AA);
        cv::polylines(canvas, std::vector<std::vector<cv::Point>>{arrow}, true,
                      cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
        break;
      }
    }
  }
  for (const Label& l : f.labels) {
    const int height = std::max(6, static_cast<int>(std::lround(l.height)));
    const Fonts::Glyphs& g = fonts_->glyphs(l.text, height, l.bold);
    const cv::Point at = point(l.at) - g.origin;
    for (int y = std::max(0, -at.y); y < g.coverage.rows && at.y + y < canvas.rows; ++y) {
      const uint8_t* cover = g.coverage.ptr<uint8_t>(y);
      uint8_t* row = canvas.ptr<uint8_t>(at.y + y);
      for (int x = std::max(0, -at.x); x < g.coverage.cols && at.x + x < canvas.cols; ++x) {
        const int a = cover[x];
        if (a == 0) continue;
        uint8_t* p = row + 3 * (at.x + x);
        p[0] = static_cast<uint8_t>((p[0] * (255 - a) + l.color.r * a) / 255);
        p[1] = static_cast<uint8_t>((p[1] * (255 - a) + l.color.g * a) / 255);
        p[2] = static_cast<uint8_t>((p[2] * (255 - a) + l.color.b * a) / 255);
      }
    }
  }
}

}  // namespace unscene
