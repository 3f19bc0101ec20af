// Stages 3 and 4 of Guskov, Vidimče, Sweldens, Schröder, "Normal Meshes"
// (SIGGRAPH 2000, §3): global vertex repositioning and curve smoothing on the
// finest level. Both re-solve the parameterization of a region of base faces
// — a base vertex's 1-ring (a disk) or a base edge's two faces (a diamond) —
// with Floater weights, its outer boundary fixed, and write the new parameter
// of every input vertex inside back (design algorithm.md §3). Internal to
// nmc_remesh.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <utility>
#include <vector>

#include "nmc/codec/mesh.h"
#include "nmc/remesh/base_domain.h"
#include "nmc/remesh/normal_remesh.h"
#include "param_charts.h"
#include "param_overlay.h"

namespace nmc::detail {

// A set of base faces laid out in one plane.
struct Region {
  std::vector<uint32_t> faces;             // base faces
  std::vector<std::array<Vec2, 3>> tri;    // chart triangle of each, corners in the face's vertex order
  std::vector<uint32_t> boundary_vertices;  // base vertices on the region's outer boundary
  std::vector<std::pair<uint32_t, uint32_t>> boundary_edges;  // (lo, hi) base edges on it
};

// The region's pieces glued into one triangulation (Patch with uv = chart
// positions, on_boundary = on the region's outer boundary).
Patch glue_region(const Overlay& overlay, const BaseCharts& charts, const Region& region);

// The parameter point at chart position x of triangles `tri` (faces `faces`):
// the triangle holding x, else the one it is least outside of (clamped).
BaryPoint chart_to_param(const std::vector<uint32_t>& faces, const std::vector<std::array<Vec2, 3>>& tri,
                         const Vec2& x);

using NetSmoothingOptions = NormalRemeshOptions::Net;

struct NetSmoothingStats {
  size_t moved_vertices = 0;     // base vertices now at another input vertex
  size_t resolved_disks = 0, resolved_diamonds = 0;
  size_t reverted = 0;           // regions put back because the cut got worse there
  size_t rebuilds = 0;           // overlay rebuilds
};

// Runs stages 3 and 4 on (base, base_to_input, param): moves base vertices
// (positions copied from the input) and rewrites param. Base vertices stay at
// a corner of one of their faces. If `overlay` is given it receives the cut
// of the final param (for update_overlay).
NetSmoothingStats smooth_net(const TriMesh& input, const BaseCharts& charts, TriMesh& base,
                             std::vector<uint32_t>& base_to_input, std::vector<BaryPoint>& param,
                             const NetSmoothingOptions& options, int threads, Overlay* overlay = nullptr);

}  // namespace nmc::detail
