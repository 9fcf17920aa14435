#include "sim/gzip.h"

#include <zlib.h>

#include "sim/error.h"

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

}  // namespace

std::string gzip_compress(const std::string& bytes) {
  ZStream z(true);
  // 15 window bits + 16: a gzip header; level 6; fixed settings keep output deterministic.
  if (deflateInit2(z.get(), 6, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) != Z_OK)
    throw Error("gzip: cannot initialise zlib");
  z.initialised();
  std::string out(deflateBound(z.get(), bytes.size()) + 32, '\0');
  z.get()->next_in = reinterpret_cast<Bytef*>(const_cast<char*>(bytes.data()));
  z.get()->avail_in = static_cast<uInt>(bytes.size());
  z.get()->next_out = reinterpret_cast<Bytef*>(out.data());
  z.get()->avail_out = static_cast<uInt>(out.size());
  if (deflate(z.get(), Z_FINISH) != Z_STREAM_END) throw Error("gzip: compression failed");
  out.resize(z.get()->total_out);
  return out;
}

std::string gzip_decompress(const std::string& bytes, const std::string& source, size_t max_bytes) {
  ZStream z(false);
  if (inflateInit2(z.get(), 15 + 16) != Z_OK) throw Error(source + ": cannot initialise zlib");
  z.initialised();
  z.get()->next_in = reinterpret_cast<Bytef*>(const_cast<char*>(bytes.data()));
  z.get()->avail_in = static_cast<uInt>(bytes.size());
  std::string out;
  char buffer[1 << 16];
  int status = Z_OK;
  while (status == Z_OK) {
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

}  // namespace unscene
