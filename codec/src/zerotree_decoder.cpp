// Incremental embedded zerotree decoder: SPIHT passes (Said & Pearlman 1996) driven by
// the adaptive binary range decoder, resumable at every symbol
// (spec/04-coefficient-coding.md §3–§7).
#include <algorithm>

#include "nmc/codec/zerotree.h"
#include "range_coder.h"
#include "zerotree_encoder_internal.h"
#include "zerotree_scan.h"

namespace nmc {

struct CoefficientDecoder::Impl {
  CoderParams params;
  uint32_t base_edges = 0;
  int levels = 0;
  std::vector<double> steps;  // s_j, then s_j^t: steps[2·j + Cls] (spec/04 §2)
  zt::Scan scan;
  rc::RangeDecoder rd;
  std::vector<uint8_t> buf;  // unconsumed bytes of the current plane (and some consumed)
  uint64_t plane_bytes = 0;  // bytes fed into the current plane
  bool complete = false;     // current plane ended: missing bytes read as 0
  bool corrupt = false;
  bool plane_symbols_done = false;
  int planes_done = 0;
  uint64_t symbols = 0;

  bool code(zt::Kind, uint32_t, uint32_t prob, int prob_bits, int& bit) {
    if (!rd.ready(buf.data(), buf.size(), complete, &corrupt)) return false;
    bit = rd.decode_with(prob, prob_bits);
    ++symbols;
    return true;
  }

