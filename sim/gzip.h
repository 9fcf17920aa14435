// Gzip in memory through zlib, with errors that name the file.
#pragma once

#include <cstddef>
#include <string>

namespace unscene {

// The default bound of gzip_decompress: well above any file the project writes but one
// (the training data, which passes its own).
constexpr size_t kMaxGzipBytes = size_t{1} << 30;

// zlib's counters are 32-bit: data goes through it in pieces of at most this many bytes.
constexpr size_t kZlibChunk = size_t{1} << 30;

// `chunk` (at most kZlibChunk) is the piece of input handed to zlib at a time; the output
// does not depend on it. Smaller values only exercise the piecewise path in tests.
std::string gzip_compress(const std::string& bytes, size_t chunk = kZlibChunk);
// Throws Error("<source>: truncated gzip data") and the like, and, since deflate reaches
// about 1000:1, Error for data that inflates beyond `max_bytes` before it is allocated.
std::string gzip_decompress(const std::string& bytes, const std::string& source,
                            size_t max_bytes = kMaxGzipBytes);

}  // namespace unscene
