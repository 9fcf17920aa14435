// The header of a model file: its kind and its config (JSON), as agent/model_file.h reads
// them from the LibTorch archive, checked without LibTorch, so that the fuzzers and the
// corpus test reach this parsing without building against torch.
#pragma once

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdint>
#include <limits>
#include <string>
#include <type_traits>

#include "sim/error.h"

namespace unscene::model_file {

// The config of a model file with "kind" added, from the archive's stored kind and config
// text. `kind` is the kind the caller needs (any if empty). Throws Error naming `path`: an
// empty or overlong kind, another kind, a config that is not a JSON object.
nlohmann::json parse_header(const std::string& stored_kind, const std::string& config_text,
                            const std::string& kind, const std::string& path);

// The first line of a library's message.
inline std::string first_line(const std::string& s) { return s.substr(0, s.find('\n')); }

// A config field, or `fallback` when absent; a field of the wrong type names the file. An
// integer field must hold an integer that fits T: nlohmann's get<int>() of 1e21 is undefined
// behaviour, and of 2^40 wraps.
template <typename T>
T field(const nlohmann::json& j, const char* name, const T& fallback, const std::string& path) {
  if (!j.contains(name)) return fallback;
  const nlohmann::json& v = j.at(name);
  if constexpr (std::is_integral_v<T> && !std::is_same_v<T, bool>) {
    using Limits = std::numeric_limits<T>;
    const bool fits = v.is_number_unsigned()
                          ? v.get<uint64_t>() <= static_cast<uint64_t>(Limits::max())
                          : v.is_number_integer() &&
                                v.get<int64_t>() >= static_cast<int64_t>(Limits::min()) &&
                                static_cast<uint64_t>(std::max<int64_t>(v.get<int64_t>(), 0)) <=
                                    static_cast<uint64_t>(Limits::max());
    if (!fits)
      throw Error(path + ": model config field '" + name + "' must be an integer in [" +
                  std::to_string(Limits::min()) + ", " + std::to_string(Limits::max()) + "]");
    return v.is_number_unsigned() ? static_cast<T>(v.get<uint64_t>())
                                  : static_cast<T>(v.get<int64_t>());
  }
  try {
    return v.get<T>();
  } catch (const std::exception&) {
    throw Error(path + ": model config field '" + name + "' has the wrong type");
  }
}

}  // namespace unscene::model_file
