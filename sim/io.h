// File helpers that follow the error policy: every failure is an unscene::Error naming the
// path, and writes go to a temporary name that is renamed into place, so a reader or a
// killed process never sees a half-written file under the final name.
#pragma once

#include <filesystem>
#include <string>

namespace unscene {

// Reads a whole file; throws Error("<path>: cannot read: <reason>") on failure.
std::string read_file(const std::filesystem::path& path);

// The temporary name a write of `path` goes to before it is renamed into place: beside it,
// with the pid, so that concurrent writers of the same file do not share one.
std::filesystem::path temporary_path(const std::filesystem::path& path);

// Writes `bytes` to `path` atomically (temporary file in the same directory, then rename).
void write_file_atomic(const std::filesystem::path& path, const std::string& bytes);

// Creates `dir` and its parents; throws Error naming it when that fails.
void make_directories(const std::filesystem::path& dir);

}  // namespace unscene
