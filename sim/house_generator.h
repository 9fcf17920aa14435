// Procedural houses. A house is drawn from a seed in five stages:
//  1. a room program (which rooms, their zone and target area), with real-plan statistics;
//  2. a rectilinear footprint (rectangle, L, T or U) on a 0.5 m layout grid;
//  3. constrained growth: first a public and a private zone, then a hallway strip into the
//     private zone, then every room inside its zone (rectangular growth, L-shaped growth,
//     then fill), keeping the best of many candidates by closeness to the target areas and
//     to the adjacency rules (bedrooms off the hallway, wet rooms as one-door leaves, ...);
//  4. walls along room boundaries, a door graph (a spanning tree over the rooms that carry
//     traffic, leaves hung on their preferred neighbour, a few extra loops), one exterior
//     door and windows;
//  5. materials and furniture by room type, placed so every doorway stays reachable.
// The split selects a disjoint stream of house seeds (docs/formats.md).
#pragma once

#include <cstdint>
#include <string>

#include "sim/house_plan.h"

namespace unscene {

// The seed of house `index` of the given split and user seed. The top two bits hold the
// split, so the streams of train, val and test never share a house seed.
uint64_t house_seed(Split split, uint64_t seed, int index);

// A readable, unique id: "<split>-<seed>-<index>", e.g. "val-7-0003".
std::string house_id(Split split, uint64_t seed, int index);

HousePlan generate_house(Split split, uint64_t seed, int index);

// The generator proper: everything about the house follows from `house_seed`.
HousePlan generate_house_from_seed(uint64_t house_seed, Split split, const std::string& id);

}  // namespace unscene
