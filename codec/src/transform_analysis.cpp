// Analysis (forward transform) of the unlifted interpolating Butterfly
// wavelet transform (spec/03-predictor-transform.md §5; Guskov et al.,
// "Normal Meshes", SIGGRAPH 2000). Interpolating and unlifted: the level-j
// points are the first V_j finest points, so each level is analysed
// independently from the same array.
#include <algorithm>
#include <cassert>

#include "nmc/codec/transform.h"

namespace nmc {

std::vector<Vec3> analyze_level(const Hierarchy& h, int j, const std::vector<Vec3>& points) {
  const Level& level = h.levels[j];
  const uint32_t V = level.vertex_count, E = level.edge_count();
  assert(points.size() >= static_cast<size_t>(V) + E);  // caller's contract
  std::vector<Vec3> details(E);
  for (uint32_t e = 0; e < E; ++e) {
    details[e] = detail_in_frame(points[V + e] - butterfly_predict(level, points, e), edge_frame(level, points, e));
  }
  return details;
}

NormalMesh analyze(const TriMesh& base, const std::vector<Vec3>& finest_points, const Hierarchy& h) {
  NormalMesh nm;
  nm.levels = h.depth();
  nm.base.faces = base.faces;
  const size_t V0 = std::min<size_t>(finest_points.size(), h.base().vertex_count);
  nm.base.points.assign(finest_points.begin(), finest_points.begin() + V0);
  nm.details.resize(nm.levels);
  for (int j = 0; j < nm.levels; ++j) nm.details[j] = analyze_level(h, j, finest_points);
  return nm;
}

}  // namespace nmc
