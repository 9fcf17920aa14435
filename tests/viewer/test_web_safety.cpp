// Issue 15, section 3: the web viewer cannot be crashed or tricked. The server runs in process
// on an ephemeral loopback port; requests go over real sockets, raw where a well-behaved
// client library would not send them.
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <mutex>
#include <thread>

#include "sim/error.h"
#include "sim/io.h"
#include "tests/sim/fixtures.h"
#include "tests/viewer/helpers.h"
#include "viewer/web/http_request.h"
#include "viewer/run/run_driver.h"
#include "viewer/web/web_server.h"

namespace unscene {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// A blocking loopback socket with a receive timeout.
class Socket {
 public:
  explicit Socket(int port, double timeout_s = 20) {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    timeval tv{static_cast<time_t>(timeout_s),
               static_cast<suseconds_t>(1e6 * (timeout_s - static_cast<time_t>(timeout_s)))};
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_port = htons(static_cast<uint16_t>(port));
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    connected_ = ::connect(fd_, reinterpret_cast<sockaddr*>(&address), sizeof address) == 0;
  }
  ~Socket() { ::close(fd_); }
  Socket(const Socket&) = delete;
  Socket& operator=(const Socket&) = delete;

  bool connected() const { return connected_; }
  bool send(const std::string& bytes) {
    return ::send(fd_, bytes.data(), bytes.size(), MSG_NOSIGNAL) ==
           static_cast<ssize_t>(bytes.size());
  }
  // Everything until the server closes the connection (or the timeout).
  std::string read_all() {
    std::string out;
    char buffer[65536];
    ssize_t n;
    while ((n = ::recv(fd_, buffer, sizeof buffer, 0)) > 0)
      out.append(buffer, static_cast<size_t>(n));
    return out;
  }
  // One response: its head, then Content-Length bytes of body. Empty on timeout or close.
  std::string read_response() {
    while (true) {
      const size_t end = pending_.find("\r\n\r\n");
      if (end != std::string::npos) {
        const size_t at = pending_.find("Content-Length: ");
        const size_t length = at < end ? std::stoul(pending_.substr(at + 16)) : 0;
        if (pending_.size() >= end + 4 + length) {
          std::string response = pending_.substr(0, end + 4 + length);
          pending_.erase(0, end + 4 + length);
          return response;
        }
      }
      char buffer[65536];
      const ssize_t n = ::recv(fd_, buffer, sizeof buffer, 0);
      if (n <= 0) return {};
      pending_.append(buffer, static_cast<size_t>(n));
    }
  }

 private:
  int fd_ = -1;
  bool connected_ = false;
  std::string pending_;
};

int status_of(const std::string& response) {
  if (response.size() < 12 || response.compare(0, 9, "HTTP/1.1 ") != 0) return -1;
  return std::stoi(response.substr(9, 3));
}

std::string body_of(const std::string& response) {
  const size_t end = response.find("\r\n\r\n");
  return end == std::string::npos ? std::string() : response.substr(end + 4);
}

std::string get_request(const std::string& path, const std::string& host = "127.0.0.1",
                        bool close = false) {
  return "GET " + path + " HTTP/1.1\r\nHost: " + host + "\r\n" +
         (close ? "Connection: close\r\n" : "") + "\r\n";
}

// One request on a fresh connection: the whole response.
std::string fetch(int port, const std::string& path, const std::string& host = "127.0.0.1") {
  Socket s(port);
  s.send(get_request(path, host, true));
  return s.read_all();
}

long rss_kib() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  return 0;
}

class WebSafety : public ::testing::Test {
 protected:
  static constexpr int kEpisodes = 12;

