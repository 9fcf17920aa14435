// The web viewer's single-page app (viewer/web/), compiled into the binary.
#pragma once

#include <map>
#include <string>
#include <string_view>

namespace unscene {

// Path relative to viewer/web/ (e.g. "index.html") -> file contents.
const std::map<std::string, std::string_view>& web_assets();

}  // namespace unscene
