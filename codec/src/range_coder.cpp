// Adaptive binary range coder: encoder side (spec/04-coefficient-coding.md §5).
#include "range_coder.h"

namespace nmc {
namespace rc {

// LZMA's ShiftLow: bytes are delayed in (cache_, cache_size_) until a carry out of
// bit 32 of low_ can no longer change them.
void RangeEncoder::shift_low() {
  if (static_cast<uint32_t>(low_) < 0xFF000000u || (low_ >> 32) != 0) {
    const uint8_t carry = static_cast<uint8_t>(low_ >> 32);
    uint8_t temp = cache_;
    do {
      out_.push_back(static_cast<uint8_t>(temp + carry));
      temp = 0xFF;
    } while (--cache_size_ != 0);
    cache_ = static_cast<uint8_t>(static_cast<uint32_t>(low_) >> 24);
  }
  ++cache_size_;
  low_ = static_cast<uint32_t>(low_) << 8;
}

std::vector<uint8_t> RangeEncoder::finish() {
  // Any value in [low, low + range) decodes the same symbols. Take the one with the
  // most trailing zero bits, so that dropping trailing zero bytes saves the most.
  for (int k = 32; k >= 0; --k) {
    const uint64_t mask = (uint64_t(1) << k) - 1;
    const uint64_t v = (low_ + mask) & ~mask;
    if (v - low_ < range_) {
      low_ = v;
      break;
    }
  }
  for (int i = 0; i < 5; ++i) shift_low();
  std::vector<uint8_t> out;
  // out_[0] is always 0 (the coded value is < 2^32 at the scale of the first byte).
  if (out_.size() > 1) out.assign(out_.begin() + 1, out_.end());
  while (!out.empty() && out.back() == 0) out.pop_back();
  low_ = 0;
  range_ = 0xFFFFFFFFu;
  cache_ = 0;
  cache_size_ = 1;
  out_.clear();
  return out;
}

}  // namespace rc
}  // namespace nmc
