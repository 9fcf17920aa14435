#include "sim/mp3d_house.h"

#include <cassert>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "sim/error.h"
#include "sim/io.h"

namespace unscene {
namespace {

// One line split into fields, with what the errors need to name it.
struct Line {
  int number = 0;  // 1-based
  std::vector<std::string> fields;
};

class HouseReader {
 public:
  HouseReader(const std::string& text, const std::string& source) : source_(source) {
    std::istringstream in(text);
    std::string raw;
    int number = 0;
    while (std::getline(in, raw)) {
      ++number;
      std::istringstream words(raw);
      Line line{number, {}};
      for (std::string w; words >> w;) line.fields.push_back(w);
      if (!line.fields.empty()) lines_.push_back(std::move(line));
    }
  }

  [[noreturn]] void fail(const Line& line, const std::string& problem) const {
    throw Error(source_ + ":" + std::to_string(line.number) + ": " + problem);
  }

  // The next line, which must begin with `letter` and have at least `fields` fields; `what`
  // names it ("region 3 of 12").
  const Line& next(const std::string& letter, size_t fields, const std::string& what) {
    if (at_ >= lines_.size())
      throw Error(source_ + ": ends before " + what + " that the H line counts (" + letter +
                  " line)");
    const Line& line = lines_[at_++];
    if (line.fields[0] != letter)
      fail(line, "expected " + what + " (a " + letter + " line), found a " + line.fields[0] +
                     " line: the counts on the H line do not match the file");
    if (line.fields.size() < fields)
      fail(line, "the " + letter + " line has " + std::to_string(line.fields.size()) +
                     " fields, expected at least " + std::to_string(fields));
    return line;
  }

  bool done() const { return at_ >= lines_.size(); }
  const Line& peek() const { return lines_[at_]; }

  double number(const Line& line, size_t i) const {
    const std::string& s = line.fields.at(i);
    char* end = nullptr;
    const double v = std::strtod(s.c_str(), &end);
    if (end != s.c_str() + s.size() || !std::isfinite(v))
      fail(line, "field " + std::to_string(i + 1) + " of the " + line.fields[0] +
                     " line is not a number: '" + s + "'");
    return v;
  }
  int integer(const Line& line, size_t i) const {
    const std::string& s = line.fields.at(i);
    char* end = nullptr;
    const long v = std::strtol(s.c_str(), &end, 10);
    if (end != s.c_str() + s.size() || v < -1 || v > 100000000)
      fail(line, "field " + std::to_string(i + 1) + " of the " + line.fields[0] +
                     " line is not an index or count: '" + s + "'");
    return static_cast<int>(v);
  }
  Vec3 vec3(const Line& line, size_t i) const {
    return {number(line, i), number(line, i + 1), number(line, i + 2)};
  }
  Mp3dBox box(const Line& line, size_t i) const { return {vec3(line, i), vec3(line, i + 3)}; }
  // The index field must be the line's position in its section.
  void expect_index(const Line& line, size_t i, int expected) const {
    const int index = integer(line, i);
    if (index != expected)
      fail(line, "the " + line.fields[0] + " line has index " + std::to_string(index) +
                     ", expected " + std::to_string(expected));
  }
  void expect_reference(const Line& line, size_t i, int count, const char* what,
                        bool none_allowed) const {
    const int ref = integer(line, i);
    if ((ref == -1 && none_allowed) || (ref >= 0 && ref < count)) return;
    fail(line, "the " + line.fields[0] + " line names " + what + " " + std::to_string(ref) +
                   " of " + std::to_string(count));
  }

