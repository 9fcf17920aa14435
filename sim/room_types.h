// Room types. The first five are RoomNav targets, in the index order the task fixes
// (0 bathroom ... 4 living_room); the rest occur in houses but are never targets.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <string_view>

namespace unscene {

enum class RoomType {
  bathroom = 0,
  bedroom,
  dining_room,
  kitchen,
  living_room,
  hallway,
  entryway,
  closet,
  laundry,
  office,
  toilet,
};

constexpr int kNumTargetTypes = 5;
constexpr int kNumRoomTypes = 11;

constexpr std::array<RoomType, kNumRoomTypes> kAllRoomTypes = {
    RoomType::bathroom,    RoomType::bedroom, RoomType::dining_room, RoomType::kitchen,
    RoomType::living_room, RoomType::hallway, RoomType::entryway,    RoomType::closet,
    RoomType::laundry,     RoomType::office,  RoomType::toilet};

inline bool is_target(RoomType type) { return static_cast<int>(type) < kNumTargetTypes; }
inline int index_of(RoomType type) { return static_cast<int>(type); }

std::string_view name_of(RoomType type);
std::optional<RoomType> parse_room_type(std::string_view name);

}  // namespace unscene
