// Base edge splits after stages 1–2 of Guskov et al., "Normal Meshes"
// (SIGGRAPH 2000, §3), before the net is smoothed (stage 3); see
// nmc/remesh/base_split.h. The two faces F1 = (a,c,b), F2 = (c,a,d) beside
// base edge (a, c) unfolded isometrically into one plane form a quad (as for
// the flips, base_flips.cpp); the input vertex u of the two patches nearest
// the chart midpoint of a–c becomes base vertex m, and the quad is cut into
// (a,m,b), (m,c,b), (c,m,d), (m,a,d). When those four are positively
// oriented in the chart, every input point of the two patches keeps its chart
// point and is written in barycentrics of the new face holding it, so Π stays
// a bijection onto the base (piecewise affine between the old pair and the
// new four). The global check then decides, as for the flips.
#include "nmc/remesh/base_split.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <set>
#include <unordered_map>
#include <utility>

#include "base_edit.h"
#include "maps_geometry.h"

namespace nmc {
namespace {

using base_edit::barycentric;
using base_edit::place;
using maps::P2;

using base_edit::EdgeKey;
using base_edit::edge_key;

// A planned split. The new faces are named by slot: 0 = (a,m,b) (replaces
// f1), 1 = (m,c,b), 2 = (c,m,d) (appended), 3 = (m,a,d) (replaces f2); m and
// the appended faces get their indices when the split is applied, so splits
// stack (keep_checked applies a batch in order and undoes it in reverse).
struct Split {
  uint32_t a = 0, b = 0, c = 0, d = 0, u = 0, f1 = 0, f2 = 0;
  Face old1{}, old2{};
  std::vector<std::pair<uint32_t, BaryPoint>> old_params;
  std::vector<std::pair<uint32_t, BaryPoint>> new_params;  // BaryPoint::face = slot
  uint32_t m = 0, f3 = 0;  // set by apply
};

double median(std::vector<double> w) {
  if (w.empty()) return 0;
  std::nth_element(w.begin(), w.begin() + w.size() / 2, w.end());
  return w[w.size() / 2];
}

class Splitter {
 public:
  Splitter(const TriMesh& input, BaseDomain& d, const BaseSplitOptions& o) : in_(input), d_(d), o_(o), incidence_(input) {}

  // One round: on disjoint face pairs, heaviest face first, each its longest
  // (curve length) splittable edge. `budget` caps the splits.
  std::vector<Split> candidates(const std::set<EdgeKey>& refused, size_t budget) {
    const TriMesh& B = d_.base;
    by_face_.assign(B.faces.size(), {});
    for (uint32_t v = 0; v < d_.input_param.size(); ++v) by_face_[d_.input_param[v].face].push_back(v);
    const std::vector<double> w = base_split_measure(in_, d_, o_.measure);
    const double reference =
        o_.relative_to_mean ? std::accumulate(w.begin(), w.end(), 0.0) / double(std::max<size_t>(1, w.size())) : median(w);
    const double threshold = o_.max_ratio * reference;
    const std::map<EdgeKey, std::vector<uint32_t>> edge_faces = base_edit::faces_by_edge(B);
    std::map<EdgeKey, double> length;
    for (const BaseDomain::Curve& cv : d_.curves) {
      double l = 0;
      for (size_t i = 0; i + 1 < cv.points.size(); ++i) l += norm(cv.points[i + 1] - cv.points[i]);
      length[edge_key(cv.a, cv.c)] = l;
    }
    std::vector<std::pair<double, uint32_t>> order;
    for (uint32_t f = 0; f < B.faces.size(); ++f)
      if (w[f] > threshold) order.push_back({w[f], f});
    std::sort(order.begin(), order.end(), [](const auto& x, const auto& y) {
      return x.first != y.first ? x.first > y.first : x.second < y.second;
    });
    std::vector<char> used(B.faces.size(), 0);
    std::vector<Split> out;
    for (const auto& [weight, f] : order) {
      if (out.size() >= budget) break;
      if (used[f]) continue;
      std::vector<std::pair<double, EdgeKey>> edges;
      for (int k = 0; k < 3; ++k) {
        const EdgeKey e = edge_key(B.faces[f][k], B.faces[f][(k + 1) % 3]);
        const auto it = length.find(e);
        const double l = it != length.end() ? it->second : norm(B.points[e.first] - B.points[e.second]);
        edges.push_back({l, e});
      }
      std::sort(edges.begin(), edges.end(), [](const auto& x, const auto& y) {
        return x.first != y.first ? x.first > y.first : x.second < y.second;
      });
      for (const auto& [l, e] : edges) {
        const std::vector<uint32_t>& fs = edge_faces.at(e);
        if (fs.size() != 2 || used[fs[0]] || used[fs[1]] || refused.count(e)) continue;
        Split s;
        if (!plan(e, fs[0], fs[1], s)) continue;
        used[fs[0]] = used[fs[1]] = 1;
        out.push_back(std::move(s));
        break;
      }
    }
    return out;
  }