  Status run() {
    if (corrupt) return NMC_FAILURE(kCorrupt, "coefficient plane %d: range decoder out of sync", planes_done);
    if (!plane_symbols_done) plane_symbols_done = scan.run_plane(*this);
    if (corrupt) return NMC_FAILURE(kCorrupt, "coefficient plane %d: range decoder out of sync", planes_done);
    // Drop consumed bytes now and then, so a long plane fed in pieces does not keep
    // its whole history (the decoder never looks back).
    const size_t pos = rd.position();
    if (pos >= 4096 && pos * 2 >= buf.size()) {
      buf.erase(buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(pos));
      rd.rebase(pos);
    }
    if (plane_symbols_done && buf.size() > rd.position() + size_t(rd.owed()))
      return NMC_FAILURE(kCorrupt, "coefficient plane %d: trailing bytes after the last symbol", planes_done);
    return Status::ok();
  }
};

CoefficientDecoder::CoefficientDecoder(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
CoefficientDecoder::CoefficientDecoder(CoefficientDecoder&&) noexcept = default;
CoefficientDecoder& CoefficientDecoder::operator=(CoefficientDecoder&&) noexcept = default;
CoefficientDecoder::~CoefficientDecoder() = default;

StatusOr<CoefficientDecoder> CoefficientDecoder::create(uint32_t base_edges, int levels, const CoderParams& params,
                                                        const CoefficientDecoderLimits& limits) {
  NMC_RETURN_IF_ERROR(validate_coder_params(params));
  if (levels < 0) return NMC_FAILURE(kInvalidArgument, "coefficient decoder: levels %d < 0", levels);
  if (levels > limits.max_levels || levels > 15)
    return NMC_FAILURE(kLimitExceeded, "coefficient decoder: %d levels exceed the limit %d", levels, limits.max_levels);
  uint64_t per = 0;
  for (int j = 0; j < levels; ++j) per += uint64_t(base_edges) << (2 * j);
  const uint64_t total = per * uint64_t(params.components());
  if (total > limits.max_coefficients || total >= (uint64_t(1) << 32))
    return NMC_FAILURE(kLimitExceeded, "coefficient decoder: %llu coefficients exceed the limit %llu",
                       static_cast<unsigned long long>(total),
                       static_cast<unsigned long long>(limits.max_coefficients));
  auto impl = std::make_unique<Impl>();
  impl->params = params;
  impl->base_edges = base_edges;
  impl->levels = levels;
  for (int j = 0; j < levels; ++j)
    for (int cls = 0; cls < 2; ++cls) {
      const double s = component_step(params, j, cls);
      // The largest reconstruction is < 2^31·s_j (or s_j^t); it must stay finite.
      if (!std::isfinite(s * 2147483648.0))
        return NMC_FAILURE(kCorrupt, "coefficient decoder: level %d %s step overflows", j,
                           cls ? "tangential" : "normal");
      impl->steps.push_back(s);
    }
  impl->scan.init(base_edges, levels, params.components(), params.top_plane, zt::ContextConfig());
  impl->rd.reset();
  return CoefficientDecoder(std::move(impl));
}

Status CoefficientDecoder::feed(const uint8_t* data, size_t size) {
  Impl& im = *impl_;
  if (im.planes_done >= im.params.plane_count)
    return NMC_FAILURE(kInvalidArgument, "coefficient decoder: all %d planes are done", im.params.plane_count);
  if (size > 0) im.buf.insert(im.buf.end(), data, data + size);
  im.plane_bytes += size;
  return im.run();
}

Status CoefficientDecoder::end_plane() {
  Impl& im = *impl_;
  if (im.planes_done >= im.params.plane_count)
    return NMC_FAILURE(kInvalidArgument, "coefficient decoder: all %d planes are done", im.params.plane_count);
  im.complete = true;
  NMC_RETURN_IF_ERROR(im.run());
  // Load the bytes owed after the last symbol: every real byte must have been read.
  if (!im.rd.ready(im.buf.data(), im.buf.size(), true, &im.corrupt) && im.corrupt)
    return NMC_FAILURE(kCorrupt, "coefficient plane %d: range decoder out of sync", im.planes_done);
  if (im.rd.position() != im.buf.size())
    return NMC_FAILURE(kCorrupt, "coefficient plane %d: trailing bytes after the last symbol", im.planes_done);
  ++im.planes_done;
  im.buf.clear();
  im.plane_bytes = 0;
  im.complete = false;
  im.plane_symbols_done = false;
  im.rd.reset();
  if (im.planes_done < im.params.plane_count) im.scan.next_plane();
  return Status::ok();
}

int CoefficientDecoder::planes_done() const { return impl_->planes_done; }
int CoefficientDecoder::plane_count() const { return impl_->params.plane_count; }
uint64_t CoefficientDecoder::symbols_decoded() const { return impl_->symbols; }
int CoefficientDecoder::levels_with_data() const { return impl_->scan.max_level(); }

namespace {

// Calls put(level, id, comp, value) for every significant coefficient below
// `up_to_level`, id = level offset + e.
template <class Put>
void for_each_significant(const CoefficientDecoder::Impl& im, int up_to_level, Put&& put) {
  const auto& lsp = im.scan.lsp();
  const uint64_t per = im.scan.per_comp();
  for (size_t i = 0; i < lsp.size(); ++i) {
    const zt::SigEntry& s = lsp[i];
    if (s.level >= up_to_level) continue;
    const uint64_t id = s.gid - uint64_t(s.comp) * per;
    // Only the bits ≥ p count (a refinement bit decoded in a pass not yet
    // complete is held back). Same expression as dequantize_value, with the
    // step precomputed.
    const int p = im.scan.known_plane(i);
    const int32_t m = static_cast<int32_t>(s.mag & ~((uint32_t(1) << p) - 1));
    const double r = double(m) + 0.5 * double((int64_t(1) << p) - 1);
    const double v = r * im.steps[2 * size_t(s.level) + (s.comp != 0)];
    const bool neg = (im.scan.flag(s.gid) & zt::kFlagNeg) != 0;
    put(s.level, id, s.comp, neg ? -v : v);
  }
}

}  // namespace

void CoefficientDecoder::reconstruct(std::vector<std::vector<Vec3>>& details) const {
  const Impl& im = *impl_;
  details.resize(im.levels);
  for (int j = 0; j < im.levels; ++j) details[j].assign(size_t(im.base_edges) << (2 * j), Vec3());
  const auto& off = im.scan.level_offset();
  for_each_significant(im, im.levels, [&](int level, uint64_t id, int comp, double v) {
    details[level][id - off[level]][comp] = v;
  });
}

void CoefficientDecoder::reconstruct_into_points(uint32_t v0, int up_to_level, std::vector<Vec3>& points) const {
  const Impl& im = *impl_;
  up_to_level = std::max(0, std::min(up_to_level, im.levels));
  const uint64_t n = v0 + im.scan.level_offset()[up_to_level];
  points.resize(n);
  std::fill(points.begin() + v0, points.end(), Vec3());
  Vec3* out = points.data() + v0;
  for_each_significant(im, up_to_level, [&](int, uint64_t id, int comp, double v) { out[id][comp] = v; });
}

StatusOr<std::vector<std::vector<Vec3>>> decode_coefficients_prefix(uint32_t base_edges, int levels,
                                                                    const EncodedCoefficients& encoded,
                                                                    const std::vector<size_t>& budget) {
  NMC_ASSIGN_OR_RETURN(CoefficientDecoder dec, CoefficientDecoder::create(base_edges, levels, encoded.params));
  if (encoded.planes.size() != encoded.params.plane_count)
    return NMC_FAILURE(kInvalidArgument, "coefficient decoder: %zu planes for plane_count %d", encoded.planes.size(),
                       encoded.params.plane_count);
  for (size_t k = 0; k < encoded.planes.size(); ++k) {
    const std::vector<uint8_t>& plane = encoded.planes[k];
    const size_t b = std::min(k < budget.size() ? budget[k] : size_t(0), plane.size());
    NMC_RETURN_IF_ERROR(dec.feed(plane.data(), b));
    if (b < plane.size()) break;
    NMC_RETURN_IF_ERROR(dec.end_plane());
  }
  std::vector<std::vector<Vec3>> details;
  dec.reconstruct(details);
  return details;
}

namespace zt {

namespace {
struct PlaneCoder {
  const std::vector<uint8_t>* plane = nullptr;
  rc::RangeDecoder rd;
  bool corrupt = false;
  bool code(Kind, uint32_t, uint32_t prob, int prob_bits, int& bit) {
    if (!rd.ready(plane->data(), plane->size(), true, &corrupt)) return false;
    bit = rd.decode_with(prob, prob_bits);
    return true;
  }
};
}  // namespace

StatusOr<QuantizedPyramid> decode_planes_with(uint32_t base_edges, int levels, const CoderParams& params,
                                              const std::vector<std::vector<uint8_t>>& planes,
                                              const ContextConfig& cfg) {
  NMC_RETURN_IF_ERROR(validate_coder_params(params));
  if (levels < 0 || levels > 12 || planes.size() != params.plane_count)
    return NMC_FAILURE(kInvalidArgument, "decode_planes_with: bad levels or plane count");
  uint64_t per = 0;
  for (int j = 0; j < levels; ++j) per += uint64_t(base_edges) << (2 * j);
  if (per * uint64_t(params.components()) > CoefficientDecoderLimits().max_coefficients)
    return NMC_FAILURE(kLimitExceeded, "decode_planes_with: too many coefficients");
  Scan scan;
  scan.init(base_edges, levels, params.components(), params.top_plane, cfg);
  PlaneCoder pc;
  for (size_t k = 0; k < planes.size(); ++k) {
    pc.plane = &planes[k];
    pc.rd.reset();
    if (!scan.run_plane(pc) || pc.corrupt) return NMC_FAILURE(kCorrupt, "decode_planes_with: plane %zu", k);
    if (k + 1 < planes.size()) scan.next_plane();
  }
  QuantizedPyramid q(levels);
  for (int j = 0; j < levels; ++j) q[j].assign(size_t(base_edges) << (2 * j), {0, 0, 0});
  for (const SigEntry& s : scan.lsp()) {
    const uint64_t id = s.gid - uint64_t(s.comp) * scan.per_comp();
    const int32_t m = static_cast<int32_t>(s.mag);
    q[s.level][id - scan.level_offset()[s.level]][s.comp] = (scan.flag(s.gid) & kFlagNeg) ? -m : m;
  }
  return q;
}

}  // namespace zt
}  // namespace nmc