  static void SetUpTestSuite() {
    root_ = new fs::path(testing::scratch_dir("web_safety"));
    const fs::path houses = testing::golden_house_with_episodes(*root_, kEpisodes, 5);
    RunConfig c;
    c.houses = houses;
    c.episodes = *root_ / "episodes.json.gz";
    c.out = *root_ / "run";
    c.agent.preset = "shortest-path";
    c.progress = false;
    run_episodes(c);
    // Stand-ins for videos (the server sends their bytes as they are), quicker than encoding.
    std::string video(256 * 1024, '\0');
    for (size_t i = 0; i < video.size(); ++i) video[i] = static_cast<char>(i * 2654435761u >> 24);
    for (const auto& entry : fs::directory_iterator(*root_ / "run" / "episodes"))
      write_file_atomic(entry.path() / "video.mp4", video);
    server_ = new testing::ServingThread({*root_ / "run"});
    port_ = server_->port();
    for (const json& e : json::parse(body_of(fetch(port_, "/api/runs/0/episodes")))) {
      const std::string id = e["episode_id"];
      frames_[id] =
          json::parse(body_of(fetch(port_, "/api/runs/0/episodes/" + id)))["frames"].get<int>();
    }
  }
  static void TearDownTestSuite() {
    delete server_;
    delete root_;
  }

  static fs::path* root_;
  static testing::ServingThread* server_;
  static int port_;
  static std::map<std::string, int> frames_;  // episode id -> frame count
};
fs::path* WebSafety::root_ = nullptr;
testing::ServingThread* WebSafety::server_ = nullptr;
int WebSafety::port_ = 0;
std::map<std::string, int> WebSafety::frames_;

// Before: SIGSEGV in OSMesaMakeCurrent with 3 episodes and 4 connections, and with 30
// episodes one request at a time (a renderer per request's composer, left current in one
// worker and destroyed or used by another).
TEST_F(WebSafety, FramesFromManyEpisodesUnderConcurrency) {
  ASSERT_EQ(static_cast<int>(frames_.size()), kEpisodes);
  std::vector<std::string> ids;
  for (const auto& [id, count] : frames_) ids.push_back(id);
  // One at a time through every episode: more than the server keeps composers for.
  for (const std::string& id : ids) {
    const std::string r = fetch(port_, "/api/runs/0/episodes/" + id + "/frames/1.png");
    ASSERT_EQ(status_of(r), 200) << id << ": " << body_of(r);
  }
  // Six connections at once, each through all episodes in its own order, kept alive.
  std::atomic<int> failures{0};
  std::vector<std::thread> clients;
  for (int k = 0; k < 6; ++k)
    clients.emplace_back([&, k] {
      Socket s(port_, 60);
      for (size_t i = 0; i < ids.size(); ++i) {
        const std::string& id = ids[(i * 5 + k) % ids.size()];
        const int frame = static_cast<int>((i + k) % frames_.at(id));
        s.send(get_request("/api/runs/0/episodes/" + id + "/frames/" + std::to_string(frame) +
                           ".png"));
        const std::string r = s.read_response();
        if (status_of(r) != 200 || r.find("Content-Type: image/png") == std::string::npos)
          ++failures;
      }
    });
  for (std::thread& t : clients) t.join();
  EXPECT_EQ(failures, 0);
  // The frame is still the recorded one after all that.
  const std::string again = fetch(port_, "/api/runs/0/episodes/" + ids[0] + "/frames/0.png");
  EXPECT_EQ(status_of(again), 200);
}

