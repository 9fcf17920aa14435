// Rounding for files: numbers are written at a fixed precision so that the same result always
// gives the same bytes, and never as "-0".
#pragma once

#include <cmath>

namespace unscene {

// v rounded to `decimals` decimal places; non-finite values pass through.
inline double round_to(double v, int decimals) {
  if (!std::isfinite(v)) return v;
  const double scale = std::pow(10.0, decimals);
  const double r = std::round(v * scale) / scale;
  return r == 0 ? 0.0 : r;
}

}  // namespace unscene
