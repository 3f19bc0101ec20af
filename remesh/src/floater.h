// Floater's shape-preserving parameterization ("Parametrization and smooth
// approximation of surface triangulations", CAGD 1997), used for stage 5 of
// Guskov et al., "Normal Meshes" (SIGGRAPH 2000): each patch onto its base
// triangle with the boundary fixed. Internal to nmc_remesh.
#pragma once

#include <cstddef>
#include <vector>

#include "nmc/codec/mesh.h"
#include "param_overlay.h"

namespace nmc::detail {

// Convex combination weights of an interior vertex p with neighbours ring
// (counter-clockwise, closed fan): Floater's shape-preserving weights, or
// mean-value weights where a scaled angle reaches π, or uniform weights when
// the fan is degenerate. Positive and summing to 1.
std::vector<double> floater_weights(const Vec3& p, const std::vector<Vec3>& ring);

struct FloaterOptions {
  double tolerance = 1e-10;  // BiCGSTAB relative residual
  int max_iterations = 500;  // BiCGSTAB cap, then SparseLU
};

struct FloaterStats {
  size_t solved = 0, iterative = 0, direct = 0, pinned = 0;  // patches; vertices kept (open fan)
};

// Re-solves the interior uv of `patch` (boundary vertices fixed), starting
// from the current uv as the initial guess. Vertices whose fan is not closed
// keep their uv (they act as boundary).
void floater_solve(Patch& patch, const FloaterOptions& options, FloaterStats* stats);

}  // namespace nmc::detail
