// Stage 7 of Guskov et al., "Normal Meshes" (SIGGRAPH 2000, §3): "We then
// recompute the parameterization for each of the patches onto a triangle
// separately. We use a piecewise linear boundary condition with the half point
// at q on the common edge" (design algorithm.md §8). Internal to nmc_remesh.
//
// After level j's piercing the level-(j+1) faces are straight triangles in
// the parameter plane through the new vertices' parameters u(q) (the current
// chart). The re-solve moves the input instead: every input vertex is carried
// by the piecewise linear map that takes each level-(j+1) face onto the face
// with its new corners at the parametric midpoints of their level-j edges (the
// boundary condition: the curve a → q → c onto the straight side, q at its
// half point, by the parameter along each half), the new vertices' parameters
// become the midpoints and the patches are re-cut from the input's new
// parameters. Then the interior is re-solved with Floater weights:
//  * after level 0 the level faces are the base faces, i.e. the patches
//    themselves, re-cut along the new curves: each is re-solved as in stage 5,
//    its boundary (the cut points) fixed — optionally spread along each half
//    of its curve by 3D arc length instead (arc_length);
//  * after level j >= 1 the input vertices of each level-j face whose whole
//    1-ring lies in that face are re-solved, the others (beside the curves,
//    and the corners of the input triangles holding the level-(j+1)
//    vertices) kept at their piecewise linear image, before the re-cut.
// So level j+1's curves are straight between midpoints in the re-solved
// chart, and its parametric midpoints, aperture tests and piercing regions
// come from it. Simplification: on levels j >= 1 the curves are held by the
// input vertices beside them, not by their cut points, so a level vertex's
// surface point in the new chart is its own point only up to the piecewise
// linear map's error inside one input triangle (on level 0 too, where the
// re-cut draws an input edge straight across the new curve).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "nmc/codec/hierarchy.h"
#include "param_charts.h"
#include "param_overlay.h"

namespace nmc::detail {

struct PatchResolveStats {
  size_t free = 0;       // input vertices re-solved with Floater weights
  size_t pinned = 0;     // kept at their piecewise linear image
  size_t unlocated = 0;  // in no level-(j+1) face of the current chart (clamped into the nearest)
  size_t inverted_before = 0, inverted_after = 0;  // overlay pieces of non-positive area
};

// The current parameter of every input vertex: the overlay's (as cut), with
// the uv of the vertices inside a patch (re-solved by stage 5 or a re-solve).
std::vector<BaryPoint> overlay_vertex_params(const Overlay& ov);

// Re-solves the parameterization after level j (`lev` = level j, `next` =
// level j+1; `params` holds the level-(j+1) vertices' parameters, the new
// ones at their u(q)): the new vertices' parameters become their edges'
// parametric midpoints and `ov` is re-cut from the re-solved input
// parameters (grids rebuilt). Base vertices stay at their corners. The result
// does not depend on `threads`.
PatchResolveStats resolve_patches(const TriMesh& input, const BaseCharts& charts, const Level& lev, const Level& next,
                                  int j, std::vector<BaryPoint>& params, const std::vector<uint32_t>& base_to_input,
                                  Overlay& ov, int threads, bool arc_length = false);

}  // namespace nmc::detail
