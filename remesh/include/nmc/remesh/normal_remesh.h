// The normal remesher, part 2: from a closed input mesh and its global
// parameterization over a base domain, build the semi-regular NORMAL mesh of
// Guskov, Vidimče, Sweldens, Schröder, "Normal Meshes" (SIGGRAPH 2000), §3
// stages 5–7: a Floater parameterization of every patch, piercing with the
// modified Butterfly predictor and the coarse-level normal, the aperture test,
// the parametric-midpoint fallback, and quadrisection in the parameter plane.
//
// Output numbering is the codec's (nmc/codec/hierarchy.h): base vertices first,
// then level by level, the vertex made on level-j edge e at index V_j + e. OBJ,
// OFF and PLY keep that order, so a written remesh can be read back and fed to
// the encoder as an already remeshed normal mesh (with the base vertex count).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "nmc/codec/hierarchy.h"
#include "nmc/codec/transform.h"
#include "nmc/codec/mesh.h"
#include "nmc/format/status.h"
#include "nmc/remesh/base_domain.h"
#include "nmc/remesh/base_flips.h"
#include "nmc/remesh/base_relocate.h"
#include "nmc/remesh/base_split.h"

namespace nmc {

// After stage 7: the finest level (or the finest `levels` levels jointly)
// fitted to the input in the least-squares sense (remesh/src/finest_fit.h,
// multilevel_fit.h). Every fitted vertex moves only along its own frame
// normal, so its detail's normal part changes and nothing else: the mesh stays
// a normal mesh (with one level, no other vertex's prediction moves).
struct FinestFitOptions {
  // On in the encoder (EncodeMeshOptions); was off in nmc remesh for its cost.
  // Measured (session 17, nmc remesh --report against off, dev set): RMS÷diag
  // at 4 levels 10-26 % lower (bunny00 1.11e-4 -> 8.19e-5, knot1 3.13e-4 ->
  // 2.43e-4, femur 6.49e-4 -> 5.78e-4), at 5 levels 9-24 % (bunny00 3.55e-5
  // -> 2.70e-5, fandisk 4.35e-4 -> 3.67e-4, camel 2.39e-4 -> 2.10e-4, femur
  // 3.37e-4 -> 3.08e-4); Hausdorff, flipped faces and intersecting pairs
  // never higher (5 levels fandisk 32 -> 7 pairs, camel 1479 -> 1397, femur
  // flips 563 -> 556). Cost: about 5M closest-point queries on bear_loop at 5
  // levels (448k finest faces): 6.3 s CPU, 4.8 s wall on 2 threads (load 3.5;
  // was 11 s CPU), against issue 4's 10 s for the whole 5-level remesh.
  // On in nmc remesh too since session 21, with one outer iteration, once
  // the lazy simplification (BaseDomainOptions::lazy_legality) made room:
  // bear_loop to 5 levels 6.97 s without the fit, 9.74 s with it (wall,
  // idle machine, no --report). RMS÷diag then (nmc remesh --levels 4, dev
  // set) bunny00 8.9e-5, knot1 1.73e-4, camel 1.82e-4, homer 1.74e-4: see
  // docs/remesh-results.md.
  bool enabled = true;
  // Tikhonov weight on the offsets, relative to each vertex's own data term
  // (the diagonal of the normal equations). Measured at 4 levels (nmc remesh):
  // knot1 RMS/diag 3.13e-4 unfitted, 2.53e-4 at 0.05, 2.32e-4 at 0.5 and 1,
  // 2.43e-4 at 2; fandisk, homer, camel about 5 % above 0.5's RMS at 2. The
  // default is 2 for the rate (session 10, full nmc bench, 0.5 -> 2): average
  // BD-rate vs draco-cl7 -60.5 -> -60.7 %, smaller than Draco from 50 to 75 dB
  // on 3 -> 4 of 8 meshes; at 5 levels the stiffer fit spends fewer bits on
  // the finest coefficients (camel, 144 base vertices: 10.34 -> 9.14 bpv at 75 dB).
  double lambda = 2;
  // Each re-finds the closest points. 1 measured (session 17, nmc remesh
  // --finest-fit --fit-iterations 1, dev set): RMS÷diag within 0.5 % of 2's
  // at 4 and 5 levels (femur 4 levels 5.80e-4 against 5.78e-4, camel 5
  // levels 2.09e-4 against 2.10e-4), the fit's cost on bear_loop 5 levels
  // 3.0 s CPU, 2.9 s wall. Not measured with the coder, which keeps 2
  // (EncodeMeshOptions); nmc remesh takes 1 for its speed.
  int outer_iterations = 1;
  int cg_max_iterations = 200;
  double cg_tolerance = 1e-6;  // relative residual of the normal equations
  // |offset| <= max_offset times half the parent edge (about the vertex's own edge length).
  double max_offset = 0.1;
  // Also move the vertices adaptive refinement left at their Butterfly point
  // (zero details that then cost the coder bits).
  bool include_stopped = false;
  // Offsets on faces that come to intersect another face (a pair the unfitted
  // mesh does not have) go back to 0 (up to 3 passes of the CGAL test).
  bool no_new_intersections = true;
  // Levels fitted jointly, the finest ones (1: the finest only; more: the
  // offsets of the finest `levels` levels solved together, each output
  // position linear in all of them with the frames frozen, remesh/src/multilevel_fit.h).
  int levels = 1;
  // Tikhonov weight of the coarser fitted levels' offsets (like `lambda`).
  // Measured at two levels (session 13, nmc bench --base-search-steps 0,
  // knot1/femur/elephant): 0.5 against 2 raises the floors by 0.15/0.10/0.28
  // dB and knot1 needs 7.34 instead of 7.65 bpv for 70 dB; 8 is worse than 2.
  double coarser_lambda = 0.5;
  // The joint fit (levels > 1) only on normal meshes of at most this many
  // levels; a deeper one fits its finest level alone (0: no limit). The
  // encoder uses 4: its 5-level streams got larger at high rates with two
  // levels fitted (session 13, nmc bench, full development set: bpv at 75 dB
  // homer 15.37 -> 16.36, knot1 18.45 -> 18.87; fandisk BD-rate -53.7 ->
  // -53.3 %), its 4-level ones smaller (elephant 35.52 -> 34.30).
  int joint_max_levels = 0;
  // Share of the input-to-output term in the symmetric distance (the rest is
  // output to input).
  double input_weight = 0.5;
};

// After stage 7, on the finest level (and with coarse_levels on the levels
// before it): new vertices beside faces facing against the input (or in
// intersecting pairs) moved to other points of the input
// (remesh/src/finest_untangle.h). Measured (session 15, nmc remesh
// --report, development set at 4 and 5 levels against off; intersections
// off): flipped faces fewer on 11 of 16 (4 levels armadillo 51 -> 46, camel 93 -> 87, homer 17 ->
// 16, femur 157 -> 141, elephant 43 -> 41; 5 levels armadillo 159 -> 147,
// fandisk 13 -> 9, camel 256 -> 247, homer 78 -> 74, femur 623 -> 591,
// elephant 112 -> 104, bunny00 5 -> 4; fandisk 4 levels 2, bunny00/knot1 0),
// self-intersecting pairs never more (5 levels fandisk 77 -> 66, elephant
// 497 -> 457, femur 2863 -> 2840), Hausdorff unchanged on all 16, RMS÷diag
// at most +0.18 % (homer 5 levels; camel 5 levels +0.16 %, armadillo 5
// levels -0.21 %). Without max_deviation femur's 5-level RMS rose 3.3 %
// (623 -> 577 flips), without max_shift too 1.9 % (557 flips). About a third
// of the flipped faces have a flipped level-(L−1) parent (4 levels 14 of 51,
// 24 of 93, 41 of 155; femur 5 levels 177 of 623): a finest-level pass cannot
// reach 0. On by default; the encoder's tries leave it off (not measured with
// the coder).
struct FinestUntangleOptions {
  int sweeps = 4;              // 0 = off
  // Also vertices beside intersecting pairs (issue 4): one test of the whole
  // finest level first (manifold_self_intersections.h, 2 threads), then each
  // move's pairs near it. Measured (session 16, nmc remesh --report, dev set
  // at 4 and 5 levels, with max_shift and max_deviation, against off):
  // intersecting pairs fewer on all 12 with any (4 levels armadillo 189 ->
  // 165, camel 384 -> 372, homer 60 -> 54, femur 433 -> 323, elephant 193 ->
  // 170; 5 levels bunny00 12 -> 0, armadillo 879 -> 793, fandisk 66 -> 61,
  // camel 1602 -> 1517, homer 549 -> 531, femur 2840 -> 2518, elephant 457 ->
  // 400), flipped faces never more (fewer on 5: 4 levels femur 141 -> 140,
  // elephant 41 -> 40; 5 levels armadillo 147 -> 146, camel 247 -> 244, femur
  // 591 -> 586), Hausdorff unchanged on all 16, RMS÷diag at most
  // +0.09 % (elephant 5 levels; armadillo 5 levels -0.15 %), non-normal share
  // +0.01 to +0.06 points. Cost on bear_loop (55k vertices) at 5 levels:
  // whole-level test 0.6 s CPU (was 0.8 s with CGAL's Surface_mesh), the
  // near-pair tests 0.1 s (were 1.0 s); the whole run 19.7 -> 20.1-20.4 s
  // user against off (load 8-10 on 2 cores; pairs 447 -> 422, flips 51, RMS
  // and Hausdorff unchanged). On by default.
  bool intersections = true;
  int cluster_rounds = 3;      // joint smoothing rounds of the clusters still facing against it (0: none)
  // A single vertex's move ends within max_shift·|a − c| of where stage 7 put
  // it (0: no bound). Not the normal-line moves (normal_bound bounds those).
  double max_shift = 0.25;
  // A move may leave no face centroid around it farther from the input than
  // the farthest was or max_deviation·|a − c| (0: no bound; a cluster: its
  // mean |a − c|). Tangential moves across a ridge cut it off. Not the
  // normal-line moves (normal_bound bounds their vertices instead).
  double max_deviation = 0.1;
  // Also after the stage 7 of each of the `coarse_levels` levels before the
  // finest (their new vertices against the flips of their child faces, before
  // the next level is pierced, so the finer Butterfly points and normals
  // follow the moved vertices): a flipped level-(L−1) parent leaves its
  // children flipped, which no finest-level move reaches. 0 = finest only.
  // Default 1 (level L−1, whose flipped faces leave their finest children
  // flipped), measured with planar_rings 1 (session 16, nmc remesh --report,
  // dev set at 4 and 5 levels, against 99e10c6): flipped faces fewer on 9 of
  // 16, never more (4 levels armadillo 46 -> 43, camel 87 -> 86, femur 141 ->
  // 137, elephant 41 -> 39; 5 levels armadillo 147 -> 136, fandisk 9 -> 5,
  // camel 247 -> 244, femur 591 -> 568, elephant 104 -> 103), pairs never
  // more (4 levels femur 433 -> 429, elephant 193 -> 185; 5 levels armadillo
  // 879 -> 848, fandisk 66 -> 35, camel 1602 -> 1588, femur 2840 -> 2726,
  // elephant 457 -> 451), Hausdorff unchanged, RMS never more than +0.01 %
  // (armadillo 4 levels -0.7 %), non-normal % at most +0.06 (femur 4 levels
  // 10.09 -> 10.15). The finer levels it changes are not guarded: without
  // planar_rings (1 against 0) armadillo 5 levels pairs 879 -> 894; all
  // levels (10) 4 levels elephant pairs 193 -> 200, 5 levels elephant flips
  // 104 -> 111, pairs 457 -> 527, RMS +10 %. Over the warped sphere with
  // stages 3-5 off (test_normal_remesh) 3 takes flips 17 -> 10 (flipped
  // parents 7 -> 1), pairs 237 -> 159.
  int coarse_levels = 1;
  // Then the new vertices of the faces still facing against the input and
  // those within planar_rings − 1 rings of them are re-placed, cluster by
  // cluster, by a Tutte solve in the plane normal to the input there, the
  // rest fixed, lifted back onto the input along that normal; kept where
  // fewer faces face against it, no pair is new and the deviation bound
  // holds (0: off). Measured (session 16, dev set, --untangle-planar-rings 1
  // against 0): flipped faces fewer on 7 of 16, never more (4 levels femur
  // 141 -> 137, armadillo 46 -> 45, camel 87 -> 86, elephant 41 -> 40; 5
  // levels femur 591 -> 582, armadillo 147 -> 145, camel 247 -> 245), pairs
  // never more (femur 433 -> 430, 2840 -> 2828; armadillo 5 levels 879 ->
  // 875; camel 1602 -> 1594), Hausdorff unchanged, RMS at most +0.03 %
  // (armadillo 5 levels), non-normal % at most +0.01. With 2 (one more ring)
  // femur 4 levels stays at 141: over the larger clusters the input is no
  // height field over one plane. No generated test shape triggers it (warped
  // ellipsoids, 4 and 5 levels): only the invariant tests cover it.
  int planar_rings = 1;
  // A single vertex also tries the other hits of its own normal line (it
  // stays normal if it takes one). Off: no flipped face fewer on the dev set
  // (session 16), pairs 4 levels femur 433 -> 430, else unchanged.
  bool line_hits = false;
  // Off-surface moves that keep a vertex normal (issue 4): a new vertex at
  // its Butterfly point pr.s (detail 0) or anywhere on its normal line
  // s + t·n is a normal vertex. With normal_bound > 0 (the bound D) the
  // finest level's sweeps run a second time after the first has run out
  // (every kept move lowers the faces against the input or the pairs around
  // it and adds no pair, so the second ends with no more of either), now
  // with: first in each sweep, for r = 0, 1, ..., zero_detail_rings, every
  // connected cluster of the new vertices of the faces facing against the
  // input grown by r rings jointly to its Butterfly points (the Butterfly
  // subdivision of the coarser level there), else to half its offsets; and
  // each single vertex also trying its Butterfly point, half its offset and
  // its line's point nearest the input. A moved vertex must end within
  // normal_bound·|a − c| of the input (unbounded, the older repair's
  // Butterfly points stood 4 % of the diagonal off the surface); not where
  // the aperture rejected a hit, nor on a level with κ = 0 (as
  // finest_line_tolerance). 0 = off.
  // Measured (session 17, /tmp/m17/measure.sh: nmc remesh --report, dev set
  // at 4 and 5 levels, base 1d0e7bd against 0.1 with zero_detail_rings 2;
  // flipped / pairs): 4 levels armadillo 40/146 -> 35/125, camel 86/348 ->
  // 83/300, femur 135/325 -> 124/293, elephant 38/170 -> 38/161; 5 levels
  // bunny00 4/0 -> 3/0, armadillo 134/749 -> 126/585, fandisk 5/32 -> 5/25,
  // camel 240/1479 -> 230/1281, homer 73/524 -> 70/458, femur 563/2409 ->
  // 519/2027, elephant 101/379 -> 97/319; the rest unchanged. Hausdorff never
  // more (armadillo 4 levels 1.092e-2 -> 1.087e-2, homer 5 levels 7.18e-3 ->
  // 7.13e-3), RMS at most +0.34 % (camel 5 levels), non-normal share -0.09
  // to 0 points. zero_detail_rings 1: femur 4 levels 126 flips, 0 (the
  // flipped faces' vertices only, session 17's first version, with 1 ring):
  // 4 levels armadillo 36, femur 130; 5 levels femur 530, elephant 99 (RMS
  // +0.4 %). Bound 0.15 (rings 1): 4 levels armadillo 32, camel 81, femur
  // 124, 5 levels femur 524, camel 231, but femur RMS +1 to +1.5 %,
  // armadillo 5 levels Hausdorff +1 %; 0.25: 4 levels armadillo 27, femur
  // 119, camel 74, but armadillo Hausdorff 1.09e-2 -> 1.29e-2, RMS +2.5 %.
  // Run alone (no first round) 0.25 took elephant 38 -> 39 flips. Also
  // tried: cluster fractions 0, 0.25, 0.5, 0.75 (femur 130 -> 129, else the
  // same); a cluster vertex whose Butterfly point is past the bound at its
  // line's point nearest the input (camel 83 -> 84).
  double normal_bound = 0.1;
  int zero_detail_rings = 2;
  // With normal_bound: also on the coarse_levels levels before the finest
  // (off: the finest only). Their finer levels are not guarded. Measured
  // (session 17, the defaults against --untangle-normal-coarse; flipped /
  // pairs): 4 levels femur 124/293 -> 120/269, homer 16/54 -> 15/48,
  // elephant 38/161 -> 37/163, armadillo pairs 125 -> 123; but 5 levels femur
  // 519/2027 -> 553/2157, elephant 97 -> 101 flips (RMS +5.6 %), armadillo
  // 126/585 -> 127/598 (camel 230/1281 -> 221/1240, homer 70 -> 69).
  bool normal_coarse = false;
  // With normal_bound: also every finest vertex still non-normal and beside
  // no face facing against the input tries its normal line's point nearest
  // the input, then its Butterfly point, within the bound (it becomes normal
  // if no face around it turns against the input and no pair is new): trades
  // interpolation for normality. Off. Measured (session 17, 4 levels, the
  // defaults against --untangle-normalize-rest): non-normal % falls 0.05-0.59
  // points (camel 9.54 -> 8.99, femur 10.12 -> 9.53, homer 4.33 -> 3.99,
  // elephant 5.92 -> 5.64, armadillo 4.21 -> 3.97), flips and pairs the same,
  // but RMS camel +3.5 %, homer +7.7 %, armadillo +1.1 %, homer Hausdorff
  // 1.25e-2 -> 1.39e-2 (bunny00 2.34e-3 -> 1.99e-3).
  bool normalize_rest = false;
};

struct NormalRemeshOptions {
  int levels = 4;  // uniform quadrisection levels L (>= 0)
  // Aperture κ per level j (the vertices made on level-j edges); a value >= 1
  // accepts every hit inside the two patches. Levels past the end use the last
  // value. Empty = the default schedule: 0.3, 0.5, 0.7 on levels 0–2, then
  // accept-all, and accept-all on the finest level (measured against [NM]'s
  // 0.2-then-accept-all in docs/remesh-results.md: fewer non-normal vertices
  // at the same error with this parameterization).
  std::vector<double> kappa;
  bool naive = false;   // subdivide the base and shoot each line at the whole mesh (no parameterization)
  int base_bits = 14;   // base positions quantized on this grid over the input's box (0 = keep exact)
  // Stage 6 fallback: a vertex failing the piercing whose parametric
  // midpoint's surface point stands far off the edge's 3D midpoint (where
  // the parameterization stretches) goes to the point of the two faces'
  // region nearest that 3D midpoint, its parameter with it. Off by default:
  // at 4 levels on the dev set flipped faces -8 %, self-intersections -17 %,
  // RMS unchanged on average (knot1 -11 %, homer +6 %), piercing up to 2x slower.
  bool closest_midpoint = false;
  // Stage 6 on the finest levels: a vertex made on one of the last
  // `naive_finest_levels` levels whose line meets neither of its two patches
  // takes the line's hit nearest its Butterfly point anywhere on the input,
  // if that lies within naive_reach·|a − c| of it along the line — [NM] §3:
  // "On the very fine levels of the hierarchy ... one can often simply use a
  // naive piercing procedure without parameter adjustment". Its parameter
  // stays the parametric midpoint (on the finest level nothing finer reads
  // it); the stage-7 checks still see its 3D position and revert it first.
  // Most misses come from thin diamonds (docs/remesh-results.md): the hit
  // lies a few percent of the edge beside the two patches in the plane.
  int naive_finest_levels = 1;
  double naive_reach = 0.25;
  // Stage 7 on the finest level: a vertex still non-normal after the checks
  // and the flip repair (not one whose hit the aperture rejected; none where
  // κ = 0) goes to the point of its normal line s + t·n nearest
  // the input (alternating projections from its fallback point) — a normal
  // vertex off the surface — if that point lies within
  // finest_line_tolerance·|a − c| of the input and no more child faces
  // around it face against the input; moves that make two finest faces
  // intersect are put back. 0 = off. Most candidates are refused by the
  // facing test: over thin diamonds the line runs beside the child faces.
  // Measured (session 14, nmc remesh, development set at 4 and 5 levels,
  // 0 -> 0.05 with finest_line_max_shift 1): non-normal % lower on 15 of the
  // 16 (camel 4 levels 10.07 -> 9.57, femur 5 levels 7.11 -> 6.45), flipped
  // faces and self-intersecting pairs never more; RMS÷diag lower on 8, at
  // most +0.17 % (femur 4 levels 6.483e-4 -> 6.495e-4, homer 5 levels
  // 2.502e-4 -> 2.506e-4, camel 5 levels +0.10 %; armadillo 4 levels -1.9 %,
  // femur 5 levels -1.2 %); 0.02: at most +0.15 % (homer 5 levels), femur
  // 5 levels -0.57 %, a few more non-normal. On by default (0.05) since
  // session 14 for these gains; its one cost: armadillo's Hausdorff at 4
  // levels grows 1.078e-2 -> 1.083e-2 (+0.44 %, output -> input; input ->
  // output falls 22 %), with any finest_line_max_shift (0.25, 0.5, 1 or
  // none), and 0.02 the same. The encoder turns it off for its tries
  // (encode_mesh.h: the coder gained nothing from it). Time
  // is no longer the reason: the intersection guard tests only faces near
  // the moved vertices (NewIntersections), at --levels 5 0.17 s CPU on
  // refined_elephant (44.5k vertices), 0.11 s on bear_loop (55k; testing the
  // whole finest level took 3.1 / 3.5 s).
  double finest_line_tolerance = 0.05;
  // With finest_line_tolerance: the point found must also lie within
  // finest_line_max_shift·|a − c| of the vertex's fallback position (0 = no
  // bound). Without it the projections can end several edges away, where the
  // line passes a part of the input far from the vertex's own, and the faces
  // around the vertex then span the gap: at 5 levels homer's RMS÷diag
  // 2.502e-4 (off) -> 2.841e-4 (+13.5 %, Hausdorff 7.18e-3 -> 9.78e-3; the
  // harm from 3 vertices moved 3.3 to 4.6 |a − c|), with the bound 2.506e-4
  // (Hausdorff 7.18e-3); 2, 1.5 and 1 the same, 0.5 2.504e-4 with fewer moves.
  double finest_line_max_shift = 1;
  // Stage 7 on the finest level: also revert a normal vertex whose child face
  // folds in the parameter plane. Off: nothing reads the finest level's
  // parameters, and the 3D check (a child facing against the input) stays.
  bool finest_fold_check = false;
  // Stage 7 on the finest level: a normal vertex beside a child face facing
  // against the input stays normal if going back to its parametric midpoint
  // (or the other surface points repair_flips tries) would leave more faces
  // around it facing against the input. Off by default: at 4 levels
  // non-normal % / flipped / self-intersecting pairs femur 11.57/194/633 ->
  // 10.48/155/922, elephant 6.12/43/193 -> 5.57/34/283, camel 10.53/102/448 ->
  // 9.54/94/598, homer 4.61/17/78 -> 4.26/18/73, RMS within -0.5 %.
  bool finest_revert_must_help = false;
  bool floater = true;  // stage 5: re-solve each patch's interior with Floater weights (boundary fixed)
  // Stage 7 as [NM] §3 has it (remesh/src/patch_resolve.h): after a level
  // (not the finest) the parameterization is re-solved so that each new
  // vertex's parameter is its side's parametric midpoint — the input carried
  // by the piecewise linear map of each child face onto the face with its
  // corners at the midpoints, the patches re-cut, the interior re-solved with
  // Floater weights (after level 0: each re-cut patch, boundary fixed; after
  // deeper levels: the input vertices inside each level face) — so the next
  // level's curves run straight between midpoints in the re-solved chart.
  // Off: the quadrisection is drawn through u(q) in the old chart (the
  // simplification named at the top of normal_remesh.cpp). Ignored with
  // adaptive_tolerance > 0. Off by default: measured worse. `nmc remesh
  // corpus/M.off o.obj --levels 4 [--resolve-patches] --report r.json`,
  // non-normal % / RMS÷diag / flipped / self-intersecting pairs, base ->
  // on: bunny00 0.59/1.111e-4/0/0 -> 0.57/1.111e-4/1/7, armadillo
  // 4.19/8.70e-4/46/189 -> 4.47/8.82e-4/48/172, fandisk 1.86/1.117e-3/2/0 ->
  // 1.58/1.105e-3/1/0, knot1 1.10/3.13e-4/0/0 -> 1.10/3.16e-4/0/0, camel
  // 9.58/6.12e-4/87/384 -> 9.75/6.13e-4/64/295, homer 4.31/7.12e-4/16/60 ->
  // 4.77/7.10e-4/32/137, femur 10.09/6.49e-4/141/433 -> 10.75/6.50e-4/199/1250,
  // elephant 5.87/9.84e-4/41/193 -> 6.06/1.045e-3/42/160. At 5 levels (base:
  // docs/remesh-results.md) armadillo 2.61 -> 3.14 %, fandisk 0.95 -> 0.84 %,
  // knot1 0.43 -> 0.43 %, camel 5.25 -> 5.42 %, homer 2.47 -> 2.76 %, femur
  // 6.48 -> 7.19 % (flipped 591 -> 898, pairs 2840 -> 8300), elephant 3.16 ->
  // 3.22 %. bunny00 at 5 levels 16.2 -> 16.6 s user (the re-solves 0.8 s).
  // The re-cut alone costs: with the targets left at u(q) (nothing moved,
  // re-cut from the Floater-solved uv) femur 10.11 % / 152 flipped / 655
  // pairs. Tried: re-solving on every level (resolve_max_level_ratio 100,
  // an earlier variant) femur 13.13 % / 315 / 2452, elephant 6.19 %;
  // resolve_arc_length (below) at 4 levels bunny00 0.55 %, armadillo 4.52 %,
  // fandisk 1.74 %, knot1 1.18 %, camel 9.94 %, homer 4.67 %, femur 10.98 %,
  // elephant 5.73 % with RMS 9.84e-4 -> 1.456e-3.
  bool resolve_patches = false;
  // resolve_patches re-solves after level j only while level j+1 has at most
  // this many vertices per input vertex: finer, a level face holds few or no
  // input vertices, and moving the input vertices bends the map inside input
  // triangles larger than the level faces (femur on every level: above).
  double resolve_max_level_ratio = 0.25;
  // resolve_patches on level 0: the points of each base edge's new curve are
  // spread along the edge by 3D arc length along each half (corner to the new
  // vertex), not by their parameter in the old chart (off; figures above).
  bool resolve_arc_length = false;
  // Error-driven adaptive refinement (0 = uniform). Where the three vertices
  // made on a level-j face's edges (j >= 1) all land within this distance of
  // their Butterfly points — relative to the input's bounding-box diagonal —
  // the surface over that face is taken as within tolerance: refinement
  // stops there, and every finer vertex inside it is the Butterfly point with
  // a zero detail (no piercing). The connectivity stays uniform to `levels`,
  // so the codec needs nothing new: a stopped region costs it only the
  // zerotree's insignificance symbols.
  double adaptive_tolerance = 0;
  FinestUntangleOptions finest_untangle;  // stage 7's last step, before finest_fit
  FinestFitOptions finest_fit;  // after stage 7
  int threads = 2;      // OpenMP threads (the output does not depend on it)
  // Before stage 3, in remesh_over_base_domain (and nmc remesh): base edge
  // splits where a face carries too much of the input (nmc/remesh/base_split.h;
  // off by default; before the flips unless base_split.after_flips),
  BaseSplitOptions base_split;
  // edge flips of the base mesh that make its faces rounder (nmc/remesh/base_flips.h).
  BaseFlipOptions base_flips;
  // Then base-vertex relocation (nmc/remesh/base_relocate.h; off by default).
  BaseRelocateOptions base_relocate;
  // Stages 3 and 4 before the patches are cut (remesh/src/net_smoothing.h).
  struct Net {
    bool reposition = true;     // stage 3: base vertices to the centre of their 1-ring's disk map
    bool smooth_curves = true;  // stage 4: re-solve each base edge's diamond, straightening its curve
    double min_fan_area_fraction = 0.25;  // stage 3 keeps every fan triangle this share of its disk wedge
    // Stage 4: a diamond holding inverted pieces is re-solved whenever that
    // leaves fewer of them, even if the base then fits its input vertices
    // worse. Off by default: fewer non-normal vertices and flips on 7 of 8
    // dev meshes, but RMS x2 on armadillo (docs/remesh-results.md).
    bool resolve_folded = false;
  } net;
};

struct NormalRemeshResult {
  NormalMesh mesh;                  // base (quantized) + details[j][e] in the frame (n, t1, t2)
  std::vector<Vec3> finest_points;  // V_L points in the codec's order
  std::vector<Face> finest_faces;   // faces of level L
  std::vector<uint8_t> non_normal;  // per vertex: 1 if its detail has tangential parts
  size_t non_normal_count = 0;
  size_t flipped_faces = 0;  // level-L faces whose normal opposes the input's at the closest point
  size_t no_hit = 0, rejected_aperture = 0, rejected_fold = 0;  // why vertices are non-normal
  // FinestUntangleOptions: finest vertices moved; flipped finest faces
  // before it and how many of them have a flipped level-(L−1) parent.
  size_t untangle_moved = 0, untangle_flipped_before = 0, untangle_parent_flipped = 0;
  // FinestUntangleOptions::coarse_levels: vertices of the coarser levels
  // moved; their child faces facing against the input before and after (sums).
  size_t untangle_coarse_moved = 0, untangle_coarse_flipped_before = 0, untangle_coarse_flipped_after = 0;
  // FinestUntangleOptions::normal_bound, all levels untangled: clusters moved
  // along their normal lines, single moves to a normal-line point off the
  // surface; normalize_rest: finest vertices made normal beside no flip.
  size_t untangle_zero_detail_moves = 0, untangle_normal_line_moves = 0, untangle_normalized = 0;
  size_t line_fallbacks = 0;  // finest vertices moved onto their normal line (finest_line_tolerance)
  // resolve_patches, summed over the levels re-solved: input vertices
  // re-solved with Floater weights, located in no child face (clamped), and
  // overlay pieces of non-positive area after the last re-cut.
  size_t resolve_free = 0, resolve_unlocated = 0, resolve_inverted_pieces = 0;
  size_t naive_hits = 0;  // misses pierced naively on the finest levels (naive_finest_levels), before stage-7 checks
  size_t net_moved_vertices = 0, net_reverted = 0;  // stage 3 moves; stage 3/4 regions put back
  std::vector<size_t> non_normal_per_level;  // [j]: non-normal vertices made on level-j edges
  // [j]: the reasons above per level (a vertex reverted by stage 7 counts as rejected_fold).
  std::vector<size_t> no_hit_per_level, rejected_aperture_per_level, rejected_fold_per_level, naive_hits_per_level;
  // FinestFitOptions: vertices moved, offsets cut to the bound, offsets
  // reverted to 0 because a face turned, and the mean |offset| / diagonal.
  size_t fit_moved = 0, fit_clamped = 0, fit_reverted = 0;
  double fit_mean_offset = 0;
  size_t stopped_vertices = 0;  // adaptive refinement: vertices left at their Butterfly point, not pierced
  std::vector<std::pair<std::string, double>> stage_seconds;

