// Gzip in memory through zlib, with errors that name the file.
#pragma once

#include <string>

namespace unscene {

std::string gzip_compress(const std::string& bytes);
// Throws Error("<source>: truncated gzip data") and the like.
std::string gzip_decompress(const std::string& bytes, const std::string& source);

}  // namespace unscene
