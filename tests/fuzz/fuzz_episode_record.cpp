// libFuzzer target: a record's episode.json: episode, renderer, metrics (viewer/run/record.h).
// Any outcome but a parse or an unscene::Error is a finding.
#include <cstddef>
#include <cstdint>
#include <string>

#include "sim/error.h"
#include "tests/fuzz/targets.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    unscene::fuzz::parse_as("episode_record",
                            std::string(reinterpret_cast<const char*>(data), size), "fuzz");
  } catch (const unscene::Error&) {
  }
  return 0;
}
