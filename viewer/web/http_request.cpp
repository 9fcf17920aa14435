#include "viewer/web/http_request.h"

#include <arpa/inet.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>

#include "sim/error.h"
#include "viewer/video/frame_layout.h"

namespace unscene {
namespace {

bool is_tchar(unsigned char c) {
  return std::isalnum(c) || std::strchr("!#$%&'*+-.^_`|~", c) != nullptr;
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

// Percent-decodes `s` (and '+' as a space in a query); false for a bad escape or a decoded
// control character.
bool decode(std::string_view s, bool plus_is_space, std::string& out) {
  out.clear();
  for (size_t i = 0; i < s.size(); ++i) {
    unsigned char c = static_cast<unsigned char>(s[i]);
    if (c == '%') {
      if (i + 2 >= s.size()) return false;
      const int hi = hex_value(s[i + 1]), lo = hex_value(s[i + 2]);
      if (hi < 0 || lo < 0) return false;
      c = static_cast<unsigned char>(16 * hi + lo);
      i += 2;
    } else if (c == '+' && plus_is_space) {
      c = ' ';
    }
    if (c < 0x20 || c == 0x7F) return false;
    out.push_back(static_cast<char>(c));
  }
  return true;
}

HeadResult bad(int status, std::string message) {
  HeadResult r;
  r.state = HeadState::bad;
  r.error = {status, std::move(message)};
  return r;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

// The request line: METHOD SP origin-form SP HTTP/1.x.
std::optional<HeadResult> parse_request_line(std::string_view line, HttpRequest& request) {
  const size_t a = line.find(' ');
  const size_t b = a == std::string_view::npos ? a : line.find(' ', a + 1);
  if (b == std::string_view::npos || line.find(' ', b + 1) != std::string_view::npos)
    return bad(400, "the request line is not 'METHOD TARGET HTTP/1.x'");
  const std::string_view method = line.substr(0, a), target = line.substr(a + 1, b - a - 1),
                         version = line.substr(b + 1);
  if (method.empty() || method.size() > 16 ||
      !std::all_of(method.begin(), method.end(), [](unsigned char c) { return is_tchar(c); }))
    return bad(400, "the request method is not a token");
  if (version.size() != 8 || version.substr(0, 5) != "HTTP/" || !std::isdigit(version[5]) ||
      version[6] != '.' || !std::isdigit(version[7]))
    return bad(400, "the request line does not end in an HTTP version");
  if (version[5] != '1') return bad(505, "only HTTP/1.0 and HTTP/1.1 are served");
  request.minor_version = version[7] - '0';
  if (request.minor_version > 1) return bad(505, "only HTTP/1.0 and HTTP/1.1 are served");
  request.method = std::string(method);
  // POST only where it changes something: a live session (no body; parameters in the query).
  const bool live_post = method == "POST" && target.substr(0, 10) == "/api/live/";
  if (method != "GET" && method != "HEAD" && !live_post)
    return bad(405, "method " + request.method + " is not allowed (GET and HEAD only)");
  if (target.size() > kMaxRequestTarget)
    return bad(414,
               "the request target is longer than " + std::to_string(kMaxRequestTarget) + " bytes");
  if (target.empty() || target.front() != '/') return bad(400, "the request target is not a path");
  if (!std::all_of(target.begin(), target.end(),
                   [](unsigned char c) { return c > 0x20 && c < 0x7F && c != '#'; }))
    return bad(400, "the request target holds a character that is not visible ASCII");
  request.target = std::string(target);
  const size_t q = target.find('?');
  if (!decode(target.substr(0, q), false, request.path))
    return bad(400, "the path holds a bad percent escape or a control character");
  // Dot segments (after decoding, so %2e%2e counts) never name anything served.
  size_t start = 0;
  while (start <= request.path.size()) {
    size_t end = request.path.find('/', start);
    if (end == std::string::npos) end = request.path.size();
    const std::string_view segment(request.path.data() + start, end - start);
    if (segment == "." || segment == "..") return bad(400, "'.' or '..' in the path");
    start = end + 1;
  }
  if (q != std::string_view::npos) {
    std::string_view query = target.substr(q + 1);
    while (!query.empty()) {
      const size_t amp = query.find('&');
      const std::string_view item = query.substr(0, amp);
      query = amp == std::string_view::npos ? std::string_view() : query.substr(amp + 1);
      if (item.empty()) continue;
      if (request.query.size() == kMaxQueryParameters)
        return bad(400, "more than " + std::to_string(kMaxQueryParameters) + " query parameters");
      const size_t eq = item.find('=');
      std::string key, value;
      if (!decode(item.substr(0, eq), true, key) ||
          (eq != std::string_view::npos && !decode(item.substr(eq + 1), true, value)))
        return bad(400, "the query holds a bad percent escape or a control character");
      request.query.emplace_back(std::move(key), std::move(value));
    }
  }
  return std::nullopt;
}

bool only_digits(std::string_view s) {
  return !s.empty() &&
         std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isdigit(c); });
}

// A decimal number of at most `digits` digits, or nothing.
std::optional<long> number(std::string_view s, size_t digits) {
  if (!only_digits(s) || s.size() > digits) return std::nullopt;
  long value = 0;
  std::from_chars(s.data(), s.data() + s.size(), value);
  return value;
}

std::vector<std::string_view> split_path(std::string_view path) {
  std::vector<std::string_view> parts;
  path.remove_prefix(1);  // the leading '/'
  while (true) {
    const size_t slash = path.find('/');
    parts.push_back(path.substr(0, slash));
    if (slash == std::string_view::npos) break;
    path.remove_prefix(slash + 1);
  }
  return parts;
}

bool is_ip_literal(const std::string& name) {
  unsigned char address[16];
  return inet_pton(AF_INET, name.c_str(), address) == 1 ||
         inet_pton(AF_INET6, name.c_str(), address) == 1;
}

bool is_loopback(const std::string& name) {
  if (name == "localhost" || name == "localhost.") return true;
  unsigned char address[16];
  if (inet_pton(AF_INET, name.c_str(), address) == 1) return address[0] == 127;
  if (inet_pton(AF_INET6, name.c_str(), address) == 1) {
    static const unsigned char loopback[16] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1};
    return std::memcmp(address, loopback, 16) == 0;
  }
  return false;
}

// The name of a host[:port] value (brackets of an IPv6 literal removed, lower case), or empty
// when it is malformed.
std::string host_name(std::string_view host) {
  host = trim(host);
  std::string_view name, port;
  if (!host.empty() && host.front() == '[') {
    const size_t close = host.find(']');
    if (close == std::string_view::npos) return {};
    name = host.substr(1, close - 1);
    const std::string_view rest = host.substr(close + 1);
    if (!rest.empty()) {
      if (rest.front() != ':') return {};
      port = rest.substr(1);
    }
    if (name.find(':') == std::string_view::npos) return {};  // brackets hold IPv6 only
  } else {
    const size_t colon = host.find(':');
    name = host.substr(0, colon);
    if (colon != std::string_view::npos) port = host.substr(colon + 1);
    if (port.find(':') != std::string_view::npos) return {};
  }
  if (!port.empty() && !number(port, 5)) return {};
  if (name.empty() || name.size() > 253) return {};
  for (unsigned char c : name)
    if (!std::isalnum(c) && c != '-' && c != '.' && c != ':' && c != '_') return {};
  return lower(name);
}

// /api/live/...: which methods go where, the session id, the query's parameters.
Route route_live(const HttpRequest& request, const std::vector<std::string_view>& parts) {
  const HttpError not_found{404, "not found"};
  const bool post = request.method == "POST";
  if (post) {
    const std::string* mark = request.header("x-unscene");
    if (!mark || *mark != "live")
      throw HttpError{403,
                      "live requests must carry the header X-Unscene: live (a cross-site "
                      "form cannot send it)"};
  }
  Route route;
  auto param = [&](const char* name, bool required) -> std::string {
    const std::string* value = request.param(name);
    if (!value && required) throw HttpError{400, std::string("missing ?") + name + "="};
    if (value && value->size() > 64) throw HttpError{400, std::string(name) + " is too long"};
    return value ? *value : std::string();
  };
  auto method = [&](bool wants_post) {
    if (post != wants_post)
      throw HttpError{405, std::string("this live request takes ") + (wants_post ? "POST" : "GET")};
  };
  auto step_number = [&](const char* name) -> std::optional<int> {
    const std::string* value = request.param(name);
    if (!value) return std::nullopt;
    const auto n = number(*value, 6);
    if (!n) throw HttpError{400, std::string(name) + " must be a step number"};
    return static_cast<int>(*n);
  };
  auto decimal = [&](const char* name) -> double {
    const std::string text = param(name, true);
    char* end = nullptr;
    const double v = std::strtod(text.c_str(), &end);
    if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(v) || std::abs(v) > 1e5)
      throw HttpError{400, std::string(name) + " must be a number"};
    return v;
  };
  if (parts.size() == 2) {
    method(false);
    route.kind = Route::Kind::live_catalogue;
    return route;
  }
  if (parts[2] == "houses" && (parts.size() == 4 || (parts.size() == 5 && parts[4] == "map.png"))) {
    method(false);
    if (!is_episode_id(parts[3])) throw HttpError{400, "bad house id"};
    route.kind = parts.size() == 4 ? Route::Kind::live_house : Route::Kind::live_house_map;
    route.house = std::string(parts[3]);
    return route;
  }
  if (parts[2] != "sessions") throw not_found;
  if (parts.size() == 3) {
    if (post && request.param("house")) {
      // An episode made from a click on a house's map.
      route.kind = Route::Kind::live_create;
      route.house = param("house", true);
      if (!is_episode_id(route.house)) throw HttpError{400, "bad house id"};
      route.x = decimal("x");
      route.z = decimal("z");
      route.yaw_deg = decimal("yaw_deg");
      route.target_type = param("target", true);
      route.agent = param("agent", false);
      route.nav = param("nav", false);
    } else if (post) {
      route.kind = Route::Kind::live_create;
      route.episode_id = param("episode", true);
      if (!is_episode_id(route.episode_id)) throw HttpError{400, "bad episode id"};
      route.agent = param("agent", false);
      route.nav = param("nav", false);
    } else {
      route.kind = Route::Kind::live_list;
    }
    return route;
  }
  if (!is_episode_id(parts[3])) throw HttpError{400, "bad session id"};
  route.session = std::string(parts[3]);
  route.expect = step_number("expect");
  if (parts.size() == 4) {
    method(false);
    route.kind = Route::Kind::live_state;
    return route;
  }
  if (parts.size() == 5 && parts[4] == "frame.png") {
    method(false);
    route.kind = Route::Kind::live_frame;
    return route;
  }
  if (parts.size() == 6 && parts[4] == "frames") {
    method(false);
    const std::string_view file = parts[5];
    if (file.size() < 5 || file.substr(file.size() - 4) != ".png") throw not_found;
    const auto frame = number(file.substr(0, file.size() - 4), 6);
    if (!frame) throw HttpError{404, "no frame '" + std::string(file.substr(0, 32)) + "'"};
    route.kind = Route::Kind::live_frame;
    route.live_frame = static_cast<int>(*frame);
    return route;
  }
  if (parts.size() != 5) throw not_found;
  if (parts[4] == "step") {
    method(true);
    route.kind = Route::Kind::live_step;
    route.action = param("action", true);
  } else if (parts[4] == "swap" || parts[4] == "fork") {
    method(true);
    route.kind = parts[4] == "swap" ? Route::Kind::live_swap : Route::Kind::live_fork;
    route.component = param("component", true);
    route.value = param("to", true);
  } else if (parts[4] == "episode") {
    method(true);
    route.kind = Route::Kind::live_episode;
    route.episode_id = param("episode", true);
    if (!is_episode_id(route.episode_id)) throw HttpError{400, "bad episode id"};
  } else if (parts[4] == "close") {
    method(true);
    route.kind = Route::Kind::live_close;
  } else {
    throw not_found;
  }
  return route;
}

}  // namespace

