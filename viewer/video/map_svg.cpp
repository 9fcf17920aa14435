#include "viewer/video/map_svg.h"

#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <tuple>
#include <unordered_map>
#include <vector>

namespace unscene {
namespace {

std::string hex(Color c) {
  char text[8];
  std::snprintf(text, sizeof text, "#%02x%02x%02x", c.r, c.g, c.b);
  return text;
}

std::string num(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.2f", v);
  std::string s = text;
  while (s.back() == '0') s.pop_back();
  if (s.back() == '.') s.pop_back();
  return s == "-0" ? "0" : s;
}

std::string escaped(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default:
        if (static_cast<unsigned char>(c) >= 32 || c == '\t') out += c;
    }
  }
  return out;
}

bool inside(const Box& panel, double x, double y) {
  return x >= panel.x && y >= panel.y && x <= panel.x + panel.width && y <= panel.y + panel.height;
}

bool same(const Box& a, const Box& b) {
  return a.x == b.x && a.y == b.y && a.width == b.width && a.height == b.height;
}

// A raster as rectangles: runs of one colour along each row, merged with the same run (same
// columns, same colour) of the rows below.
void image_rectangles(const ImageLayer& layer, const Box& panel, std::string& out) {
  const Image& im = layer.image;
  if (im.width == 0 || im.height == 0) return;
  const double sx = static_cast<double>(layer.area.width) / im.width;
  const double sy = static_cast<double>(layer.area.height) / im.height;
  auto colour = [&](int row, int col) {
    const uint8_t* p = &im.rgb[3 * (static_cast<size_t>(row) * im.width + col)];
    return std::make_tuple(p[0], p[1], p[2]);
  };
  struct Open {
    int first_row;
  };
  // Runs open from earlier rows, by (first column, end column, colour).
  std::map<std::tuple<int, int, std::tuple<uint8_t, uint8_t, uint8_t>>, Open> open;
  auto emit = [&](int c0, int c1, std::tuple<uint8_t, uint8_t, uint8_t> c, int r0, int r1) {
    const auto [r, g, b] = c;
    out += "<rect x=\"" + num(layer.area.x - panel.x + c0 * sx) + "\" y=\"" +
           num(layer.area.y - panel.y + r0 * sy) + "\" width=\"" + num((c1 - c0) * sx) +
           "\" height=\"" + num((r1 - r0) * sy) + "\" fill=\"" + hex(Color{r, g, b}) + "\"/>\n";
  };
  for (int row = 0; row <= im.height; ++row) {
    std::map<std::tuple<int, int, std::tuple<uint8_t, uint8_t, uint8_t>>, Open> next;
    for (int col = 0; row < im.height && col < im.width;) {
      const auto c = colour(row, col);
      int end = col + 1;
      while (end < im.width && colour(row, end) == c) ++end;
      const auto key = std::make_tuple(col, end, c);
      const auto it = open.find(key);
      next[key] = it != open.end() ? it->second : Open{row};
      if (it != open.end()) open.erase(it);
      col = end;
    }
    for (const auto& [key, run] : open)
      emit(std::get<0>(key), std::get<1>(key), std::get<2>(key), run.first_row, row);
    open = std::move(next);
  }
}

// A region of cells as one path: its boundaries as closed subpaths, filled even-odd so that
// holes stay open whatever their orientation.
void region_path(const CellRegion& region, const MapCells& map, const ImageLayer& layer,
                 const Box& panel, std::string& out) {
  const double sx = static_cast<double>(layer.area.width) / map.cols;
  const double sy = static_cast<double>(layer.area.height) / map.rows;
  std::string d;
  for (const auto& loop : cell_boundaries(region.cells, map.rows, map.cols)) {
    for (size_t i = 0; i < loop.size(); ++i)
      d += (i == 0 ? (d.empty() ? "M" : " M") : " L") +
           num(layer.area.x - panel.x + loop[i].x() * sx) + "," +
           num(layer.area.y - panel.y + loop[i].y() * sy);
    d += " Z";
  }
  if (d.empty()) return;
  out += "<path class=\"" + escaped(region.name) + "\"" +
         (region.room >= 0 ? " data-room=\"" + std::to_string(region.room) + "\"" : "") +
         " fill=\"" + hex(region.color) + "\" fill-rule=\"evenodd\" d=\"" + d + "\"/>\n";
}

}  // namespace

