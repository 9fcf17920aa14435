#include "render/plan_image.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "render/room_palette.h"
#include "sim/error.h"
#include "sim/io.h"

namespace unscene {

namespace {

void write_png(const cv::Mat& image, const std::filesystem::path& path) {
  std::vector<uchar> bytes;
  if (!cv::imencode(".png", image, bytes)) throw Error(path.string() + ": cannot encode PNG");
  write_file_atomic(path, std::string(bytes.begin(), bytes.end()));
}

cv::Mat draw_plan(const HousePlan& plan, double pixels_per_metre) {
  const Rect bounds = bounding_rect(plan.footprint).inflated(0.5);
  const int width = static_cast<int>(std::ceil(bounds.width() * pixels_per_metre));
  const int height = static_cast<int>(std::ceil(bounds.depth() * pixels_per_metre));
  cv::Mat image(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  // Image rows follow +z, columns +x: the picture is the map seen from above with -Z up.
  auto px = [&](const Vec2& p) {
    return cv::Point(static_cast<int>(std::lround((p.x() - bounds.min.x()) * pixels_per_metre)),
                     static_cast<int>(std::lround((p.y() - bounds.min.y()) * pixels_per_metre)));
  };
  for (const Room& room : plan.rooms) {
    std::vector<cv::Point> points;
    for (const Vec2& p : room.polygon) points.push_back(px(p));
    const Rgb8 c = room_color(room.type);
    cv::fillPoly(image, std::vector<std::vector<cv::Point>>{points}, cv::Scalar(c.b, c.g, c.r),
                 cv::LINE_AA);
  }
  for (const Furniture& f : plan.furniture) {
    const Rect r = f.footprint();
    cv::rectangle(image, px(r.min), px(r.max), cv::Scalar(90, 90, 90), cv::FILLED);
    cv::rectangle(image, px(r.min), px(r.max), cv::Scalar(40, 40, 40), 1);
    // A tick on the front side.
    const double yaw = f.facing_deg * M_PI / 180.0;
    const Vec2 front(-std::sin(yaw), -std::cos(yaw));
    const Vec2 half_extent(r.width() / 2, r.depth() / 2);
    cv::line(image, px(r.center()), px(r.center() + front.cwiseProduct(half_extent)),
             cv::Scalar(220, 220, 220), 1);
  }
  for (const Wall& w : plan.walls) {
    if (w.open) {
      cv::line(image, px(w.a), px(w.b), cv::Scalar(160, 160, 160), 1, cv::LINE_AA);
      continue;
    }
    const int thickness =
        std::max(1, static_cast<int>(std::lround(w.thickness * pixels_per_metre)));
    cv::line(image, px(w.a), px(w.b), cv::Scalar(30, 30, 30), thickness);
  }
  for (const Window& win : plan.windows) {
    const Wall& w = plan.walls[win.wall];
    const Vec2 dir = (w.b - w.a).normalized();
    const int thickness =
        std::max(1, static_cast<int>(std::lround(w.thickness * pixels_per_metre)));
    cv::line(image, px(win.center - win.width / 2 * dir), px(win.center + win.width / 2 * dir),
             cv::Scalar(235, 200, 120), thickness);
  }
  for (const Door& d : plan.doors) {
    const Wall& w = plan.walls[d.wall];
    const Vec2 dir = (w.b - w.a).normalized();
    const int thickness =
        std::max(1, static_cast<int>(std::lround(w.thickness * pixels_per_metre))) + 2;
    const cv::Scalar color = w.exterior() ? cv::Scalar(0, 0, 200) : cv::Scalar(255, 255, 255);
    cv::line(image, px(d.center - d.width / 2 * dir), px(d.center + d.width / 2 * dir), color,
             thickness);
  }
  for (size_t i = 0; i < plan.rooms.size(); ++i) {
    const Room& room = plan.rooms[i];
    Vec2 c = Vec2::Zero();
    for (const Vec2& p : room.polygon) c += p;
    c /= static_cast<double>(room.polygon.size());
    if (!contains(room.polygon, c)) c = room.polygon[0] + Vec2(0.4, 0.4);
    cv::putText(image, std::string(name_of(room.type)), px(c) - cv::Point(30, 0),
                cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  return image;
}

}  // namespace

void write_plan_image(const HousePlan& plan, const std::filesystem::path& path,
                      double pixels_per_metre) {
  write_png(draw_plan(plan, pixels_per_metre), path);
}

void write_plan_sheet(const std::vector<HousePlan>& plans, const std::filesystem::path& path,
                      int columns, int tile_pixels) {
  const int rows = (static_cast<int>(plans.size()) + columns - 1) / columns;
  cv::Mat sheet(rows * tile_pixels, columns * tile_pixels, CV_8UC3, cv::Scalar(255, 255, 255));
  for (size_t i = 0; i < plans.size(); ++i) {
    const Rect bounds = bounding_rect(plans[i].footprint).inflated(0.5);
    const double ppm = (tile_pixels - 20) / std::max(bounds.width(), bounds.depth() + 0.6);
    const cv::Mat tile = draw_plan(plans[i], ppm);
    const int x = static_cast<int>(i % columns) * tile_pixels,
              y = static_cast<int>(i / columns) * tile_pixels;
    tile.copyTo(sheet(cv::Rect(x + 10, y + 22, tile.cols, tile.rows)));
    cv::putText(sheet, plans[i].id, cv::Point(x + 10, y + 16), cv::FONT_HERSHEY_SIMPLEX, 0.45,
                cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  write_png(sheet, path);
}

}  // namespace unscene
