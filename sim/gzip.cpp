#include "sim/gzip.h"

#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "sim/error.h"
#include "sim/io.h"

namespace unscene {
namespace {

// Owns a z_stream for its lifetime: deflateEnd or inflateEnd on the way out.
class ZStream {
 public:
  explicit ZStream(bool deflating) : deflating_(deflating) {}
  ~ZStream() {
    if (!initialised_) return;
    if (deflating_) {
      deflateEnd(&stream_);
    } else {
      inflateEnd(&stream_);
    }
  }
  z_stream* get() { return &stream_; }
  void initialised() { initialised_ = true; }

 private:
  z_stream stream_{};
  bool deflating_;
  bool initialised_ = false;
};

// 15 window bits + 16: a gzip header; level 6; fixed settings keep output deterministic.
void init_deflate(ZStream& z) {
  if (deflateInit2(z.get(), 6, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) != Z_OK)
    throw Error("gzip: cannot initialise zlib");
  z.initialised();
}

// Deflates `size` bytes at `data` with `flush` (Z_FINISH ends the stream), handing each
// piece of compressed output to `emit`; `source` names the data in the error.
template <typename Emit>
void deflate_piece(z_stream* z, const char* data, size_t size, int flush, const Emit& emit,
                   const std::string& source) {
  z->next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data));
  z->avail_in = static_cast<uInt>(size);
  char buffer[1 << 16];
  do {
    z->next_out = reinterpret_cast<Bytef*>(buffer);
    z->avail_out = sizeof buffer;
    if (deflate(z, flush) == Z_STREAM_ERROR) throw Error(source + ": compression failed");
    emit(buffer, sizeof buffer - z->avail_out);
  } while (z->avail_out == 0);
}

}  // namespace

std::string gzip_compress(const std::string& bytes, size_t chunk) {
  ZStream z(true);
  init_deflate(z);
  // zlib counts in 32 bits: the input goes in pieces of at most `chunk` bytes, so that data
  // of 4 GiB and more is compressed whole rather than cut at its size modulo 2^32.
  chunk = std::clamp<size_t>(chunk, 1, kZlibChunk);
  std::string out;
  const auto append = [&](const char* piece, size_t n) { out.append(piece, n); };
  size_t offset = 0;
  int flush = Z_NO_FLUSH;
  while (flush != Z_FINISH) {
    const size_t n = std::min(chunk, bytes.size() - offset);
    const char* piece = bytes.data() + offset;
    offset += n;
    flush = offset == bytes.size() ? Z_FINISH : Z_NO_FLUSH;
    deflate_piece(z.get(), piece, n, flush, append, "gzip");
  }
  return out;
}

std::string gzip_decompress(const std::string& bytes, const std::string& source, size_t max_bytes) {
  ZStream z(false);
  if (inflateInit2(z.get(), 15 + 16) != Z_OK) throw Error(source + ": cannot initialise zlib");
  z.initialised();
  z.get()->next_in = reinterpret_cast<Bytef*>(const_cast<char*>(bytes.data()));
  size_t unread = bytes.size();  // beyond avail_in, which counts in 32 bits
  auto feed = [&] {
    const size_t n = std::min(unread, kZlibChunk - z.get()->avail_in);
    z.get()->avail_in += static_cast<uInt>(n);
    unread -= n;
  };
  feed();
  std::string out;
  char buffer[1 << 16];
  int status = Z_OK;
  while (status == Z_OK) {
    if (z.get()->avail_in < kZlibChunk / 2) feed();
    z.get()->next_out = reinterpret_cast<Bytef*>(buffer);
    z.get()->avail_out = sizeof buffer;
    status = inflate(z.get(), Z_NO_FLUSH);
    if (status != Z_OK && status != Z_STREAM_END && status != Z_BUF_ERROR)
      throw Error(source + ": not valid gzip data" +
                  (z.get()->msg ? std::string(" (") + z.get()->msg + ")" : ""));
    const size_t produced = sizeof buffer - z.get()->avail_out;
    if (out.size() + produced > max_bytes)
      throw Error(source + ": gzip data inflates beyond " + std::to_string(max_bytes) +
                  " bytes, more than a file of this kind holds");
    out.append(buffer, produced);
    if (status == Z_BUF_ERROR) break;
  }
  if (status != Z_STREAM_END) throw Error(source + ": truncated gzip data");
  return out;
}

struct GzipFileWriter::Stream {
  ZStream z{true};
};

GzipFileWriter::GzipFileWriter(std::filesystem::path path)
    : path_(std::move(path)),
      temporary_(temporary_path(path_)),
      stream_(std::make_unique<Stream>()) {
  init_deflate(stream_->z);
  out_.open(temporary_, std::ios::binary | std::ios::trunc);
  if (!out_) throw Error(path_.string() + ": cannot write: " + std::strerror(errno));
}

GzipFileWriter::~GzipFileWriter() {
  if (committed_) return;
  out_.close();
  std::error_code ignored;
  std::filesystem::remove(temporary_, ignored);
}

void GzipFileWriter::write(const std::string& bytes) {
  require(!committed_, "gzip: a write after commit");
  // In pieces of at most kZlibChunk bytes: zlib counts in 32 bits.
  for (size_t offset = 0; offset < bytes.size(); offset += kZlibChunk)
    deflate_into_file(bytes.data() + offset, std::min(kZlibChunk, bytes.size() - offset), false);
}

void GzipFileWriter::commit() {
  require(!committed_, "gzip: committed twice");
  deflate_into_file(nullptr, 0, true);
  out_.close();
  if (!out_) throw Error(path_.string() + ": write failed: " + std::strerror(errno));
  std::error_code ec;
  std::filesystem::rename(temporary_, path_, ec);
  if (ec) throw Error(path_.string() + ": cannot write: " + ec.message());
  committed_ = true;
}

void GzipFileWriter::deflate_into_file(const char* data, size_t size, bool finish) {
  const auto write = [&](const char* piece, size_t n) {
    out_.write(piece, static_cast<std::streamsize>(n));
  };
  deflate_piece(stream_->z.get(), data, size, finish ? Z_FINISH : Z_NO_FLUSH, write,
                path_.string());
  if (!out_) throw Error(path_.string() + ": write failed: " + std::strerror(errno));
}

}  // namespace unscene
