#include "sim/house_stats.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <optional>
#include <set>
#include <sstream>

#include "sim/error.h"

namespace unscene {
namespace {

// Real-plan targets (FACTS.md): median share of floor area with its 10th-90th percentile.
struct ShareTarget {
  double median, p10, p90;
};
std::optional<ShareTarget> share_target(RoomType t) {
  switch (t) {
    case RoomType::living_room: return ShareTarget{0.35, 0.25, 0.47};
    case RoomType::kitchen: return ShareTarget{0.22, 0.08, 0.40};
    case RoomType::bedroom: return ShareTarget{0.20, 0.13, 0.51};
    case RoomType::bathroom: return ShareTarget{0.058, 0.035, 0.10};
    case RoomType::hallway: return ShareTarget{0.07, -1, -1};
    case RoomType::laundry: return ShareTarget{0.045, -1, -1};
    case RoomType::toilet: return ShareTarget{0.027, -1, -1};
    case RoomType::closet: return ShareTarget{0.021, -1, -1};
    default: return std::nullopt;
  }
}

std::string fmt(const char* format, double a, double b = 0, double c = 0) {
  char buffer[128];
  std::snprintf(buffer, sizeof buffer, format, a, b, c);
  return buffer;
}

}  // namespace

double percentile(std::vector<double> values, double q) {
  if (values.empty()) return std::nan("");
  std::sort(values.begin(), values.end());
  const double pos = q * static_cast<double>(values.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos));
  const size_t hi = std::min(values.size() - 1, lo + 1);
  return values[lo] + (pos - static_cast<double>(lo)) * (values[hi] - values[lo]);
}

double median(std::vector<double> values) { return percentile(std::move(values), 0.5); }

std::vector<HousePlan> load_house_plans(const std::filesystem::path& dir) {
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) throw Error(dir.string() + ": not a directory");
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (name.size() > 11 && name.compare(name.size() - 11, 11, ".house.json") == 0)
      files.push_back(entry.path());
  }
  if (files.empty()) throw Error(dir.string() + ": no *.house.json plans");
  std::sort(files.begin(), files.end());
  std::vector<HousePlan> plans;
  for (const auto& f : files) plans.push_back(load_house_plan(f));
  return plans;
}

HouseStats compute_house_stats(const std::vector<HousePlan>& plans) {
  HouseStats s;
  s.houses = static_cast<int>(plans.size());
  for (RoomType t : kAllRoomTypes) s.types[t];
  for (const HousePlan& plan : plans) {
    const double area = plan.floor_area();
    s.floor_areas.push_back(area);
    s.room_counts.push_back(static_cast<int>(plan.rooms.size()));
    ++s.shapes[plan.shape];
    std::map<RoomType, double> type_area;
    std::map<RoomType, int> type_count;
    for (const Room& room : plan.rooms) {
      type_area[room.type] += signed_area(room.polygon);
      ++type_count[room.type];
    }
    std::vector<int> openings(plan.rooms.size(), 0);
    for (const Door& d : plan.doors) {
      const Wall& w = plan.walls[d.wall];
      ++openings[w.room_a];
      if (!w.exterior()) ++openings[w.room_b];
    }
    std::set<std::pair<int, int>> open_pairs;
    for (const Wall& w : plan.walls)
      if (w.open && open_pairs.insert({w.room_a, w.room_b}).second)
        ++openings[w.room_a], ++openings[w.room_b];
    for (RoomType t : kAllRoomTypes) {
      RoomTypeStats& ts = s.types[t];
      ts.rooms_per_house.push_back(type_count[t]);
      if (type_count[t] > 0) {
        ++ts.houses_with;
        ts.area_shares.push_back(type_area[t] / area);
      }
    }
    for (size_t i = 0; i < plan.rooms.size(); ++i)
      s.types[plan.rooms[i].type].doorways_per_room.push_back(openings[i]);
    std::set<std::pair<RoomType, RoomType>> pairs;
    const auto connections = plan.room_connections();
    for (size_t i = 0; i < connections.size(); ++i)
      for (int j : connections[i]) {
        RoomType a = plan.rooms[i].type, b = plan.rooms[j].type;
        if (b < a) std::swap(a, b);
        pairs.insert({a, b});
      }
    for (const auto& p : pairs) ++s.connections[p];
  }
  return s;
}

