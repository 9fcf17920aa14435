// The walker of walker.py in C++, for `--agent exec:PATH/walker_agent` (docs/agents.md):
// forward, a left turn when the centre of the depth image is nearer than 0.5 m, STOP after
// 40 steps. It needs nothing but the standard library.
#include <cstdio>
#include <cstring>
#include <iostream>
#include <string>
#include <vector>

// The integer after "key": in a header line (the protocol's headers are flat JSON).
long field(const std::string& line, const char* key) {
  const size_t at = line.find(std::string("\"") + key + "\":");
  return at == std::string::npos ? 0 : std::stol(line.substr(at + std::strlen(key) + 3));
}

int main() {
  std::string line;
  while (std::getline(std::cin, line)) {
    const long rgb = field(line, "rgb_bytes"), depth_bytes = field(line, "depth_bytes");
    std::vector<char> payload(rgb + depth_bytes);
    std::cin.read(payload.data(), static_cast<std::streamsize>(payload.size()));
    if (line.find("\"type\":\"act\"") == std::string::npos) continue;  // reset: no reply
    const long w = field(line, "width"), h = field(line, "height");
    float centre = 1;
    if (w > 0) std::memcpy(&centre, payload.data() + rgb + 4 * (h / 2 * w + w / 2), 4);
    const char* action = field(line, "step") >= 40 ? "STOP"
                         : centre < 0.05f          ? "TURN_LEFT"
                                                   : "MOVE_FORWARD";
    std::printf("{\"action\": \"%s\"}\n", action);
    std::fflush(stdout);
  }
}