// Before: summary.json, metrics.jsonl, an episode's metrics.json or steps.jsonl linking out of
// the run were served or parsed (only episode directories and video.mp4 were checked).
TEST_F(WebSafety, FilesSymlinkedOutOfARunAreRefused) {
  const fs::path outside = *root_ / "outside";
  make_directories(outside);
  const fs::path run = *root_ / "linked_run";
  fs::remove_all(run);
  fs::copy(*root_ / "run", run, fs::copy_options::recursive);
  // Outside copies, marked so that a leak shows in an answer.
  const std::string metrics = read_file(run / "metrics.jsonl");
  std::string marked = metrics;
  for (size_t at; (at = marked.find("golden_house")) != std::string::npos;)
    marked.replace(at, 12, "SECRET_HOUSE");
  write_file_atomic(outside / "metrics.jsonl", marked);
  write_file_atomic(outside / "summary.json", "{\"SECRET\": 1}");
  const std::string marks = read_file(run / "episodes" / "1" / "metrics.json");
  write_file_atomic(outside / "metrics.json", marks.substr(0, marks.find("golden_house")) +
                                                  "SECRET_HOUSE" +
                                                  marks.substr(marks.find("golden_house") + 12));
  fs::copy_file(run / "episodes" / "2" / "steps.jsonl", outside / "steps.jsonl");
  fs::copy_file(run / "episodes" / "3" / "episode.json", outside / "episode.json");
  fs::copy_file(run / "episodes" / "4" / "video.mp4", outside / "video.mp4");
  auto link = [&](const fs::path& file, const fs::path& target) {
    fs::remove(file);
    fs::create_symlink(target, file);
  };
  link(run / "summary.json", outside / "summary.json");
  link(run / "metrics.jsonl", outside / "metrics.jsonl");
  link(run / "episodes" / "2" / "steps.jsonl", outside / "steps.jsonl");
  link(run / "episodes" / "3" / "episode.json", outside / "episode.json");
  link(run / "episodes" / "4" / "video.mp4", outside / "video.mp4");

  WebServer server({run});
  const int port = server.bind("127.0.0.1", 0);
  std::thread serving([&] { server.serve(); });
  auto expect_refused = [&](const std::string& path) {
    const std::string r = fetch(port, path);
    EXPECT_EQ(status_of(r), 403) << path << ": " << r.substr(0, 300);
    EXPECT_EQ(r.find("SECRET"), std::string::npos) << path;
    EXPECT_NE(body_of(r).find("resolves outside its run"), std::string::npos)
        << path << ": " << body_of(r);
  };
  expect_refused("/api/runs");                            // summary.json
  expect_refused("/api/runs/0/episodes");                 // metrics.jsonl
  expect_refused("/api/runs/0/episodes/2");               // steps.jsonl
  expect_refused("/api/runs/0/episodes/2/frames/1.png");  // steps.jsonl, parsed for a frame
  expect_refused("/api/runs/0/episodes/3");               // episode.json
  expect_refused("/api/runs/0/episodes/4/video.mp4");     // video.mp4
  // A live run's list reads the per-episode marks instead; one linking out is refused too.
  link(run / "metrics.jsonl", outside / "metrics.jsonl");
  const std::string run_json = read_file(run / "run.json");
  write_file_atomic(
      run / "run.json",
      json{{"status", "running"}, {"config", json::parse(run_json)["config"]}}.dump());
  link(run / "episodes" / "1" / "metrics.json", outside / "metrics.json");
  expect_refused("/api/runs/0/episodes");
  // Episodes without links still answer.
  EXPECT_EQ(status_of(fetch(port, "/api/runs/0/episodes/0")), 200);
  EXPECT_EQ(status_of(fetch(port, "/api/runs/0/episodes/0/frames/2.png")), 200);
  server.stop();
  serving.join();
}

// Before: no Host check, so a DNS rebinding page (Host: evil.example) got 200.
TEST_F(WebSafety, TheHostHeaderMustNameThisServer) {
  for (const char* host :
       {"127.0.0.1", "127.0.0.1:8080", "localhost", "LOCALHOST:9000", "[::1]:8080", "127.1.2.3"})
    EXPECT_EQ(status_of(fetch(port_, "/api/runs", host)), 200) << host;
  for (const char* host : {"evil.example", "evil.example:8080", "127.0.0.1.evil.example",
                           "localhost.evil.example", "10.0.0.1", "[::2]", ""}) {
    const std::string r = fetch(port_, "/api/runs", host);
    EXPECT_EQ(status_of(r), 403) << host;
    EXPECT_EQ(body_of(r).find("\"index\""), std::string::npos) << host;
  }
  Socket s(port_);
  s.send("GET /api/runs HTTP/1.1\r\n\r\n");
  EXPECT_EQ(status_of(s.read_all()), 400);  // no Host at all

  // --host widens what is accepted: its own name, and for a wildcard any address literal.
  EXPECT_TRUE(host_allowed("viewer.lab:8080", {"viewer.lab"}));
  EXPECT_FALSE(host_allowed("evil.example", {"viewer.lab"}));
  EXPECT_TRUE(host_allowed("192.168.1.20:8080", {"0.0.0.0"}));
  EXPECT_TRUE(host_allowed("[fe80::1]:8080", {"::"}));
  EXPECT_FALSE(host_allowed("evil.example:8080", {"0.0.0.0"}));
  EXPECT_FALSE(host_allowed("192.168.1.20", {"127.0.0.1"}));
  EXPECT_TRUE(host_allowed("[::1]", {}));
  EXPECT_FALSE(host_allowed("[127.0.0.1]", {}));
  EXPECT_FALSE(host_allowed("localhost:80:80", {}));
  EXPECT_FALSE(host_allowed("localhost:http", {}));
}