const std::string* HttpRequest::header(std::string_view name) const {
  for (const auto& [key, value] : headers)
    if (key == name) return &value;
  return nullptr;
}

const std::string* HttpRequest::param(std::string_view name) const {
  for (const auto& [key, value] : query)
    if (key == name) return &value;
  return nullptr;
}

HeadResult parse_request_head(std::string_view bytes, HttpRequest& request) {
  request = HttpRequest{};
  size_t pos = 0;
  // Empty lines before the request line are skipped, as RFC 9112 asks.
  while (pos < bytes.size() && (bytes[pos] == '\r' || bytes[pos] == '\n')) {
    if (bytes[pos] == '\r' && (pos + 1 >= bytes.size() || bytes[pos + 1] != '\n'))
      return pos + 1 >= bytes.size() ? HeadResult{} : bad(400, "a bare CR in the request head");
    pos += bytes[pos] == '\r' ? 2 : 1;
    if (pos > 8) return bad(400, "empty lines instead of a request line");
  }
  bool first = true;
  bool saw_length = false;
  while (true) {
    const size_t nl = bytes.find('\n', pos);
    if (nl == std::string_view::npos) {
      if (bytes.size() > kMaxRequestHead)
        return bad(431,
                   "the request head is longer than " + std::to_string(kMaxRequestHead) + " bytes");
      return HeadResult{};
    }
    if (nl + 1 > kMaxRequestHead)
      return bad(431,
                 "the request head is longer than " + std::to_string(kMaxRequestHead) + " bytes");
    std::string_view line = bytes.substr(pos, nl - pos);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line.find('\r') != std::string_view::npos) return bad(400, "a bare CR in the request head");
    pos = nl + 1;
    if (first) {
      if (auto error = parse_request_line(line, request)) return *error;
      first = false;
      continue;
    }
    if (line.empty()) break;
    if (line.front() == ' ' || line.front() == '\t')
      return bad(400, "a folded header line (obsolete line folding is not accepted)");
    const size_t colon = line.find(':');
    if (colon == std::string_view::npos || colon == 0)
      return bad(400, "a header line without a name");
    const std::string_view name = line.substr(0, colon);
    if (!std::all_of(name.begin(), name.end(), [](unsigned char c) { return is_tchar(c); }))
      return bad(400, "a header name that is not a token");
    const std::string_view value = trim(line.substr(colon + 1));
    if (!std::all_of(value.begin(), value.end(),
                     [](unsigned char c) { return c == '\t' || (c >= 0x20 && c != 0x7F); }))
      return bad(400, "a control character in a header value");
    if (request.headers.size() == kMaxHeaders)
      return bad(431, "more than " + std::to_string(kMaxHeaders) + " headers");
    request.headers.emplace_back(lower(name), std::string(value));
    const std::string& key = request.headers.back().first;
    if (key == "transfer-encoding")
      return bad(400, "a request body is not accepted (Transfer-Encoding)");
    if (key == "content-length") {
      if (saw_length || !only_digits(value) ||
          value.find_first_not_of('0') != std::string_view::npos)
        return bad(400, "a request body is not accepted (Content-Length)");
      saw_length = true;
    }
  }
  int hosts = 0;
  for (const auto& [key, value] : request.headers) hosts += key == "host";
  if (hosts != 1) return bad(400, hosts == 0 ? "no Host header" : "more than one Host header");
  request.keep_alive = request.minor_version == 1;
  for (const auto& [key, value] : request.headers) {
    if (key != "connection") continue;
    std::string_view rest = value;
    while (!rest.empty()) {
      const size_t comma = rest.find(',');
      const std::string token = lower(trim(rest.substr(0, comma)));
      rest = comma == std::string_view::npos ? std::string_view() : rest.substr(comma + 1);
      if (token == "close") request.keep_alive = false;
      if (token == "keep-alive" && request.minor_version == 0) request.keep_alive = true;
    }
  }
  HeadResult r;
  r.state = HeadState::complete;
  r.length = pos;
  return r;
}

