// Edge flips of the base mesh after stages 1–2 of Guskov et al., "Normal
// Meshes" (SIGGRAPH 2000, §3), before the net is smoothed (stage 3): the MAPS
// simplification only picks collapses, so it leaves long, thin base faces
// that the uniform refinement then samples badly. Flipping base edge (a, c)
// of F1 = (a,c,b), F2 = (c,a,d) gives G1 = (b,a,d), G2 = (d,c,b). The two old
// faces unfolded isometrically into one plane form a quad; when it is convex,
// each input point of the two patches (a planar point of the quad) is written
// in barycentrics of the new face holding it there, so Π stays a bijection
// onto the base (piecewise affine between the old and the new pair).
#include "nmc/remesh/base_flips.h"

#include <algorithm>
#include <map>
#include <set>
#include <tuple>

#include "base_edit.h"
#include "maps_geometry.h"

namespace nmc {
namespace {

using base_edit::barycentric;
using base_edit::place;
using maps::P2;

using base_edit::EdgeKey;
using base_edit::edge_key;

struct Flip {
  uint32_t f1 = 0, f2 = 0;
  Face old1{}, old2{}, new1{}, new2{};
  std::vector<std::pair<uint32_t, BaryPoint>> old_params, new_params;
};

class Flipper {
 public:
  Flipper(const TriMesh& input, BaseDomain& d, const BaseFlipOptions& o)
      : in_(input), d_(d), o_(o), incidence_(input) {
    if (o.max_crease_share > 0)
      for (const auto& e : crease_base_edges(input, d, o)) crease_edges_.insert(e);
  }
  size_t crease_edges() const { return crease_edges_.size(); }

  // One round: candidates on disjoint faces, worst old quality first.
  std::vector<Flip> candidates(const std::set<std::tuple<uint32_t, uint32_t, uint32_t, uint32_t>>& refused) {
    const TriMesh& B = d_.base;
    by_face_.assign(B.faces.size(), {});
    for (uint32_t v = 0; v < d_.input_param.size(); ++v) by_face_[d_.input_param[v].face].push_back(v);
    const std::map<EdgeKey, std::vector<uint32_t>> edge_faces = base_edit::faces_by_edge(B);
    valence_.assign(B.points.size(), 0);
    edges_.clear();
    for (const auto& [e, fs] : edge_faces) {
      edges_.insert(e);
      ++valence_[e.first];
      ++valence_[e.second];
    }
    struct Cand {
      double old_q;
      EdgeKey e;
    };
    std::vector<Cand> order;
    for (const auto& [e, fs] : edge_faces) {
      if (fs.size() != 2) continue;
      const Face& F = B.faces[fs[0]];
      const Face& G = B.faces[fs[1]];
      order.push_back({std::min(quality(F), quality(G)), e});
    }
    std::sort(order.begin(), order.end(), [](const Cand& x, const Cand& y) {
      return x.old_q != y.old_q ? x.old_q < y.old_q : x.e < y.e;
    });
    std::vector<char> used(B.faces.size(), 0);
    std::vector<Flip> out;
    for (const Cand& c : order) {
      const std::vector<uint32_t>& fs = edge_faces.at(c.e);
      if (used[fs[0]] || used[fs[1]]) continue;
      Flip f;
      if (!plan(c.e, fs[0], fs[1], refused, f)) continue;
      used[fs[0]] = used[fs[1]] = 1;
      edges_.erase(c.e);
      edges_.insert(edge_key(f.new1[0], f.new1[2]));  // (b, d)
      --valence_[c.e.first];
      --valence_[c.e.second];
      out.push_back(std::move(f));
    }
    return out;
  }

  void apply(const Flip& f, bool forward) {
    d_.base.faces[f.f1] = forward ? f.new1 : f.old1;
    d_.base.faces[f.f2] = forward ? f.new2 : f.old2;
    for (const auto& [v, p] : forward ? f.new_params : f.old_params) d_.input_param[v] = p;
  }

 private:
  double quality(const Face& F) const {
    const TriMesh& B = d_.base;
    return maps::triangle_quality(B.points[F[0]], B.points[F[1]], B.points[F[2]]);
  }

