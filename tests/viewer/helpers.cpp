#include "tests/viewer/helpers.h"

#include <sys/wait.h>

#include <array>
#include <cstdio>

#include "sim/episode_generator.h"
#include "sim/house.h"
#include "sim/io.h"

namespace unscene::testing {

CommandOutcome run_shell(const std::string& command) {
  FILE* pipe = ::popen(command.c_str(), "r");
  std::string output;
  std::array<char, 4096> buffer;
  for (size_t n; (n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0;)
    output.append(buffer.data(), n);
  const int status = ::pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, output};
}

CommandOutcome run_unscene(const std::string& args) {
  return run_shell(std::string(UNSCENE_BINARY) + " " + args + " 2>&1");
}

std::filesystem::path golden_house_with_episodes(const std::filesystem::path& dir, int count,
                                                 uint64_t seed) {
  const std::filesystem::path houses = dir / "houses";
  make_directories(houses);
  std::filesystem::copy_file(std::string(UNSCENE_TEST_DATA) + "/golden_house.house.json",
                             houses / "golden_house.house.json");
  const HouseSet set(houses);
  save_episodes(generate_episodes(set, set.ids(), count, seed), dir / "episodes.json.gz");
  return houses;
}

ServingThread::ServingThread(std::vector<std::filesystem::path> runs)
    : server_(std::move(runs)),
      port_(server_.bind("127.0.0.1", 0)),
      thread_([this] { server_.serve(); }) {}

ServingThread::~ServingThread() {
  server_.stop();
  thread_.join();
}

}  // namespace unscene::testing
