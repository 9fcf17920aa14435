// Statistics of a set of house plans, set beside the real-plan targets of
// docs/houses.md (floor-area shares, rooms per house, doorways per room, adjacencies).
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "sim/house_plan.h"

namespace unscene {

struct RoomTypeStats {
  int houses_with = 0;                 // houses holding at least one room of the type
  std::vector<double> area_shares;     // per such house: the type's share of floor area
  std::vector<int> rooms_per_house;    // per house (zero included)
  std::vector<int> doorways_per_room;  // per room: doors plus open walls
};

struct HouseStats {
  int houses = 0;
  std::vector<double> floor_areas;
  std::vector<int> room_counts;
  std::map<std::string, int> shapes;
  std::map<RoomType, RoomTypeStats> types;
  std::map<std::pair<RoomType, RoomType>, int> connections;  // houses with the pair joined
};

// Every *.house.json in `dir`, in name order; throws Error when there is none.
std::vector<HousePlan> load_house_plans(const std::filesystem::path& dir);

HouseStats compute_house_stats(const std::vector<HousePlan>& plans);

// A plain-text table for the terminal.
std::string format_house_stats(const HouseStats& stats);

double median(std::vector<double> values);
double percentile(std::vector<double> values, double q);

}  // namespace unscene
