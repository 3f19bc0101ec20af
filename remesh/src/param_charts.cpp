// Charts of the base domain (see param_charts.h).
#include "param_charts.h"

#include <algorithm>
#include <map>
#include <stdexcept>

namespace nmc::detail {

BaryPoint normalized(BaryPoint p) {
  double s = 0;
  for (double& b : p.b) {
    if (!(b > 0)) b = 0;  // also clears NaN
    s += b;
  }
  if (s <= 0) {
    p.b[0] = p.b[1] = p.b[2] = 1.0 / 3;
    return p;
  }
  for (double& b : p.b) b /= s;
  return p;
}

BaseCharts::BaseCharts(const TriMesh& base) : base_(&base) {
  const auto& F = base.faces;
  nbr_.assign(F.size(), {UINT32_MAX, UINT32_MAX, UINT32_MAX});
  vfaces_.assign(base.points.size(), {});
  std::map<std::pair<uint32_t, uint32_t>, uint32_t> half;  // directed edge -> face
  for (uint32_t f = 0; f < F.size(); ++f)
    for (int i = 0; i < 3; ++i) {
      half[{F[f][i], F[f][(i + 1) % 3]}] = f;
      vfaces_[F[f][i]].push_back(f);
    }
  for (uint32_t f = 0; f < F.size(); ++f)
    for (int i = 0; i < 3; ++i) {
      auto it = half.find({F[f][(i + 1) % 3], F[f][i]});
      if (it == half.end()) throw std::invalid_argument("base mesh is not closed");
      nbr_[f][i] = it->second;
    }
}

void BaseCharts::vertex_ring(uint32_t v, std::vector<uint32_t>* faces, std::vector<uint32_t>* ring) const {
  faces->clear();
  ring->clear();
  const auto& vf = vfaces_[v];
  if (vf.empty()) return;
  uint32_t f = vf[0];
  for (size_t guard = 0; guard <= vf.size(); ++guard) {
    int c = corner(f, v);
    const Face& F = base_->faces[f];
    faces->push_back(f);
    ring->push_back(F[(c + 1) % 3]);
    // Next face counter-clockwise around v: across edge (v, F[c+2]).
    uint32_t next = nbr_[f][(c + 2) % 3];
    if (next == (*faces)[0]) break;
    f = next;
  }
}

std::optional<Vec2> BaseCharts::vertex_in_chart(uint32_t f, uint32_t v) const {
  const auto& R = reference_corners();
  int c = corner(f, v);
  if (c >= 0) return R[c];
  for (int i = 0; i < 3; ++i) {
    uint32_t g = nbr_[f][i];
    if (corner(g, v) >= 0) {
      // v is the far vertex of the flap across edge (i, i+1): reflection of corner i+2.
      return R[i] + R[(i + 1) % 3] - R[(i + 2) % 3];
    }
  }
  return std::nullopt;
}

std::optional<BaryPoint> BaseCharts::in_face(uint32_t g, const BaryPoint& p) const {
  if (p.face == g) return p;
  const Face& P = base_->faces[p.face];
  BaryPoint q{g, {0, 0, 0}};
  for (int i = 0; i < 3; ++i) {
    if (p.b[i] <= 0) continue;
    int c = corner(g, P[i]);
    if (c < 0) return std::nullopt;
    q.b[c] += p.b[i];
  }
  return q;
}

std::optional<Vec2> BaseCharts::to_chart(uint32_t f, const BaryPoint& p) const {
  const auto& R = reference_corners();
  auto place = [&](const BaryPoint& q) -> std::optional<Vec2> {
    const Face& Q = base_->faces[q.face];
    if (q.face == f) {
      Vec2 uv;
      for (int i = 0; i < 3; ++i) uv = uv + R[corner(f, Q[i])] * q.b[i];
      return uv;
    }
    for (int k = 0; k < 3; ++k) {
      if (nbr_[f][k] != q.face) continue;
      Vec2 far = R[k] + R[(k + 1) % 3] - R[(k + 2) % 3];
      Vec2 uv;
      for (int i = 0; i < 3; ++i) {
        int c = corner(f, Q[i]);
        // The flap's far vertex may also be a vertex of f on tiny bases
        // (tetrahedron): the two shared vertices are the edge's ends.
        bool shared = Q[i] == base_->faces[f][k] || Q[i] == base_->faces[f][(k + 1) % 3];
        uv = uv + (shared ? R[c] : far) * q.b[i];
      }
      return uv;
    }
    return std::nullopt;
  };
  if (auto uv = place(p)) return uv;
  // On an edge or at a vertex: re-express in f or a neighbour holding the support.
  uint32_t cands[4] = {f, nbr_[f][0], nbr_[f][1], nbr_[f][2]};
  for (uint32_t g : cands)
    if (auto q = in_face(g, p)) return place(*q);
  return std::nullopt;
}

std::optional<BaryPoint> BaseCharts::from_chart(uint32_t f, const Vec2& uv, double tol) const {
  const auto& R = reference_corners();
  double l[3];
  barycentric2(uv, R[0], R[1], R[2], l);
  int neg = 0, k = -1;
  for (int i = 0; i < 3; ++i)
    if (l[i] < -tol) {
      ++neg;
      k = i;
    }
  if (neg == 0) return normalized(BaryPoint{f, {l[0], l[1], l[2]}});
  if (neg > 1) return std::nullopt;
  // Across the edge opposite corner k: edge (k+1, k+2) is edge index k+1.
  int e = (k + 1) % 3;
  uint32_t g = nbr_[f][e];
  Vec2 c[3];
  for (int i = 0; i < 3; ++i) {
    BaryPoint unit{g, {0, 0, 0}};
    unit.b[i] = 1;
    c[i] = *to_chart(f, unit);
  }
  double m[3];
  if (!barycentric2(uv, c[0], c[1], c[2], m)) return std::nullopt;
  for (double x : m)
    if (x < -tol) return std::nullopt;
  return normalized(BaryPoint{g, {m[0], m[1], m[2]}});
}

}  // namespace nmc::detail
