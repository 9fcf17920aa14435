// The parsers the fuzz targets drive, by target name (tests/fuzz/fuzz_<name>.cpp and its
// corpus tests/fuzz/corpus/<name>/): shared by the libFuzzer targets (clang, make fuzz) and
// by the corpus replay test of `make test` (g++), so both exercise the same calls.
#pragma once

#include <string>
#include <vector>

namespace unscene::fuzz {

// Feeds `bytes` to the parser of `target` as the file `source`. Returns normally when the
// input parses; throws unscene::Error when the parser refuses it, which is the only other
// acceptable outcome. Anything else (another exception, a crash) is a finding.
void parse_as(const std::string& target, const std::string& bytes, const std::string& source);

// The targets parse_as knows.
const std::vector<std::string>& targets();

}  // namespace unscene::fuzz
