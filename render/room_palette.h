// The colour of each room type in every top-down picture the project draws (sRGB, 0-255).
#pragma once

#include <array>
#include <cstdint>

#include "sim/room_types.h"

namespace unscene {

struct Rgb8 {
  uint8_t r, g, b;
};

inline Rgb8 room_color(RoomType type) {
  static constexpr std::array<Rgb8, kNumRoomTypes> kColors = {{
      {86, 180, 233},   // bathroom
      {230, 159, 0},    // bedroom
      {0, 158, 115},    // dining_room
      {213, 94, 0},     // kitchen
      {204, 121, 167},  // living_room
      {190, 190, 170},  // hallway
      {170, 170, 200},  // entryway
      {150, 130, 110},  // closet
      {140, 180, 190},  // laundry
      {200, 200, 120},  // office
      {120, 160, 220},  // toilet
  }};
  return kColors[static_cast<size_t>(type)];
}

}  // namespace unscene
