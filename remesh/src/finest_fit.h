// After stage 7 of the normal remesher (Guskov et al., "Normal Meshes",
// SIGGRAPH 2000): the finest level fitted to the input in the least-squares
// sense instead of interpolating it. Internal to nmc_remesh.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "input_tree.h"
#include "nmc/codec/hierarchy.h"
#include "nmc/codec/transform.h"
#include "nmc/remesh/normal_remesh.h"

namespace nmc::detail {

struct FinestFitStats {
  size_t moved = 0, clamped = 0, reverted = 0;
  double mean_offset = 0;  // mean |offset| over the moved vertices
};

// Adds to the normal part of every level-(L−1) detail of `mesh` (the finest
// level's vertices; those with frozen[e] keep theirs) the offset t_e that
// minimizes, linearised around the current surface, the symmetric squared
// distance to `input` (output-face samples to the input's tangent planes at
// their closest points, input samples to the output's closest faces) plus
// lambda·t². `finest_points` (V_L points synthesized from `mesh`) are then
// resynthesized from the new details with the decoder's arithmetic.
// `input_tree` is the input's. With options.levels > 1, fit_finest_levels
// (multilevel_fit.h) instead.
FinestFitStats fit_finest_level(const TriMesh& input, const InputTree& input_tree, const Hierarchy& h,
                                const std::vector<uint8_t>& frozen, const FinestFitOptions& options, int threads,
                                NormalMesh& mesh, std::vector<Vec3>& finest_points);

}  // namespace nmc::detail
