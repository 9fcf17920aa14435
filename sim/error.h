// The project's one error policy.
//
//  - Programmer bugs (broken invariants, impossible states) are `assert`s.
//  - Bad input and failed I/O throw `unscene::Error` with a one-line, user-readable message
//    that names the file (or argument) and the problem. The CLI prints it as
//    `unscene: error: <message>` and exits 1.
//  - Bad command-line usage throws `unscene::UsageError`; the CLI exits 2 with usage.
//  - Suspect but usable input is logged as a warning (see sim/log.h); there are no silent
//    fallbacks.
//  - Every C handle from a third-party library is owned by an RAII wrapper.
#pragma once

#include <stdexcept>
#include <string>

namespace unscene {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

class UsageError : public Error {
 public:
  explicit UsageError(const std::string& message) : Error(message) {}
};

// Throws Error(message) when `condition` is false: for checks of input, not of invariants.
inline void require(bool condition, const std::string& message) {
  if (!condition) throw Error(message);
}

}  // namespace unscene
