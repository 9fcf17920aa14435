// The header of a model file: its kind and its config (JSON), as agent/model_file.h reads
// them from the LibTorch archive, checked without LibTorch, so that the fuzzers and the
// corpus test reach this parsing without building against torch.
#pragma once

#include <nlohmann/json.hpp>

#include <string>

#include "sim/error.h"

namespace unscene::model_file {

// The config of a model file with "kind" added, from the archive's stored kind and config
// text. `kind` is the kind the caller needs (any if empty). Throws Error naming `path`: an
// empty or overlong kind, another kind, a config that is not a JSON object.
nlohmann::json parse_header(const std::string& stored_kind, const std::string& config_text,
                            const std::string& kind, const std::string& path);

// The first line of a library's message.
inline std::string first_line(const std::string& s) { return s.substr(0, s.find('\n')); }

// A config field, or `fallback` when absent; a field of the wrong type names the file.
template <typename T>
T field(const nlohmann::json& j, const char* name, const T& fallback, const std::string& path) {
  if (!j.contains(name)) return fallback;
  try {
    return j.at(name).get<T>();
  } catch (const std::exception&) {
    throw Error(path + ": model config field '" + name + "' has the wrong type");
  }
}

}  // namespace unscene::model_file
