#include "sim/log.h"

#include <spdlog/sinks/stdout_color_sinks.h>

#include <array>
#include <cstdlib>
#include <mutex>
#include <sstream>
#include <string>

namespace unscene {
namespace {

constexpr std::array<const char*, 4> kModuleNames = {"sim", "render", "agent", "viewer"};

// Parses UNSCENE_LOG for `name`: the last bare level is the default, `name=level` overrides.
spdlog::level::level_enum level_for(const std::string& name) {
  spdlog::level::level_enum level = spdlog::level::info;
  const char* setting = std::getenv("UNSCENE_LOG");
  if (!setting) return level;
  std::stringstream items(setting);
  std::string item;
  while (std::getline(items, item, ',')) {
    const auto eq = item.find('=');
    if (eq == std::string::npos) {
      level = spdlog::level::from_str(item);
    } else if (item.substr(0, eq) == name) {
      return spdlog::level::from_str(item.substr(eq + 1));
    }
  }
  return level;
}

}  // namespace

spdlog::logger& log(Module module) {
  static std::once_flag once;
  static std::array<std::shared_ptr<spdlog::logger>, kModuleNames.size()> loggers;
  std::call_once(once, [] {
    auto sink = std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
    for (size_t i = 0; i < kModuleNames.size(); ++i) {
      loggers[i] = std::make_shared<spdlog::logger>(kModuleNames[i], sink);
      loggers[i]->set_level(level_for(kModuleNames[i]));
      loggers[i]->set_pattern("[%n %l] %v");
    }
  });
  return *loggers[static_cast<size_t>(module)];
}

}  // namespace unscene
