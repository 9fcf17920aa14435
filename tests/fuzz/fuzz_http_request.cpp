// libFuzzer target: the web viewer's request handling without sockets (viewer/web/http_request.h).
// Bytes as a client would send them: the request line, headers, path and query parsed, the
// Host header checked, the route resolved. Anything but a clean result or an HttpError is a
// finding; so is a parse that breaks the invariants the server relies on.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "viewer/web/http_request.h"

namespace {

void check(bool condition) {
  if (!condition) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace unscene;
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  HttpRequest request;
  const HeadResult head = parse_request_head(bytes, request);
  if (head.state == HeadState::bad) {
    check(head.error.status >= 400 && head.error.status < 600 && !head.error.message.empty());
    check(head.error.message.find('\n') == std::string::npos);
    return 0;
  }
  if (head.state == HeadState::incomplete) {
    check(size <= kMaxRequestHead);
    return 0;
  }
  check(head.length > 0 && head.length <= size && head.length <= kMaxRequestHead);
  // POST only to the live API (view --live), whose parameters are in the query.
  check(request.method == "GET" || request.method == "HEAD" ||
        (request.method == "POST" && request.path.rfind("/api/live/", 0) == 0));
  check(!request.path.empty() && request.path.front() == '/');
  check(request.path.find("/../") == std::string::npos &&
        request.path.find('\0') == std::string::npos);
  check(request.header("host") != nullptr);
  check(request.headers.size() <= kMaxHeaders && request.query.size() <= kMaxQueryParameters);
  // Parsing the same head again, alone, gives the same request.
  HttpRequest again;
  const HeadResult second = parse_request_head(bytes.substr(0, head.length), again);
  check(second.state == HeadState::complete && second.length == head.length);
  check(again.path == request.path && again.query == request.query &&
        again.headers == request.headers);

  const std::string& host = *request.header("host");
  host_allowed(host, {"127.0.0.1"});
  host_allowed(host, {"0.0.0.0"});
  host_allowed(host, {"::"});
  host_allowed(host, {"viewer.example"});
  try {
    const Route route = route_request(request);
    const bool live = route.kind >= Route::Kind::live_catalogue;
    if (!live && route.kind != Route::Kind::asset && route.kind != Route::Kind::runs &&
        route.kind != Route::Kind::episodes)
      check(is_episode_id(route.episode_id));
    // A live request names a valid session (and episode, or the house and finite start of a
    // click's episode), and changes one only by POST.
    const bool house =
        route.kind == Route::Kind::live_house || route.kind == Route::Kind::live_house_map;
    if (live && route.kind != Route::Kind::live_catalogue && route.kind != Route::Kind::live_list &&
        route.kind != Route::Kind::live_create && !house)
      check(is_episode_id(route.session));
    if (house) check(is_episode_id(route.house));
    if (route.kind == Route::Kind::live_create && !route.house.empty())
      check(is_episode_id(route.house) && route.x && route.z && route.yaw_deg &&
            std::isfinite(*route.x + *route.z + *route.yaw_deg));
    else if (route.kind == Route::Kind::live_create || route.kind == Route::Kind::live_episode)
      check(is_episode_id(route.episode_id));
    const bool changes =
        route.kind == Route::Kind::live_create || route.kind == Route::Kind::live_step ||
        route.kind == Route::Kind::live_swap || route.kind == Route::Kind::live_fork ||
        route.kind == Route::Kind::live_episode || route.kind == Route::Kind::live_close;
    check(changes == (request.method == "POST"));
    if (route.kind == Route::Kind::asset)
      check(route.asset.find('/') == std::string::npos && route.asset.front() != '.');
    check(route.scale >= 1 && route.scale <= 4 && route.frame >= 0);
  } catch (const HttpError& e) {
    check(e.status >= 400 && e.status < 500 && !e.message.empty());
  }
  return 0;
}
