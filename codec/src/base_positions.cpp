// Base-mesh residual binarization over the adaptive binary range coder
// (spec/02-base-mesh.md §7.4; coder: spec/04 §5).
#include "base_positions.h"

#include <algorithm>

namespace nmc {
namespace base_coding {

ResidualContexts::ResidualContexts() {
  std::fill(&sign[0], &sign[0] + 2, rc::kProbInit);
  std::fill(&length[0][0], &length[0][0] + 64, rc::kProbInit);
  std::fill(&mantissa[0][0], &mantissa[0][0] + 64, rc::kProbInit);
}

int uniform_bits(uint32_t range) {
  int n = 0;
  while (n < 32 && (uint64_t(1) << n) < range) ++n;
  return n;
}

void Sink::raw(uint32_t v, int n) {
  for (int i = n - 1; i >= 0; --i) {
    uint16_t half = rc::kProbInit;  // a fresh probability: never adapts
    rc_.encode(half, int((v >> i) & 1u));
  }
}

void Sink::uniform(uint32_t v, uint32_t range) { raw(v, uniform_bits(range)); }

// Bit length of m ≥ 1.
static int bit_length(uint64_t m) {
  int n = 0;
  while (m >> n) ++n;
  return n;
}

void Sink::residual(ResidualContexts& c, int kind, int64_t r, int bits) {
  const uint64_t m = uint64_t(r < 0 ? -r : r);
  const int len = bit_length(m);  // 0..bits; 0 iff r = 0
  // len in uniform_bits(bits + 1) bits, most significant first, each with the
  // context of its node in the binary tree of prefixes.
  uint32_t node = 1;
  for (int i = uniform_bits(uint32_t(bits) + 1) - 1; i >= 0; --i) {
    const int b = (len >> i) & 1;
    bit(c.length[kind][node], b);
    node = 2 * node + uint32_t(b);
  }
  if (len == 0) return;
  bit(c.sign[kind], r < 0);
  if (len >= 2) {
    bit(c.mantissa[kind][len], int((m >> (len - 2)) & 1u));
    raw(uint32_t(m & ((uint64_t(1) << (len - 2)) - 1)), len - 2);
  }
}

Status Source::bit(uint16_t& p, int* b) {
  bool corrupt = false;
  if (!rc_.ready(data_, size_, true, &corrupt))
    return NMC_FAILURE(kCorrupt, "base mesh: the range-coded body is inconsistent");
  *b = rc_.decode(p);
  return Status::ok();
}

Status Source::raw(int n, uint32_t* v) {
  uint32_t out = 0;
  for (int i = 0; i < n; ++i) {
    uint16_t half = rc::kProbInit;
    int b = 0;
    NMC_RETURN_IF_ERROR(bit(half, &b));
    out = (out << 1) | uint32_t(b);
  }
  *v = out;
  return Status::ok();
}

Status Source::uniform(uint32_t range, uint32_t* v) {
  NMC_RETURN_IF_ERROR(raw(uniform_bits(range), v));
  if (*v >= range) return NMC_FAILURE(kCorrupt, "base mesh: operand %u out of range %u", *v, range);
  return Status::ok();
}

Status Source::residual(ResidualContexts& c, int kind, int bits, int64_t* r) {
  const int levels = uniform_bits(uint32_t(bits) + 1);
  uint32_t node = 1;
  for (int i = levels - 1; i >= 0; --i) {
    int b = 0;
    NMC_RETURN_IF_ERROR(bit(c.length[kind][node], &b));
    node = 2 * node + uint32_t(b);
  }
  const int len = int(node - (1u << levels));
  if (len > bits) return NMC_FAILURE(kCorrupt, "base mesh: residual of %d bits on a %d-bit grid", len, bits);
  if (len == 0) {
    *r = 0;
    return Status::ok();
  }
  int negative = 0;
  NMC_RETURN_IF_ERROR(bit(c.sign[kind], &negative));
  uint64_t m = 1;
  if (len >= 2) {
    int top = 0;
    uint32_t low = 0;
    NMC_RETURN_IF_ERROR(bit(c.mantissa[kind][len], &top));
    NMC_RETURN_IF_ERROR(raw(len - 2, &low));
    m = ((uint64_t(2 + top)) << (len - 2)) | low;
  }
  *r = negative ? -int64_t(m) : int64_t(m);
  return Status::ok();
}

Status Source::finish() {
  bool corrupt = false;
  // Load the bytes the register is still owed: a valid body ends exactly there.
  if (!rc_.ready(data_, size_, true, &corrupt))
    return NMC_FAILURE(kCorrupt, "base mesh: the range-coded body is inconsistent at its end");
  if (rc_.position() != size_)
    return NMC_FAILURE(kCorrupt, "base mesh: %zu bytes after the range-coded body", size_ - rc_.position());
  return Status::ok();
}

}  // namespace base_coding
}  // namespace nmc
