// Base-vertex relocation after stages 1–2 of Guskov et al., "Normal Meshes"
// (SIGGRAPH 2000, §3), after the base edge flips and before the net is
// smoothed (stage 3); see nmc/remesh/base_relocate.h. Base vertex v with ring
// w_0 … w_{K-1} and fan faces f_k = (v, w_k, w_{k+1}) is flattened with the
// MAPS z^a map (v at the origin, w_k at z_k). Moving v to the input vertex u
// at chart point c keeps every face's corners; each input point of the fan
// keeps its chart point and is written in barycentrics of the triangle
// (c, z_k, z_{k+1}) holding it, so Π stays a bijection onto the base
// (piecewise affine between the old and the new fan) when those triangles
// are positively oriented. The global check then decides, as for the flips.
#include "nmc/remesh/base_relocate.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <unordered_map>
#include <utility>

#include "base_edit.h"
#include "maps_geometry.h"

namespace nmc {
namespace {

using base_edit::barycentric;
using maps::P2;
using Objective = BaseRelocateOptions::Objective;

struct Move {
  uint32_t v = 0, old_input = 0, new_input = 0;
  Vec3 old_pos, new_pos;
  std::vector<std::pair<uint32_t, BaryPoint>> old_params, new_params;
};

// The fan of a base vertex, flattened.
struct Fan {
  uint32_t v = 0;
  std::vector<uint32_t> ring, faces;  // w_k, f_k = (v, w_k, w_{k+1})
  std::vector<int> cv, cw0, cw1;      // corners of v, w_k, w_{k+1} in f_k
  std::vector<P2> z;                  // chart images of w_k
  double polygon = 0;                 // twice the ring polygon's chart area
  std::vector<uint32_t> points;       // input vertices carried by the fan faces
  std::vector<uint32_t> slot;         // fan face index k of each point's face
  std::vector<P2> at;                 // their chart points
};

class Relocator {
 public:
  Relocator(const TriMesh& input, BaseDomain& d, const BaseRelocateOptions& o)
      : in_(input), d_(d), o_(o), incidence_(input), vertex_area_(input.points.size(), 0.0) {
    for (const Face& F : input.faces) {
      const double a = norm(cross(input.points[F[1]] - input.points[F[0]], input.points[F[2]] - input.points[F[0]])) / 6;
      for (uint32_t v : F) vertex_area_[v] += a;
    }
  }

  std::vector<Move> candidates(const std::set<std::pair<uint32_t, uint32_t>>& refused) {
    const TriMesh& B = d_.base;
    by_face_.assign(B.faces.size(), {});
    for (uint32_t v = 0; v < d_.input_param.size(); ++v) by_face_[d_.input_param[v].face].push_back(v);
    face_measure_.assign(B.faces.size(), 0.0);
    for (uint32_t f = 0; f < B.faces.size(); ++f) face_measure_[f] = measure_of_face(f);
    maps::HalfEdges he(B);
    // Worst fans first.
    std::vector<std::pair<double, uint32_t>> order;
    std::vector<Fan> fans(B.points.size());
    for (uint32_t v = 0; v < B.points.size(); ++v) {
      if (!build_fan(he, v, fans[v])) continue;
      order.push_back({badness(fan_value(fans[v])), v});
    }
    std::sort(order.begin(), order.end(), [](const auto& x, const auto& y) {
      return x.first != y.first ? x.first > y.first : x.second < y.second;
    });
    std::vector<char> blocked(B.points.size(), 0);
    std::vector<Move> out;
    for (const auto& [bad, v] : order) {
      if (blocked[v]) continue;
      Move m;
      if (!plan(fans[v], refused, m)) continue;
      blocked[v] = 1;
      for (uint32_t w : fans[v].ring) blocked[w] = 1;
      out.push_back(std::move(m));
    }
    return out;
  }

  void apply(const Move& m, bool forward) {
    d_.base.points[m.v] = forward ? m.new_pos : m.old_pos;
    d_.base_to_input[m.v] = forward ? m.new_input : m.old_input;
    d_.input_to_base[m.new_input] = forward ? m.v : BaseDomain::kNotBase;
    d_.input_to_base[m.old_input] = forward ? BaseDomain::kNotBase : m.v;
    for (const auto& [u, p] : forward ? m.new_params : m.old_params) d_.input_param[u] = p;
  }

