// Progressive quality at plane ends, whatever the mesh (spec/04 §7, §9).
//
// A bit-plane's refinement pass counts as a whole when its chunk ends
// (spec/04 §7): every value significant before the plane moves from the
// midpoint of its interval to the midpoint of a half. On average that lowers
// the error, but a value that lay near the old midpoint moves a quarter
// interval away from it, and the Butterfly synthesis functions overlap, so a
// few coarse values can outweigh the rest: on one remesh of the bumpy sphere
// (tests/test_progressive_quality.cpp) the end of the third plane lost
// 0.14-0.19 dB, 0.12 dB of it from one level-0 normal coefficient 2 % of an
// interval below its refinement boundary.
//
// The encoder knows every value, so it checks each plane end against the end
// of the plane's sorting pass and, where the plane end is worse, moves such
// near-boundary values across their boundary: a move of at most 1/8 of the
// refinement interval (a few finest quanta at the coarse levels where it
// matters) that keeps every higher bit, so earlier prefixes are unchanged. The
// closed loop (encoder.cpp) then re-quantizes the finer levels around the
// moved vertex, so the full stream still lands every vertex as before except
// the moved ones. The bit stream format is unchanged.
#include "prefix_nudge.h"

#include <algorithm>
#include <cmath>

namespace nmc {

namespace {

uint32_t magnitude(int32_t q) { return q < 0 ? uint32_t(-int64_t(q)) : uint32_t(q); }

// Quanta a value of magnitude a must move to flip its bit n (bits above kept),
// and the new magnitude.
uint32_t flip_target(uint32_t a, int n) {
  const uint32_t high = (a >> (n + 1)) << (n + 1);
  return (a >> n) & 1u ? high | ((1u << n) - 1) : high | (1u << n);
}

// The details a decoder reconstructs at the end of plane n's sorting pass
// (refined = false) or at the end of the plane (refined = true), spec/04 §7.
void prefix_details(const CoderParams& p, const QuantizedPyramid& q, int n, bool refined,
                    std::vector<std::vector<Vec3>>& details, int* levels_with_data) {
  details.resize(q.size());
  *levels_with_data = 0;
  const int comps = p.components();
  for (size_t j = 0; j < q.size(); ++j) {
    details[j].assign(q[j].size(), Vec3());
    for (size_t e = 0; e < q[j].size(); ++e)
      for (int c = 0; c < comps; ++c) {
        const int32_t v = q[j][e][c];
        const uint32_t a = magnitude(v);
        if ((a >> n) == 0) continue;
        const int known = (a >> (n + 1)) != 0 && !refined ? n + 1 : n;
        const int32_t m = static_cast<int32_t>((a >> known) << known);
        details[j][e][c] = dequantize_value(p, int(j), c, v < 0 ? -m : m, known);
        *levels_with_data = int(j) + 1;
      }
  }
}

// Unit vertex normals of the input's finest level (sums of face normals, which
// weight by area).
std::vector<Vec3> vertex_normals(const EncodeInput& in, const Hierarchy& h) {
  std::vector<Vec3> nrm(in.finest_points.size());
  for (const Face& f : h.finest().faces) {
    const Vec3& a = in.finest_points[f[0]];
    const Vec3 n = cross(in.finest_points[f[1]] - a, in.finest_points[f[2]] - a);
    for (uint32_t v : f) nrm[v] = nrm[v] + n;
  }
  for (Vec3& n : nrm) {
    const double l = norm(n);
    if (l > 0) n = n / l;
  }
  return nrm;
}

// Squared distances of the synthesized vertices to the input's tangent planes
// at the same vertices: what a surface-to-surface distance (PSNR against the
// input) sees; sliding along the surface (tangential error) does not count.
double surface_error(const EncodeInput& in, const std::vector<Vec3>& normals, const Hierarchy& h,
                     const std::vector<std::vector<Vec3>>& details, int level) {
  const std::vector<Vec3> pts = synthesize(in.base.points, details, h, level);
  double s = 0;
  for (size_t v = in.base.points.size(); v < pts.size(); ++v) {
    const double d = dot(pts[v] - in.finest_points[v], normals[v]);
    s += d * d;
  }
  return s;
}

}  // namespace

bool apply_prefix_nudge(const PrefixNudge& nd, double max_move, int32_t& q) {
  const int n = nd.plane;
  const uint32_t a = magnitude(q);
  if (n >= 31 || (a >> (n + 1)) == 0 || (((a >> n) & 1u) != 0) == nd.up) return false;
  const uint32_t t = flip_target(a, n);
  const double cost = t > a ? double(t - a) : double(a - t);
  if (cost > max_move * std::ldexp(1.0, n)) return false;
  q = q < 0 ? -static_cast<int32_t>(t) : static_cast<int32_t>(t);
  return true;
}

int find_prefix_nudges(const EncodeInput& in, const Hierarchy& h, const CoderParams& params, int min_plane,
                       const QuantizedPyramid& q, int first_plane, const PrefixNudgeOptions& o,
                       std::vector<PrefixNudge>& nudges) {
  uint32_t top_mag = 0;
  for (const auto& level : q)
    for (const auto& v : level)
      for (int c = 0; c < 3; ++c) top_mag = std::max(top_mag, magnitude(v[c]));
  if (top_mag == 0) return -1;
  int top = 0;
  while ((top_mag >> (top + 1)) != 0) ++top;
  const int L = static_cast<int>(q.size());
  const double allowed = std::pow(10.0, o.tolerance_db / 10.0);
  std::vector<std::vector<Vec3>> details;
  const std::vector<Vec3> normals = vertex_normals(in, h);
  for (int k = std::max(first_plane, 1); top - k >= min_plane; ++k) {
    const int n = top - k;
    int with_data = 0;
    prefix_details(params, q, n, false, details, &with_data);
    // The decoder's automatic level (stream_decoder.cpp) and the full level.
    std::vector<int> levels{L};
    if (std::min(L, with_data + 1) < L) levels.insert(levels.begin(), with_data + 1);
    std::vector<double> before;
    for (int l : levels) before.push_back(surface_error(in, normals, h, details, l));
    prefix_details(params, q, n, true, details, &with_data);
    // Sum over levels of error / error at the end of the sorting pass.
    auto score = [&](bool* within) {
      double s = 0;
      *within = true;
      for (size_t i = 0; i < levels.size(); ++i) {
        const double e = surface_error(in, normals, h, details, levels[i]);
        if (before[i] > 0) s += e / before[i];
        if (e > before[i] * allowed) *within = false;
      }
      return s;
    };
    bool within = true;
    double current = score(&within);
    if (within) continue;
    // Candidates: values refined in this plane, by the cost of flipping bit n.
    struct Candidate {
      double cost;
      PrefixNudge nudge;
    };
    std::vector<Candidate> cands;
    const double max_cost = o.max_move * std::ldexp(1.0, n);
    for (int j = 0; j < L; ++j)
      for (size_t e = 0; e < q[j].size(); ++e)
        for (int c = 0; c < params.components(); ++c) {
          const uint32_t a = magnitude(q[j][e][c]);
          if ((a >> (n + 1)) == 0) continue;
          const uint32_t t = flip_target(a, n);
          const double cost = t > a ? double(t - a) : double(a - t);
          if (cost > max_cost) continue;
          cands.push_back({cost, PrefixNudge{uint32_t(j), uint32_t(e), uint8_t(c), uint8_t(n), t > a}});
        }
    std::sort(cands.begin(), cands.end(), [](const Candidate& x, const Candidate& y) { return x.cost < y.cost; });
    if (cands.size() > size_t(o.max_trials_per_plane)) cands.resize(o.max_trials_per_plane);
    QuantizedPyramid trial = q;
    bool accepted = false;
    for (const Candidate& cd : cands) {
      int32_t& v = trial[cd.nudge.level][cd.nudge.edge][cd.nudge.comp];
      const int32_t old = v;
      if (!apply_prefix_nudge(cd.nudge, o.max_move, v)) continue;
      prefix_details(params, trial, n, true, details, &with_data);
      bool w = false;
      const double s = score(&w);
      if (s < current) {
        current = s;
        nudges.push_back(cd.nudge);
        accepted = true;
        if (w) break;
      } else {
        v = old;
      }
    }
    if (accepted) return k;
  }
  return -1;
}

}  // namespace nmc
