// The whole encoder for a closed input mesh: remesh (Guskov et al., "Normal
// Meshes", SIGGRAPH 2000) → code (Khodakovsky & Guskov, "Compression of
// Normal Meshes") → rate–distortion table → cut.
#include "nmc/remesh/encode_mesh.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>

#include "nmc/codec/decoder.h"
#include "nmc/format/container.h"

namespace nmc {

namespace {
double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

uint32_t centi_db(double psnr) {
  if (!(psnr > 0)) return 0;
  return static_cast<uint32_t>(std::lround(std::min(psnr, 400.0) * 100.0));
}

// What a decoder outputs after `planes` complete planes (its automatic level).
TriMesh decoder_view(const EncodedStream& stream, const Hierarchy& h, int planes) {
  std::vector<std::vector<Vec3>> details;
  reconstruct_quantized(stream.coefficients.params, stream.quantized, planes, details);
  // The decoder's automatic level: levels with data plus one (decoder.h).
  return reconstruct_at_planes(stream, h, planes, std::min(h.depth(), levels_with_data(details) + 1));
}
}  // namespace

MeshReference::MeshReference(TriMesh mesh, const MetroOptions& options)
    : mesh_(std::move(mesh)), options_(options), tree_(mesh_), samples_(sample_surface(mesh_, options_)),
      diagonal_(bounding_box(mesh_.points).diagonal()) {}

MetroResult MeshReference::measure(const TriMesh& other) const { return metro(mesh_, tree_, samples_, other, options_); }

MetroOptions rd_table_metro_options() {
  MetroOptions o;
  o.samples_per_face = 2;
  o.min_samples = 50000;
  return o;
}

double rd_window_score(const std::vector<std::pair<uint64_t, double>>& plane_psnr, uint64_t input_vertices,
                       double min_bpv, double max_bpv) {
  // The frontier in (log bpv, PSNR).
  std::vector<std::pair<double, double>> c;
  for (const auto& [bytes, psnr] : plane_psnr) {
    const double bpv = 8.0 * static_cast<double>(bytes) / static_cast<double>(std::max<uint64_t>(1, input_vertices));
    if (bpv > 0 && std::isfinite(psnr) && (c.empty() || psnr > c.back().second)) c.emplace_back(std::log(bpv), psnr);
  }
  if (c.empty() || !(max_bpv > min_bpv) || !(min_bpv > 0)) return 0;
  const double a = std::log(min_bpv), b = std::log(max_bpv);
  const int n = 256;  // midpoint rule; plane ends are far apart in log rate
  double sum = 0;
  size_t k = 0;
  for (int i = 0; i < n; ++i) {
    const double x = a + (b - a) * (i + 0.5) / n;
    if (x < c.front().first) continue;  // 0 dB
    while (k + 1 < c.size() && c[k + 1].first <= x) ++k;
    if (k + 1 == c.size()) { sum += c.back().second; continue; }
    const double f = (x - c[k].first) / (c[k + 1].first - c[k].first);
    sum += c[k].second + f * (c[k + 1].second - c[k].second);
  }
  return sum / n;
}

namespace {

// The level search stops here: 6 levels over a base of a few dozen vertices
// is already ~10^5 output vertices per 10^4 input ones.
constexpr int kMaxSearchLevels = 5;
// No finer-level try over fewer base vertices than this.
constexpr size_t kMinFinerBase = 12;

// One remesh (or recognised normal mesh) → coded stream → PSNR per plane.
struct Attempt {
  EncodeInput in;
  Hierarchy h;
  EncodedStream stream;
  std::vector<uint64_t> ends;                           // plane_end_offsets(stream)
  std::vector<std::pair<uint64_t, double>> plane_psnr;  // per plane when measured
  size_t non_normal_vertices = 0, flipped_faces = 0;
  std::vector<std::pair<std::string, double>> stage_seconds;
  double remesh_seconds = 0, code_seconds = 0, rd_seconds = 0;
};

// Measures the planes of `a` that have no PSNR yet, or with `upto_bytes` > 0
// only those a rate–distortion score up to that rate reads: every plane
// ending at or below it, the first one past it and the last one (the full
// stream's PSNR). The others stay NaN until a later call fills them. The
// decoded meshes of the late planes are the largest, so a base-search
// candidate that is not kept skips the costliest measurements.
void measure_planes(Attempt& a, const MeshReference& ref, uint64_t upto_bytes = 0) {
  const auto t0 = std::chrono::steady_clock::now();
  const size_t n = a.ends.size();
  if (a.plane_psnr.size() != n)
    for (size_t k = 0; k < n; ++k) a.plane_psnr.emplace_back(a.ends[k], std::nan(""));
  bool past = false;
  for (size_t k = 0; k < n; ++k) {
    const bool wanted = upto_bytes == 0 || !past || k + 1 == n;
    past |= upto_bytes > 0 && a.ends[k] > upto_bytes;
    if (wanted && std::isnan(a.plane_psnr[k].second))
      a.plane_psnr[k].second = ref.measure(decoder_view(a.stream, a.h, static_cast<int>(k + 1))).psnr;
  }
  a.rd_seconds += seconds_since(t0);
}

// The planes measured so far, in order.
std::vector<std::pair<uint64_t, double>> measured_planes(const Attempt& a) {
  std::vector<std::pair<uint64_t, double>> out;
  for (const auto& p : a.plane_psnr)
    if (!std::isnan(p.second)) out.push_back(p);
  return out;
}

// How a search try differs from the options: another area cap (< 0: the
// options' own) and base splits on.
struct TryVariant {
  double area_cap = -1;
  bool base_split = false;
};

// Base domains simplified ahead for the search's candidates, by request:
// build_base_domains gives them all from one simplification, each equal to
// what build_base_domain would make for its request.
struct PrebuiltDomains {
  std::map<size_t, BaseDomain> by_request;
  double seconds = 0;  // the shared simplification's, reported by each
};

StatusOr<Attempt> attempt_encode(const TriMesh& input, const EncodeMeshOptions& o, const EncodeInput& proto,
                                 size_t base_vertices, int levels, const MeshReference* ref,
                                 uint64_t measure_upto_bytes, const PrebuiltDomains* prebuilt = nullptr,
                                 const TryVariant& variant = TryVariant()) {
  const auto t0 = std::chrono::steady_clock::now();
  Attempt a;
  a.in = proto;
  EncodeInput& in = a.in;
  const PositionGrid grid = make_position_grid(in.input_box, in.position_bits);
  if (o.semi_regular) {
    int found_levels = o.levels;
    StatusOr<RemeshedInput> r = recognize_semi_regular(input, o.levels);
    if (!r.is_ok()) r = recognize_semi_regular_any(input, &found_levels);
    if (!r.is_ok()) return r.status();
    // Already a normal mesh: snap its base to the grid; finer levels stay.
    in.base = r->base;
    quantize_mesh_positions(in.base, grid);
    in.finest_points = r->finest_points;
    std::copy(in.base.points.begin(), in.base.points.end(), in.finest_points.begin());
    in.levels = found_levels;
  } else {
    BaseDomainOptions domain = o.domain;
    domain.base_vertices = base_vertices;
    if (variant.area_cap >= 0) domain.area_cap = variant.area_cap;  // else the options' own
    NormalRemeshOptions ro = o.remesh;
    if (variant.base_split) {
      ro.base_split.enabled = true;
      ro.base_split.measure = BaseSplitOptions::Measure::kChord;  // session 14: area came out worse
    }
    ro.levels = levels;
    ro.base_bits = in.position_bits;
    const auto it = prebuilt ? prebuilt->by_request.find(base_vertices) : std::map<size_t, BaseDomain>::const_iterator();
    NMC_ASSIGN_OR_RETURN(NormalRemeshResult r,
                         prebuilt && it != prebuilt->by_request.end()
                             ? remesh_over_base_domain(input, it->second, prebuilt->seconds, ro)
                             : remesh_to_normal_mesh(input, domain, ro));
    in.base = r.mesh.base;
    in.finest_points = std::move(r.finest_points);
    in.levels = levels;
    a.non_normal_vertices = r.non_normal_count;
    a.flipped_faces = r.flipped_faces;
    a.stage_seconds = r.stage_seconds;
  }
  // Base chunk method 2 codes the base in its own traversal order (spec/02 §7):
  // renumber now, before anything depends on the order.
  NMC_RETURN_IF_ERROR(reorder_base_for_coding(&in.base, &in.finest_points, in.levels));
  NMC_ASSIGN_OR_RETURN(a.h, build_hierarchy(in.base.faces, static_cast<uint32_t>(in.base.points.size()), in.levels));
  a.remesh_seconds = seconds_since(t0);

  const auto t1 = std::chrono::steady_clock::now();
  EncodeOptions eo;
  eo.coder = o.coder;
  NMC_ASSIGN_OR_RETURN(a.stream, encode_stream(in, eo));
  a.code_seconds = seconds_since(t1);
  a.ends = plane_end_offsets(a.stream);
  if (ref) measure_planes(a, *ref, measure_upto_bytes);
  return a;
}

// The best PSNR of the planes measured (with a partial measurement the last
// plane's stands for the planes it skipped: past the saturation they differ by
// hundredths of a dB).
double full_psnr(const Attempt& a) {
  double best = 0;
  for (const auto& p : a.plane_psnr)
    if (!std::isnan(p.second)) best = std::max(best, p.second);
  return best;
}

}  // namespace

StatusOr<EncodeMeshResult> encode_mesh(const TriMesh& input, const EncodeMeshOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  if (input.points.size() > o.max_input_vertices)
    return NMC_FAILURE(kLimitExceeded, "the input has %zu vertices, above the limit of %zu", input.points.size(),
                       o.max_input_vertices);
  EncodeMeshResult res;
  EncodeInput proto;
  proto.input_vertices = input.points.size();
  proto.input_faces = input.faces.size();
  proto.input_box = bounding_box(input.points);
  proto.position_bits = o.remesh.base_bits > 0 ? o.remesh.base_bits : 16;

  const BaseSearchOptions& bs = o.base_search;
  const bool search = !o.semi_regular && o.domain.base_vertices == 0 && bs.steps > 0 && bs.factor > 1;
  std::unique_ptr<MeshReference> ref;
  if (o.rd_table || o.target_psnr > 0 || o.trim_planes || search)
    ref = std::make_unique<MeshReference>(input, o.rd_metro);

  // A search scores candidates by their rate–distortion curve up to
  // score_max_bpv; only the kept one is measured past it (below).
  const uint64_t score_bytes =
      search && !bs.measure_all_planes ? static_cast<uint64_t>(std::ceil(bs.score_max_bpv * static_cast<double>(proto.input_vertices) / 8.0)) : 0;
  const uint64_t score_window_bytes =
      static_cast<uint64_t>(std::floor(bs.score_max_bpv * static_cast<double>(proto.input_vertices) / 8.0));
  const auto ta = std::chrono::steady_clock::now();
  NMC_ASSIGN_OR_RETURN(Attempt best,
                       attempt_encode(input, o, proto, o.domain.base_vertices, o.levels, ref.get(), score_bytes));
  if (search) {
    // Every larger base up to `steps`, the best score kept: the floor is not
    // monotone in the base size (homer, session 3: 57.1 dB at 40 base
    // vertices, 56.2 at 80, 69.1 at 160), so a lower score does not end the
    // search; a remesh that fails does.
    const double v = static_cast<double>(proto.input_vertices);
    auto score = [&](const Attempt& a) { return rd_window_score(a.plane_psnr, proto.input_vertices, bs.score_min_bpv, bs.score_max_bpv); };
    double best_score = score(best);
    size_t kept = 0;  // index in res.base_candidates of `best`
    size_t best_request = 0;  // BaseDomainOptions::base_vertices that made `best`
    // Remeshes and codes one candidate, records it, keeps it if it scores best.
    auto try_candidate = [&](size_t base_size, int levels, const PrebuiltDomains* prebuilt,
                             const TryVariant& variant = TryVariant()) {
      const auto tc = std::chrono::steady_clock::now();
      StatusOr<Attempt> next =
          attempt_encode(input, o, proto, base_size, levels, ref.get(), score_bytes, prebuilt, variant);
      BaseCandidate c{base_size, levels, next.is_ok() ? next->in.base.points.size() : 0,
                      variant.area_cap >= 0 ? variant.area_cap : o.domain.area_cap,
                      variant.base_split || o.remesh.base_split.enabled, next.is_ok(), 0, 0, 0, {}, false};
      if (next.is_ok()) c.full_psnr = full_psnr(*next), c.score = score(*next), c.plane_psnr = measured_planes(*next);
      c.seconds = seconds_since(tc);
      res.base_candidates.push_back(c);
      if (c.ok && c.score > best_score) {
        best_score = c.score;
        best = std::move(*next);
        kept = res.base_candidates.size() - 1;
        best_request = base_size;
      }
      return c.ok;
    };
    res.base_candidates.push_back({0, o.levels, best.in.base.points.size(), o.domain.area_cap, o.remesh.base_split.enabled, true,
                                   full_psnr(best), best_score,
                                   seconds_since(ta), measured_planes(best), false});
    const size_t first = best.in.base.points.size();
    const bool finer = bs.try_finer_level && o.levels < kMaxSearchLevels;
    auto finer_request = [](size_t best_size) { return best_size / 2; };
    // The requests the search can make: `steps` sizes growing from the
    // automatic base's, and half of each (or of the automatic one) for the
    // finer-level try. Bases larger than one that a simplification reached
    // are reached exactly, so the halves of the larger ones are their
    // requests' halves; a size not simplified here is built on its own.
    std::vector<size_t> sizes;
    for (size_t size = first; sizes.size() < static_cast<size_t>(bs.steps);) {
      size = static_cast<size_t>(std::lround(static_cast<double>(size) * bs.factor));
      if (static_cast<double>(size) > v / bs.min_input_per_base) break;
      sizes.push_back(size);
    }
    PrebuiltDomains prebuilt;
    if (bs.share_simplification && full_psnr(best) < bs.enough_psnr && (!sizes.empty() || finer)) {
      std::vector<size_t> requests = sizes;
      if (finer) {
        std::vector<size_t> best_sizes = sizes;  // the sizes the best base can have
        best_sizes.push_back(first);
        for (size_t b : best_sizes)
          if (finer_request(b) >= kMinFinerBase) requests.push_back(finer_request(b));
        if (bs.finer_at_best_base) requests.push_back(0);  // the automatic base's own request
      }
      std::sort(requests.begin(), requests.end());
      requests.erase(std::unique(requests.begin(), requests.end()), requests.end());
      const auto tp = std::chrono::steady_clock::now();
      StatusOr<std::vector<BaseDomain>> domains = build_base_domains(input, requests, o.domain);
      prebuilt.seconds = seconds_since(tp);
      if (domains.is_ok())  // else each candidate is built, and fails or not, on its own
        for (size_t k = 0; k < requests.size(); ++k) prebuilt.by_request.emplace(requests[k], std::move((*domains)[k]));
    }
    for (size_t size : sizes) {
      if (full_psnr(best) >= bs.enough_psnr) break;
      if (!try_candidate(size, o.levels, &prebuilt)) break;
    }
    // One level more, at half the best base and (finer_at_best_base) at the
    // best base itself, both when the best of `levels` stays below
    // enough_psnr. A half whose simplification stalls at the best base's size
    // is the same remesh, tried once.
    const size_t best_base = best.in.base.points.size(), level_best_request = best_request;
    const size_t half = finer_request(best_base);
    // One more level over the best base has V_L + E_L = V_L + 3/2·F_L vertices
    // (every vertex stays, every edge of the closed finest level gets one); a
    // base of another size in proportion.
    const double finer_at_best = static_cast<double>(best.in.finest_points.size()) +
                                 1.5 * static_cast<double>(best.h.finest().faces.size());
    auto within_cap = [&](size_t base_size) {
      return bs.max_finer_output_vertices == 0 ||
             finer_at_best * static_cast<double>(base_size) / static_cast<double>(best_base) <=
                 static_cast<double>(bs.max_finer_output_vertices);
    };
    if (finer && full_psnr(best) < bs.enough_psnr) {
      bool tried_best_base = false;
      if (half >= kMinFinerBase && within_cap(half)) {
        try_candidate(half, o.levels + 1, &prebuilt);
        tried_best_base = res.base_candidates.back().base_vertices == best_base;
      }
      if (bs.finer_at_best_base && !tried_best_base && within_cap(best_base))
        try_candidate(level_best_request, o.levels + 1, &prebuilt);
    }
    // The kept base and levels with the area cap (its domain is simplified on
    // its own: the cap depends on the request).
    auto reaches_enough_within_window = [&](const Attempt& a) {
      for (const auto& [bytes, psnr] : a.plane_psnr)
        if (!std::isnan(psnr) && psnr >= bs.enough_psnr && bytes <= score_window_bytes) return true;
      return false;
    };
    if (bs.retry_area_cap > 0 && o.domain.area_cap == 0 && !reaches_enough_within_window(best)) {
      const size_t request = res.base_candidates[kept].requested;  // copied: try_candidate appends
      const int levels = res.base_candidates[kept].levels;
      TryVariant capped;
      capped.area_cap = bs.retry_area_cap;
      try_candidate(request, levels, nullptr, capped);
    }
    // Then the kept base and levels (and cap) with base splits: they even out
    // a base the simplification crowded (femur's tunnels, BaseSplitOptions).
    // The kept request's domain is the prebuilt one unless the cap made it.
    if (bs.retry_base_split && !o.remesh.base_split.enabled && !reaches_enough_within_window(best)) {
      const BaseCandidate k = res.base_candidates[kept];  // copied: try_candidate appends
      TryVariant split;
      split.area_cap = k.area_cap;
      split.base_split = true;
      try_candidate(k.requested, k.levels, k.area_cap == o.domain.area_cap ? &prebuilt : nullptr, split);
    }
    measure_planes(best, *ref);
    res.base_candidates[kept].kept = true;
    res.base_candidates[kept].plane_psnr = best.plane_psnr;
  }

  EncodeInput& in = best.in;
  const Hierarchy& h = best.h;
  res.remeshed_input = o.semi_regular;
  res.non_normal_vertices = best.non_normal_vertices;
  res.flipped_faces = best.flipped_faces;
  res.stage_seconds = best.stage_seconds;
  res.normal_mesh = TriMesh{in.finest_points, h.finest().faces};
  res.levels = in.levels;
  res.base_vertices = in.base.points.size();
  res.base_faces = in.base.faces.size();
  res.output_vertices = in.finest_points.size();
  // Times of the kept attempt; a search's other attempts count in `seconds` only.
  res.remesh_seconds = best.remesh_seconds;
  res.code_seconds = best.code_seconds;
  res.rd_seconds = best.rd_seconds;
  res.stream = std::move(best.stream);
  EncodedStream& stream = res.stream;
  const std::vector<uint64_t>& ends = best.ends;

  if (ref) {
    const auto t2 = std::chrono::steady_clock::now();
    for (const auto& [bytes, psnr] : best.plane_psnr) {
      res.plane_psnr.emplace_back(bytes, psnr);
      // chunk_bytes must increase strictly: a plane of zero bytes adds nothing.
      if (o.rd_table && (stream.header.rd_table.empty() || stream.header.rd_table.back().chunk_bytes < bytes))
        stream.header.rd_table.push_back({bytes, centi_db(psnr)});
    }
    if (o.trim_planes && !res.plane_psnr.empty()) {
      double top = res.plane_psnr.front().second;
      for (const auto& p : res.plane_psnr) top = std::max(top, p.second);
      size_t keep = 0;
      while (res.plane_psnr[keep].second < top - o.trim_tolerance_db) ++keep;
      stream.coefficients.planes.resize(keep + 1);
      res.plane_psnr.resize(keep + 1);
      res.trimmed_planes = ends.size() - (keep + 1);
    }
    res.rd_seconds += seconds_since(t2);
  }

  NMC_ASSIGN_OR_RETURN(std::vector<uint8_t> full, write_stream(stream, 0));
  uint64_t budget = o.target_bytes;
  if (o.target_bpv > 0) budget = static_cast<uint64_t>(std::floor(o.target_bpv * in.input_vertices / 8.0));
  if (o.target_psnr > 0) {
    // The first plane that reaches the target, then bisection inside it.
    size_t k = 0;
    while (k < res.plane_psnr.size() && res.plane_psnr[k].second < o.target_psnr) ++k;
    if (k < res.plane_psnr.size()) {
      // Where plane k's chunk is in the file, from its own TOC (chunk 0 is
      // the base mesh; every chunk has its checksum in front of it).
      ParsedContainer pc;
      NMC_RETURN_IF_ERROR(parse_container(full.data(), full.size(), DecodeLimits(), &pc));
      if (pc.toc.size() < k + 2) return NMC_FAILURE(kInvalidArgument, "encoder: the file has no chunk for bit-plane %zu", k);
      const ChunkInfo &before = pc.toc[k], &plane = pc.toc[k + 1];
      uint64_t lo = before.offset + before.size, hi = plane.offset + plane.size + 16;
      for (int it = 0; it < 8 && hi - lo > 16; ++it) {
        const uint64_t mid = lo + (hi - lo) / 2;
        StatusOr<std::vector<uint8_t>> cut = write_stream(stream, mid);
        StatusOr<DecodeResult> d = cut.is_ok() ? decode_buffer(cut->data(), cut->size()) : StatusOr<DecodeResult>(cut.status());
        if (d.is_ok() && ref->measure(d->mesh).psnr >= o.target_psnr) hi = mid; else lo = mid;
      }
      budget = hi;
    }  // else: the whole stream stays below the target; it is all written
  }
  if (budget > 0 && budget < full.size()) {
    NMC_ASSIGN_OR_RETURN(res.file, write_stream(stream, budget));
  } else {
    res.file = std::move(full);
  }
  res.seconds = seconds_since(t0);
  return res;
}

}  // namespace nmc