 private:
  // The objective per fan face (quality, carried area or plane error) and how
  // a fan combines them: the smallest quality, the largest area, the summed
  // plane error.
  double measure_of_face(uint32_t f) const {
    const TriMesh& B = d_.base;
    const Face& F = B.faces[f];
    if (o_.objective == Objective::kQuality)
      return maps::triangle_quality(B.points[F[0]], B.points[F[1]], B.points[F[2]]);
    const Vec3 n = maps::unit_normal(B.points[F[0]], B.points[F[1]], B.points[F[2]]);
    double s = 0;
    for (uint32_t u : by_face_[f]) {
      if (o_.objective == Objective::kArea) {
        s += vertex_area_[u];
      } else {
        const double h = dot(in_.points[u] - B.points[F[0]], n);
        s += h * h;
      }
    }
    return s;
  }
  double combine(double acc, double x) const {
    if (o_.objective == Objective::kQuality) return std::min(acc, x);
    if (o_.objective == Objective::kArea) return std::max(acc, x);
    return acc + x;
  }
  double start() const { return o_.objective == Objective::kQuality ? 1.0 : 0.0; }
  double fan_value(const Fan& fan) const {
    double s = start();
    for (uint32_t f : fan.faces) s = combine(s, face_measure_[f]);
    return s;
  }
  // Larger is worse.
  double badness(double value) const { return o_.objective == Objective::kQuality ? -value : value; }
  bool better(double now, double before) const {
    return o_.objective == Objective::kQuality ? now > o_.min_gain * before : now * o_.min_gain < before;
  }

  bool build_fan(const maps::HalfEdges& he, uint32_t v, Fan& fan) const {
    const TriMesh& B = d_.base;
    fan.v = v;
    const uint32_t start_h = he.out[v];
    if (start_h == maps::HalfEdges::kNone) return false;
    uint32_t h = start_h;
    std::vector<Vec3> pos;
    do {
      const uint32_t f = maps::HalfEdges::face(h);
      fan.ring.push_back(he.to(h));
      fan.faces.push_back(f);
      fan.cv.push_back(int(h % 3));
      fan.cw0.push_back(int((h % 3 + 1) % 3));
      fan.cw1.push_back(int((h % 3 + 2) % 3));
      pos.push_back(B.points[he.to(h)]);
      h = he.ccw(h);
    } while (h != maps::HalfEdges::kNone && h != start_h && fan.ring.size() <= B.faces.size());
    if (h != start_h) return false;
    const size_t K = fan.ring.size();
    if (K < 3) return false;
    std::vector<uint32_t> sorted = fan.ring;
    std::sort(sorted.begin(), sorted.end());
    if (std::unique(sorted.begin(), sorted.end()) != sorted.end() || std::binary_search(sorted.begin(), sorted.end(), v))
      return false;
    if (!maps::flatten_ring(B.points[v], pos, fan.z)) return false;
    for (size_t k = 0; k < K; ++k) {
      const double a = maps::orient2(P2{0, 0}, fan.z[k], fan.z[(k + 1) % K]);
      if (!(a > 0)) return false;
      fan.polygon += a;
    }
    for (size_t k = 0; k < K; ++k)
      for (uint32_t u : by_face_[fan.faces[k]]) {
        const BaryPoint& p = d_.input_param[u];
        fan.points.push_back(u);
        fan.slot.push_back(uint32_t(k));
        fan.at.push_back(p.b[fan.cw0[k]] * fan.z[k] + p.b[fan.cw1[k]] * fan.z[(k + 1) % K]);
      }
    return true;
  }

  // The fan with v at chart point c (input vertex u): new parameters of its
  // points, and whether every new face keeps an interior point.
  bool reexpress(const Fan& fan, P2 c, uint32_t u, std::vector<std::pair<uint32_t, BaryPoint>>& out) const {
    const size_t K = fan.ring.size();
    out.clear();
    std::vector<char> inside(K, 0);
    for (size_t i = 0; i < fan.points.size(); ++i) {
      size_t best_k = 0;
      double best_min = -INFINITY, best_w[3] = {1, 0, 0};
      for (size_t k = 0; k < K; ++k) {
        double w[3];
        if (!barycentric(fan.at[i], c, fan.z[k], fan.z[(k + 1) % K], w)) return false;
        const double m = std::min({w[0], w[1], w[2]});
        if (m > best_min) best_min = m, best_k = k, std::copy(w, w + 3, best_w);
      }
      BaryPoint p;
      p.face = fan.faces[best_k];
      double sum = 0;
      for (int j = 0; j < 3; ++j) sum += (best_w[j] = std::clamp(best_w[j], 0.0, 1.0));
      p.b[fan.cv[best_k]] = best_w[0] / sum;
      p.b[fan.cw0[best_k]] = best_w[1] / sum;
      p.b[fan.cw1[best_k]] = best_w[2] / sum;
      if (fan.points[i] == u) {  // exactly at the moved corner
        p.face = fan.faces[0];
        p.b[0] = p.b[1] = p.b[2] = 0;
        p.b[fan.cv[0]] = 1;
      } else if (std::min({p.b[0], p.b[1], p.b[2]}) > 1e-9) {
        inside[best_k] = 1;
      }
      out.push_back({fan.points[i], p});
    }
    return std::all_of(inside.begin(), inside.end(), [](char x) { return x != 0; });
  }