  bool plan(EdgeKey e, uint32_t fa, uint32_t fb, const std::set<std::tuple<uint32_t, uint32_t, uint32_t, uint32_t>>& refused,
            Flip& f) {
    const TriMesh& B = d_.base;
    // Orient: F1 holds the half-edge a→c.
    uint32_t a = e.first, c = e.second;
    auto corner = [&](const Face& F, uint32_t v) { return int(std::find(F.begin(), F.end(), v) - F.begin()); };
    {
      const Face& F = B.faces[fa];
      if (F[(corner(F, a) + 1) % 3] != c) std::swap(a, c);
    }
    const uint32_t f1 = fa, f2 = fb;
    const Face F1 = B.faces[f1], F2 = B.faces[f2];
    const uint32_t b = F1[(corner(F1, c) + 1) % 3];
    const uint32_t dd = F2[(corner(F2, a) + 1) % 3];
    if (F2[(corner(F2, c) + 1) % 3] != a || b == dd) return false;
    if (refused.count({a, c, b, dd}) || crease_edges_.count(e)) return false;
    if (valence_[a] <= 3 || valence_[c] <= 3 || edges_.count(edge_key(b, dd))) return false;
    const Vec3 &Pa = B.points[a], &Pb = B.points[b], &Pc = B.points[c], &Pd = B.points[dd];
    const Face G1 = {b, a, dd}, G2 = {dd, c, b};
    const double q_old = std::min(quality(F1), quality(F2));
    const double q_new = std::min(quality(G1), quality(G2));
    if (!(q_new > o_.min_gain * q_old)) return false;
    const Vec3 n1 = maps::unit_normal(Pa, Pc, Pb), n2 = maps::unit_normal(Pc, Pa, Pd);
    const Vec3 m1 = maps::unit_normal(Pb, Pa, Pd), m2 = maps::unit_normal(Pd, Pc, Pb);
    if (dot(m1, m2) < std::min(o_.min_normal_dot, dot(n1, n2))) return false;
    if (dot(m1, n1 + n2) <= 0 || dot(m2, n1 + n2) <= 0) return false;

    // Old pair unfolded: a = (0,0), c = (|ac|, 0), b above, d below.
    std::map<uint32_t, P2> q;
    q[a] = {0, 0};
    q[c] = {norm(Pc - Pa), 0};
    q[b] = place(Pa, Pc, Pb, true);
    q[dd] = place(Pa, Pc, Pd, false);
    const double quad = maps::orient2(q[a], q[c], q[b]) + maps::orient2(q[c], q[a], q[dd]);
    const double s1 = maps::orient2(q[b], q[a], q[dd]), s2 = maps::orient2(q[dd], q[c], q[b]);
    if (!(s1 >= o_.min_area_share * quad && s2 >= o_.min_area_share * quad)) return false;

    // Re-express the input points of both patches.
    f.f1 = f1, f.f2 = f2, f.old1 = F1, f.old2 = F2, f.new1 = G1, f.new2 = G2;
    size_t inside1 = 0, inside2 = 0;
    std::map<uint32_t, BaryPoint> now;  // input vertex → new parameter
    for (uint32_t fo : {f1, f2}) {
      const Face& F = B.faces[fo];
      for (uint32_t v : by_face_[fo]) {
        const BaryPoint& p = d_.input_param[v];
        f.old_params.push_back({v, p});
        P2 z{0, 0};
        for (int k = 0; k < 3; ++k) z = z + p.b[k] * q[F[k]];
        double w1[3] = {0, 0, 0}, w2[3] = {0, 0, 0};
        barycentric(z, q[b], q[a], q[dd], w1);
        barycentric(z, q[dd], q[c], q[b], w2);
        const double m1w = std::min({w1[0], w1[1], w1[2]}), m2w = std::min({w2[0], w2[1], w2[2]});
        const bool in1 = m1w >= m2w;
        double* w = in1 ? w1 : w2;
        BaryPoint np;
        np.face = in1 ? f1 : f2;
        double sum = 0;
        for (int k = 0; k < 3; ++k) sum += (np.b[k] = std::clamp(w[k], 0.0, 1.0));
        for (int k = 0; k < 3; ++k) np.b[k] /= sum;
        if (std::min({np.b[0], np.b[1], np.b[2]}) > 1e-9) ++(in1 ? inside1 : inside2);
        now[v] = np;
        f.new_params.push_back({v, np});
      }
    }
    if (!inside1 || !inside2) return false;  // a face with no input area
    if (o_.max_chord_growth > 0) {
      double old_sq = 0, new_sq = 0;
      for (size_t i = 0; i < f.old_params.size(); ++i) {
        const Vec3& P = in_.points[f.old_params[i].first];
        const bool was1 = f.old_params[i].second.face == f1, is1 = f.new_params[i].second.face == f1;
        const double od = dot(P - (was1 ? Pa : Pc), was1 ? n1 : n2);
        const double nd = dot(P - (is1 ? Pb : Pd), is1 ? m1 : m2);
        old_sq += od * od;
        new_sq += nd * nd;
      }
      if (new_sq > o_.max_chord_growth * o_.max_chord_growth * old_sq) return false;
    }

    // Input triangles wholly in the new pair must keep their orientation in
    // its isometric chart (b = (0,0), d = (|bd|, 0), c above, a below).
    std::map<uint32_t, P2> r;
    r[b] = {0, 0};
    r[dd] = {norm(Pd - Pb), 0};
    r[c] = place(Pb, Pd, Pc, true);
    r[a] = place(Pb, Pd, Pa, false);
    auto chart_new = [&](const BaryPoint& p) {
      const Face& F = p.face == f1 ? G1 : G2;
      P2 z{0, 0};
      for (int k = 0; k < 3; ++k) z = z + p.b[k] * r[F[k]];
      return z;
    };
    auto chart_old = [&](const BaryPoint& p) {
      const Face& F = p.face == f1 ? F1 : F2;
      P2 z{0, 0};
      for (int k = 0; k < 3; ++k) z = z + p.b[k] * q[F[k]];
      return z;
    };
    std::vector<uint32_t> moved;
    for (const auto& vp : now) moved.push_back(vp.first);
    return base_edit::keeps_orientation(
        in_, incidence_, moved,
        [&](uint32_t v, P2* old_at, P2* new_at) {
          const auto it = now.find(v);
          if (it == now.end()) return false;
          *old_at = chart_old(d_.input_param[v]);
          *new_at = chart_new(it->second);
          return true;
        },
        1e-14 * quad);
  }

