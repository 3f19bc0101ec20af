// The least-squares fit of a normal mesh's finest levels, jointly (after
// stage 7 of Guskov et al., "Normal Meshes", SIGGRAPH 2000). Internal to
// nmc_remesh.
#pragma once

#include <cstdint>
#include <vector>

#include "finest_fit.h"

namespace nmc::detail {

// fit_finest_level over the finest `options.levels` levels at once: the
// normal part of every detail of levels L−K .. L−1 (K = min(options.levels,
// L)) moves by the offset that minimizes the linearised symmetric squared
// distance of the finest mesh to `input` plus the Tikhonov terms. Frozen:
// finest vertices with frozen[e], and coarser vertices the remesher left at
// their Butterfly point (zero detail) or made non-normal (a tangential part),
// unless options.include_stopped (then only the non-normal ones). Every
// vertex keeps its tangential parts, so a normal vertex stays exactly normal;
// `finest_points` are resynthesized with the decoder's arithmetic.
FinestFitStats fit_finest_levels(const TriMesh& input, const InputTree& input_tree, const Hierarchy& h,
                                 const std::vector<uint8_t>& frozen, const FinestFitOptions& options, int threads,
                                 NormalMesh& mesh, std::vector<Vec3>& finest_points);

}  // namespace nmc::detail
