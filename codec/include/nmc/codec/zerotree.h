// nmc/codec/zerotree.h — quantization and the embedded coefficient coder:
// SPIHT-style zerotree bit-plane passes over the 4-ary edge hierarchy, every
// bit through a project-own adaptive binary range coder (spec/04-coefficient-coding.md).
//
// Based on: A. Said, W. A. Pearlman, "A New, Fast, and Efficient Image Codec Based on
// Set Partitioning in Hierarchical Trees", IEEE TCSVT 6(3), 1996; A. Khodakovsky,
// I. Guskov, "Compression of Normal Meshes", 2003.
//
// Coefficient layout (implicit, supplied by the caller): E0 base edges, L levels.
// Level j has E0·4^j coefficients; the children of (j, e) are (j+1, 4e+0..3).
// details[j][e] = Vec3(normal c, tangential t1, tangential t2).
//
// Decoder parts (params, dequantization, CoefficientDecoder) live in nmc_decoder;
// quantize_value / encode_* live in nmc_codec.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "nmc/codec/mesh.h"
#include "nmc/format/status.h"

namespace nmc {

// ---------------------------------------------------------------------------
// Stream parameters (stored in the container header, fixed size, little-endian)

constexpr size_t kCoderParamsSize = 14;
constexpr int kMaxTopPlane = 30;     // |q| < 2^31
constexpr int kMaxGammaEighths = 32; // γ ≤ 4
constexpr int kMaxTangentialEighths = 64;  // τ ≤ 8: tangential steps at most 2^8 times the normal one
constexpr uint8_t kCoderFlagTangential = 0x01;  // on-disk bit, never renumber

struct CoderParams {
  double step = 1.0;          // Δ: finite, > 0, normal
  uint8_t gamma_eighths = 8;  // γ·8; level-j step is s_j = Δ·2^{γ j}, i.e. weight w_j = 2^{−γ j}
  uint8_t top_plane = 0;      // n_max = ⌊log2 max|q|⌋ (0 when all q are 0)
  uint8_t plane_count = 0;    // chunks: planes n_max, n_max−1, …, n_max−plane_count+1 (0..n_max+1)
  uint8_t flags = 0;          // bit 0: tangential components coded; other bits reserved (0)
  // Tangential weight (format 0.4): t1, t2 of level j use s_j^t = s_j·2^{τ_0 + τ_1 j}, with
  // τ_0 = tangential_eighths/8 and τ_1 = tangential_slope_eighths/8 (both 0 when the
  // tangential flag is clear). A tangential error moves a vertex along the surface, which the
  // surface-to-surface distance barely sees, so those bits may arrive later.
  uint8_t tangential_eighths = 0;        // 8τ_0 (0..kMaxTangentialEighths)
  uint8_t tangential_slope_eighths = 0;  // 8τ_1 (0..kMaxGammaEighths)