  // The objective of the fan with v at P and the given parameters.
  double value_with(const Fan& fan, const Vec3& P, const std::vector<std::pair<uint32_t, BaryPoint>>& params) const {
    const TriMesh& B = d_.base;
    const size_t K = fan.ring.size();
    std::vector<double> per(K, 0.0);
    std::unordered_map<uint32_t, size_t> slot;
    for (size_t k = 0; k < K; ++k) slot[fan.faces[k]] = k;
    std::vector<Vec3> n(K);
    for (size_t k = 0; k < K; ++k) {
      n[k] = maps::unit_normal(P, B.points[fan.ring[k]], B.points[fan.ring[(k + 1) % K]]);
      if (o_.objective == Objective::kQuality)
        per[k] = maps::triangle_quality(P, B.points[fan.ring[k]], B.points[fan.ring[(k + 1) % K]]);
    }
    if (o_.objective != Objective::kQuality)
      for (const auto& [u, p] : params) {
        const size_t k = slot[p.face];
        if (o_.objective == Objective::kArea) {
          per[k] += vertex_area_[u];
        } else {
          const double h = dot(in_.points[u] - P, n[k]);
          per[k] += h * h;
        }
      }
    double s = start();
    for (double x : per) s = combine(s, x);
    return s;
  }

  // Σ squared distance from the fan's input vertices to the base point their
  // parameter names, v taken at P (stage 3's fit measure).
  double fit(const Fan& fan, const Vec3& P, const std::vector<std::pair<uint32_t, BaryPoint>>& params) const {
    const TriMesh& B = d_.base;
    double s = 0;
    for (const auto& [u, p] : params) {
      const Face& F = B.faces[p.face];
      Vec3 x;
      for (int j = 0; j < 3; ++j) x = x + (F[j] == fan.v ? P : B.points[F[j]]) * p.b[j];
      s += squared_norm(in_.points[u] - x);
    }
    return s;
  }

  // Chart point of a parameter in the fan with v at c.
  static P2 chart(const Fan& fan, const std::unordered_map<uint32_t, size_t>& slot, P2 c, const BaryPoint& p) {
    const size_t k = slot.at(p.face), K = fan.ring.size();
    return p.b[fan.cv[k]] * c + p.b[fan.cw0[k]] * fan.z[k] + p.b[fan.cw1[k]] * fan.z[(k + 1) % K];
  }