bool host_allowed(std::string_view host, const std::vector<std::string>& names) {
  const std::string name = host_name(host);
  if (name.empty()) return false;
  if (is_loopback(name)) return true;
  for (const std::string& allowed : names) {
    std::string n = lower(allowed);
    if (n.size() > 2 && n.front() == '[' && n.back() == ']') n = n.substr(1, n.size() - 2);
    if (n == name) return true;
    if ((n == "0.0.0.0" || n == "::") && is_ip_literal(name)) return true;
  }
  return false;
}

bool is_episode_id(std::string_view id) {
  return !id.empty() && id.size() <= 64 && std::all_of(id.begin(), id.end(), [](unsigned char c) {
    return std::isalnum(c) || c == '_' || c == '-';
  });
}

bool is_panel_name(std::string_view name) {
  return !name.empty() && name.size() <= 32 &&
         std::all_of(name.begin(), name.end(),
                     [](unsigned char c) { return std::isalnum(c) || c == '_' || c == '-'; });
}

Route route_request(const HttpRequest& request) {
  const HttpError not_found{404, "not found"};
  Route route;
  const std::vector<std::string_view> parts = split_path(request.path);
  if (parts.size() == 1) {
    const std::string_view name = parts[0];
    route.asset = name.empty() ? "index.html" : std::string(name);
    if (!name.empty() &&
        (name.front() == '.' || !std::all_of(name.begin(), name.end(), [](unsigned char c) {
           return std::isalnum(c) || c == '.' || c == '_' || c == '-';
         })))
      throw not_found;
    return route;
  }
  if (parts.size() >= 2 && parts[0] == "api" && parts[1] == "live")
    return route_live(request, parts);
  if (request.method == "POST")
    throw HttpError{405, "method POST is not allowed here (GET and HEAD only)"};
  if (parts.size() < 2 || parts[0] != "api" || parts[1] != "runs") throw not_found;
  if (parts.size() == 2) {
    route.kind = Route::Kind::runs;
    return route;
  }
  const auto run = number(parts[2], 6);
  if (!run) throw HttpError{404, "no run '" + std::string(parts[2].substr(0, 32)) + "'"};
  route.run = static_cast<size_t>(*run);
  if (parts.size() < 4 || parts[3] != "episodes") throw not_found;
  if (parts.size() == 4) {
    route.kind = Route::Kind::episodes;
    if (const std::string* s = request.param("success")) {
      if (*s != "0" && *s != "1") throw HttpError{400, "success must be 0 or 1"};
      route.success = *s == "1";
    }
    if (const std::string* t = request.param("target")) route.target = *t;
    if (const std::string* o = request.param("outcome")) route.outcome = *o;
    if (const std::string* s = request.param("scene")) route.scene = *s;
    return route;
  }
  if (!is_episode_id(parts[4])) throw HttpError{400, "bad episode id"};
  route.episode_id = std::string(parts[4]);
  if (parts.size() == 5) {
    route.kind = Route::Kind::episode;
    return route;
  }
  if (parts.size() == 6 && parts[5] == "video.mp4") {
    route.kind = Route::Kind::video;
    return route;
  }
  auto frame_options = [&] {
    if (const std::string* s = request.param("scale")) {
      const auto scale = number(*s, 1);
      if (!scale || *scale < 1 || *scale > 4) throw HttpError{400, "scale must lie in [1, 4]"};
      route.scale = static_cast<int>(*scale);
    }
    if (const std::string* p = request.param("planner")) {
      if (*p != "0" && *p != "1") throw HttpError{400, "planner must be 0 or 1"};
      route.planner = *p == "1";
    }
    if (const std::string* w = request.param("with")) {
      const auto other = number(*w, 6);
      if (!other) throw HttpError{400, "with must be a run index"};
      route.with = static_cast<size_t>(*other);
    }
    if (const std::string* l = request.param("layout")) {
      try {
        route.layout = parse_frame_layout(*l).spec();
      } catch (const Error& e) {
        throw HttpError{400, e.what()};
      }
    }
  };
  if (parts.size() == 6 && parts[5] == "clip.mp4") {
    // Frames from..to, encoded on demand: ?from=A&to=B, A <= B, at most kMaxClipFrames.
    const std::string* from = request.param("from");
    const std::string* to = request.param("to");
    const auto a = from ? number(*from, 6) : std::nullopt;
    const auto b = to ? number(*to, 6) : std::nullopt;
    if (!a || !b || *a > *b || *b - *a + 1 > kMaxClipFrames)
      throw HttpError{400, "a clip needs ?from=A&to=B, A <= B, at most " +
                               std::to_string(kMaxClipFrames) + " frames"};
    route.kind = Route::Kind::clip;
    route.from = static_cast<int>(*a);
    route.to = static_cast<int>(*b);
    frame_options();
    return route;
  }
  if (parts.size() == 8 && parts[5] == "panels") {
    // An agent's own image panel of a step (unscene.Recorder's debug images).
    if (!is_panel_name(parts[6])) throw HttpError{400, "bad panel name"};
    const std::string_view file = parts[7];
    if (file.size() < 5 || file.substr(file.size() - 4) != ".png") throw not_found;
    const auto step = number(file.substr(0, file.size() - 4), 6);
    if (!step) throw HttpError{404, "no step '" + std::string(file.substr(0, 32)) + "'"};
    route.kind = Route::Kind::panel;
    route.panel = std::string(parts[6]);
    route.frame = static_cast<int>(*step);
    return route;
  }
  if (parts.size() == 8 && parts[5] == "frames" && parts[7] == "map.svg") {
    // The allocentric map of a step as SVG.
    const auto frame = number(parts[6], 6);
    if (!frame) throw HttpError{404, "no frame '" + std::string(parts[6].substr(0, 32)) + "'"};
    route.kind = Route::Kind::map_svg;
    route.frame = static_cast<int>(*frame);
    frame_options();
    return route;
  }
  if (parts.size() != 7 || parts[5] != "frames") throw not_found;
  const std::string_view file = parts[6];
  if (file.size() < 5 || file.substr(file.size() - 4) != ".png") throw not_found;
  const auto frame = number(file.substr(0, file.size() - 4), 6);
  if (!frame) throw HttpError{404, "no frame '" + std::string(file.substr(0, 32)) + "'"};
  route.kind = Route::Kind::frame;
  route.frame = static_cast<int>(*frame);
  frame_options();
  return route;
}

}  // namespace unscene
