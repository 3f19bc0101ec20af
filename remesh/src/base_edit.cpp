// Shared machinery of the base-mesh shape passes (base_edit.h).
#include "base_edit.h"

#include <set>
#include <utility>

#include "param_check.h"

namespace nmc::base_edit {

std::map<EdgeKey, std::vector<uint32_t>> faces_by_edge(const TriMesh& mesh) {
  std::map<EdgeKey, std::vector<uint32_t>> out;
  for (uint32_t f = 0; f < mesh.faces.size(); ++f)
    for (int k = 0; k < 3; ++k) out[edge_key(mesh.faces[f][k], mesh.faces[f][(k + 1) % 3])].push_back(f);
  return out;
}

bool barycentric(maps::P2 p, maps::P2 a, maps::P2 b, maps::P2 c, double out[3]) {
  const double area = maps::orient2(a, b, c);
  if (!(area > 0)) return false;
  out[0] = maps::orient2(p, b, c) / area;
  out[1] = maps::orient2(a, p, c) / area;
  out[2] = 1 - out[0] - out[1];
  return true;
}

maps::P2 place(const Vec3& P0, const Vec3& P1, const Vec3& P2v, bool up) {
  const Vec3 e = P1 - P0;
  const double l = norm(e);
  if (!(l > 0)) return {0, 0};
  const double x = dot(P2v - P0, e) / l;
  const double y = norm(cross(e, P2v - P0)) / l;
  return {x, up ? y : -y};
}

bool Score::no_worse_than(const Score& s) const {
  return outside <= s.outside && flipped <= s.flipped && degenerate <= s.degenerate && unchecked <= s.unchecked &&
         crossing <= s.crossing && base_flipped <= s.base_flipped && failures <= s.failures;
}

Score score(const TriMesh& input, BaseDomain& d) { return score(input, maps::HalfEdges(input), d); }

Score score(const TriMesh& input, const maps::HalfEdges& input_halfedges, BaseDomain& d) {
  compute_curves(input, input_halfedges, d);
  const ParamCheck c = check_parameterization(input, d, false);  // no edit changes the Euler characteristics
  Score s;
  s.outside = c.vertices_outside;
  s.flipped = c.flipped_triangles;
  s.degenerate = c.degenerate_triangles;
  s.unchecked = c.unchecked_triangles;
  s.crossing = c.crossing_curves;
  s.base_flipped = c.base_flipped_faces;
  s.failures = d.curve_failures;
  return s;
}

VertexFaces::VertexFaces(const TriMesh& input) {
  first.assign(input.points.size() + 1, 0);
  for (const Face& f : input.faces)
    for (uint32_t v : f) ++first[v + 1];
  for (size_t v = 0; v < input.points.size(); ++v) first[v + 1] += first[v];
  faces.resize(first.back());
  std::vector<uint32_t> fill(first.begin(), first.end() - 1);
  for (uint32_t f = 0; f < input.faces.size(); ++f)
    for (uint32_t v : input.faces[f]) faces[fill[v]++] = f;
}

bool keeps_orientation(const TriMesh& input, const VertexFaces& incidence, const std::vector<uint32_t>& moved,
                       const std::function<bool(uint32_t, maps::P2*, maps::P2*)>& where, double min_area) {
  std::set<uint32_t> seen;
  for (uint32_t v : moved)
    for (uint32_t i = incidence.first[v]; i < incidence.first[v + 1]; ++i) {
      const uint32_t t = incidence.faces[i];
      if (!seen.insert(t).second) continue;
      maps::P2 before[3], after[3];
      bool all = true;
      for (int k = 0; k < 3 && all; ++k) all = where(input.faces[t][k], &before[k], &after[k]);
      if (!all) continue;
      if (maps::orient2(before[0], before[1], before[2]) > 0 && !(maps::orient2(after[0], after[1], after[2]) > min_area))
        return false;
    }
  return true;
}

size_t keep_checked(const TriMesh& input, BaseDomain& d, size_t n, const std::function<void(size_t, bool)>& apply,
                    const std::function<void(size_t)>& refuse, Score& best) {
  size_t kept = 0;
  const maps::HalfEdges input_halfedges(input);  // for every score below
  std::vector<std::pair<size_t, size_t>> todo = {{0, n}};
  while (!todo.empty()) {
    const auto [lo, hi] = todo.back();
    todo.pop_back();
    if (lo >= hi) continue;
    for (size_t i = lo; i < hi; ++i) apply(i, true);
    const Score s = score(input, input_halfedges, d);
    if (s.no_worse_than(best)) {
      best = s;
      kept += hi - lo;
      continue;
    }
    for (size_t i = hi; i-- > lo;) apply(i, false);
    if (hi - lo == 1) {
      refuse(lo);
      continue;
    }
    const size_t mid = lo + (hi - lo) / 2;
    todo.push_back({mid, hi});
    todo.push_back({lo, mid});
  }
  return kept;
}

void finish(const TriMesh& input, BaseDomain& d) {
  compute_curves(input, d);
  if (!d.snapshots.empty()) {
    d.snapshots.back().mesh = d.base;
    d.snapshots.back().to_input = d.base_to_input;
    d.snapshots.back().input_param = d.input_param;
  }
}

}  // namespace nmc::base_edit