  void apply(Split& s, bool forward) {
    TriMesh& B = d_.base;
    if (forward) {
      s.m = uint32_t(B.points.size());
      s.f3 = uint32_t(B.faces.size());
      B.points.push_back(in_.points[s.u]);
      d_.base_to_input.push_back(s.u);
      d_.input_to_base[s.u] = s.m;
      B.faces[s.f1] = {s.a, s.m, s.b};
      B.faces[s.f2] = {s.m, s.a, s.d};
      B.faces.push_back({s.m, s.c, s.b});
      B.faces.push_back({s.c, s.m, s.d});
      if (d_.base_face_component.size() == B.faces.size() - 2) {
        d_.base_face_component.push_back(d_.base_face_component[s.f1]);
        d_.base_face_component.push_back(d_.base_face_component[s.f2]);
      }
      const uint32_t face_of_slot[4] = {s.f1, s.f3, s.f3 + 1, s.f2};
      for (auto [v, p] : s.new_params) {
        p.face = face_of_slot[p.face];
        d_.input_param[v] = p;
      }
      return;
    }
    // Undo: the last split applied is on top.
    B.points.pop_back();
    d_.base_to_input.pop_back();
    d_.input_to_base[s.u] = BaseDomain::kNotBase;
    B.faces.resize(s.f3);
    if (d_.base_face_component.size() == size_t(s.f3) + 2) d_.base_face_component.resize(s.f3);
    B.faces[s.f1] = s.old1;
    B.faces[s.f2] = s.old2;
    for (const auto& [v, p] : s.old_params) d_.input_param[v] = p;
  }