// Before: a second `view` on the same port also bound (SO_REUSEPORT) and took half the requests.
TEST_F(WebSafety, ASecondServerOnThePortIsRefused) {
  WebServer second({*root_ / "run"});
  try {
    second.bind("127.0.0.1", port_);
    FAIL() << "a second server bound port " << port_;
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("in use"), std::string::npos) << e.what();
  }
  // The command: one line, exit 1, at once (`timeout` ends it if it served instead).
  const std::string command = "timeout 30 " + std::string(UNSCENE_BINARY) + " view " +
                              (*root_ / "run").string() + " --port " + std::to_string(port_) +
                              " 2>&1";
  const auto [status, output] = testing::run_shell(command);
  EXPECT_EQ(status, 1) << output;
  EXPECT_EQ(std::count(output.begin(), output.end(), '\n'), 1) << output;
  EXPECT_NE(output.find("unscene: error: cannot listen on 127.0.0.1:" + std::to_string(port_)),
            std::string::npos)
      << output;
  // Every request still reaches this server.
  for (int i = 0; i < 10; ++i) EXPECT_EQ(status_of(fetch(port_, "/api/runs")), 200);
}

// Before: 20 half-sent connections blocked every request for 15 s (8 workers each held by a
// blocking read of 5 s; a listen backlog of 5).
TEST_F(WebSafety, HalfSentConnectionsDoNotStarveOthers) {
  std::vector<std::unique_ptr<Socket>> stalled;
  for (int i = 0; i < 40; ++i) {
    stalled.push_back(std::make_unique<Socket>(port_));
    ASSERT_TRUE(stalled.back()->connected());
    stalled.back()->send("GET /api/runs HTTP/1.1\r\nHost: 127.0");
  }
  std::vector<std::unique_ptr<Socket>> silent;  // connected, nothing sent
  for (int i = 0; i < 40; ++i) silent.push_back(std::make_unique<Socket>(port_));
  const auto start = Clock::now();
  for (int i = 0; i < 20; ++i) {
    const std::string r = fetch(port_, i % 2 ? "/api/runs" : "/api/runs/0/episodes");
    ASSERT_EQ(status_of(r), 200);
  }
  // Generous: the point is seconds against 15 s, on a busy machine.
  EXPECT_LT(seconds_since(start), 5.0);
}