std::vector<std::vector<Eigen::Vector2i>> cell_boundaries(const std::vector<int>& cells, int rows,
                                                          int cols) {
  std::vector<uint8_t> in(static_cast<size_t>(rows) * cols, 0);
  for (int c : cells)
    if (c >= 0 && c < rows * cols) in[c] = 1;
  auto inside = [&](int r, int c) {
    return r >= 0 && c >= 0 && r < rows && c < cols && in[static_cast<size_t>(r) * cols + c];
  };
  // The edges between a cell of the region and one outside it, directed clockwise around the
  // region (the region on their right), each corner with its outgoing edges (two where cells
  // touch only at that corner).
  struct Edge {
    Eigen::Vector2i from, to;
    bool used = false;
  };
  std::vector<Edge> edges;
  std::unordered_map<int64_t, std::array<int, 2>> outgoing;
  auto key = [&](const Eigen::Vector2i& v) { return int64_t{v.y()} * (cols + 1) + v.x(); };
  auto add = [&](Eigen::Vector2i a, Eigen::Vector2i b) {
    auto& out = outgoing.try_emplace(key(a), std::array<int, 2>{-1, -1}).first->second;
    out[out[0] < 0 ? 0 : 1] = static_cast<int>(edges.size());
    edges.push_back({a, b});
  };
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      if (!inside(r, c)) continue;
      if (!inside(r - 1, c)) add({c, r}, {c + 1, r});
      if (!inside(r, c + 1)) add({c + 1, r}, {c + 1, r + 1});
      if (!inside(r + 1, c)) add({c + 1, r + 1}, {c, r + 1});
      if (!inside(r, c - 1)) add({c, r + 1}, {c, r});
    }
  std::vector<std::vector<Eigen::Vector2i>> loops;
  for (size_t first = 0; first < edges.size(); ++first) {
    if (edges[first].used) continue;
    std::vector<Eigen::Vector2i> corners;
    for (int e = static_cast<int>(first); !edges[e].used;) {
      edges[e].used = true;
      corners.push_back(edges[e].from);
      // At a corner that two cells share only diagonally, turn right: that keeps to the cell the
      // edge came along, so such cells are separate polygons.
      const Eigen::Vector2i d = edges[e].to - edges[e].from;
      const Eigen::Vector2i right(-d.y(), d.x());
      const std::array<int, 2>& next = outgoing.at(key(edges[e].to));
      // Each incoming edge has its own outgoing one, so the walk comes back to `first`.
      e = next[1] >= 0 && edges[next[1]].to - edges[next[1]].from == right ? next[1] : next[0];
    }
    // Leave out corners where the boundary goes straight on.
    std::vector<Eigen::Vector2i> loop;
    const size_t n = corners.size();
    for (size_t i = 0; i < n; ++i) {
      const Eigen::Vector2i in_dir = corners[i] - corners[(i + n - 1) % n];
      const Eigen::Vector2i out_dir = corners[(i + 1) % n] - corners[i];
      if (in_dir != out_dir) loop.push_back(corners[i]);
    }
    loops.push_back(std::move(loop));
  }
  return loops;
}

