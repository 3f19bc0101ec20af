// Synthesis (inverse transform) of the unlifted interpolating Butterfly
// wavelet transform (spec/03-predictor-transform.md §5). Guskov et al.,
// "Normal Meshes", SIGGRAPH 2000: a normal mesh is a base mesh plus, per
// level, one offset per edge along the coarse-level normal; non-normal
// vertices carry two more (tangential) components.
#include <algorithm>

#include "nmc/codec/transform.h"

namespace nmc {

Vec3 apply_detail(const Vec3& prediction, const Frame& f, const Vec3& d) {
  return prediction + ((f.n * d.x + f.t1 * d.y) + f.t2 * d.z);
}

Vec3 detail_in_frame(const Vec3& offset, const Frame& f) {
  return Vec3(dot(offset, f.n), dot(offset, f.t1), dot(offset, f.t2));
}

void synthesize_level(const Hierarchy& h, int j, const std::vector<Vec3>& details_j, std::vector<Vec3>& points) {
  const Level& level = h.levels[j];
  const uint32_t V = level.vertex_count, E = level.edge_count();
  points.resize(static_cast<size_t>(V) + E);
  const uint32_t given = static_cast<uint32_t>(std::min<size_t>(details_j.size(), E));
  // Predictions read only points[0, V) and writes go to [V, V + E), so the
  // result does not depend on the order of the edges.
  // A missing detail goes through the same arithmetic as an explicit zero, so
  // both give the same bits (including the sign of zero).
  const Vec3 zero;
  for (uint32_t e = 0; e < E; ++e) {
    const Vec3 s = butterfly_predict(level, points, e);
    const Frame f = edge_frame(level, points, e);
    points[V + e] = apply_detail(s, f, e < given ? details_j[e] : zero);
  }
}

std::vector<Vec3> synthesize(const std::vector<Vec3>& base_points, const std::vector<std::vector<Vec3>>& details,
                             const Hierarchy& h, int up_to_level) {
  up_to_level = std::max(0, std::min(up_to_level, h.depth()));
  std::vector<Vec3> points;
  points.reserve(h.levels[up_to_level].vertex_count);
  points.assign(base_points.begin(), base_points.begin() + std::min<size_t>(base_points.size(), h.base().vertex_count));
  points.resize(h.base().vertex_count);
  static const std::vector<Vec3> kNone;
  for (int j = 0; j < up_to_level; ++j)
    synthesize_level(h, j, j < static_cast<int>(details.size()) ? details[j] : kNone, points);
  return points;
}

std::vector<Vec3> synthesize(const NormalMesh& nm, const Hierarchy& h, int up_to_level) {
  return synthesize(nm.base.points, nm.details, h, std::min(up_to_level, nm.levels));
}

TriMesh synthesize_mesh(const NormalMesh& nm, const Hierarchy& h, int up_to_level) {
  up_to_level = std::max(0, std::min({up_to_level, nm.levels, h.depth()}));
  TriMesh mesh;
  mesh.points = synthesize(nm, h, up_to_level);
  mesh.faces = h.levels[up_to_level].faces;
  return mesh;
}

}  // namespace nmc
