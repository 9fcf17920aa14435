// Replays every fuzz corpus and regression input (tests/fuzz/corpus/<target>/,
// tests/fuzz/regressions/<target>/) through the parsers of the normal build: each must
// parse or be refused with unscene::Error, never crash or throw anything else. This keeps
// the libFuzzer corpora exercised by `make test`, where clang is not installed.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "sim/error.h"
#include "sim/io.h"
#include "tests/fuzz/targets.h"

namespace unscene {
namespace {

namespace fs = std::filesystem;

// Runs every file under <folder>/<target>/ for each known target; returns how many ran.
int replay(const std::string& folder, bool expect_seeds) {
  int files = 0, refused = 0;
  for (const std::string& target : fuzz::targets()) {
    const fs::path dir = fs::path(UNSCENE_FUZZ_DIR) / folder / target;
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) {
      EXPECT_FALSE(expect_seeds) << dir << ": target " << target << " has no seeds";
      continue;
    }
    for (const auto& entry : fs::directory_iterator(dir)) {
      if (!entry.is_regular_file()) continue;
      ++files;
      const std::string bytes = read_file(entry.path());
      try {
        fuzz::parse_as(target, bytes, entry.path().string());
      } catch (const Error& e) {
        ++refused;
        const std::string message = e.what();
        EXPECT_EQ(message.find('\n'), std::string::npos) << entry.path() << ": " << message;
        EXPECT_NE(message.find(entry.path().string()), std::string::npos)
            << entry.path() << ": the error does not name the file: " << message;
      } catch (const std::exception& e) {
        ADD_FAILURE() << entry.path() << ": not an unscene::Error: " << e.what();
      }
    }
  }
  std::printf("%s: %d files, %d parsed, %d refused\n", folder.c_str(), files, files - refused,
              refused);
  return files;
}

TEST(FuzzCorpus, EverySeedParsesOrIsRefusedWithAnError) { EXPECT_GT(replay("corpus", true), 0); }

TEST(FuzzCorpus, EveryRegressionInputParsesOrIsRefusedWithAnError) { replay("regressions", false); }

// Each seed directory belongs to a target the replay knows (a new fuzz_<name>.cpp adds its
// parser to tests/fuzz/targets.cpp, or its corpus would go unreplayed here).
TEST(FuzzCorpus, EveryCorpusDirectoryHasATarget) {
  const auto& known = fuzz::targets();
  for (const char* folder : {"corpus", "regressions"}) {
    std::error_code ec;
    const fs::path dir = fs::path(UNSCENE_FUZZ_DIR) / folder;
    if (!fs::is_directory(dir, ec)) continue;
    for (const auto& entry : fs::directory_iterator(dir))
      EXPECT_NE(std::find(known.begin(), known.end(), entry.path().filename().string()),
                known.end())
          << entry.path() << " is replayed by no target of tests/fuzz/targets.cpp";
  }
}

}  // namespace
}  // namespace unscene
