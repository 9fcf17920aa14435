// Belief maps: per target room type, a probability for each of the paper's three classes
// (0 outside the house, 1 inside but not type r, 2 type r) over an egocentric size x size
// grid laid out as the ego crops (sim/topdown.h: agent at the centre, heading up).
#pragma once

#include <vector>

#include "sim/room_types.h"

namespace unscene {

struct BeliefMaps {
  int size = 64;
  std::vector<float> probability;  // [type][class][row][col], kNumTargetTypes x 3 x size x size

  BeliefMaps() = default;
  explicit BeliefMaps(int cells)
      : size(cells), probability(static_cast<size_t>(kNumTargetTypes) * 3 * cells * cells, 0) {}
  float& at(int type, int klass, int row, int col) {
    return probability[((static_cast<size_t>(type) * 3 + klass) * size + row) * size + col];
  }
  float at(int type, int klass, int row, int col) const {
    return probability[((static_cast<size_t>(type) * 3 + klass) * size + row) * size + col];
  }
};

}  // namespace unscene
