// The face pairs the least-squares fit of a normal mesh's finest levels
// (multilevel_fit.cpp; Guskov et al., "Normal Meshes", SIGGRAPH 2000, after
// stage 7) makes intersect, for its no_new_intersections passes. Internal to
// nmc_remesh.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "nmc/codec/mesh.h"

namespace nmc::detail {

// fresh(now) is set_difference(self_intersecting_face_pairs(now),
// self_intersecting_face_pairs(before)) for meshes with `before`'s faces, the
// calls made one after another as some vertices move between them. On a
// closed oriented 2-manifold (manifold_self_intersections.h) only the first
// call tests the whole mesh: a later one tests the faces around the vertices
// that moved since the call before against the faces whose boxes meet theirs
// (BoxGrid, box_grid.h; manifold_pairs_with), and whether a pair of `now`
// intersects in `before` is decided for that pair alone (manifold_pairs_with:
// the same decision as the whole-mesh test). Otherwise both meshes are tested
// whole on every call.
class FitNewIntersections {
 public:
  FitNewIntersections(const TriMesh& before, int threads);
  std::vector<std::pair<uint32_t, uint32_t>> fresh(const TriMesh& now);

 private:
  TriMesh before_;
  int threads_;
  bool manifold_;
  bool have_had_ = false;
  std::vector<std::pair<uint32_t, uint32_t>> had_;  // pairs of before_ (when tested whole)
  bool have_now_ = false;
  std::vector<Vec3> last_;                          // the previous call's points
  std::vector<std::pair<uint32_t, uint32_t>> now_;  // the previous call's pairs
};

}  // namespace nmc::detail
