#include "viewer/figures/figure_canvas.h"

#include <cairo-pdf.h>
#include <cairo-svg.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "render/room_palette.h"
#include "sim/error.h"
#include "sim/io.h"

namespace unscene::figure {
namespace {

namespace fs = std::filesystem;

struct SurfaceDeleter {
  void operator()(cairo_surface_t* s) const { cairo_surface_destroy(s); }
};
struct ContextDeleter {
  void operator()(cairo_t* cr) const { cairo_destroy(cr); }
};
using Surface = std::unique_ptr<cairo_surface_t, SurfaceDeleter>;
using Context = std::unique_ptr<cairo_t, ContextDeleter>;

// An RGB24 Cairo surface holding the image's pixels.
Surface image_surface(const Image& image) {
  Surface surface(cairo_image_surface_create(CAIRO_FORMAT_RGB24, image.width, image.height));
  cairo_surface_flush(surface.get());
  unsigned char* data = cairo_image_surface_get_data(surface.get());
  const int stride = cairo_image_surface_get_stride(surface.get());
  for (int row = 0; row < image.height; ++row) {
    auto* out = reinterpret_cast<uint32_t*>(data + static_cast<size_t>(row) * stride);
    const uint8_t* in = &image.rgb[3 * static_cast<size_t>(row) * image.width];
    for (int col = 0; col < image.width; ++col, in += 3)
      out[col] = (uint32_t{in[0]} << 16) | (uint32_t{in[1]} << 8) | in[2];
  }
  cairo_surface_mark_dirty(surface.get());
  return surface;
}

void rename_into_place(const fs::path& temp, const fs::path& final_path) {
  std::error_code ec;
  fs::rename(temp, final_path, ec);
  if (ec) throw Error(final_path.string() + ": cannot write: " + ec.message());
}

void check(cairo_surface_t* surface, const fs::path& path) {
  const cairo_status_t status = cairo_surface_status(surface);
  if (status != CAIRO_STATUS_SUCCESS)
    throw Error(path.string() + ": cannot write: " + cairo_status_to_string(status));
}

void polygon(cairo_t* cr, const std::vector<Eigen::Vector2d>& points) {
  cairo_move_to(cr, points[0].x(), points[0].y());
  for (size_t i = 1; i < points.size(); ++i) cairo_line_to(cr, points[i].x(), points[i].y());
  cairo_close_path(cr);
}

// Fills the current path and outlines it in white, one frame pixel wide, as the rasteriser
// draws its markers.
void fill_with_white_edge(cairo_t* cr, const Rgb& fill) {
  set_source(cr, fill);
  cairo_fill_preserve(cr);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_set_line_width(cr, 1);
  cairo_stroke(cr);
}

}  // namespace

Rgb rgb(Color c) { return {c.r / 255.0, c.g / 255.0, c.b / 255.0}; }

Rgb viridis(double t) {
  static const double stops[8][3] = {
      {0.267, 0.005, 0.329}, {0.275, 0.194, 0.497}, {0.213, 0.359, 0.552}, {0.153, 0.498, 0.558},
      {0.122, 0.633, 0.531}, {0.288, 0.762, 0.428}, {0.626, 0.854, 0.223}, {0.993, 0.906, 0.144}};
  t = std::clamp(t, 0.0, 1.0) * 7;
  const int i = std::min(6, static_cast<int>(t));
  const double f = t - i;
  return {stops[i][0] * (1 - f) + stops[i + 1][0] * f, stops[i][1] * (1 - f) + stops[i + 1][1] * f,
          stops[i][2] * (1 - f) + stops[i + 1][2] * f};
}

void set_source(cairo_t* cr, const Rgb& c, double alpha) {
  cairo_set_source_rgba(cr, c.r, c.g, c.b, alpha);
}

double text_width(cairo_t* cr, const std::string& s, double size, bool bold) {
  cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL,
                         bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
  cairo_text_extents_t e;
  cairo_text_extents(cr, s.c_str(), &e);
  return e.x_advance;
}

void text(cairo_t* cr, double x, double y, const std::string& s, double size, Align align,
          bool bold) {
  const double width = text_width(cr, s, size, bold);  // also selects the font
  const double left = align == Align::left ? x : align == Align::centre ? x - width / 2 : x - width;
  cairo_move_to(cr, left, y);
  cairo_show_text(cr, s.c_str());
}

void paint_image(cairo_t* cr, const Image& image, double x, double y, double width, double height,
                 bool smooth) {
  if (image.width == 0 || image.height == 0) return;
  const Surface surface = image_surface(image);
  cairo_save(cr);
  cairo_rectangle(cr, x, y, width, height);
  cairo_clip(cr);
  cairo_translate(cr, x, y);
  cairo_scale(cr, width / image.width, height / image.height);
  cairo_set_source_surface(cr, surface.get(), 0, 0);
  cairo_pattern_set_filter(cairo_get_source(cr), smooth ? CAIRO_FILTER_GOOD : CAIRO_FILTER_NEAREST);
  cairo_pattern_set_extend(cairo_get_source(cr), CAIRO_EXTEND_PAD);
  cairo_paint(cr);
  cairo_restore(cr);
}

void agent_arrow(cairo_t* cr, double x, double y, double heading, double size, const Rgb& fill,
                 const Rgb& outline) {
  const Eigen::Vector2d c(x, y), d(std::cos(heading), std::sin(heading)), n(-d.y(), d.x());
  polygon(cr, {c + 1.4 * size * d, c - size * d + 0.9 * size * n, c - 0.4 * size * d,
               c - size * d - 0.9 * size * n});
  set_source(cr, fill);
  cairo_fill_preserve(cr);
  set_source(cr, outline);
  cairo_set_line_width(cr, std::max(0.3, size * 0.15));
  cairo_stroke(cr);
}

void star(cairo_t* cr, double x, double y, double radius, const Rgb& fill) {
  std::vector<Eigen::Vector2d> points;
  for (int i = 0; i < 10; ++i) {
    const double a = -M_PI / 2 + i * M_PI / 5, r = i % 2 ? radius * 0.45 : radius;
    points.emplace_back(x + r * std::cos(a), y + r * std::sin(a));
  }
  polygon(cr, points);
  set_source(cr, fill);
  cairo_fill_preserve(cr);
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_line_width(cr, std::max(0.25, radius * 0.12));
  cairo_stroke(cr);
}

void dot(cairo_t* cr, double x, double y, double radius, const Rgb& fill, bool hollow) {
  cairo_new_sub_path(cr);
  cairo_arc(cr, x, y, radius, 0, 2 * M_PI);
  if (hollow) {
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_fill_preserve(cr);
    set_source(cr, fill);
    cairo_set_line_width(cr, std::max(0.3, radius * 0.4));
    cairo_stroke(cr);
    return;
  }
  set_source(cr, fill);
  cairo_fill_preserve(cr);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_set_line_width(cr, std::max(0.25, radius * 0.3));
  cairo_stroke(cr);
}

void MapPanel::paint(cairo_t* cr, const Image& image, const MapGrid& g, bool smooth) const {
  paint_image(cr, image, to_x(g.origin_x), to_y(g.origin_z),
              g.cols * g.metres_per_cell * points_per_metre(),
              g.rows * g.metres_per_cell * points_per_metre(), smooth);
}

MapPanel MapPanel::fit(const MapGrid& grid, double x, double y, double width, double height) {
  MapPanel p;
  p.grid = grid;
  p.scale = std::min(width / grid.cols, height / grid.rows);
  p.x = x + (width - grid.cols * p.scale) / 2;
  p.y = y + (height - grid.rows * p.scale) / 2;
  return p;
}

Image plan_image(const TopDownMaps& maps, const std::function<bool(RoomType)>& tint) {
  const MapGrid& g = maps.grid;
  Image image;
  image.width = g.cols, image.height = g.rows;
  image.rgb.assign(static_cast<size_t>(g.size()) * 3, 255);
  for (int i = 0; i < g.size(); ++i) {
    if (maps.room[i] < 0) continue;
    const RoomType type = maps.room_types[maps.room[i]];
    const Rgb8 c = tint(type) ? room_color(type) : Rgb8{175, 175, 175};
    uint8_t* p = &image.rgb[3 * static_cast<size_t>(i)];
    // Floor lightened two thirds towards white; walls and furniture half way to light grey.
    const bool floor = maps.navigable[i] != 0;
    p[0] = static_cast<uint8_t>(floor ? (c.r + 2 * 255) / 3 : (c.r + 200) / 2);
    p[1] = static_cast<uint8_t>(floor ? (c.g + 2 * 255) / 3 : (c.g + 200) / 2);
    p[2] = static_cast<uint8_t>(floor ? (c.b + 2 * 255) / 3 : (c.b + 200) / 2);
  }
  return image;
}

void draw_frame(cairo_t* cr, const FrameDescription& f) {
  cairo_save(cr);
  set_source(cr, rgb(f.background));
  cairo_rectangle(cr, 0, 0, f.width, f.height);
  cairo_fill(cr);
  for (const ImageLayer& layer : f.images)
    paint_image(cr, layer.image, layer.area.x, layer.area.y, layer.area.width, layer.area.height,
                layer.smooth);
  for (const RectangleShape& r : f.rectangles) {
    set_source(cr, rgb(r.color), r.alpha);
    if (r.line_width > 0) {
      // OpenCV draws a w-pixel outline over the box's edge pixels and outward; the same band.
      const double w = r.line_width, inset = 0.5 - (w - 1) / 2.0;
      cairo_rectangle(cr, r.box.x + inset, r.box.y + inset, r.box.width - 2 * inset,
                      r.box.height - 2 * inset);
      cairo_set_line_width(cr, w);
      cairo_set_line_join(cr, CAIRO_LINE_JOIN_MITER);
      cairo_stroke(cr);
    } else {
      cairo_rectangle(cr, r.box.x, r.box.y, r.box.width, r.box.height);
      cairo_fill(cr);
    }
  }
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  for (const Polyline& line : f.lines) {
    if (line.points.size() < 2) continue;
    cairo_save(cr);
    cairo_rectangle(cr, line.clip.x, line.clip.y, line.clip.width, line.clip.height);
    cairo_clip(cr);
    cairo_set_line_width(cr, std::max(1.0, line.width));
    if (line.colors.size() < line.points.size() - 1) {  // one colour: one path, joined
      set_source(cr, line.colors.empty() ? Rgb{} : rgb(line.colors[0]));
      cairo_move_to(cr, line.points[0].x() + 0.5, line.points[0].y() + 0.5);
      for (size_t i = 1; i < line.points.size(); ++i)
        cairo_line_to(cr, line.points[i].x() + 0.5, line.points[i].y() + 0.5);
      cairo_stroke(cr);
    } else {
      for (size_t i = 1; i < line.points.size(); ++i) {
        set_source(cr, rgb(line.colors[i - 1]));
        cairo_move_to(cr, line.points[i - 1].x() + 0.5, line.points[i - 1].y() + 0.5);
        cairo_line_to(cr, line.points[i].x() + 0.5, line.points[i].y() + 0.5);
        cairo_stroke(cr);
      }
    }
    cairo_restore(cr);
  }
  for (const Marker& m : f.markers) {
    const double x = m.at.x() + 0.5, y = m.at.y() + 0.5;  // pixel centres
    if (m.clip.width > 0 &&
        (m.at.x() < m.clip.x || m.at.y() < m.clip.y || m.at.x() >= m.clip.x + m.clip.width ||
         m.at.y() >= m.clip.y + m.clip.height))
      continue;
    const double size = std::max(2.0, m.size);
    switch (m.shape) {
      case MarkerShape::circle:
        cairo_new_sub_path(cr);
        cairo_arc(cr, x, y, size, 0, 2 * M_PI);
        fill_with_white_edge(cr, rgb(m.color));
        break;
      case MarkerShape::square:
        cairo_rectangle(cr, x - size, y - size, 2 * size, 2 * size);
        fill_with_white_edge(cr, rgb(m.color));
        break;
      case MarkerShape::cross:
        set_source(cr, rgb(m.color));
        cairo_set_line_width(cr, 2);
        cairo_move_to(cr, x - size, y - size);
        cairo_line_to(cr, x + size, y + size);
        cairo_move_to(cr, x - size, y + size);
        cairo_line_to(cr, x + size, y - size);
        cairo_stroke(cr);
        break;
      case MarkerShape::arrow: {
        const Eigen::Vector2d c(x, y), d(std::cos(m.heading), std::sin(m.heading)),
            n(-d.y(), d.x());
        polygon(cr, {c + 1.4 * m.size * d, c - m.size * d + 0.9 * m.size * n, c - 0.4 * m.size * d,
                     c - m.size * d - 0.9 * m.size * n});
        fill_with_white_edge(cr, rgb(m.color));
        break;
      }
    }
  }
  for (const Label& l : f.labels) {
    set_source(cr, rgb(l.color));
    // The rasteriser (OpenCV FreeType) puts a label's baseline one text height below its anchor.
    text(cr, l.at.x(), l.at.y() + l.height, l.text, l.height, Align::left, l.bold);
  }
  cairo_restore(cr);
}

void write_figure(const fs::path& base, double width, double height, double png_dpi,
                  const std::function<void(cairo_t*)>& draw) {
  make_directories(base.parent_path());
  auto vector_file = [&](const fs::path& path, Surface surface) {
    {
      const Context cr(cairo_create(surface.get()));
      draw(cr.get());
    }
    cairo_surface_finish(surface.get());
    check(surface.get(), path);
    surface.reset();
    rename_into_place(path.string() + ".tmp", path);
  };
  const fs::path pdf = base.string() + ".pdf", svg = base.string() + ".svg",
                 png = base.string() + ".png";
  Surface pdf_surface(cairo_pdf_surface_create((pdf.string() + ".tmp").c_str(), width, height));
  // A fixed date keeps the file the same from run to run.
  cairo_pdf_surface_set_metadata(pdf_surface.get(), CAIRO_PDF_METADATA_CREATE_DATE,
                                 "2020-08-23T00:00:00");
  cairo_pdf_surface_set_metadata(pdf_surface.get(), CAIRO_PDF_METADATA_CREATOR, "unscene figure");
  vector_file(pdf, std::move(pdf_surface));
  vector_file(svg,
              Surface(cairo_svg_surface_create((svg.string() + ".tmp").c_str(), width, height)));

  const double scale = png_dpi / 72;
  const Surface image(cairo_image_surface_create(
      CAIRO_FORMAT_RGB24, static_cast<int>(std::ceil(width * scale - 1e-6)),
      static_cast<int>(std::ceil(height * scale - 1e-6))));
  {
    const Context cr(cairo_create(image.get()));
    cairo_scale(cr.get(), scale, scale);
    draw(cr.get());
  }
  const std::string temp = png.string() + ".tmp";
  const cairo_status_t status = cairo_surface_write_to_png(image.get(), temp.c_str());
  if (status != CAIRO_STATUS_SUCCESS)
    throw Error(png.string() + ": cannot write: " + cairo_status_to_string(status));
  rename_into_place(temp, png);
}

}  // namespace unscene::figure
