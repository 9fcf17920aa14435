// Real floor plans in: vector annotations in the Raster-to-Vector format (Liu, Wu, Kohli and
// Furukawa, ICCV 2017; docs/houses.md, "Real floor plans") made into ordinary house plans.
// Walls are centre lines with small gaps and overshoots, doors openings on them, and a room
// is the region between walls that holds a room label. The importer segments the plan on a
// 5 cm grid: walls and doors drawn as barriers, each labelled region flood-filled, the
// barriers shared out between the rooms on either side, and the outlines traced into room
// polygons and walls; doors go onto the walls they lie on, and a room with no annotated door
// gets one on its longest inner wall. Materials and furniture come from the generator's
// furnishing by room type.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "sim/house_plan.h"

namespace unscene {

struct PlanImportSettings {
  // The plans' scale is not given; 0 takes it from the doors: the median door is 0.85 m.
  double pixels_per_metre = 0;
  double cell = 0.05;  // the segmentation grid, metres
  // Walls are extended by this at both ends, closing the annotations' gaps (overshoots are
  // harmless).
  double gap_tolerance = 0.15;
  // Unlabelled enclosed regions at least this large become rooms (living rooms from 8 m2,
  // else hallways); smaller ones (pipe shafts, wall cavities) are shared out with the rooms
  // around them.
  double min_unlabelled_room_m2 = 2.0;
};

// What the importer did beyond the annotation, for its report.
struct PlanImportReport {
  int rooms = 0;
  int doors = 0;
  int doors_added = 0;          // rooms without an annotated door given one
  int doors_dropped = 0;        // annotated doors on no wall of the segmented plan
  int labels_outside = 0;       // room labels outside the walls (balconies, mostly)
  int labels_merged = 0;        // a second label in a room already labelled
  int walls_opened = 0;         // a room whose walls are all too short for a door opened
  int rooms_apart = 0;          // rooms apart from the largest piece of the house, left out
  int unlabelled_rooms = 0;     // unlabelled enclosed regions made rooms
  double pixels_per_metre = 0;  // the scale used
};

// The room type of a Raster-to-Vector room label: bedroom, kitchen, living_room, bathroom;
// washing_room as laundry, restroom as toilet, corridor and stairs as hallway, entrance as
// entryway, closet. nullopt for balconies (outside the house), icons and walls.
std::optional<RoomType> r2v_room_type(std::string_view category);

// One plan from the text of its annotation. Throws Error naming `source` and the line for a
// malformed line, and Error "<source>: cannot be made into a house: <reason>" for a plan
// that does not give one walkable house (no room, rooms in several pieces, ...).
HousePlan import_r2v_plan(const std::string& text, const std::string& source, const std::string& id,
                          Split split, uint64_t seed, const PlanImportSettings& settings = {},
                          PlanImportReport* report = nullptr);

class House;
// Why a built house is not one walkable house: a navigation mesh of several islands, a room
// without navigable floor, or one that cannot be reached from the first; nullopt when it is.
std::optional<std::string> walkability_problem(const House& house);

}  // namespace unscene