 private:
  bool plan(EdgeKey e, uint32_t fa, uint32_t fb, Split& s) const {
    const TriMesh& B = d_.base;
    uint32_t a = e.first, c = e.second;
    auto corner = [&](const Face& F, uint32_t v) { return int(std::find(F.begin(), F.end(), v) - F.begin()); };
    if (B.faces[fa][(corner(B.faces[fa], a) + 1) % 3] != c) std::swap(a, c);  // F1 holds a→c
    const Face F1 = B.faces[fa], F2 = B.faces[fb];
    const uint32_t b = F1[(corner(F1, c) + 1) % 3];
    const uint32_t dd = F2[(corner(F2, a) + 1) % 3];
    if (F2[(corner(F2, c) + 1) % 3] != a || b == dd) return false;
    const Vec3 &Pa = B.points[a], &Pb = B.points[b], &Pc = B.points[c], &Pd = B.points[dd];

    // The quad chart: a = (0,0), c = (|ac|, 0), b above, d below.
    std::unordered_map<uint32_t, P2> q;
    const double len = norm(Pc - Pa);
    q[a] = {0, 0};
    q[c] = {len, 0};
    q[b] = place(Pa, Pc, Pb, true);
    q[dd] = place(Pa, Pc, Pd, false);
    const double quad = maps::orient2(q[a], q[c], q[b]) + maps::orient2(q[c], q[a], q[dd]);
    if (!(quad > 0)) return false;
    const P2 mid{len / 2, 0};
    constexpr uint32_t kM = BaseDomain::kNotBase - 1;  // m's id while planning

    struct At {
      uint32_t v;
      P2 z;
    };
    std::vector<At> points;
    for (uint32_t fo : {fa, fb}) {
      const Face& F = B.faces[fo];
      for (uint32_t v : by_face_[fo]) {
        const BaryPoint& p = d_.input_param[v];
        P2 z{0, 0};
        for (int k = 0; k < 3; ++k) z = z + p.b[k] * q[F[k]];
        points.push_back({v, z});
      }
    }
    // Candidate m: ordinary input vertices near the midpoint, nearest first.
    std::vector<std::pair<double, size_t>> cand;
    for (size_t i = 0; i < points.size(); ++i) {
      if (d_.input_to_base[points[i].v] != BaseDomain::kNotBase) continue;
      const P2 dz = points[i].z - mid;
      const double dist = std::sqrt(dz.x * dz.x + dz.y * dz.y);
      if (dist <= o_.max_offset * len) cand.push_back({dist, i});
    }
    std::sort(cand.begin(), cand.end());
    const Vec3 n1 = maps::unit_normal(Pa, Pc, Pb), n2 = maps::unit_normal(Pc, Pa, Pd);
    constexpr size_t kTries = 8;
    for (size_t t = 0; t < cand.size() && t < kTries; ++t) {
      const At& mu = points[cand[t].second];
      const P2 zm = mu.z;
      // The four new faces in the chart (corners as in the slots' faces).
      const P2 T[4][3] = {{q[a], zm, q[b]}, {zm, q[c], q[b]}, {q[c], zm, q[dd]}, {zm, q[a], q[dd]}};
      bool ok = true;
      for (int k = 0; k < 4 && ok; ++k) ok = maps::orient2(T[k][0], T[k][1], T[k][2]) >= o_.min_area_share * quad;
      if (!ok) continue;
      const Vec3& Pm = in_.points[mu.v];
      const Vec3 nn[4] = {maps::unit_normal(Pa, Pm, Pb), maps::unit_normal(Pm, Pc, Pb), maps::unit_normal(Pc, Pm, Pd),
                          maps::unit_normal(Pm, Pa, Pd)};
      ok = dot(nn[0], n1) > 0 && dot(nn[1], n1) > 0 && dot(nn[2], n2) > 0 && dot(nn[3], n2) > 0;
      // Adjacent new faces: across m–b, m–c, m–d, m–a.
      for (int k = 0; k < 4 && ok; ++k) ok = dot(nn[k], nn[(k + 1) % 4]) >= o_.min_normal_dot;
      if (!ok) continue;
      // Re-express: each point in the new face holding it (largest smallest
      // barycentric), u exactly at corner m of slot 0.
      std::vector<std::pair<uint32_t, BaryPoint>> params;
      std::unordered_map<uint32_t, P2> new_at;
      bool inside[4] = {false, false, false, false};
      for (const At& x : points) {
        BaryPoint p;
        const uint32_t corner_of = x.v == mu.v ? kM : d_.input_to_base[x.v];
        if (corner_of != BaseDomain::kNotBase) {
          // A base vertex (or u): exactly at its corner of the first new
          // face around it.
          const uint32_t slot_face[4][3] = {{a, kM, b}, {kM, c, b}, {c, kM, dd}, {kM, a, dd}};
          int slot = -1, k = -1;
          for (int sl = 0; sl < 4 && slot < 0; ++sl)
            for (int j = 0; j < 3; ++j)
              if (slot_face[sl][j] == corner_of) slot = sl, k = j;
          if (slot < 0) return false;  // a base vertex inside the quad: cannot happen on a valid domain
          p.face = uint32_t(slot);
          p.b[0] = p.b[1] = p.b[2] = 0;
          p.b[k] = 1;
        } else {
          int best = 0;
          double best_min = -INFINITY, best_w[3] = {1, 0, 0};
          for (int k = 0; k < 4; ++k) {
            double wk[3];
            if (!barycentric(x.z, T[k][0], T[k][1], T[k][2], wk)) return false;
            const double mn = std::min({wk[0], wk[1], wk[2]});
            if (mn > best_min) best_min = mn, best = k, std::copy(wk, wk + 3, best_w);
          }
          p.face = uint32_t(best);
          double sum = 0;
          for (int j = 0; j < 3; ++j) sum += (p.b[j] = std::clamp(best_w[j], 0.0, 1.0));
          for (int j = 0; j < 3; ++j) p.b[j] /= sum;
          if (std::min({p.b[0], p.b[1], p.b[2]}) > 1e-9) inside[best] = true;
        }
        new_at[x.v] = p.b[0] * T[p.face][0] + p.b[1] * T[p.face][1] + p.b[2] * T[p.face][2];
        params.push_back({x.v, p});
      }
      if (!(inside[0] && inside[1] && inside[2] && inside[3])) continue;  // a face with no input area
      std::unordered_map<uint32_t, P2> old_at;
      std::vector<uint32_t> moved;
      for (const At& x : points) old_at[x.v] = x.z, moved.push_back(x.v);
      // Input triangles wholly in the quad keep their orientation (only
      // clamping moves a point).
      if (!base_edit::keeps_orientation(
              in_, incidence_, moved,
              [&](uint32_t v, P2* before, P2* after) {
                const auto it = old_at.find(v);
                if (it == old_at.end()) return false;
                *before = it->second;
                *after = new_at.at(v);
                return true;
              },
              1e-14 * quad))
        continue;
      s.a = a, s.b = b, s.c = c, s.d = dd, s.u = mu.v, s.f1 = fa, s.f2 = fb;
      s.old1 = F1, s.old2 = F2;
      for (const At& x : points) s.old_params.push_back({x.v, d_.input_param[x.v]});
      s.new_params = std::move(params);
      return true;
    }
    return false;
  }

