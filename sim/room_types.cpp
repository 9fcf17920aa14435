#include "sim/room_types.h"

namespace unscene {
namespace {

constexpr std::array<std::string_view, kNumRoomTypes> kNames = {
    "bathroom", "bedroom", "dining_room", "kitchen", "living_room", "hallway",
    "entryway", "closet",  "laundry",     "office",  "toilet"};

}  // namespace

std::string_view name_of(RoomType type) { return kNames[static_cast<size_t>(type)]; }

std::optional<RoomType> parse_room_type(std::string_view name) {
  for (size_t i = 0; i < kNames.size(); ++i)
    if (kNames[i] == name) return static_cast<RoomType>(i);
  return std::nullopt;
}

}  // namespace unscene