 private:
  std::string source_;
  std::vector<Line> lines_;
  size_t at_ = 0;
};

std::string what(const char* kind, size_t i, size_t n) {
  return std::string(kind) + " " + std::to_string(i) + " of " + std::to_string(n);
}

std::string num(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.4f", v);
  std::string s = text;
  if (s == "-0.0000") s = "0.0000";
  return s;
}
std::string vec(const Vec3& v) { return num(v.x()) + " " + num(v.y()) + " " + num(v.z()); }
std::string box(const Mp3dBox& b) { return vec(b.lo) + "  " + vec(b.hi); }

}  // namespace

std::vector<Vec2> Mp3dHouse::region_polygon(int region) const {
  for (size_t s = 0; s < surfaces.size(); ++s) {
    if (surfaces[s].region != region) continue;
    std::vector<Vec2> polygon;
    for (const Mp3dVertex& v : vertices)
      if (v.surface == static_cast<int>(s)) polygon.emplace_back(v.position.x(), v.position.y());
    if (polygon.size() >= 3) return polygon;
  }
  return {};
}

char mp3d_label_of(RoomType type) {
  switch (type) {
    case RoomType::bathroom: return 'a';
    case RoomType::bedroom: return 'b';
    case RoomType::dining_room: return 'd';
    case RoomType::kitchen: return 'k';
    case RoomType::living_room: return 'l';
    case RoomType::hallway: return 'h';
    case RoomType::entryway: return 'e';
    case RoomType::closet: return 'c';
    case RoomType::laundry: return 'j';
    case RoomType::office: return 'o';
    case RoomType::toilet: return 't';
  }
  return 'z';
}

std::optional<RoomType> room_type_of_mp3d_label(char label) {
  switch (label) {
    case 'a': return RoomType::bathroom;
    case 'b': return RoomType::bedroom;
    case 'd': return RoomType::dining_room;
    case 'k': return RoomType::kitchen;
    case 'l': return RoomType::living_room;
    case 'h': return RoomType::hallway;
    case 's': return RoomType::hallway;  // stairs
    case 'e': return RoomType::entryway;
    case 'c': return RoomType::closet;
    case 'j': return RoomType::laundry;
    case 'u': return RoomType::laundry;  // utility room
    case 't': return RoomType::toilet;
    case 'o': return RoomType::office;
    // Rooms that are never targets and have no type of ours: family room, garage, library,
    // meeting room, lounge, rec room, tv room, gym, other room, bar, classroom, dining booth,
    // spa. They stay inside the house (class 1 of every belief map).
    case 'f':
    case 'g':
    case 'i':
    case 'm':
    case 'n':
    case 'r':
    case 'v':
    case 'w':
    case 'z':
    case 'B':
    case 'C':
    case 'D':
    case 'S': return RoomType::office;
    default:  // p porch, x outdoor, y balcony, Z junk, - no label
      return std::nullopt;
  }
}

Mp3dHouse parse_mp3d_house(const std::string& text, const std::string& source) {
  HouseReader r(text, source);
  if (r.done()) throw Error(source + ": empty, not an MP3D .house file");
  {
    const Line& first = r.peek();
    if (first.fields[0] != "ASCII")
      r.fail(first, "not an MP3D .house file (it must begin with 'ASCII 1.1')");
    r.next("ASCII", 1, "the ASCII header");
  }
  Mp3dHouse h;
  const Line& head = r.next("H", 24, "the H line");
  h.name = head.fields[1];
  h.label = head.fields[2];
  h.image_count = r.integer(head, 3);
  const int panoramas = r.integer(head, 4), vertices = r.integer(head, 5),
            surfaces = r.integer(head, 6);
  h.segment_count = r.integer(head, 7);
  h.object_count = r.integer(head, 8);
  h.category_count = r.integer(head, 9);
  const int regions = r.integer(head, 10), portals = r.integer(head, 11),
            levels = r.integer(head, 12);
  for (int count : {h.image_count, panoramas, vertices, surfaces, h.segment_count, h.object_count,
                    h.category_count, regions, portals, levels})
    if (count < 0) r.fail(head, "the H line has a negative count");
  h.box = r.box(head, 18);

  for (int i = 0; i < levels; ++i) {
    const Line& l = r.next("L", 13, what("level", i, levels));
    r.expect_index(l, 1, i);
    h.levels.push_back({r.integer(l, 2), l.fields[3], r.vec3(l, 4), r.box(l, 7)});
  }
  for (int i = 0; i < regions; ++i) {
    const Line& l = r.next("R", 16, what("region", i, regions));
    r.expect_index(l, 1, i);
    r.expect_reference(l, 2, levels, "level", true);
    if (l.fields[5].size() != 1) r.fail(l, "region label '" + l.fields[5] + "' is not one letter");
    h.regions.push_back(
        {r.integer(l, 2), l.fields[5][0], r.vec3(l, 6), r.box(l, 9), r.number(l, 15)});
  }
  for (int i = 0; i < portals; ++i) {
    const Line& l = r.next("P", 11, what("portal", i, portals));
    r.expect_index(l, 1, i);
    r.expect_reference(l, 2, regions, "region", true);
    r.expect_reference(l, 3, regions, "region", true);
    h.portals.push_back({r.integer(l, 2), r.integer(l, 3), l.fields[4], r.box(l, 5)});
  }
  for (int i = 0; i < surfaces; ++i) {
    const Line& l = r.next("S", 17, what("surface", i, surfaces));
    r.expect_index(l, 1, i);
    r.expect_reference(l, 2, regions, "region", true);
    h.surfaces.push_back({r.integer(l, 2), l.fields[4], r.vec3(l, 5), r.vec3(l, 8), r.box(l, 11)});
  }
  for (int i = 0; i < vertices; ++i) {
    const Line& l = r.next("V", 10, what("vertex", i, vertices));
    r.expect_index(l, 1, i);
    r.expect_reference(l, 2, surfaces, "surface", false);
    h.vertices.push_back({r.integer(l, 2), l.fields[3], r.vec3(l, 4), r.vec3(l, 7)});
  }
  for (int i = 0; i < panoramas; ++i) {
    const Line& l = r.next("P", 8, what("panorama", i, panoramas));
    r.expect_index(l, 2, i);
    r.expect_reference(l, 3, regions, "region", true);
    h.panoramas.push_back({l.fields[1], r.integer(l, 3), r.vec3(l, 5)});
  }
  for (int i = 0; i < h.image_count; ++i) r.next("I", 2, what("image", i, h.image_count));
  for (int i = 0; i < h.category_count; ++i) r.next("C", 2, what("category", i, h.category_count));
  for (int i = 0; i < h.object_count; ++i) r.next("O", 2, what("object", i, h.object_count));
  for (int i = 0; i < h.segment_count; ++i) r.next("E", 2, what("segment", i, h.segment_count));
  if (!r.done())
    r.fail(r.peek(), "a " + r.peek().fields[0] +
                         " line after every line that the H line counts: the counts do not "
                         "match the file");
  return h;
}

Mp3dHouse load_mp3d_house(const std::filesystem::path& path) {
  return parse_mp3d_house(read_file(path), path.string());
}

std::string mp3d_house_text(const Mp3dHouse& h) {
  assert(h.image_count == 0 && h.category_count == 0 && h.object_count == 0 &&
         h.segment_count == 0);
  std::string out = "ASCII 1.1\n";
  auto line = [&](const std::string& s) { out += s + "\n"; };
  auto count = [](size_t n) { return std::to_string(n); };
  line("H  " + h.name + " " + h.label + "  0 " + count(h.panoramas.size()) + " " +
       count(h.vertices.size()) + " " + count(h.surfaces.size()) + " 0 0 0 " +
       count(h.regions.size()) + " " + count(h.portals.size()) + " " + count(h.levels.size()) +
       "  0 0 0 0 0  " + box(h.box) + "  0 0 0 0 0");
  for (size_t i = 0; i < h.levels.size(); ++i) {
    const Mp3dLevel& l = h.levels[i];
    line("L  " + count(i) + " " + std::to_string(l.region_count) + " " + l.label + "  " +
         vec(l.position) + "  " + box(l.box) + "  0 0 0 0 0");
  }
  for (size_t i = 0; i < h.regions.size(); ++i) {
    const Mp3dRegion& g = h.regions[i];
    line("R  " + count(i) + " " + std::to_string(g.level) + " 0 0 " + std::string(1, g.label) +
         "  " + vec(g.position) + "  " + box(g.box) + "  " + num(g.height) + "  0 0 0 0");
  }
  for (size_t i = 0; i < h.portals.size(); ++i) {
    const Mp3dPortal& p = h.portals[i];
    line("P  " + count(i) + " " + std::to_string(p.region0) + " " + std::to_string(p.region1) +
         " " + p.label + "  " + box(p.box) + "  0 0 0 0");
  }
  for (size_t i = 0; i < h.surfaces.size(); ++i) {
    const Mp3dSurface& s = h.surfaces[i];
    line("S  " + count(i) + " " + std::to_string(s.region) + " 0 " + s.label + "  " +
         vec(s.position) + "  " + vec(s.normal) + "  " + box(s.box) + "  0 0 0 0 0");
  }
  for (size_t i = 0; i < h.vertices.size(); ++i) {
    const Mp3dVertex& v = h.vertices[i];
    line("V  " + count(i) + " " + std::to_string(v.surface) + " " + v.label + "  " +
         vec(v.position) + "  " + vec(v.normal) + "  0 0 0");
  }
  for (size_t i = 0; i < h.panoramas.size(); ++i) {
    const Mp3dPanorama& p = h.panoramas[i];
    line("P  " + p.name + "  " + count(i) + " " + std::to_string(p.region) + " 0  " +
         vec(p.position) + "  0 0 0 0 0");
  }
  return out;
}

void save_mp3d_house(const Mp3dHouse& house, const std::filesystem::path& path) {
  write_file_atomic(path, mp3d_house_text(house));
}

}  // namespace unscene