  bool plan(const Fan& fan, const std::set<std::pair<uint32_t, uint32_t>>& refused, Move& m) const {
    const TriMesh& B = d_.base;
    const size_t K = fan.ring.size();
    const uint32_t v = fan.v;
    const uint32_t u0 = d_.base_to_input[v];
    std::vector<Vec3> old_n(K);
    double old_dot = 1;
    for (size_t k = 0; k < K; ++k)
      old_n[k] = maps::unit_normal(B.points[v], B.points[fan.ring[k]], B.points[fan.ring[(k + 1) % K]]);
    for (size_t k = 0; k < K; ++k) old_dot = std::min(old_dot, dot(old_n[k], old_n[(k + 1) % K]));
    const double need_dot = std::min(o_.min_normal_dot, old_dot);
    const double before = fan_value(fan);

    // Candidate points: input vertices of the fan (not base vertices) in the
    // ring polygon's kernel, with a margin, whose fan does not fold in 3D.
    std::vector<size_t> cand;
    for (size_t i = 0; i < fan.points.size(); ++i) {
      const uint32_t u = fan.points[i];
      if (u == u0 || d_.input_to_base[u] != BaseDomain::kNotBase || refused.count({v, u})) continue;
      bool ok = true;
      for (size_t k = 0; k < K && ok; ++k)
        ok = maps::orient2(fan.at[i], fan.z[k], fan.z[(k + 1) % K]) >= o_.min_area_share * fan.polygon;
      if (!ok) continue;
      const Vec3& P = in_.points[u];
      std::vector<Vec3> n(K);
      for (size_t k = 0; k < K; ++k) n[k] = maps::unit_normal(P, B.points[fan.ring[k]], B.points[fan.ring[(k + 1) % K]]);
      for (size_t k = 0; k < K && ok; ++k) ok = dot(n[k], old_n[k]) > 0 && dot(n[k], n[(k + 1) % K]) >= need_dot;
      if (ok) cand.push_back(i);
    }
    if (cand.empty()) return false;
    if (o_.objective != Objective::kQuality && cand.size() > o_.max_candidates) {
      std::vector<size_t> thin;
      for (size_t j = 0; j < o_.max_candidates; ++j) thin.push_back(cand[j * cand.size() / o_.max_candidates]);
      cand.swap(thin);
    }
    // Rank by the objective (area, plane: through the re-expressed fan).
    std::vector<std::pair<double, size_t>> ranked;
    std::vector<std::pair<uint32_t, BaryPoint>> params;
    for (size_t i : cand) {
      const uint32_t u = fan.points[i];
      double val;
      if (o_.objective == Objective::kQuality) {
        val = value_with(fan, in_.points[u], params);
      } else {
        if (!reexpress(fan, fan.at[i], u, params)) continue;
        val = value_with(fan, in_.points[u], params);
      }
      if (better(val, before)) ranked.push_back({badness(val), i});
    }
    std::sort(ranked.begin(), ranked.end());

    std::unordered_map<uint32_t, size_t> slot;
    for (size_t k = 0; k < K; ++k) slot[fan.faces[k]] = k;
    std::vector<std::pair<uint32_t, BaryPoint>> old;
    for (uint32_t u : fan.points) old.push_back({u, d_.input_param[u]});
    const double old_fit = o_.max_fit_growth > 0 ? fit(fan, B.points[v], old) : 0;
    std::unordered_map<uint32_t, size_t> index;
    for (size_t i = 0; i < fan.points.size(); ++i) index[fan.points[i]] = i;
    constexpr size_t kTries = 8;
    for (size_t t = 0; t < ranked.size() && t < kTries; ++t) {
      const size_t i = ranked[t].second;
      const uint32_t u = fan.points[i];
      const P2 c = fan.at[i];
      if (!reexpress(fan, c, u, params)) continue;
      if (o_.max_fit_growth > 0 && fit(fan, in_.points[u], params) > o_.max_fit_growth * old_fit) continue;
      // Input triangles wholly in the fan keep their orientation in its chart
      // (only clamping moves a point there).
      const bool ok = base_edit::keeps_orientation(
          in_, incidence_, fan.points,
          [&](uint32_t x, P2* old_at, P2* new_at) {
            const auto it = index.find(x);
            if (it == index.end()) return false;
            *old_at = fan.at[it->second];
            *new_at = chart(fan, slot, c, params[it->second].second);
            return true;
          },
          1e-14 * fan.polygon);
      if (!ok) continue;
      m.v = v;
      m.old_input = u0;
      m.new_input = u;
      m.old_pos = B.points[v];
      m.new_pos = in_.points[u];
      m.old_params = old;
      m.new_params = params;
      return true;
    }
    return false;
  }

  const TriMesh& in_;
  BaseDomain& d_;
  const BaseRelocateOptions& o_;
  const base_edit::VertexFaces incidence_;
  std::vector<double> vertex_area_;
  std::vector<std::vector<uint32_t>> by_face_;
  std::vector<double> face_measure_;
};

}  // namespace

Status relocate_base_vertices(const TriMesh& input, BaseDomain& d, const BaseRelocateOptions& o,
                              BaseRelocateStats* stats) {
  BaseRelocateStats st;
  if (d.input_param.size() != input.points.size())
    return NMC_FAILURE(kInvalidArgument, "base relocation: %zu parameters for %zu input vertices",
                       d.input_param.size(), input.points.size());
  if (d.base_to_input.size() != d.base.points.size() || d.input_to_base.size() != input.points.size())
    return NMC_FAILURE(kInvalidArgument, "base relocation: base/input vertex maps do not match the meshes");
  if (!o.enabled) {
    if (stats) *stats = st;
    return Status::ok();
  }
  Relocator relocator(input, d, o);
  std::set<std::pair<uint32_t, uint32_t>> refused;  // (base vertex, input vertex)
  base_edit::Score best = base_edit::score(input, d);
  for (int round = 0; round < o.max_rounds; ++round) {
    std::vector<Move> moves = relocator.candidates(refused);
    if (moves.empty()) break;
    ++st.rounds;
    st.candidates += moves.size();
    const size_t kept = base_edit::keep_checked(
        input, d, moves.size(), [&](size_t i, bool forward) { relocator.apply(moves[i], forward); },
        [&](size_t i) {
          refused.insert({moves[i].v, moves[i].new_input});
          ++st.refused_by_check;
        },
        best);
    st.moves += kept;
    if (!kept) break;
  }
  base_edit::finish(input, d);
  if (stats) *stats = st;
  return Status::ok();
}

}  // namespace nmc
