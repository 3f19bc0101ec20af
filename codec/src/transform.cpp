// Synthesis (inverse transform) of the unlifted interpolating Butterfly
// wavelet transform (spec/03-predictor-transform.md §5). Guskov et al.,
// "Normal Meshes", SIGGRAPH 2000: a normal mesh is a base mesh plus, per
// level, one offset per edge along the coarse-level normal; non-normal
// vertices carry two more (tangential) components.
#include <algorithm>

#include "butterfly_impl.h"
#include "nmc/codec/transform.h"

namespace nmc {

Vec3 apply_detail(const Vec3& prediction, const Frame& f, const Vec3& d) {
  return prediction + ((f.n * d.x + f.t1 * d.y) + f.t2 * d.z);
}

Vec3 detail_in_frame(const Vec3& offset, const Frame& f) {
  return Vec3(dot(offset, f.n), dot(offset, f.t1), dot(offset, f.t2));
}

namespace {

// points[V + e] = prediction + frame · d[e] for the level's edges; d may be
// points + V itself (each entry is read before it is overwritten).
// Predictions read only points[0, V) and writes go to [V, V + E), so the
// result does not depend on the order of the edges.
void synthesize_edges(const Level& level, const Vec3* d, Vec3* points) {
  const uint32_t V = level.vertex_count, E = level.edge_count();
  const Vec3* P = points;
  Vec3* out = points + V;
  for (uint32_t e = 0; e < E; ++e) {
    const Vec3 de = d[e];
    out[e] = apply_detail(detail::predict(level, P, e), detail::frame(level, P, e), de);
  }
}

uint32_t vertices_after(const Hierarchy& h, int up_to_level) {
  if (up_to_level == 0) return h.base().vertex_count;
  const Level& last = h.levels[up_to_level - 1];
  return last.vertex_count + last.edge_count();
}

}  // namespace

void synthesize_level(const Hierarchy& h, int j, const std::vector<Vec3>& details_j, std::vector<Vec3>& points) {
  const Level& level = h.levels[j];
  const uint32_t V = level.vertex_count, E = level.edge_count();
  points.resize(static_cast<size_t>(V) + E);
  // A missing detail goes through the same arithmetic as an explicit zero, so
  // both give the same bits (including the sign of zero).
  const size_t given = std::min<size_t>(details_j.size(), E);
  std::copy(details_j.begin(), details_j.begin() + given, points.begin() + V);
  std::fill(points.begin() + V + given, points.end(), Vec3());
  synthesize_edges(level, points.data() + V, points.data());
}

void synthesize_in_place(const Hierarchy& h, int up_to_level, std::vector<Vec3>& points) {
  for (int j = 0; j < up_to_level; ++j) synthesize_edges(h.levels[j], points.data() + h.levels[j].vertex_count, points.data());
}

void synthesize_into(const std::vector<Vec3>& base_points, const std::vector<std::vector<Vec3>>& details,
                     const Hierarchy& h, int up_to_level, std::vector<Vec3>& points) {
  up_to_level = std::max(0, std::min(up_to_level, h.depth() + 1));
  const uint32_t V0 = h.base().vertex_count;
  points.assign(vertices_after(h, up_to_level), Vec3());
  std::copy(base_points.begin(), base_points.begin() + std::min<size_t>(base_points.size(), V0), points.begin());
  for (int j = 0; j < up_to_level && j < static_cast<int>(details.size()); ++j) {
    const Level& level = h.levels[j];
    const size_t given = std::min<size_t>(details[j].size(), level.edge_count());
    std::copy(details[j].begin(), details[j].begin() + given, points.begin() + level.vertex_count);
  }
  synthesize_in_place(h, up_to_level, points);
}

std::vector<Vec3> synthesize(const std::vector<Vec3>& base_points, const std::vector<std::vector<Vec3>>& details,
                             const Hierarchy& h, int up_to_level) {
  std::vector<Vec3> points;
  synthesize_into(base_points, details, h, std::min(up_to_level, h.depth()), points);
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
