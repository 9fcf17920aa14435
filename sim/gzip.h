// Gzip in memory through zlib, with errors that name the file.
#pragma once

#include <cstddef>
#include <filesystem>
#include <fstream>
#include <memory>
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

// A gzip file written a piece at a time, so that its content is never whole in memory: the
// same bytes gzip_compress gives for the pieces' concatenation, written to a temporary name
// beside `path` (as write_file_atomic) and renamed to it by commit(). A writer destroyed
// before commit() removes its temporary file, and whatever `path` held stays.
class GzipFileWriter {
 public:
  explicit GzipFileWriter(std::filesystem::path path);
  ~GzipFileWriter();
  GzipFileWriter(const GzipFileWriter&) = delete;
  GzipFileWriter& operator=(const GzipFileWriter&) = delete;

  void write(const std::string& bytes);
  void commit();

 private:
  struct Stream;
  void deflate_into_file(const char* data, size_t size, bool finish);

  std::filesystem::path path_, temporary_;
  std::ofstream out_;
  std::unique_ptr<Stream> stream_;
  bool committed_ = false;
};

}  // namespace unscene