  bool code_tangential() const { return (flags & kCoderFlagTangential) != 0; }
  int components() const { return code_tangential() ? 3 : 1; }
};

// Checks every field (ranges, reserved bits). kCorrupt on failure.
Status validate_coder_params(const CoderParams& params);
// Writes exactly kCoderParamsSize bytes:
//   f64 step | u8 gamma_eighths | u8 top_plane | u8 plane_count | u8 flags
//   | u8 tangential_eighths | u8 tangential_slope_eighths
void write_coder_params(const CoderParams& params, uint8_t out[kCoderParamsSize]);
// Reads and validates; size must be exactly kCoderParamsSize. Safe on untrusted input.
StatusOr<CoderParams> read_coder_params(const uint8_t* data, size_t size);

// s_j = Δ·2^{γ j}, computed exactly as ldexp(Δ·T[(8γ·j) mod 8], ⌊8γ·j / 8⌋) with the
// tabulated binary64 constants T[k] = 2^{k/8} (normative).
// This is the normal component's step.
double level_step(const CoderParams& params, int level);
// The step of component `comp` (0 normal, 1 t1, 2 t2) at `level`: s_j for the normal,
// s_j^t = Δ·2^{γ j + τ_0 + τ_1 j} for t1, t2, computed as level_step with the exponent
// (8γ + 8τ_1)·j + 8τ_0 in eighths (normative, spec/04 §2).
double component_step(const CoderParams& params, int level, int comp);

// Reconstruction of one quantized magnitude of component `comp` with bits ≥ `known_plane`
// known: significant → sign·(mag + (2^known_plane − 1)/2)·step; mag == 0 → 0. Full
// precision (known_plane 0) gives q·step exactly.
double dequantize_value(const CoderParams& params, int level, int comp, int32_t q, int known_plane);

// ---------------------------------------------------------------------------
// Encoder (nmc_codec)

struct ZerotreeOptions {
  double step = 0.0;           // Δ; ≤ 0: derived from the data as the power of two
                               // 2^{⌊log2 max|c·w_j|⌋ + 1 − planes}
  int planes = 16;             // with step ≤ 0: bit planes above Δ (1..31)
  int gamma_eighths = 4;       // γ·8 (0..32). γ = 1 is the synthesis-norm (L2) weight; γ = 1/2
                               // measured 0.2–0.7 dB better in vertex RMS at equal bytes (spec/04 §9);
                               // 3/8 took 1.5 % fewer bits on the dev set but broke issue 6's 0.05 dB
                               // prefix monotonicity at the automatic level (spec/04 §9)
  bool code_tangential = true; // false: t1, t2 are not coded and decode as 0
  int tangential_eighths = 0;        // 8τ_0 (0..64): t1, t2 of level j get the step s_j·2^{τ_0 + τ_1 j}
  int tangential_slope_eighths = 8;  // 8τ_1 (0..32). τ_1 = 1: 7 % fewer bits at equal PSNR than τ = 0
                                     // on four dev meshes; larger weights lose at high rates (spec/04 §9)
  int min_plane = 0;           // lowest plane coded; > 0 drops the finest planes
};

// q = round-half-away(v / step) with component_step(params, level, comp). Returns false
// (q untouched) if |v / step| + 0.5 ≥ 2^31 or v is not finite.
bool quantize_value(const CoderParams& params, int level, int comp, double value, int32_t& q);

// Quantized pyramid: q[j][e][comp], comp 0 normal, 1 t1, 2 t2.
using QuantizedPyramid = std::vector<std::vector<std::array<int32_t, 3>>>;

// Chooses Δ (unless options.step > 0), γ and flags from the data. top_plane and
// plane_count are filled in by encode_quantized. kInvalidArgument on bad sizes or options.
StatusOr<CoderParams> choose_coder_params(uint32_t base_edges, int levels,
                                          const std::vector<std::vector<Vec3>>& details,
                                          const ZerotreeOptions& options);
// Quantizes all details with `params` (kInvalidArgument if a value does not fit).
StatusOr<QuantizedPyramid> quantize_pyramid(const CoderParams& params,
                                            const std::vector<std::vector<Vec3>>& details);

struct EncodedCoefficients {
  CoderParams params;                       // with top_plane and plane_count set
  std::vector<std::vector<uint8_t>> planes; // one range-coded chunk per bit-plane, top first
};

// Codes an already quantized pyramid (closed-loop callers quantize level by level
// themselves). params.step/gamma/flags are used as given; top_plane is computed
// from max|q|; planes below options.min_plane are not coded. Tangential components
// are ignored (treated as 0) if !params.code_tangential(). Deterministic.
StatusOr<EncodedCoefficients> encode_quantized(uint32_t base_edges, int levels, const QuantizedPyramid& q,
                                               CoderParams params, int min_plane = 0);

// choose_coder_params + quantize_pyramid + encode_quantized.
StatusOr<EncodedCoefficients> encode_coefficients(uint32_t base_edges, int levels,
                                                  const std::vector<std::vector<Vec3>>& details,
                                                  const ZerotreeOptions& options);

// Worst-case size of one plane chunk (bytes): 5 symbols per coded coefficient, at most
// one byte each, plus 8. Holds for every plane of every input with these counts.
size_t encode_bound_per_plane(uint32_t base_edges, int levels, bool code_tangential);

// The encoder's reconstruction after the first `planes_done` complete planes, computed
// directly from q (not by decoding): equals CoefficientDecoder::reconstruct after
// feeding those planes. details is resized to the pyramid.
void reconstruct_quantized(const CoderParams& params, const QuantizedPyramid& q, int planes_done,
                           std::vector<std::vector<Vec3>>& details);

// ---------------------------------------------------------------------------
// Decoder (nmc_decoder)

struct CoefficientDecoderLimits {
  uint64_t max_coefficients = uint64_t(1) << 27;  // coded coefficients (all components)
  int max_levels = 12;
};

// Incremental SPIHT decoder. Context probabilities carry over from plane to plane;
// the range decoder restarts at every plane. Feed the bytes of the current plane in any piece sizes
// (down to one byte); it decodes every symbol whose value is determined by the bytes
// fed so far (spec/04 §6: the range decoder's 4-byte register must hold real bytes),
// then waits. end_plane() declares the plane complete (missing tail bytes read as 0)
// and moves to the next. reconstruct() may be called at any time; the result depends
// only on the bytes fed, never on how they were split. Safe on untrusted bytes:
// bounded memory (lists ≤ 3× the coefficient count) and bounded work per plane.
class CoefficientDecoder {
 public:
  // kLimitExceeded if the coefficient count exceeds the limits, kCorrupt if params
  // are invalid, kInvalidArgument on levels < 0.
  static StatusOr<CoefficientDecoder> create(uint32_t base_edges, int levels, const CoderParams& params,
                                             const CoefficientDecoderLimits& limits = {});
  CoefficientDecoder(CoefficientDecoder&&) noexcept;
  CoefficientDecoder& operator=(CoefficientDecoder&&) noexcept;
  ~CoefficientDecoder();

