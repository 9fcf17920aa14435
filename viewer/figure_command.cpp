#include "viewer/figure_command.h"

#include <cairo-pdf.h>
#include <cairo-svg.h>
#include <cairo.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <functional>

#include "sim/error.h"
#include "sim/house.h"
#include "sim/io.h"
#include "viewer/room_priors.h"

namespace unscene {
namespace {

namespace fs = std::filesystem;

// Figure sizes in points (1/72 in): a two-column paper's page width.
constexpr double kPageWidth = 7.0 * 72;

// Viridis, sampled at eight stops and interpolated.
void viridis(double t, double& r, double& g, double& b) {
  static const double stops[8][3] = {{0.267, 0.005, 0.329}, {0.275, 0.194, 0.497},
                                     {0.213, 0.359, 0.552}, {0.153, 0.498, 0.558},
                                     {0.122, 0.633, 0.531}, {0.288, 0.762, 0.428},
                                     {0.626, 0.854, 0.223}, {0.993, 0.906, 0.144}};
  t = std::clamp(t, 0.0, 1.0) * 7;
  const int i = std::min(6, static_cast<int>(t));
  const double f = t - i;
  r = stops[i][0] * (1 - f) + stops[i + 1][0] * f;
  g = stops[i][1] * (1 - f) + stops[i + 1][1] * f;
  b = stops[i][2] * (1 - f) + stops[i + 1][2] * f;
}

void text(cairo_t* cr, double x, double y, const std::string& s, double size, bool centred) {
  cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
  cairo_text_extents_t e;
  cairo_text_extents(cr, s.c_str(), &e);
  cairo_move_to(cr, centred ? x - e.width / 2 - e.x_bearing : x, y);
  cairo_show_text(cr, s.c_str());
}

// Draws one figure three times: PDF and SVG (vector) and PNG (at `png_scale` x), each
// written to a temporary name and renamed.
void write_figure(const fs::path& base, double width, double height, double png_scale,
                  const std::function<void(cairo_t*)>& draw) {
  make_directories(base.parent_path());
  auto finish = [&](cairo_surface_t* surface, const fs::path& temp, const fs::path& final_path) {
    cairo_t* cr = cairo_create(surface);
    draw(cr);
    cairo_destroy(cr);
    cairo_surface_finish(surface);
    const cairo_status_t status = cairo_surface_status(surface);
    cairo_surface_destroy(surface);
    if (status != CAIRO_STATUS_SUCCESS)
      throw Error(final_path.string() + ": cannot write: " + cairo_status_to_string(status));
    std::error_code ec;
    fs::rename(temp, final_path, ec);
    if (ec) throw Error(final_path.string() + ": cannot write: " + ec.message());
  };
  const fs::path pdf = base.string() + ".pdf", svg = base.string() + ".svg",
                 png = base.string() + ".png";
  cairo_surface_t* p = cairo_pdf_surface_create((pdf.string() + ".tmp").c_str(), width, height);
  // A fixed date keeps the file the same from run to run.
  cairo_pdf_surface_set_metadata(p, CAIRO_PDF_METADATA_CREATE_DATE, "2020-08-23T00:00:00");
  cairo_pdf_surface_set_metadata(p, CAIRO_PDF_METADATA_CREATOR, "unscene figure");
  finish(p, pdf.string() + ".tmp", pdf);
  finish(cairo_svg_surface_create((svg.string() + ".tmp").c_str(), width, height),
         svg.string() + ".tmp", svg);
  cairo_surface_t* image = cairo_image_surface_create(
      CAIRO_FORMAT_RGB24, static_cast<int>(std::ceil(width * png_scale)),
      static_cast<int>(std::ceil(height * png_scale)));
  cairo_t* cr = cairo_create(image);
  cairo_scale(cr, png_scale, png_scale);
  draw(cr);
  cairo_destroy(cr);
  const std::string temp = png.string() + ".tmp";
  const cairo_status_t status = cairo_surface_write_to_png(image, temp.c_str());
  cairo_surface_destroy(image);
  if (status != CAIRO_STATUS_SUCCESS)
    throw Error(png.string() + ": cannot write: " + cairo_status_to_string(status));
  std::error_code ec;
  fs::rename(temp, png, ec);
  if (ec) throw Error(png.string() + ": cannot write: " + ec.message());
}

struct PriorsOptions {
  std::string houses;
  std::string out;
  int cells = 48;
};

void priors_figure(const PriorsOptions& o) {
  if (o.cells < 4 || o.cells > 512) throw UsageError("--cells must be in [4, 512]");
  const HouseSet set(o.houses);
  std::vector<HousePlan> plans;
  for (const std::string& id : set.ids()) plans.push_back(load_house_plan(set.dir() / (id + ".house.json")));
  if (plans.empty()) throw Error(o.houses + ": no *.house.json plans");
  const RoomPriors priors = room_priors(plans, o.cells);
  if (priors.houses == 0) throw Error(o.houses + ": no house has a kitchen");

  const double margin = 10, gap = 8, title = 14, legend = 26;
  const double panel = (kPageWidth - 2 * margin - 4 * gap) / kNumTargetTypes;
  const double height = margin + title + panel + legend + margin;
  float top = 0;
  for (const auto& d : priors.density)
    for (float v : d) top = std::max(top, v);
  auto draw = [&](cairo_t* cr) {
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    for (int t = 0; t < kNumTargetTypes; ++t) {
      const double x0 = margin + t * (panel + gap), y0 = margin + title;
      // The density as an image, drawn unsmoothed: one pixel a cell.
      const int n = priors.cells;
      cairo_surface_t* image = cairo_image_surface_create(CAIRO_FORMAT_RGB24, n, n);
      cairo_surface_flush(image);
      unsigned char* data = cairo_image_surface_get_data(image);
      const int stride = cairo_image_surface_get_stride(image);
      for (int row = 0; row < n; ++row)
        for (int col = 0; col < n; ++col) {
          double r, g, b;
          viridis(priors.density[t][static_cast<size_t>(row) * n + col] / top, r, g, b);
          uint32_t* px = reinterpret_cast<uint32_t*>(data + row * stride) + col;
          *px = (static_cast<uint32_t>(r * 255 + 0.5) << 16) |
                (static_cast<uint32_t>(g * 255 + 0.5) << 8) | static_cast<uint32_t>(b * 255 + 0.5);
        }
      cairo_surface_mark_dirty(image);
      cairo_save(cr);
      cairo_translate(cr, x0, y0);
      cairo_scale(cr, panel / n, panel / n);
      cairo_set_source_surface(cr, image, 0, 0);
      cairo_pattern_set_filter(cairo_get_source(cr), CAIRO_FILTER_NEAREST);
      cairo_rectangle(cr, 0, 0, n, n);
      cairo_fill(cr);
      cairo_restore(cr);
      cairo_surface_destroy(image);
      cairo_set_source_rgb(cr, 0, 0, 0);
      cairo_set_line_width(cr, 0.5);
      cairo_rectangle(cr, x0, y0, panel, panel);
      cairo_stroke(cr);
      std::string name(name_of(static_cast<RoomType>(t)));
      for (char& ch : name)
        if (ch == '_') ch = ' ';
      text(cr, x0 + panel / 2, margin + 9, name, 8, true);
    }
    // The colour bar: share of houses.
    const double bx = margin, by = margin + title + panel + 8, bw = 120, bh = 6;
    for (int i = 0; i < 120; ++i) {
      double r, g, b;
      viridis(i / 119.0, r, g, b);
      cairo_set_source_rgb(cr, r, g, b);
      cairo_rectangle(cr, bx + i * bw / 120, by, bw / 120 + 0.05, bh);
      cairo_fill(cr);
    }
    cairo_set_source_rgb(cr, 0, 0, 0);
    char label[160];
    std::snprintf(label, sizeof label, "0   share of houses   %.2f        %d houses, scaled and mirrored: kitchen bottom-left",
                  top, priors.houses);
    text(cr, bx, by + bh + 9, label, 6.5, false);
  };
  const fs::path base = fs::path(o.out) / "priors";
  write_figure(base, kPageWidth, height, 300.0 / 72, draw);
  std::printf("wrote %s.{pdf,svg,png} from %d houses\n", base.c_str(), priors.houses);
}

}  // namespace

void add_figure_command(CLI::App& app) {
  CLI::App* figure = app.add_subcommand("figure", "Paper figures as PDF, SVG and PNG (Cairo)");
  figure->require_subcommand(1);
  auto po = std::make_shared<PriorsOptions>();
  CLI::App* priors = figure->add_subcommand(
      "priors", "Figure 2: room-type densities with every house's kitchen bottom-left");
  priors->add_option("--houses", po->houses, "directory of *.house.json plans")->required();
  priors->add_option("--out", po->out, "output directory")->required();
  priors->add_option("--cells", po->cells, "density grid cells a side")->capture_default_str();
  priors->callback([po] { priors_figure(*po); });
}

}  // namespace unscene
