// Small hand-made plans for tests, built inline.
#pragma once

#include "sim/house_plan.h"

namespace unscene::testing {

// Two 4 m x 4 m rooms side by side (a living room at x in [0, 4], a bedroom at x in
// [4, 8], z in [0, 4]), joined by one 0.9 m doorway centred at (4, 0.8) in the shared
// wall, with an exterior door in the living room's left wall. No furniture.
HousePlan two_room_plan();

}  // namespace unscene::testing
