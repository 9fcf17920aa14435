// Small hand-made plans for tests, built inline.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "sim/house_plan.h"

namespace unscene::testing {

// Two 4 m x 4 m rooms side by side (a living room at x in [0, 4], a bedroom at x in
// [4, 8], z in [0, 4]), joined by one 0.9 m doorway centred at (4, 0.8) in the shared
// wall, with an exterior door in the living room's left wall. No furniture.
HousePlan two_room_plan();

}  // namespace unscene::testing

namespace unscene::testing {

// Three rooms in a row along x: a bedroom [0, 4], a living room [4, 16] and a second
// bedroom [16, 20], z in [0, 4], with doorways centred at z = 2 in both shared walls.
// From a start in the living room, the nearer bedroom holds P_GT.
HousePlan three_room_plan();

// A fresh, empty directory for this test process under the build's test scratch area.
std::string scratch_dir(const std::string& name);

// Writes `plans` into a fresh directory under the test scratch area and returns it.
std::string write_plans(const std::string& name, const std::vector<HousePlan>& plans);

// The message of the unscene::Error that `f` throws, or "" when it throws none.
std::string error_of(const std::function<void()>& f);

}  // namespace unscene::testing
