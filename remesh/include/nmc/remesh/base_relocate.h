// Shape post-pass on a finished base domain (between stages 2 and 3 of
// Guskov, Vidimče, Sweldens, Schröder, "Normal Meshes", SIGGRAPH 2000, §3),
// after the edge flips of base_flips.h: each base vertex may move to another
// input vertex inside its 1-ring (the union of its base faces, flattened with
// the MAPS z^a map) when that makes its fan better by the chosen measure.
// Unlike stage 3 (net_smoothing.cpp: the Floater disk centre, kept only if
// the base fits the input no worse) the target here is the base faces' own
// shape or the input area they carry.
#pragma once

#include <cstddef>

#include "nmc/format/status.h"
#include "nmc/remesh/base_domain.h"

namespace nmc {

struct BaseRelocateOptions {
  // Off by default (nmc remesh --base-relocate OBJECTIVE turns it on). Measured (session 9, before = a18c336, nmc remesh
  // --levels 4 [--base-relocate quality], i.e. the quality objective with
  // max_fit_growth 1; rms_rel ×1e-4 / Hausdorff ×1e-3 / non-normal % /
  // flipped faces / self-intersections):
  //   bunny00   1.11 -> 1.09, 2.34 -> 2.58, 0.60 -> 0.38, 0 -> 0, 0 -> 0
  //   armadillo 8.88 -> 8.81, 10.8 -> 11.0, 4.47 -> 3.98, 52 -> 60, 189 -> 175
  //   fandisk   11.3 -> 11.2, 15.5 -> 17.3, 2.56 -> 2.12, 7 -> 4, 37 -> 6
  //   knot1     3.13 -> 2.94, 1.91 -> 1.76, 1.10 -> 0.62, 0 -> 0, 0 -> 0
  //   camel     6.14 -> 5.97, 8.77 -> 10.9, 10.5 -> 10.4, 102 -> 106, 448 -> 348
  //   homer     7.16 -> 7.24, 12.5 -> 11.8, 4.61 -> 4.40, 17 -> 20, 78 -> 80
  //   femur     6.48 -> 6.48, 9.02 -> 9.02, 11.6 -> 11.1, 194 -> 168, 633 -> 535
  //   elephant  9.87 -> 8.66, 17.4 -> 13.1, 6.12 -> 5.47, 43 -> 44, 193 -> 226
  // (geometric-mean RMS -3 %; 1–91 moves a mesh, most candidates refused by
  // the global check). Without the fit test (max_fit_growth 0) camel 7.30,
  // elephant 10.2 (RMS +2 % on average); the area objective: bunny00 1.43,
  // camel 8.17, femur 6.50, knot1 2.95. With the flips' crease guard
  // (both on, the default): fandisk 11.6, camel 5.97 / 311 self-int., femur
  // 6.48 / 395, the rest as above; nmc bench --meshes
  // knot1,femur,homer,fandisk --no-meshopt --draco-levels 7
  // --timing-repeats 1 (BD-rate vs Draco cl7, floor dB): knot1 -56.8 ->
  // -59.8 %, 77.8 -> 78.7; femur -54.9 -> -54.7 %, 69.3 -> 69.3; homer
  // -59.3 -> -60.7 %, 73.9 -> 73.8; fandisk -54.1 -> -56.9 %, 75.1 -> 75.0.
  // But the effect swings by mesh and level (lead, same session, crease guard
  // on, rms_rel off -> on): at 5 levels homer 2.50e-4 -> 3.44e-4 (+38 %),
  // elephant 4.28e-4 -> 3.39e-4 (-21 %), the other six within 5 %; off the
  // development set refined_elephant (44k vertices) 1.42e-4 -> 2.45e-4 at 5
  // levels (Hausdorff 4.2e-3 -> 9.9e-3) and 5.10e-4 -> 5.73e-4 at 4, cactus
  // -7 %, bull and blobby -2 %, bear +2 %. A move that fits the fan's input
  // vertices no worse can still cost the finer levels much; until a move is
  // judged by something closer to the remesh error, it stays an option.
  bool enabled = false;
  enum class Objective {
    kQuality,  // raise the fan's smallest 3D face quality (4√3·area / Σ edge²)
    kArea,     // lower the largest input surface area a fan face carries
    kPlane,    // lower Σ squared distance of the fan's input vertices to their base face's plane
  };
  Objective objective = Objective::kQuality;
  // A move is taken when it improves the objective by this factor (quality:
  // new > min_gain·old; area, plane: new·min_gain < old).
  double min_gain = 1.1;
  // Each new fan triangle keeps at least this share of the ring polygon's
  // area in the z^a chart (the re-expression is affine per face there).
  double min_area_share = 0.02;
  // Adjacent new fan faces keep normal dot >= min_normal_dot (or not less
  // than the old fan's worst pair), so a move does not fold the base.
  double min_normal_dot = 0.5;
  // The base through the new parameterization may fit the fan's input
  // vertices (Σ squared distance, as stage 3 measures) at most this factor
  // worse; 0 = no test. 1 is stage 3's rule.
  double max_fit_growth = 1;
  // Candidate positions per vertex: the fan's input vertices, thinned to at
  // most this many for the area and plane objectives (each costs a
  // re-expression of the fan).
  size_t max_candidates = 96;
  int max_rounds = 4;  // rounds over independent base vertices
};

struct BaseRelocateStats {
  size_t moves = 0;
  size_t candidates = 0;        // moves that passed the local tests
  size_t refused_by_check = 0;  // then undone: the global check got worse
  int rounds = 0;
};

// Moves base vertices of `domain` (see BaseRelocateOptions). Every input
// vertex of the fan keeps its place in the fan's z^a chart and is written in
// barycentrics of the new fan triangle holding it there; the old base
// vertex's input vertex becomes an ordinary point. A round of moves is kept
// only if check_parameterization counts no more flipped, degenerate or
// unchecked input triangles, crossing curves, flipped base faces or curve
// failures than before (bisected otherwise), as for the flips. The curves
// are re-traced and the last snapshot (the base) follows.
Status relocate_base_vertices(const TriMesh& input, BaseDomain& domain, const BaseRelocateOptions& options,
                              BaseRelocateStats* stats = nullptr);

}  // namespace nmc