  const TriMesh& in_;
  BaseDomain& d_;
  const BaseFlipOptions& o_;
  const base_edit::VertexFaces incidence_;
  std::set<EdgeKey> crease_edges_;
  std::vector<std::vector<uint32_t>> by_face_;
  std::set<EdgeKey> edges_;
  std::vector<int> valence_;
};

}  // namespace

std::vector<std::pair<uint32_t, uint32_t>> crease_base_edges(const TriMesh& input, const BaseDomain& d,
                                                             const BaseFlipOptions& o) {
  std::vector<char> sharp(input.points.size(), 0);
  std::map<EdgeKey, uint32_t> first_face;
  auto normal = [&](uint32_t f) {
    const Face& F = input.faces[f];
    return maps::unit_normal(input.points[F[0]], input.points[F[1]], input.points[F[2]]);
  };
  for (uint32_t f = 0; f < input.faces.size(); ++f)
    for (int k = 0; k < 3; ++k) {
      const EdgeKey e = edge_key(input.faces[f][k], input.faces[f][(k + 1) % 3]);
      const auto [it, fresh] = first_face.emplace(e, f);
      if (!fresh && dot(normal(it->second), normal(f)) < o.crease_dot) sharp[e.first] = sharp[e.second] = 1;
    }
  std::vector<EdgeKey> out;
  for (const BaseDomain::Curve& cv : d.curves) {
    double on = 0, total = 0;
    auto at_sharp = [&](const BaseDomain::CurvePoint& p) { return sharp[p.t < 0.5 ? p.u : p.v] != 0; };
    for (size_t i = 0; i + 1 < cv.points.size() && i + 1 < cv.where.size(); ++i) {
      const double l = norm(cv.points[i + 1] - cv.points[i]);
      total += l;
      if (at_sharp(cv.where[i]) && at_sharp(cv.where[i + 1])) on += l;
    }
    if (total > 0 && on > o.max_crease_share * total) out.push_back(edge_key(cv.a, cv.c));
  }
  return out;
}

double min_face_quality(const TriMesh& base) {
  double q = base.faces.empty() ? 0 : 1;
  for (const Face& F : base.faces)
    q = std::min(q, maps::triangle_quality(base.points[F[0]], base.points[F[1]], base.points[F[2]]));
  return q;
}

Status improve_base_shape(const TriMesh& input, BaseDomain& d, const BaseFlipOptions& o, BaseFlipStats* stats) {
  BaseFlipStats st;
  st.min_quality_before = st.min_quality_after = min_face_quality(d.base);
  if (d.input_param.size() != input.points.size())
    return NMC_FAILURE(kInvalidArgument, "base flips: %zu parameters for %zu input vertices", d.input_param.size(),
                       input.points.size());
  if (!o.enabled) {
    if (stats) *stats = st;
    return Status::ok();
  }
  base_edit::Score best = base_edit::score(input, d);  // also traces the curves the crease guard reads
  Flipper flipper(input, d, o);
  st.crease_edges = flipper.crease_edges();
  std::set<std::tuple<uint32_t, uint32_t, uint32_t, uint32_t>> refused;
  for (int round = 0; round < o.max_rounds; ++round) {
    std::vector<Flip> flips = flipper.candidates(refused);
    if (flips.empty()) break;
    ++st.rounds;
    st.candidates += flips.size();
    std::vector<char> on(flips.size(), 0);
    const size_t kept_this_round = base_edit::keep_checked(
        input, d, flips.size(), [&](size_t i, bool forward) { flipper.apply(flips[i], forward), on[i] = forward; },
        [&](size_t i) {
          const Flip& f = flips[i];
          // (a, c, b, d) as plan() names them: new1 = (b, a, d), new2 = (d, c, b).
          refused.insert({f.new1[1], f.new2[1], f.new1[0], f.new1[2]});
          ++st.refused_by_check;
        },
        best);
    st.flips += kept_this_round;
    for (size_t i = 0; i < flips.size(); ++i)  // on disjoint faces: any order within a round
      if (on[i]) st.kept.push_back({flips[i].new1[1], flips[i].new2[1]});
    if (!kept_this_round) break;
  }
  base_edit::finish(input, d);
  st.min_quality_after = min_face_quality(d.base);
  if (stats) *stats = st;
  return Status::ok();
}

}  // namespace nmc