  TriMesh finest_mesh() const { return TriMesh{finest_points, finest_faces}; }
};

// The κ used for the vertices made on level-j edges.
double aperture_for_level(const NormalRemeshOptions& options, int j);

// Builds the normal mesh of `input` over `domain` (from build_base_domain).
StatusOr<NormalRemeshResult> remesh_normal(const TriMesh& input, const BaseDomain& domain,
                                           const NormalRemeshOptions& options);

// The base mesh's shape before stage 3: the edge splits (options.base_split),
// the edge flips (options.base_flips) and the base-vertex relocation
// (options.base_relocate). Every user of the
// remesher's base (remesh_over_base_domain, nmc remesh, the report tools)
// goes through this one call, so they all see the same base.
Status improve_base(const TriMesh& input, BaseDomain& domain, const NormalRemeshOptions& options,
                    BaseFlipStats* flip_stats = nullptr, BaseRelocateStats* relocate_stats = nullptr,
                    BaseSplitStats* split_stats = nullptr);

// improve_base then remesh_normal, over a domain
// built beforehand (build_base_domains: the encoder's base search makes
// several from one simplification); `domain_seconds` is reported as the
// "base_domain" stage.
StatusOr<NormalRemeshResult> remesh_over_base_domain(const TriMesh& input, BaseDomain domain, double domain_seconds,
                                                     const NormalRemeshOptions& options);

// build_base_domain then remesh_over_base_domain; the encoder calls this.
StatusOr<NormalRemeshResult> remesh_to_normal_mesh(const TriMesh& input, const BaseDomainOptions& domain_options,
                                                   const NormalRemeshOptions& options);

// Level-L faces of `mesh` whose normal points against the normal of `reference`
// at the closest point of each face's centroid.
size_t count_flipped_faces(const TriMesh& mesh, const TriMesh& reference);

}  // namespace nmc
