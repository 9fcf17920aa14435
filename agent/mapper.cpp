#include "agent/mapper.h"

namespace unscene {

BeliefMaps one_hot_beliefs(const std::array<std::vector<uint8_t>, kNumTargetTypes>& crops,
                           int cells) {
  BeliefMaps maps(cells);
  for (int t = 0; t < kNumTargetTypes; ++t)
    for (int row = 0; row < cells; ++row)
      for (int col = 0; col < cells; ++col)
        maps.at(t, crops[t][static_cast<size_t>(row) * cells + col], row, col) = 1;
  return maps;
}

}  // namespace unscene
