// The input mesh cut along the net of curves into one patch per base face
// (Guskov et al., "Normal Meshes", SIGGRAPH 2000, §3: "These curves define a
// network of triangular shaped patches corresponding to the base domain
// triangles"). Every patch is a planar triangulation of the reference
// triangle of its base face (param_charts.h) whose vertices carry their 3D
// position on the input surface: input vertices inside the face, and the
// points where input edges cross the base edges (the curves). Cutting changes
// no geometry: a cut point lies on its input edge. Internal to nmc_remesh.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

#include "nmc/codec/mesh.h"
#include "nmc/remesh/base_domain.h"
#include "param_charts.h"

namespace nmc::detail {

struct Patch {
  std::vector<Vec2> uv;                      // reference coordinates of the base face
  std::vector<Vec3> pos;                     // position on the input surface
  std::vector<uint32_t> input_vertex;        // input vertex, or UINT32_MAX for a cut point
  std::vector<uint8_t> on_boundary;          // 1 on the face's boundary (fixed in Floater solves)
  std::vector<uint64_t> key;                 // shared by the copies of one point in neighbouring patches
  std::vector<std::array<uint32_t, 3>> tris;  // counter-clockwise in uv when the map is valid
  std::vector<uint32_t> tri_input;            // input triangle each piece comes from

  // Point-location grid over the reference triangle's box (built by build_grid).
  int gw = 0, gh = 0;
  double cell = 1;
  std::vector<uint32_t> cell_start, cell_items;
  std::vector<std::array<int, 2>> piece_cell;  // per piece: its lowest (column, row) of cells
};

// Base vertices carrying weight in a parameter point, sorted.
struct Support {
  uint32_t v[3];
  int n = 0;
  bool contains(uint32_t x) const { return (n > 0 && v[0] == x) || (n > 1 && v[1] == x) || (n > 2 && v[2] == x); }
};

// Where an input edge meets the net.
struct Crossing {
  double t;     // along the edge from its lower-numbered end
  BaryPoint p;  // on a base edge
};

struct OverlayTopology;  // the input's edges and vertex-triangle incidence (param_overlay.cpp)

struct Overlay {
  std::vector<Patch> patches;  // one per base face
  size_t cut_edges = 0;        // input edges crossing the net
  size_t broken_edges = 0;     // input edges with no chart holding both ends (their triangles dropped)
  size_t dropped_triangles = 0;
  size_t inverted_pieces = 0;  // pieces with negative area in the parameter plane (after build_grids)

  // The cut as update_overlay needs it: everything of an input triangle
  // depends only on its own vertices' parameters, so a change of some
  // parameters re-cuts only the patches their triangles reach.
  const TriMesh* input = nullptr;
  const BaseCharts* charts = nullptr;
  std::shared_ptr<const OverlayTopology> topology;
  std::vector<BaryPoint> param;             // as given
  std::vector<BaryPoint> clean_param;       // tiny barycentrics cleared
  std::vector<Support> support;             // of clean_param
  std::vector<uint8_t> edge_state;          // per input edge: 0 inside one face, 1 cut, 2 broken
  std::vector<std::vector<Crossing>> crossings;  // per input edge, by t
  std::vector<std::vector<uint32_t>> reach;  // per input triangle: base faces it is cut into (sorted)
  std::vector<uint8_t> dropped;             // per input triangle: no piece anywhere
  std::vector<std::vector<uint32_t>> members;  // per patch: input triangles reaching it (sorted)
  std::vector<std::vector<uint8_t>> made_piece;  // per patch, per member: it left a piece there
};

// Cuts the input along the net defined by `param` (one BaryPoint per input
// vertex, base vertices at corners). `input` and `charts` must outlive the
// result. The patches are cut in parallel on `threads` threads; the result
// does not depend on the thread count.
Overlay build_overlay(const TriMesh& input, const BaseCharts& charts, const std::vector<BaryPoint>& param,
                      int threads = 1);

// Re-cuts `overlay` (from build_overlay or update_overlay) for new parameters:
// the patches reached by the triangles of the vertices whose parameter
// changed are cut again. The result equals build_overlay(param) (point keys
// aside, which only identify points). Grids are not rebuilt.
void update_overlay(Overlay& overlay, const std::vector<BaryPoint>& param, int threads = 1);

// (Re)builds every patch's point-location grid; call after changing uv.
void build_grids(Overlay& overlay);

// A point of the input surface found from a parameter point.
struct SurfaceHit {
  Vec3 point;
  uint32_t face = 0, tri = 0;  // base face (patch) and piece
  double bary[3] = {1, 0, 0};  // in the piece
  bool inside = false;         // false: outside every piece, clamped to the nearest one found
};

// Locates uv (reference coordinates of base face f) in f's patch.
SurfaceHit locate(const Overlay& overlay, uint32_t f, const Vec2& uv);
// The surface point of a parameter point.
SurfaceHit surface_point(const Overlay& overlay, const BaryPoint& p);

// Calls visit(t) once for every piece t of `patch` in a grid cell that
// [lo, hi] overlaps, in no particular order (each piece is reported in the
// first such cell it occupies).
template <typename Visit>
void for_pieces_in_box(const Patch& pa, const Vec2& lo, const Vec2& hi, Visit visit) {
  if (pa.tris.empty()) return;
  auto column = [&](double x) { return std::clamp(int(std::floor(x / pa.cell)), 0, pa.gw - 1); };
  auto row = [&](double y) { return std::clamp(int(std::floor(y / pa.cell)), 0, pa.gh - 1); };
  const int i0 = column(lo.x), i1 = column(hi.x), j0 = row(lo.y), j1 = row(hi.y);
  for (int j = j0; j <= j1; ++j)
    for (int i = i0; i <= i1; ++i) {
      const size_t k = size_t(j) * pa.gw + i;
      for (uint32_t m = pa.cell_start[k]; m < pa.cell_start[k + 1]; ++m) {
        const uint32_t t = pa.cell_items[m];
        const auto& c = pa.piece_cell[t];
        if (std::max(c[0], i0) == i && std::max(c[1], j0) == j) visit(t);
      }
    }
}

}  // namespace nmc::detail
