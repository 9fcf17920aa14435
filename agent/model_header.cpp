#include "agent/model_header.h"

namespace unscene::model_file {

nlohmann::json parse_header(const std::string& stored_kind, const std::string& config_text,
                            const std::string& kind, const std::string& path) {
  // Kinds are short names (mapper, point, ...); anything else is not a file of ours.
  constexpr size_t kMaxKindLength = 64;
  if (stored_kind.empty() || stored_kind.size() > kMaxKindLength ||
      stored_kind.find_first_of(std::string("\n\r\0", 3)) != std::string::npos)
    throw Error(path + ": not an unscene model file (its kind is not a name)");
  if (!kind.empty() && stored_kind != kind)
    throw Error(path + ": is a " + stored_kind + " model, not a " + kind + " model");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(config_text);
  } catch (const nlohmann::json::exception& e) {
    throw Error(path + ": unreadable model config (" + first_line(e.what()) + ")");
  }
  if (!j.is_object()) throw Error(path + ": unreadable model config (not a JSON object)");
  j["kind"] = stored_kind;
  return j;
}

}  // namespace unscene::model_file
