#include "render/run_deflate.h"

#include <zlib.h>

#include <algorithm>
#include <array>
#include <cassert>
#include <cstring>
#include <functional>
#include <queue>
#include <utility>

namespace unscene {
namespace {

constexpr int kMinMatch = 3, kMaxMatch = 258;
constexpr uint32_t kPixelDistance = 1u << 16;  // a token's flag: the match is 3 bytes back
constexpr size_t kBlockTokens = 1 << 15;       // a fresh Huffman code this often
constexpr int kLiteralSymbols = 286, kDistanceSymbols = 30, kLengthSymbols = 19;
constexpr int kEndOfBlock = 256;

// RFC 1951 3.2.5: the symbol and extra bits of each match length.
struct LengthCode {
  uint16_t symbol = 0;
  uint8_t extra_bits = 0;
  uint16_t extra = 0;
};

const std::array<LengthCode, kMaxMatch + 1>& length_codes() {
  static const auto table = [] {
    constexpr std::array<int, 29> base = {3,  4,  5,  6,   7,   8,   9,   10,  11, 13,
                                          15, 17, 19, 23,  27,  31,  35,  43,  51, 59,
                                          67, 83, 99, 115, 131, 163, 195, 227, 258};
    constexpr std::array<int, 29> extra = {0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2,
                                           2, 3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0};
    std::array<LengthCode, kMaxMatch + 1> codes{};
    for (int code = 0; code < 29; ++code)
      for (int length = base[code]; length < base[code] + (1 << extra[code]) && length <= kMaxMatch;
           ++length)
        codes[length] = {static_cast<uint16_t>(257 + code), static_cast<uint8_t>(extra[code]),
                         static_cast<uint16_t>(length - base[code])};
    codes[kMaxMatch] = {285, 0, 0};  // 258 has a code of its own, not 227 + 31
    return codes;
  }();
  return table;
}

// Huffman code lengths for the frequencies, none longer than max_bits. At least two
// frequencies must be non-zero. Where the optimal code is too deep, the frequencies are
// halved (keeping every used symbol) until it is not: all equal, a code is ceil(log2 n) deep.
std::vector<uint8_t> huffman_lengths(std::vector<uint32_t> freq, int max_bits) {
  std::vector<int> symbols;
  for (int s = 0; s < static_cast<int>(freq.size()); ++s)
    if (freq[s] > 0) symbols.push_back(s);
  assert(symbols.size() >= 2);
  const int leaves = static_cast<int>(symbols.size());
  for (;;) {
    using Node = std::pair<uint64_t, int>;  // weight, index
    std::priority_queue<Node, std::vector<Node>, std::greater<>> heap;
    std::vector<int> parent(2 * leaves - 1, -1);
    for (int i = 0; i < leaves; ++i) heap.push({freq[symbols[i]], i});
    int next = leaves;
    while (heap.size() > 1) {
      const Node a = heap.top();
      heap.pop();
      const Node b = heap.top();
      heap.pop();
      parent[a.second] = parent[b.second] = next;
      heap.push({a.first + b.first, next++});
    }
    // A parent has a higher index than its children: depths from the root down.
    std::vector<int> depth(next, 0);
    for (int node = next - 2; node >= 0; --node) depth[node] = depth[parent[node]] + 1;
    if (*std::max_element(depth.begin(), depth.begin() + leaves) <= max_bits) {
      std::vector<uint8_t> lengths(freq.size(), 0);
      for (int i = 0; i < leaves; ++i) lengths[symbols[i]] = static_cast<uint8_t>(depth[i]);
      return lengths;
    }
    for (int s : symbols) freq[s] = (freq[s] + 1) / 2;
  }
}

// A canonical Huffman code (RFC 1951 3.2.2), each code bit-reversed: deflate packs bits from
// the least significant end but sends a code's most significant bit first.
struct HuffmanCode {
  std::vector<uint8_t> lengths;
  std::vector<uint16_t> codes;
};

HuffmanCode canonical_code(std::vector<uint8_t> lengths) {
  std::array<int, 16> count{};
  for (uint8_t l : lengths) ++count[l];
  count[0] = 0;
  std::array<int, 16> next{};
  for (int bits = 1, code = 0; bits < 16; ++bits) {
    code = (code + count[bits - 1]) << 1;
    next[bits] = code;
  }
  HuffmanCode h{std::move(lengths), {}};
  h.codes.assign(h.lengths.size(), 0);
  for (size_t s = 0; s < h.lengths.size(); ++s) {
    const int l = h.lengths[s];
    if (l == 0) continue;
    const int code = next[l]++;
    int reversed = 0;
    for (int b = 0; b < l; ++b) reversed |= ((code >> b) & 1) << (l - 1 - b);
    h.codes[s] = static_cast<uint16_t>(reversed);
  }
  return h;
}

// How many bytes from a equal the bytes from b (b before a, the ranges may overlap), at most
// limit, eight at a time.
size_t run_length(const uint8_t* a, const uint8_t* b, size_t limit) {
  size_t n = 0;
  while (n + 8 <= limit) {
    uint64_t x, y;
    std::memcpy(&x, a + n, 8);
    std::memcpy(&y, b + n, 8);
    if (x != y) return n + static_cast<size_t>(__builtin_ctzll(x ^ y)) / 8;
    n += 8;
  }
  while (n < limit && a[n] == b[n]) ++n;
  return n;
}

}  // namespace

RunDeflater::RunDeflater() {
  tokens_.reserve(kBlockTokens + kMaxMatch);
  out_ = "\x78\x01";  // zlib: deflate with a 32 KiB window, "fastest" level; a multiple of 31
}

void RunDeflater::add(const uint8_t* bytes, size_t size) {
  adler_ = static_cast<uint32_t>(adler32(adler_, bytes, static_cast<uInt>(size)));
  size_t i = 0;
  while (i < size) {
    const size_t limit = std::min<size_t>(kMaxMatch, size - i);
    const size_t byte_run = i >= 1 ? run_length(bytes + i, bytes + i - 1, limit) : 0;
    const size_t pixel_run = i >= 3 ? run_length(bytes + i, bytes + i - 3, limit) : 0;
    if (std::max(byte_run, pixel_run) >= kMinMatch) {
      const bool pixel = pixel_run > byte_run;
      const size_t length = pixel ? pixel_run : byte_run;
      tokens_.push_back(static_cast<uint32_t>(256 + length) | (pixel ? kPixelDistance : 0));
      i += length;
    } else {
      tokens_.push_back(bytes[i++]);
    }
    if (tokens_.size() >= kBlockTokens) flush_block(false);
  }
}

void RunDeflater::put_bits(uint64_t bits, int count) {
  bit_buffer_ |= bits << bit_count_;
  bit_count_ += count;
  if (bit_count_ >= 32) {
    for (int k = 0; k < 4; ++k) out_.push_back(static_cast<char>((bit_buffer_ >> (8 * k)) & 255));
    bit_buffer_ >>= 32;
    bit_count_ -= 32;
  }
}

// One block with a dynamic Huffman code (RFC 1951 3.2.7) for the tokens gathered.
void RunDeflater::flush_block(bool last) {
  const auto& lengths_table = length_codes();
  std::vector<uint32_t> literal_freq(kLiteralSymbols, 0), distance_freq(kDistanceSymbols, 0);
  for (uint32_t t : tokens_) {
    const uint32_t value = t & 0xffff;
    if (value < 256) {
      ++literal_freq[value];
    } else {
      ++literal_freq[lengths_table[value - 256].symbol];
      ++distance_freq[(t & kPixelDistance) ? 2 : 0];
    }
  }
  literal_freq[kEndOfBlock] = 1;
  // Two symbols at least in each alphabet, so that each code is a complete tree.
  literal_freq[0] = std::max<uint32_t>(literal_freq[0], 1);
  distance_freq[0] = std::max<uint32_t>(distance_freq[0], 1);
  distance_freq[2] = std::max<uint32_t>(distance_freq[2], 1);
  const HuffmanCode literal = canonical_code(huffman_lengths(literal_freq, 15));
  const HuffmanCode distance = canonical_code(huffman_lengths(distance_freq, 15));

  int literal_count = kLiteralSymbols;
  while (literal_count > 257 && literal.lengths[literal_count - 1] == 0) --literal_count;
  int distance_count = kDistanceSymbols;
  while (distance_count > 1 && distance.lengths[distance_count - 1] == 0) --distance_count;

  // Both code lengths sequences as one, in the code-length alphabet: 0-15 a length, 16 the
  // previous length 3-6 times, 17 and 18 a run of 3-10 and 11-138 zeros.
  std::vector<uint8_t> sequence(literal.lengths.begin(), literal.lengths.begin() + literal_count);
  sequence.insert(sequence.end(), distance.lengths.begin(),
                  distance.lengths.begin() + distance_count);
  std::vector<std::pair<uint8_t, uint8_t>> length_tokens;  // symbol, extra bits' value
  for (size_t i = 0; i < sequence.size();) {
    const uint8_t value = sequence[i];
    size_t run = 1;
    while (i + run < sequence.size() && sequence[i + run] == value) ++run;
    i += run;
    if (value == 0) {
      for (; run >= 11; run -= std::min<size_t>(run, 138))
        length_tokens.push_back({18, static_cast<uint8_t>(std::min<size_t>(run, 138) - 11)});
      if (run >= 3) length_tokens.push_back({17, static_cast<uint8_t>(run - 3)}), run = 0;
    } else {
      length_tokens.push_back({value, 0});
      --run;
      for (; run >= 3; run -= std::min<size_t>(run, 6))
        length_tokens.push_back({16, static_cast<uint8_t>(std::min<size_t>(run, 6) - 3)});
    }
    for (; run > 0; --run) length_tokens.push_back({value, 0});
  }
  std::vector<uint32_t> length_freq(kLengthSymbols, 0);
  for (const auto& [symbol, extra] : length_tokens) ++length_freq[symbol];
  if (std::count_if(length_freq.begin(), length_freq.end(), [](uint32_t f) { return f > 0; }) < 2)
    ++length_freq[length_freq[0] > 0 ? 1 : 0];
  const HuffmanCode lengths = canonical_code(huffman_lengths(length_freq, 7));
  constexpr std::array<int, kLengthSymbols> order = {16, 17, 18, 0, 8,  7, 9,  6, 10, 5,
                                                     11, 4,  12, 3, 13, 2, 14, 1, 15};
  int order_count = kLengthSymbols;
  while (order_count > 4 && lengths.lengths[order[order_count - 1]] == 0) --order_count;

  put_bits(last ? 1 : 0, 1);
  put_bits(2, 2);  // a dynamic Huffman block
  put_bits(literal_count - 257, 5);
  put_bits(distance_count - 1, 5);
  put_bits(order_count - 4, 4);
  for (int k = 0; k < order_count; ++k) put_bits(lengths.lengths[order[k]], 3);
  constexpr std::array<int, kLengthSymbols> extra_bits = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0,
                                                          0, 0, 0, 0, 0, 0, 2, 3, 7};
  for (const auto& [symbol, extra] : length_tokens) {
    put_bits(lengths.codes[symbol], lengths.lengths[symbol]);
    if (extra_bits[symbol] > 0) put_bits(extra, extra_bits[symbol]);
  }
  for (uint32_t t : tokens_) {
    const uint32_t value = t & 0xffff;
    if (value < 256) {
      put_bits(literal.codes[value], literal.lengths[value]);
      continue;
    }
    const LengthCode& code = lengths_table[value - 256];
    put_bits(literal.codes[code.symbol], literal.lengths[code.symbol]);
    if (code.extra_bits > 0) put_bits(code.extra, code.extra_bits);
    const int d = (t & kPixelDistance) ? 2 : 0;
    put_bits(distance.codes[d], distance.lengths[d]);
  }
  put_bits(literal.codes[kEndOfBlock], literal.lengths[kEndOfBlock]);
  tokens_.clear();
}

std::string RunDeflater::finish() {
  flush_block(true);
  while (bit_count_ > 0) {
    out_.push_back(static_cast<char>(bit_buffer_ & 255));
    bit_buffer_ >>= 8;
    bit_count_ = std::max(0, bit_count_ - 8);
  }
  for (int shift = 24; shift >= 0; shift -= 8)
    out_.push_back(static_cast<char>((adler_ >> shift) & 255));
  return std::move(out_);
}

}  // namespace unscene