// A head must arrive within head_timeout_s of its first byte, however slowly it trickles in;
// an idle kept-alive connection is closed after idle_timeout_s.
TEST_F(WebSafety, SlowHeadsAndIdleConnectionsAreClosedOnTime) {
  WebServerLimits limits;
  limits.head_timeout_s = 1;
  limits.idle_timeout_s = 1;
  WebServer server({*root_ / "run"}, limits);
  const int port = server.bind("127.0.0.1", 0);
  std::thread serving([&] { server.serve(); });
  Socket half(port);
  half.send("GET /api/runs HTTP/1.1\r\nHost: 127");
  Socket trickle(port);
  Socket idle(port);
  const auto start = Clock::now();
  const std::string head = get_request("/api/runs");
  std::string answer;
  for (size_t i = 0; i < head.size() - 2 && seconds_since(start) < 4; ++i) {
    if (!trickle.send(head.substr(i, 1))) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_EQ(status_of(half.read_all()), 408);
  EXPECT_EQ(status_of(trickle.read_all()), 408);
  EXPECT_EQ(idle.read_all(), "");  // closed without a word
  EXPECT_LT(seconds_since(start), 6.0);
  EXPECT_EQ(status_of(fetch(port, "/api/runs")), 200);
  server.stop();
  serving.join();
}

TEST_F(WebSafety, MalformedRequestsGetOneLineErrors) {
  const std::vector<std::pair<std::string, int>> cases = {
      {"POST /api/runs HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Length: 2\r\n\r\n{}", 405},
      {"GET /api/runs HTTP/1.1\r\nHost: 127.0.0.1\r\nTransfer-Encoding: chunked\r\n\r\n0\r\n\r\n",
       400},
      {"GET /api/runs HTTP/2.0\r\nHost: 127.0.0.1\r\n\r\n", 505},
      {"GET /api/runs HTTP/1.1\r\nHost: 127.0.0.1\r\nHost: evil.example\r\n\r\n", 400},
      {"GET /api/runs HTTP/1.1\r\nHost: 127.0.0.1\r\nX: a\r\n folded\r\n\r\n", 400},
      {"GET /" + std::string(5000, 'a') + " HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n", 414},
      {"GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nX: " + std::string(20000, 'a') + "\r\n\r\n", 431},
      {"GET /api/runs/0/episodes/%00/frames/1.png HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n", 400},
      {"GET /api/runs/0/episodes/%zz HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n", 400},
      {"GET /api/runs/99999999999999999999999/episodes HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n", 404},
      {"GET /api/runs/0/episodes?success=maybe HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n", 400},
      {"GET /api/runs/0/episodes/0/frames/1.png?scale=%FF HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n",
       400},
      {"GET /api/runs/0/episodes/%FF%FE HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n", 400},
      {"GET http://127.0.0.1/api/runs HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n", 400},
      {"\x16\x03\x01\x02\x10\x01\x02\x01\xfc\x03\x03\r\n\r\n", 400},  // a TLS hello
  };
  for (const auto& [request, expected] : cases) {
    Socket s(port_);
    s.send(request);
    const std::string r = s.read_response();  // some keep the connection, some close it
    EXPECT_EQ(status_of(r), expected) << request.substr(0, 80);
    const std::string body = body_of(r);
    EXPECT_EQ(body.find('\n'), std::string::npos) << body;
    EXPECT_NO_THROW(json::parse(body).at("error").get<std::string>()) << body;
  }
  // HEAD answers the head alone; pipelined requests are answered in order.
  Socket s(port_);
  s.send("HEAD /api/runs HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n" + get_request("/app.js") +
         get_request("/api/runs/0/episodes/0", "127.0.0.1", true));
  const std::string all = s.read_all();
  EXPECT_EQ(all.find("HTTP/1.1 200 OK"), 0u);
  size_t responses = 0;
  for (size_t at = 0; (at = all.find("HTTP/1.1 200 OK", at)) != std::string::npos; ++at)
    ++responses;
  EXPECT_EQ(responses, 3u);
}

// Mixed load over 16 kept-alive connections: JSON, frames of many episodes, videos, traversal
// attempts. Asserts every answer and bounded memory; the latencies are printed, not asserted
// (this is a 2-core shared machine). UNSCENE_WEB_LOAD_REQUESTS=2000 runs the size.
TEST_F(WebSafety, MixedLoadOnLoopback) {
  const char* size = std::getenv("UNSCENE_WEB_LOAD_REQUESTS");
  const int total = size ? std::atoi(size) : 480;
  constexpr int kConnections = 16;
  std::vector<std::string> ids;
  for (const auto& [id, count] : frames_) ids.push_back(id);
  struct Request {
    std::string path;
    int status;
  };
  auto request_for = [&](int i) -> Request {
    const std::string& id = ids[static_cast<size_t>(i * 7) % ids.size()];
    const std::string frame = std::to_string(i % frames_.at(id));
    switch (i % 10) {
      case 0: return {"/api/runs", 200};
      case 1: return {"/api/runs/0/episodes?success=1", 200};
      case 2: return {"/api/runs/0/episodes/" + id, 200};
      case 3: return {"/api/runs/0/episodes/" + id + "/frames/" + frame + ".png", 200};
      case 4: return {"/api/runs/0/episodes/" + id + "/video.mp4", 200};
      case 5: return {"/app.js", 200};
      case 6:
        return {i % 20 < 10 ? "/api/runs/0/episodes/..%2f..%2foutside/video.mp4"
                            : "/%2e%2e/%2e%2e/etc/passwd",
                400};
      case 7: return {"/api/runs/0/episodes/" + id + "/frames/99999.png", 404};
      case 8:
        return {
            "/api/runs/0/episodes/" + ids[static_cast<size_t>(i) % ids.size()] + "/frames/0.png",
            200};
      default: return {"/api/runs/0/episodes/" + id, 200};
    }
  };
  // A first pass warms the caches so that the memory measured next is the steady state.
  for (int i = 0; i < 40; ++i) fetch(port_, request_for(i).path);
  const long rss_before = rss_kib();

  std::atomic<int> next{0}, errors{0};
  std::mutex latencies_mutex;
  std::vector<double> latencies, frame_latencies, other_latencies;
  long rss_peak = rss_before;
  std::atomic<bool> sampling{true};
  std::thread sampler([&] {
    while (sampling) {
      rss_peak = std::max(rss_peak, rss_kib());
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  });
  const auto start = Clock::now();
  std::vector<std::thread> clients;
  for (int k = 0; k < kConnections; ++k)
    clients.emplace_back([&] {
      auto socket = std::make_unique<Socket>(port_, 60);
      std::vector<double> mine, frames, others;
      for (int i; (i = next++) < total;) {
        const Request q = request_for(i);
        const auto t0 = Clock::now();
        std::string r;
        if (socket->send(get_request(q.path))) r = socket->read_response();
        mine.push_back(seconds_since(t0) * 1000);
        (q.path.find("/frames/") != std::string::npos ? frames : others)
            .push_back(mine.back());
        if (status_of(r) != q.status) {
          ++errors;
          ADD_FAILURE() << q.path << ": " << r.substr(0, 200);
        }
        if (r.find("Connection: close") != std::string::npos)
          socket = std::make_unique<Socket>(port_, 60);
      }
      std::lock_guard<std::mutex> lock(latencies_mutex);
      latencies.insert(latencies.end(), mine.begin(), mine.end());
      frame_latencies.insert(frame_latencies.end(), frames.begin(), frames.end());
      other_latencies.insert(other_latencies.end(), others.begin(), others.end());
    });
  for (std::thread& t : clients) t.join();
  const double wall = seconds_since(start);
  sampling = false;
  sampler.join();
  EXPECT_EQ(errors, 0);
  ASSERT_EQ(static_cast<int>(latencies.size()), total);
  auto pct = [](std::vector<double> v, double p) {
    if (v.empty()) return 0.0;
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, static_cast<size_t>(p * v.size()))];
  };
  std::printf(
      "web load: %d requests, %d connections, %.2f s, %.0f req/s; latency ms p50 %.1f p90 %.1f "
      "p99 %.1f max %.1f (frames, %zu: p50 %.1f p99 %.1f; the rest: p50 %.1f p99 %.1f); RSS %ld "
      "MiB after a warm-up, peak %ld MiB\n",
      total, kConnections, wall, total / wall, pct(latencies, 0.5), pct(latencies, 0.9),
      pct(latencies, 0.99), pct(latencies, 1.0), frame_latencies.size(), pct(frame_latencies, 0.5),
      pct(frame_latencies, 0.99), pct(other_latencies, 0.5), pct(other_latencies, 0.99),
      rss_before / 1024, rss_peak / 1024);
  // Memory bounded: the composer cache and per-connection buffers, not a growth per request.
  EXPECT_LT(rss_peak - rss_before, 400 * 1024)
      << "RSS grew from " << rss_before << " to " << rss_peak << " KiB";
  // The server still answers.
  EXPECT_EQ(status_of(fetch(port_, "/api/runs")), 200);
}

}  // namespace
}  // namespace unscene
