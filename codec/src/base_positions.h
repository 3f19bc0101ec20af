// Base-mesh position residuals (internal; normative in spec/02-base-mesh.md §7.4):
// adaptive binary range coding (the coder of spec/04 §5, range_coder.h) of
// integer residuals q − prediction, binarized as bit length (a binary number
// with one adaptive context per tree node), sign and mantissa (Exp-Golomb
// style, Teuhola 1978). A tree of ⌈log2(B+1)⌉ decisions learns from the few
// hundred residuals of a base mesh faster than a unary code would.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "nmc/format/status.h"
#include "range_coder.h"

namespace nmc {
namespace base_coding {

// Residual context sets: after a parallelogram or a previous-vertex prediction.
enum ResidualKind { kParallelogram = 0, kDelta = 1 };

struct ResidualContexts {
  ResidualContexts();
  uint16_t sign[2], length[2][32], mantissa[2][32];  // length: by tree node 1..31
};

// Encoder side: the project's range coder plus helpers.
class Sink {
 public:
  void bit(uint16_t& p, int b) { rc_.encode(p, b); }
  // n bits of v, most significant first, each at probability 1/2 (not adapted).
  void raw(uint32_t v, int n);
  // v in [0, range): ceil(log2 range) raw bits.
  void uniform(uint32_t v, uint32_t range);
  void residual(ResidualContexts& c, int kind, int64_t r, int bits);
  std::vector<uint8_t> finish() { return rc_.finish(); }

 private:
  rc::RangeEncoder rc_;
};

// Decoder side over one complete body; bytes past its end read as 0.
class Source {
 public:
  Source(const uint8_t* data, size_t size) : data_(data), size_(size) { rc_.reset(); }
  Status bit(uint16_t& p, int* b);
  Status raw(int n, uint32_t* v);
  Status uniform(uint32_t range, uint32_t* v);  // kCorrupt if the value is ≥ range
  // Residual r with |r| < 2^bits.
  Status residual(ResidualContexts& c, int kind, int bits, int64_t* r);
  // After the last symbol: every byte of the body was needed (kCorrupt if not).
  Status finish();

 private:
  rc::RangeDecoder rc_;
  const uint8_t* data_;
  size_t size_;
};

// Bits of a uniform value in [0, range): smallest n with 2^n ≥ range.
int uniform_bits(uint32_t range);

}  // namespace base_coding
}  // namespace nmc
