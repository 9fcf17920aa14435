// Which panels a frame shows (`unscene render --layout SPEC`, the web viewer's `?layout=`).
// The default is the paper's trajectory-video layout (docs/video.md); the planner's panels,
// the depth image and the depth planner's occupancy grid, and the points panel (P_GT and the
// predicted point on the top-down map, the last panel of row 1 in the paper's video) are added
// on request.
//
// A spec is one of:
//   default                      the paper's panels: rgb, map, ego, status, crops, beliefs
//   all                          every panel
//   +NAME,-NAME,...              the default with panels added (+) or dropped (-), in order
//   NAME,NAME,...                exactly these panels
// Signed and bare names are not mixed in one spec; spaces around items are allowed.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "sim/error.h"

namespace unscene {

enum class Panel { rgb, map, ego, status, crops, beliefs, depth, occupancy, points };
inline constexpr int kNumPanels = 9;

// The panel's name in specs: rgb, map, ego, status, crops, beliefs, depth, occupancy, points.
inline std::string_view name_of(Panel panel);

struct FrameLayout {
  std::array<bool, kNumPanels> shown{true, true, true, true, true, true, false, false, false};

  bool has(Panel p) const { return shown[static_cast<size_t>(p)]; }
  void set(Panel p, bool on) { shown[static_cast<size_t>(p)] = on; }
  bool is_default() const { return shown == FrameLayout{}.shown; }
  // The canonical spec: "default", or the default's changes as "+depth,-beliefs" (in panel
  // order), so that equal layouts have equal specs (cache keys, file names, URLs).
  std::string spec() const;
  bool operator==(const FrameLayout& o) const { return shown == o.shown; }
};

// Throws Error with one line naming the problem: an empty spec or item, an unknown panel
// (listing the known ones), a panel added twice or added and dropped, signed and bare names
// mixed, or a layout without any panel.
// Inline, with no source file: the web viewer's request parser checks ?layout= with it, and
// the fuzzers build that parser without the viewer library.
inline FrameLayout parse_frame_layout(std::string_view spec);

namespace layout_detail {

inline constexpr std::array<std::string_view, kNumPanels> kNames = {
    "rgb", "map", "ego", "status", "crops", "beliefs", "depth", "occupancy", "points"};

inline std::optional<Panel> panel_named(std::string_view name) {
  for (int i = 0; i < kNumPanels; ++i)
    if (kNames[i] == name) return static_cast<Panel>(i);
  return std::nullopt;
}

inline std::string known_panels() {
  std::string list;
  for (std::string_view name : kNames) list += (list.empty() ? "" : ", ") + std::string(name);
  return list;
}

inline std::string_view trimmed(std::string_view s) {
  while (!s.empty() && s.front() == ' ') s.remove_prefix(1);
  while (!s.empty() && s.back() == ' ') s.remove_suffix(1);
  return s;
}

// The spec's text as it may be shown in an error: printable, and not too long.
inline std::string shown(std::string_view s) {
  std::string out;
  for (char c : s.substr(0, 40)) out += (c >= 32 && c < 127) ? c : '?';
  return out + (s.size() > 40 ? "..." : "");
}

}  // namespace layout_detail

inline std::string_view name_of(Panel panel) {
  return layout_detail::kNames[static_cast<size_t>(panel)];
}

inline std::string FrameLayout::spec() const {
  using namespace layout_detail;
  if (is_default()) return "default";
  const FrameLayout defaults;
  std::string out;
  for (int i = 0; i < kNumPanels; ++i)
    if (shown[i] != defaults.shown[i])
      out += (out.empty() ? "" : ",") + std::string(shown[i] ? "+" : "-") + std::string(kNames[i]);
  return out;
}

inline FrameLayout parse_frame_layout(std::string_view spec) {
  using namespace layout_detail;
  const std::string where = "layout '" + shown(spec) + "': ";
  const std::string_view whole = trimmed(spec);
  if (whole.empty()) throw Error(where + "empty; give default, all, +NAME,-NAME or NAME,NAME");
  if (whole == "default") return {};
  if (whole == "all") {
    FrameLayout layout;
    layout.shown.fill(true);
    return layout;
  }
  std::vector<std::string_view> items;
  for (size_t start = 0;;) {
    const size_t comma = whole.find(',', start);
    items.push_back(trimmed(whole.substr(
        start, comma == std::string_view::npos ? std::string_view::npos : comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  std::optional<bool> signed_items;
  FrameLayout layout;
  std::array<bool, kNumPanels> named{};
  for (std::string_view item : items) {
    if (item.empty()) throw Error(where + "an empty item (two commas, or a comma at an end)");
    const bool is_signed = item.front() == '+' || item.front() == '-';
    const bool add = item.front() != '-';
    const std::string_view name = is_signed ? trimmed(item.substr(1)) : item;
    if (name == "default" || name == "all")
      throw Error(where + "'" + std::string(name) + "' must be the whole spec");
    const std::optional<Panel> panel = panel_named(name);
    if (!panel)
      throw Error(where + "unknown panel '" + shown(name) + "' (known: " + known_panels() + ")");
    if (signed_items && *signed_items != is_signed)
      throw Error(where + "mixes +NAME/-NAME with bare names; use one or the other");
    if (!signed_items) {
      signed_items = is_signed;
      if (!is_signed) layout.shown.fill(false);  // exactly the panels named
    }
    const size_t i = static_cast<size_t>(*panel);
    if (named[i]) throw Error(where + "names panel '" + std::string(name) + "' twice");
    named[i] = true;
    layout.shown[i] = add;
  }
  bool any = false;
  for (bool on : layout.shown) any |= on;
  if (!any) throw Error(where + "leaves no panel to draw");
  return layout;
}

}  // namespace unscene