std::string panel_svg(const FrameDescription& f, const Box& panel, const std::string& title,
                      const MapCells* map) {
  std::string out = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  out += "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + std::to_string(panel.width) +
         "\" height=\"" + std::to_string(panel.height) + "\" viewBox=\"0 0 " +
         std::to_string(panel.width) + " " + std::to_string(panel.height) + "\">\n";
  out += "<title>" + escaped(title) + "</title>\n";
  out += "<defs><clipPath id=\"panel\"><rect width=\"" + std::to_string(panel.width) +
         "\" height=\"" + std::to_string(panel.height) + "\"/></clipPath></defs>\n";
  out += "<g clip-path=\"url(#panel)\">\n";
  out += "<rect class=\"background\" width=\"" + std::to_string(panel.width) + "\" height=\"" +
         std::to_string(panel.height) + "\" fill=\"" + hex(f.background) + "\"/>\n";
  for (const ImageLayer& layer : f.images) {
    if (!inside(panel, layer.area.x, layer.area.y) ||
        !inside(panel, layer.area.x + layer.area.width, layer.area.y + layer.area.height))
      continue;
    out += "<g class=\"" + escaped(layer.name) + "\" shape-rendering=\"crispEdges\">\n";
    if (map && layer.name == map->layer && map->rows == layer.image.height &&
        map->cols == layer.image.width) {
      for (const CellRegion& region : map->regions) region_path(region, *map, layer, panel, out);
    } else {
      image_rectangles(layer, panel, out);
    }
    out += "</g>\n";
  }
  for (const RectangleShape& r : f.rectangles) {
    if (!inside(panel, r.box.x, r.box.y) ||
        !inside(panel, r.box.x + r.box.width, r.box.y + r.box.height))
      continue;
    const std::string paint = r.line_width > 0
                                  ? "fill=\"none\" stroke=\"" + hex(r.color) +
                                        "\" stroke-width=\"" + std::to_string(r.line_width) + "\""
                                  : "fill=\"" + hex(r.color) + "\"";
    out += "<rect x=\"" + std::to_string(r.box.x - panel.x) + "\" y=\"" +
           std::to_string(r.box.y - panel.y) + "\" width=\"" + std::to_string(r.box.width) +
           "\" height=\"" + std::to_string(r.box.height) + "\" " + paint +
           (r.alpha < 1 ? " opacity=\"" + num(r.alpha) + "\"" : "") + "/>\n";
  }
  auto at = [&](const Eigen::Vector2d& p) {
    return num(p.x() - panel.x) + "," + num(p.y() - panel.y);
  };
  for (const Polyline& line : f.lines) {
    if (!same(line.clip, panel) || line.points.size() < 2) continue;
    // One polyline per run of segments of one colour.
    out += "<g class=\"" + escaped(line.name) + "\" fill=\"none\" stroke-width=\"" +
           num(line.width) + "\" stroke-linecap=\"round\" stroke-linejoin=\"round\">\n";
    auto colour_of = [&](size_t segment) {
      if (line.colors.size() >= line.points.size() - 1) return line.colors[segment];
      return line.colors.empty() ? Color{} : line.colors[0];
    };
    for (size_t i = 1; i < line.points.size();) {
      const Color c = colour_of(i - 1);
      std::string points = at(line.points[i - 1]);
      size_t j = i;
      for (; j < line.points.size(); ++j) {
        const Color d = colour_of(j - 1);
        if (d.r != c.r || d.g != c.g || d.b != c.b) break;
        points += " " + at(line.points[j]);
      }
      out += "<polyline stroke=\"" + hex(c) + "\" points=\"" + points + "\"/>\n";
      i = j;
    }
    out += "</g>\n";
  }
  for (const Marker& m : f.markers) {
    if (!same(m.clip, panel) || !inside(panel, m.at.x(), m.at.y())) continue;
    const std::string cls = "class=\"marker " + escaped(m.name) + "\" ";
    const std::string x = num(m.at.x() - panel.x), y = num(m.at.y() - panel.y);
    switch (m.shape) {
      case MarkerShape::circle:
        out += "<circle " + cls + "cx=\"" + x + "\" cy=\"" + y + "\" r=\"" + num(m.size) +
               "\" fill=\"" + hex(m.color) + "\" stroke=\"#ffffff\"/>\n";
        break;
      case MarkerShape::square:
        out += "<rect " + cls + "x=\"" + num(m.at.x() - panel.x - m.size) + "\" y=\"" +
               num(m.at.y() - panel.y - m.size) + "\" width=\"" + num(2 * m.size) + "\" height=\"" +
               num(2 * m.size) + "\" fill=\"" + hex(m.color) + "\" stroke=\"#ffffff\"/>\n";
        break;
      case MarkerShape::cross: {
        const Eigen::Vector2d a(m.size, m.size), b(m.size, -m.size);
        out += "<path " + cls + "d=\"M" + at(m.at - a) + " L" + at(m.at + a) + " M" + at(m.at - b) +
               " L" + at(m.at + b) + "\" stroke=\"" + hex(m.color) +
               "\" stroke-width=\"2\" fill=\"none\"/>\n";
        break;
      }
      case MarkerShape::arrow: {
        // The rasteriser's arrow: a tip, two barbs and a notch.
        const Eigen::Vector2d d(std::cos(m.heading), std::sin(m.heading)), n(-d.y(), d.x());
        out += "<polygon " + cls + "points=\"" + at(m.at + 1.4 * m.size * d) + " " +
               at(m.at - m.size * d + 0.9 * m.size * n) + " " + at(m.at - 0.4 * m.size * d) + " " +
               at(m.at - m.size * d - 0.9 * m.size * n) + "\" fill=\"" + hex(m.color) +
               "\" stroke=\"#ffffff\"/>\n";
        break;
      }
    }
  }
  for (const Label& l : f.labels) {
    if (!inside(panel, l.at.x(), l.at.y())) continue;
    // The rasteriser's labels hang from their top-left corner; SVG's stand on a baseline.
    out += "<text x=\"" + num(l.at.x() - panel.x) + "\" y=\"" +
           num(l.at.y() - panel.y + 0.8 * l.height) +
           "\" font-family=\"DejaVu Sans, Verdana, sans-serif\" font-size=\"" + num(l.height) +
           "\" fill=\"" + hex(l.color) + "\"" + (l.bold ? " font-weight=\"bold\"" : "") + ">" +
           escaped(l.text) + "</text>\n";
  }
  out += "</g>\n</svg>\n";
  return out;
}

}  // namespace unscene
