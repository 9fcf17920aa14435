// The web viewer's requests without sockets: one HTTP/1.x request head parsed from bytes,
// its Host header checked, its path and query mapped onto the viewer's routes. Pure functions
// of their arguments, so they are fuzzed directly (tests/fuzz/fuzz_http_request.cpp) and the
// server (viewer/web/web_server.cpp) only moves bytes and reads the runs. Anything outside the
// limits below, or not a GET or HEAD without a body, is refused with a status and one line;
// the live API (/api/live/...) also takes POST without a body, its parameters in the query.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace unscene {

// The largest request head (request line, headers, blank line) that is read, the largest
// request target, the most headers and query parameters.
constexpr size_t kMaxRequestHead = 16 * 1024;
constexpr size_t kMaxRequestTarget = 4096;
constexpr size_t kMaxHeaders = 64;
constexpr size_t kMaxQueryParameters = 32;

struct HttpRequest {
  std::string method;                                        // GET, HEAD, or POST (live)
  std::string target;                                        // as sent: path and query
  std::string path;                                          // percent-decoded
  std::vector<std::pair<std::string, std::string>> query;    // decoded, in order
  std::vector<std::pair<std::string, std::string>> headers;  // names in lower case
  int minor_version = 1;                                     // HTTP/1.0 or HTTP/1.1
  bool keep_alive = true;

  // The first header of that (lower-case) name, or the first parameter of that name; null if none.
  const std::string* header(std::string_view name) const;
  const std::string* param(std::string_view name) const;
};

// An answer other than 200: its status and a one-line message, sent as {"error": message}.
struct HttpError {
  int status;
  std::string message;
};

enum class HeadState { incomplete, complete, bad };

struct HeadResult {
  HeadState state = HeadState::incomplete;
  size_t length = 0;         // complete: the bytes of the head, its blank line included
  HttpError error{400, ""};  // bad: 400, 405, 414, 431 or 505 and what is wrong
};

// Parses the request head at the start of `bytes` into `request`. Incomplete until its blank
// line has arrived (lines end in CRLF or LF); bad as soon as the bytes cannot become a GET or
// HEAD request (or a POST to /api/live/) within the limits: an origin-form target of visible
// ASCII, valid percent escapes, no control characters or dot segments in the decoded path,
// header names that are tokens, exactly one Host header, no body (Content-Length other than 0,
// Transfer-Encoding).
HeadResult parse_request_head(std::string_view bytes, HttpRequest& request);

// Whether a Host header value names this server, whatever its port: a loopback name or address
// (localhost, 127.0.0.0/8, [::1]), or one of `names` (the address the server was bound to, as
// --host gave it). A wildcard name (0.0.0.0 or ::) admits every IP address literal too: a DNS
// rebinding page always sends its own host name, never a literal.
bool host_allowed(std::string_view host, const std::vector<std::string>& names);

// The longest clip the viewer encodes on demand (a minute at the videos' 10 frames/s).
inline constexpr int kMaxClipFrames = 600;

struct Route {
  // The live_ kinds are the live API (viewer/web/live_session.h): GET /api/live (the
  // catalogue), GET /api/live/sessions, POST /api/live/sessions?episode=E[&agent=P][&nav=N]
  // (or ?house=H&x=X&z=Z&yaw_deg=D&target=T instead of episode: a click-made episode),
  // GET /api/live/houses/H and /api/live/houses/H/map.png,
  // GET /api/live/sessions/S, POST .../S/step?action=A[&expect=T], POST
  // .../S/swap?component=C&to=V[&expect=T] (and .../S/fork, the same parameters), POST
  // .../S/episode?episode=E, POST .../S/close,
  // GET .../S/frames/N.png and .../S/frame.png (the latest). POST needs the header
  // X-Unscene: live, which a cross-site form cannot send (403 without it).
  enum class Kind {
    asset,
    runs,
    episodes,
    episode,
    frame,
    map_svg,
    video,
    panel,
    clip,
    live_catalogue,
    live_list,
    live_create,
    live_state,
    live_step,
    live_swap,
    live_fork,
    live_episode,
    live_close,
    live_frame,
    live_house,
    live_house_map
  };
  Kind kind = Kind::asset;
  std::string asset;       // asset: a file name of the compiled-in app (index.html for /)
  size_t run = 0;          // the run's index, not yet checked against the runs served
  std::string episode_id;  // [A-Za-z0-9_-]{1,64}
  int frame = 0;           // frame, map_svg, panel: the step
  std::string panel;       // panel: an agent's image panel, [A-Za-z0-9_-]{1,32}
  int scale = 1;           // frame: 1 to 4
  bool planner = true;     // frame, map_svg, clip: the planner's layer (?planner=0 hides it)
  // frame, clip: the panels (?layout=SPEC, viewer/video/frame_layout.h), as a canonical spec
  std::string layout = "default";
  int from = 0, to = 0;        // clip: the first and last frame, at most kMaxClipFrames apart
  std::optional<size_t> with;  // frame: another run's path overlaid (?with=RUN, compare)
  // episodes: the optional filters ?success=0|1&target=T&outcome=O&scene=S
  std::optional<bool> success;
  std::optional<std::string> target, outcome, scene;
  // live: the session ([A-Za-z0-9_-]{1,64}); step's action; swap's and fork's component and value;
  // create's agent and navigator; the step a request expects the session to be at; live_frame's
  // frame (none: the latest). create and episode name their episode in episode_id.
  std::string session, action, component, value, agent, nav;
  std::optional<int> expect, live_frame;
  // live_create from a click, live_house, live_house_map: the house; the click's start (x, z,
  // metres), heading (degrees) and target type
  std::string house, target_type;
  std::optional<double> x, z, yaw_deg;
};

// Maps a parsed request onto a route. Throws HttpError: 404 for a path that is no route, 400
// for a bad episode id or parameter.
Route route_request(const HttpRequest& request);

// Whether `id` is a valid episode id, [A-Za-z0-9_-]{1,64}.
bool is_episode_id(std::string_view id);
// Whether `name` is a valid name of an agent's image panel, [A-Za-z0-9_-]{1,32}.
bool is_panel_name(std::string_view name);

}  // namespace unscene
