// Least-squares fit of the finest level of a normal mesh (after stage 7 of
// Guskov, Vidimče, Sweldens, Schröder, "Normal Meshes", SIGGRAPH 2000).
//
// Piercing puts every vertex on the input, so the finest level interpolates
// it and its flat faces sag inside convex regions and bulge out of concave
// ones: the error is one-sided. Moving each finest vertex along its frame
// normal by the offset that minimizes the squared distance both ways (what
// `nmc metro` measures) centres the faces on the surface instead. Only the
// normal part of a finest detail changes, so the mesh stays a normal mesh and
// the codec still codes one scalar per normal vertex; no other vertex is
// predicted from the finest level, so nothing else moves.
//
// Each outer iteration linearises around the current surface (closest points
// fixed, face normals fixed) and solves the sparse normal equations by
// conjugate gradients; offsets are bounded by a fraction of the vertex's edge
// length, and an offset that turns one of its faces by more than 60° from its
// pre-fit orientation, or makes it face against the input, or makes it
// intersect another face, goes back to 0.
//
// The solver is multilevel_fit.cpp's for every level count: the finest level
// alone (FinestFitOptions::levels = 1) is its K = 1 case, where no finest
// frame depends on an unknown.
#include "finest_fit.h"

#include "multilevel_fit.h"

namespace nmc::detail {

FinestFitStats fit_finest_level(const TriMesh& input, const InputTree& input_tree, const Hierarchy& h,
                                const std::vector<uint8_t>& frozen, const FinestFitOptions& options, int threads,
                                NormalMesh& mesh, std::vector<Vec3>& finest_points) {
  FinestFitOptions o = options;
  if (o.joint_max_levels > 0 && mesh.levels > o.joint_max_levels) o.levels = 1;
  return fit_finest_levels(input, input_tree, h, frozen, o, threads, mesh, finest_points);
}

}  // namespace nmc::detail
