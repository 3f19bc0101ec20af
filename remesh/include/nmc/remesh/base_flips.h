// Shape post-pass on a finished base domain (between stages 2 and 3 of
// Guskov, Vidimče, Sweldens, Schröder, "Normal Meshes", SIGGRAPH 2000, §3):
// edge flips of the base mesh that make its triangles rounder without
// changing its vertex set. Long, thin base faces carry most of the
// remesher's error and its missed piercings (issues 4 and 7); the
// simplification cannot avoid them all, since it only chooses collapses.
#pragma once

#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "nmc/format/status.h"
#include "nmc/remesh/base_domain.h"

namespace nmc {

struct BaseFlipOptions {
  // On by default. Measured (session 8, before = bcd19db, nmc remesh --levels
  // 4, rms_rel ×1e-4 / non-normal % / flipped faces / self-intersections):
  //   bunny00   1.05 -> 1.11, 1.09 -> 0.60, 0 -> 0, 0 -> 0
  //   armadillo 8.96 -> 8.87, 5.35 -> 4.47, 70 -> 52, 381 -> 189
  //   fandisk   10.2 -> 11.3, 2.13 -> 2.56, 4 -> 7, 0 -> 37
  //   knot1     7.40 -> 3.13, 2.19 -> 1.10, 11 -> 0, 39 -> 0
  //   camel     6.99 -> 6.14, 11.1 -> 10.5, 98 -> 102, 589 -> 448
  //   homer     9.18 -> 7.16, 6.57 -> 4.61, 44 -> 17, 140 -> 78
  //   femur     8.33 -> 6.48, 11.8 -> 11.6, 171 -> 194, 773 -> 633
  //   elephant  9.71 -> 9.87, 5.67 -> 6.12, 51 -> 43, 236 -> 193
  // nmc bench --meshes knot1,femur,camel,elephant --no-meshopt
  // --draco-levels 7 --base-search-steps 0 (floor dB, BD-rate vs Draco cl7):
  // knot1 62.6 -> 70.1, -45.7 -> -60.5 %; femur 61.6 -> 63.8, -55.2 ->
  // -59.9 %; camel 63.1 -> 64.2, -42.9 -> -56.0 %; elephant 60.3 -> 60.1,
  // -36.9 -> -33.8 %.
  bool enabled = true;
  // Flip base edge (a, c) of faces (a,c,b), (c,a,d) to (b, d) when the smaller
  // 3D quality (4√3·area / Σ edge²) of the two new faces exceeds that of the
  // two old ones by this factor (max–min: each flip raises the local minimum).
  double min_gain = 1.1;
  // The two faces unfolded into one plane must form a quad convex at a and c
  // by this margin: each new face keeps at least this share of the quad's
  // planar area (the re-expression of the input points is affine per new face).
  double min_area_share = 0.02;
  // The new faces' normals must keep dot >= min_normal_dot (or not less than
  // the old pair's), so a flip does not fold the base across a crease.
  double min_normal_dot = 0.5;
  // The flip must not move the base surface away from the input: the RMS
  // distance of the two patches' input vertices to the plane of their base
  // face may grow at most by this factor (0 = no test). Guards creases
  // (fandisk), where the max–min flip would cut a corner off.
  // Measured at 1 (4 levels, rms_rel ×1e-4): fewer flips (4–7 a mesh),
  // fandisk 10.6 and self-intersections 0, but camel 7.87, homer 8.64 (1.5:
  // camel 7.03, fandisk 11.2): off.
  double max_chord_growth = 0;
  // Feature guard: a base edge whose curve runs along a crease of the input
  // is not flipped. A curve point counts as on a crease when the input vertex
  // nearest it has an incident input edge whose two faces' normals have dot
  // < crease_dot; the edge is kept when more than max_crease_share of its
  // curve's length lies between such points (0 = no test). Judged on the
  // curves the flips start from (edges made by a flip are not guarded).
  // Measured (session 9, before = a18c336 without the guard, nmc remesh
  // --levels 4; rms_rel ×1e-4 / non-normal % / flipped / self-intersections;
  // guarded edges): fandisk 11.28 -> 11.19, 2.56 -> 1.97, 7 -> 2, 37 -> 0
  // (10); camel 6.139 -> 6.139, 10.53 -> 10.01, 102 -> 96, 448 -> 415 (11);
  // femur 6.483 -> 6.483, 11.57 -> 10.98, 194 -> 158, 633 -> 483 (181);
  // knot1, homer, elephant unchanged.
  double max_crease_share = 0.5;
  double crease_dot = 0.5;
  int max_rounds = 20;  // rounds of independent flips
};

struct BaseFlipStats {
  size_t flips = 0;
  size_t candidates = 0;             // flips that passed the local tests
  size_t refused_by_check = 0;       // then undone: the global check got worse
  size_t crease_edges = 0;           // base edges the feature guard keeps
  int rounds = 0;
  double min_quality_before = 0, min_quality_after = 0;  // over base faces, 3D
  // The kept flips in the order they were made, each as the base edge (a, c)
  // it removed: replaying them with edge flips on a copy of the old base
  // gives the new one (the simplification's stall flips, base_domain.cpp).
  std::vector<std::pair<uint32_t, uint32_t>> kept;
};

// Flips base edges of `domain` (see BaseFlipOptions), re-expressing every
// input vertex of the two patches in the new pair at the same point of the
// planar quad, so the parameterization stays bijective; a round of flips is
// kept only if check_parameterization counts no more flipped, degenerate or
// unchecked input triangles, crossing curves, flipped base faces or curve
// failures than before (a bad round is bisected). The curves are re-traced
// (compute_curves) and the last snapshot (the base) follows; earlier
// snapshots are untouched (nothing downstream reads them).
Status improve_base_shape(const TriMesh& input, BaseDomain& domain, const BaseFlipOptions& options,
                          BaseFlipStats* stats = nullptr);

// The base edges (a, c), a < c, of `domain` whose curves the feature guard
// keeps (BaseFlipOptions::max_crease_share, crease_dot; the curves as they
// are in `domain`).
std::vector<std::pair<uint32_t, uint32_t>> crease_base_edges(const TriMesh& input, const BaseDomain& domain,
                                                             const BaseFlipOptions& options);

// Smallest 3D quality 4√3·area / Σ edge² over the faces of `base`.
double min_face_quality(const TriMesh& base);

}  // namespace nmc
