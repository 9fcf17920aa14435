// Checks of option text shared by the subcommands. CLI11 validators see the text as typed,
// before CLI11 converts it: the conversion of "-1" or "18446744073709551616" to a 64-bit
// seed would give the same 2^64 - 1 for both, and "-1" is the default "all" of some counts.
#pragma once

#include <CLI/CLI.hpp>

#include <cstdint>
#include <string>

namespace unscene {

// A 64-bit seed: decimal digits only, at most 2^64 - 1.
inline CLI::Validator seed_check() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        const std::string max = "18446744073709551615";
        const bool digits =
            !text.empty() && text.find_first_not_of("0123456789") == std::string::npos;
        if (!digits || text.size() > max.size() || (text.size() == max.size() && text > max))
          return "a seed is a decimal integer in [0, 2^64 - 1], not '" + text + "'";
        return "";
      },
      "SEED");
}

// An integer count of at least `least`.
inline CLI::Validator at_least(long long least) {
  return CLI::Validator(
      [least](std::string& text) -> std::string {
        try {
          size_t used = 0;
          const long long v = std::stoll(text, &used);
          if (used == text.size() && v >= least) return "";
        } catch (const std::exception&) {
        }
        return "must be an integer of at least " + std::to_string(least) + ", not '" + text + "'";
      },
      "INT");
}

}  // namespace unscene
