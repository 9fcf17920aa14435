// Materials and furniture for a laid-out house. Both are drawn from per-room-type
// distributions that correlate with the type without deciding it: tiles are likelier in
// kitchens and bathrooms and carpet in bedrooms, but every type has several finishes; beds
// stand in bedrooms, sofas in living rooms, and optional pieces are often absent. Furniture
// is placed so that every doorway of a room stays reachable from every other, with room to
// stand well inside the room.
#pragma once

#include "sim/house_plan.h"
#include "sim/random.h"

namespace unscene {

// Fills plan.rooms[*].floor / .wall and plan.furniture. Rooms, walls and doors must be set.
void furnish(HousePlan& plan, Rng& rng);

// True when, with this furniture, an agent of radius 0.1 m can walk between all doorways
// of `room`, reach a spot at least 0.3 m inside the room's boundary, and reach every free
// spot of the room (no pockets walled in by furniture).
bool room_stays_walkable(const HousePlan& plan, int room, const std::vector<Rect>& obstacles);

}  // namespace unscene
