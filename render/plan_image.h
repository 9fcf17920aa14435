// A top-down drawing of a house plan: rooms tinted by type, walls, doorways, windows and
// furniture, for a quick look at what the generator made (`unscene houses --png`).
#pragma once

#include <filesystem>
#include <vector>

#include "sim/house_plan.h"

namespace unscene {

// Writes a PNG drawn at `pixels_per_metre`; throws Error naming the path on failure.
void write_plan_image(const HousePlan& plan, const std::filesystem::path& path,
                      double pixels_per_metre = 40);

// Several plans side by side, each scaled into a square tile, with its id above it.
void write_plan_sheet(const std::vector<HousePlan>& plans, const std::filesystem::path& path,
                      int columns = 4, int tile_pixels = 360);

}  // namespace unscene
