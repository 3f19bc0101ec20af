// Adaptive binary range coder (internal), normative in spec/04-coefficient-coding.md §5.
// A 32-bit range coder with carry propagation in the style of LZMA's rc (Igor Pavlov,
// public domain). encode/decode: 12-bit probabilities with shift-5 adaptation (the
// simple contexts of the base mesh coder, spec/02); encode_with/decode_with: a
// probability of up to 16 bits that the caller adapts (the coefficient contexts,
// spec/04 §5.1, adapted in zerotree_scan.h). Differences from
// LZMA, all normative: the always-zero first byte is not stored; the flush writes the
// value with the most trailing zero bits in the final interval and trailing zero bytes
// are dropped (the decoder reads bytes past the end of a complete chunk as 0); a
// decoder symbol is decoded only once its 4-byte register holds real bytes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace nmc {
namespace rc {

constexpr int kProbBits = 12;
constexpr uint32_t kProbOne = 1u << kProbBits;  // 4096
constexpr uint16_t kProbInit = kProbOne / 2;    // P(bit = 0) = 1/2
constexpr int kAdaptShift = 5;
constexpr uint32_t kTop = 1u << 24;

// p is the probability of a 0 bit in units of 1/4096; it stays within [31, 4065].
inline void adapt(uint16_t& p, int bit) {
  if (bit) p = static_cast<uint16_t>(p - (p >> kAdaptShift));
  else p = static_cast<uint16_t>(p + ((kProbOne - p) >> kAdaptShift));
}

class RangeEncoder {
 public:
  void encode(uint16_t& p, int bit) {
    encode_with(p, kProbBits, bit);
    adapt(p, bit);
  }
  // Codes `bit` with P(0) = p0 / 2^prob_bits (1 ≤ p0 < 2^prob_bits, prob_bits ≤ 16);
  // the caller adapts its own probability state.
  void encode_with(uint32_t p0, int prob_bits, int bit) {
    const uint32_t bound = (range_ >> prob_bits) * p0;
    if (bit) {
      low_ += bound;
      range_ -= bound;
    } else {
      range_ = bound;
    }
    while (range_ < kTop) {
      range_ <<= 8;
      shift_low();
    }
  }
  // Flushes and returns the chunk; the encoder is reset for the next chunk.
  std::vector<uint8_t> finish();

 private:
  void shift_low();
  uint64_t low_ = 0;
  uint32_t range_ = 0xFFFFFFFFu;
  uint8_t cache_ = 0;
  uint64_t cache_size_ = 1;
  std::vector<uint8_t> out_;
};

// Decoder over a caller-owned, growing byte buffer of one chunk.
class RangeDecoder {
 public:
  void reset() {
    range_ = 0xFFFFFFFFu;
    code_ = 0;
    need_ = 4;
    pos_ = 0;
  }
  // Loads the bytes the register is owed from buf[pos, size); when `complete`, bytes
  // past the end read as 0. Returns false if a byte is missing (need more input) or
  // if the register is inconsistent (code ≥ range: never for a valid stream; sets
  // *corrupt).
  bool ready(const uint8_t* buf, size_t size, bool complete, bool* corrupt) {
    while (need_ > 0) {
      if (pos_ < size) {
        code_ = (code_ << 8) | buf[pos_++];
      } else if (complete) {
        code_ <<= 8;
      } else {
        return false;
      }
      --need_;
    }
    if (code_ >= range_) {
      *corrupt = true;
      return false;
    }
    return true;
  }
  // Precondition: ready() returned true.
  int decode(uint16_t& p) {
    const int bit = decode_with(p, kProbBits);
    adapt(p, bit);
    return bit;
  }
  // Precondition: ready() returned true. P(0) = p0 / 2^prob_bits, no adaptation.
  // Branch-free: sign and refinement bits are close to random, so a branch on the
  // decision would mispredict about half the time.
  int decode_with(uint32_t p0, int prob_bits) {
    const uint32_t bound = (range_ >> prob_bits) * p0;
    const int bit = code_ >= bound ? 1 : 0;
    const uint32_t mask = 0u - static_cast<uint32_t>(bit);
    code_ -= bound & mask;
    range_ = (bound & ~mask) | ((range_ - bound) & mask);
    while (range_ < kTop) {
      range_ <<= 8;
      ++need_;
    }
    return bit;
  }
  size_t position() const { return pos_; }  // real bytes loaded so far
  int owed() const { return need_; }
  void rebase(size_t dropped) { pos_ -= dropped; }

 private:
  uint32_t range_ = 0xFFFFFFFFu;
  uint32_t code_ = 0;
  int need_ = 4;
  size_t pos_ = 0;
};

}  // namespace rc
}  // namespace nmc