  // Appends bytes to the current plane and decodes as far as possible.
  // kInvalidArgument if all planes are already done.
  Status feed(const uint8_t* data, size_t size);
  // Finishes the current plane. kCorrupt if it holds bytes the decoder never reads
  // (trailing bytes); kInvalidArgument if all planes are already done.
  Status end_plane();

  int planes_done() const;          // complete planes
  int plane_count() const;          // params.plane_count
  bool done() const { return planes_done() == plane_count(); }
  uint64_t symbols_decoded() const; // total binary symbols decoded so far (changes = progress)
  // 1 + the highest level holding a significant coefficient (0 if none): the number of
  // levels that carry information at this prefix.
  int levels_with_data() const;

  // Current dequantized details (resized to the pyramid; insignificant → 0).
  void reconstruct(std::vector<std::vector<Vec3>>& details) const;
  // The same for levels < up_to_level written as synthesize_in_place expects:
  // detail (j, e) at points[v0 + E0·(4^j − 1)/3 + e]. Resizes points to that
  // level's vertex count and zeroes every entry from v0 on; points[0, v0) are
  // left for the caller's base points.
  void reconstruct_into_points(uint32_t v0, int up_to_level, std::vector<Vec3>& points) const;

  struct Impl;

 private:
  explicit CoefficientDecoder(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// Decodes `encoded` with a byte budget per plane: plane k gets
// min(budget[k], size) bytes (missing entries: 0 bytes); a plane fed completely is
// ended, the first one fed partially or not at all stops decoding. This is the
// reconstruction a decoder shows at that prefix. Errors as CoefficientDecoder.
StatusOr<std::vector<std::vector<Vec3>>> decode_coefficients_prefix(uint32_t base_edges, int levels,
                                                                    const EncodedCoefficients& encoded,
                                                                    const std::vector<size_t>& budget);

}  // namespace nmc