  const TriMesh& in_;
  BaseDomain& d_;
  const BaseSplitOptions& o_;
  const base_edit::VertexFaces incidence_;
  std::vector<std::vector<uint32_t>> by_face_;
};

double max_over_median(const std::vector<double>& w) {
  if (w.empty()) return 0;
  const double mid = median(w);
  return mid > 0 ? *std::max_element(w.begin(), w.end()) / mid : 0;
}

}  // namespace

std::vector<double> base_split_measure(const TriMesh& input, const BaseDomain& d, BaseSplitOptions::Measure measure) {
  std::vector<double> w = base_face_surface_areas(input, d);
  if (measure == BaseSplitOptions::Measure::kArea) return w;
  // Area × mean squared distance of the face's input vertices to its plane.
  const TriMesh& B = d.base;
  std::vector<double> sq(B.faces.size(), 0.0);
  std::vector<size_t> count(B.faces.size(), 0);
  std::vector<Vec3> n(B.faces.size());
  for (size_t f = 0; f < B.faces.size(); ++f)
    n[f] = maps::unit_normal(B.points[B.faces[f][0]], B.points[B.faces[f][1]], B.points[B.faces[f][2]]);
  for (uint32_t v = 0; v < d.input_param.size(); ++v) {
    const uint32_t f = d.input_param[v].face;
    const double h = dot(input.points[v] - B.points[B.faces[f][0]], n[f]);
    sq[f] += h * h;
    ++count[f];
  }
  for (size_t f = 0; f < w.size(); ++f) w[f] *= count[f] ? sq[f] / double(count[f]) : 0.0;
  return w;
}

Status split_base_edges(const TriMesh& input, BaseDomain& d, const BaseSplitOptions& o, BaseSplitStats* stats) {
  BaseSplitStats st;
  if (d.input_param.size() != input.points.size())
    return NMC_FAILURE(kInvalidArgument, "base splits: %zu parameters for %zu input vertices", d.input_param.size(),
                       input.points.size());
  if (d.base_to_input.size() != d.base.points.size() || d.input_to_base.size() != input.points.size())
    return NMC_FAILURE(kInvalidArgument, "base splits: base/input vertex maps do not match the meshes");
  if (!(o.max_ratio >= 0) || !(o.max_added_fraction >= 0) || !(o.max_added_fraction <= 1e6))
    return NMC_FAILURE(kInvalidArgument, "base splits: ratio %g and added fraction %g must be non-negative", o.max_ratio,
                       o.max_added_fraction);
  st.ratio_before = st.ratio_after = max_over_median(base_split_measure(input, d, o.measure));
  if (!o.enabled) {
    if (stats) *stats = st;
    return Status::ok();
  }
  const size_t cap = std::max<size_t>(1, size_t(o.max_added_fraction * double(d.base.points.size())));
  base_edit::Score best = base_edit::score(input, d);  // also traces the curves the edge lengths read
  Splitter splitter(input, d, o);
  std::set<EdgeKey> refused;
  for (int round = 0; round < o.max_rounds && st.splits < cap; ++round) {
    // keep_checked's last score may have been of a batch it undid: this
    // round's edge lengths read the curves of the kept state.
    if (round > 0) compute_curves(input, d);
    std::vector<Split> splits = splitter.candidates(refused, cap - st.splits);
    if (splits.empty()) break;
    ++st.rounds;
    st.candidates += splits.size();
    std::vector<char> on(splits.size(), 0);
    const size_t kept = base_edit::keep_checked(
        input, d, splits.size(),
        [&](size_t i, bool forward) { splitter.apply(splits[i], forward), on[i] = forward; },
        [&](size_t i) {
          refused.insert(edge_key(splits[i].a, splits[i].c));
          ++st.refused_by_check;
        },
        best);
    st.splits += kept;
    if (!kept) break;
    // The kept splits, by the vertex each made (batches stack in that order).
    std::vector<std::pair<uint32_t, size_t>> made;
    for (size_t i = 0; i < splits.size(); ++i)
      if (on[i]) made.push_back({splits[i].m, i});
    std::sort(made.begin(), made.end());
    for (const auto& [m, i] : made) st.kept.push_back({splits[i].a, splits[i].c});
  }
  base_edit::finish(input, d);
  st.ratio_after = max_over_median(base_split_measure(input, d, o.measure));
  if (stats) *stats = st;
  return Status::ok();
}

}  // namespace nmc