std::string format_house_stats(const HouseStats& s) {
  std::ostringstream out;
  std::vector<double> areas = s.floor_areas;
  std::vector<double> counts(s.room_counts.begin(), s.room_counts.end());
  out << "houses: " << s.houses << "\n";
  out << "floor area m2: median " << fmt("%.0f", median(areas)) << ", range "
      << fmt("%.0f-%.0f", *std::min_element(areas.begin(), areas.end()),
             *std::max_element(areas.begin(), areas.end()))
      << "  (target roughly 50-300)\n";
  out << "rooms per house: median " << fmt("%.0f", median(counts)) << ", range "
      << fmt("%.0f-%.0f", *std::min_element(counts.begin(), counts.end()),
             *std::max_element(counts.begin(), counts.end()))
      << "  (target 4-14)\n";
  out << "footprints:";
  for (const auto& [shape, n] : s.shapes) out << " " << shape << " " << n;
  out << "\n\n";

  out << "type          houses  rooms/house  area share: median (p10-p90)   target median "
         "(p10-p90)  doorways/room\n";
  for (const auto& [type, ts] : s.types) {
    char line[256];
    const double mean_rooms =
        std::accumulate(ts.rooms_per_house.begin(), ts.rooms_per_house.end(), 0.0) /
        std::max(1, s.houses);
    const double mean_doors =
        ts.doorways_per_room.empty()
            ? 0
            : std::accumulate(ts.doorways_per_room.begin(), ts.doorways_per_room.end(), 0.0) /
                  static_cast<double>(ts.doorways_per_room.size());
    std::string share = "-";
    if (!ts.area_shares.empty())
      share = fmt("%.3f (%.3f-%.3f)", median(ts.area_shares), percentile(ts.area_shares, 0.1),
                  percentile(ts.area_shares, 0.9));
    std::string target = "-";
    if (const auto t = share_target(type))
      target =
          t->p10 < 0 ? fmt("%.3f", t->median) : fmt("%.3f (%.3f-%.3f)", t->median, t->p10, t->p90);
    std::snprintf(line, sizeof line, "%-13s %6.0f%% %12.2f  %-30s %-24s %.2f\n",
                  std::string(name_of(type)).c_str(),
                  100.0 * ts.houses_with / std::max(1, s.houses), mean_rooms, share.c_str(),
                  target.c_str(), mean_doors);
    out << line;
  }

  const RoomTypeStats& bedrooms = s.types.at(RoomType::bedroom);
  std::map<int, int> bedroom_hist;
  for (int n : bedrooms.rooms_per_house) ++bedroom_hist[n];
  out << "\nbedrooms per house:";
  for (const auto& [n, c] : bedroom_hist)
    out << fmt("  %.0f: %.0f%%", n, 100.0 * c / std::max(1, s.houses));
  out << "   (target 1: 50%, 2: 30%, 3: 11%)\n";
  const RoomTypeStats& baths = s.types.at(RoomType::bathroom);
  int one = 0, two = 0;
  for (int d : baths.doorways_per_room) one += d == 1, two += d == 2;
  const double nb = std::max<size_t>(1, baths.doorways_per_room.size());
  out << "bathroom doorways: one " << fmt("%.0f%%", 100.0 * one / nb) << ", two "
      << fmt("%.0f%%", 100.0 * two / nb) << "   (target one 83%, two 14%)\n";

  std::vector<std::pair<int, std::pair<RoomType, RoomType>>> ranked;
  for (const auto& [pair, n] : s.connections) ranked.push_back({n, pair});
  std::sort(ranked.begin(), ranked.end(), [](const auto& a, const auto& b) {
    return a.first != b.first ? a.first > b.first : a.second < b.second;
  });
  out << "\nmost frequent connections (share of houses):\n";
  for (size_t i = 0; i < std::min<size_t>(12, ranked.size()); ++i)
    out << "  " << name_of(ranked[i].second.first) << " - " << name_of(ranked[i].second.second)
        << fmt(": %.0f%%\n", 100.0 * ranked[i].first / std::max(1, s.houses));
  out << "  (real plans, most frequent first: bedroom-closet, bedroom-outside, balcony-bedroom,\n"
         "   bathroom-washroom, bedroom-kitchen, outside-kitchen, bedroom-living, "
         "outside-corridor,\n"
         "   corridor-toilet)\n";
  return out.str();
}

}  // namespace unscene
