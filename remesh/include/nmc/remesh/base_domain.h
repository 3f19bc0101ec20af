// Stages 1–2 of the normal-mesh remesher (Guskov, Vidimče, Sweldens,
// Schröder, "Normal Meshes", SIGGRAPH 2000, §3): Garland–Heckbert half-edge
// simplification with MAPS bookkeeping (Lee, Sweldens, Schröder, Cowsar,
// Dobkin, "MAPS: Multiresolution Adaptive Parameterization of Surfaces",
// SIGGRAPH 1998) gives a base domain, a bijective global parameterization of
// every input vertex over it, and the net of curves (images of the base edges
// on the input surface). Design: shared/design/algorithm.md §2–§3.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "nmc/codec/mesh.h"
#include "nmc/format/status.h"

namespace nmc {

// A point in a triangle `face` of some mesh, by barycentrics on the face's
// three corners in the order mesh.faces[face][0..2]; each in [0,1], sum 1.
struct BaryPoint {
  uint32_t face = 0;
  double b[3] = {1, 0, 0};
};

struct BaseDomainOptions {
  // Target number of base vertices over all components; 0 = automatic:
  // max(round(V/250), automatic_min) (the paper used 33–234 base vertices
  // for 10k–50k inputs, V/60–V/510; V/250 gives 40–200 there).
  // Split over components in proportion to their vertex counts, never below
  // what a component's genus needs (4 for a sphere, the Heawood bound
  // ceil((7 + sqrt(1 + 48g)) / 2) for genus g ≥ 1; automatic: also at least
  // automatic_min_per_genus·g, since a handle needs a ring of well-shaped
  // faces). The simplification stops earlier when no legal collapse remains.
  size_t base_vertices = 0;
  size_t automatic_min = 40;            // the paper's smallest bases had 33 and 37
  size_t automatic_min_per_genus = 16;  // Torus3 (genus 3): 98 base vertices
  // Automatic size, second part: the size above is the smallest; a
  // component's base may grow, up to its share of min(automatic_max,
  // V / automatic_min_input_per_base) base vertices, to the smallest size whose relative deviation from the input
  // (base_deviation below) is at most automatic_max_deviation and whose
  // parameterization passes check_parameterization (no flipped triangle, no
  // crossing curves: with recheck off the simplification passes through
  // states with a transient flip, armadillo at 196-231 base vertices). A
  // base far from the surface it carries is what makes the normal lines of
  // the coarse levels miss their two patches and the finest faces flip. The
  // simplification to the smallest size looks at every size on its way
  // down; a grown base costs one more simplification, to it. Where the
  // smallest size is within the bound it is kept; where no size up to the
  // cap qualifies, growing is not the cure (femur: its tiny tunnels, 0.216 at
  // 108 base vertices, 0.181 at 320) and the smallest is kept too. 0 turns it
  // off. The encoder keeps it off: its base search measures rate–distortion
  // itself (encoder_domain_defaults). Measured (session 18, nmc remesh
  // --levels 4): docs/remesh-results.md.
  double automatic_max_deviation = 0.16;
  size_t automatic_max = 234;  // the paper's largest base
  // ... and to at most V / automatic_min_input_per_base: a base is still a
  // simplification (the paper's carried 60–510 input vertices each). Without
  // it small inputs grew to a few input vertices per base vertex (session 18,
  // nmc remesh --levels 3, base / non-normal % / RMS÷diag, formula -> grown
  // without the cap: helmet, 496 vertices, 48 / 7.11 / 3.0e-3 -> 72 / 5.85 /
  // 1.1e-3; triceratops, 2832, 41 / 10.42 / 2.2e-3 -> 225 / 6.68 / 6.0e-4;
  // rotor_small, 2400, 40 / 9.72 / 2.6e-3 -> 222 / 7.80 / 1.4e-3: better
  // meshes, at 5-9 times the formula's output). With the cap these keep the
  // formula's base; the development set's sizes are the same with and
  // without it (elephant 2775 -> 123, homer 4930 -> 160).
  size_t automatic_min_input_per_base = 20;
  // Legality thresholds (algorithm.md §2.4): after a collapse every new face
  // has quality 4√3·area / Σ edge² ≥ min_triangle_quality and every pair of
  // adjacent faces touched by it has normal dot ≥ min_normal_dot. Where the
  // region already was worse before the collapse, "not worse than before".
  // Each new face's normal also keeps dot ≥ min_normal_dot with its normal
  // before the collapse (no flips).
  double min_triangle_quality = 0.2;
  double min_normal_dot = 0.2;
  // When no collapse is legal before the target is reached, the thresholds
  // relax step by step (step i: quality ·0.7^i, normal dot −0.3·i, at least
  // −0.95) for the passes that need it, at most max_relax_steps steps; 0
  // keeps them fixed.
  int max_relax_steps = 5;
  // Refuse a collapse that would flip an input triangle in the level's
  // charts (the definition check_parameterization counts flips by).
  bool refuse_flips = true;
  // Refuse a collapse whose new face's normal would oppose the input surface
  // it carries (the area vector of the input triangles wholly in it, with
  // and without those at its corners): check_parameterization's
  // base_flipped_faces, which the shape tests miss since they compare a new
  // face with the old star's faces only. Needs refuse_flips. Measured
  // (session 10, bench_base_domain, automatic request; before -> after):
  // base_flipped armadillo 2 -> 0 (base 104 -> 107), camel 1 -> 0 (72 ->
  // 74), homer 1 -> 0 (40), elephant 1 -> 0 (48), femur 3 -> 0 (108 -> 124)
  // but curve crossings femur 0 -> 8 (all on one curve that wanders around a
  // base vertex; curve_failures 6 -> 5); bunny00, fandisk, knot1 unchanged;
  // bumpy_sphere(5, 0.25, 12) at 12 stalls at 14 without, reaches 12 with.
  // Off by default: downstream (nmc remesh --levels 4, rms_rel / non-normal
  // % / flipped faces) elephant 9.87e-4 / 6.12 / 43 -> 1.76e-3 / 6.39 / 63,
  // femur 6.48e-4 / 11.0 / 158 -> 5.78e-4 / 12.8 / 290, homer 7.16e-4 / 4.61
  // / 17 -> 7.23e-4 / 4.83 / 18, armadillo 8.88e-4 / 4.47 / 52 -> 8.93e-4 /
  // 4.55 / 48, camel 6.14e-4 / 10.0 / 96 -> 6.00e-4 / 9.84 / 83.
  bool refuse_base_flips = false;
  // The flip check (refuse_flips) refuses a collapse when some input
  // triangle near it has no level chart (maps_orient.h rules 1–3). With
  // pass_unchartable, once the simplification has stalled at its loosest
  // thresholds with param_flip refusals, a triangle none of whose points
  // moves and that had no chart before the collapse either no longer
  // refuses it (not worse than before): such triangles (left, presumably,
  // by collapses taken on stale answers, see recheck; not traced) otherwise
  // block every collapse around them for good. Measured (session 10): bumpy_sphere(6)
  // at 164 stalls at 1821 without (stuck pass: 7049 of 11520 refusals are
  // param_flip, all of them triangles without a chart, 4358 of those with
  // no point moving), reaches 164 with it: flips and crossings 0,
  // base_flipped 2 -> 1; nmc remesh --levels 4 --base-vertices 164
  // (before: the stalled base of 1821) rms_rel 8.92e-5 -> 8.45e-5, output
  // 465666 -> 41474 vertices, non-normal 2.53 -> 1.84 %, flipped faces 53 ->
  // 1, self-intersections 102 -> 0. Runs that do not stall are unchanged, and so
  // are the dev set's stalled ones (camel 72, femur 108: byte-identical;
  // their stuck passes have no such triangles), so nmc remesh on the dev
  // set is unchanged. Applied from the first pass on instead, it reached 164
  // with 8.5 s simplify CPU (20 s either way otherwise), but changed every
  // dev-set base and added flips (knot1 0 -> 2) and stalls (homer 40 -> 46).
  bool pass_unchartable = true;
  // Once the simplification has stalled at its loosest thresholds with
  // param_flip refusals (after pass_unchartable, if on), a collapse whose
  // relocated points would flip input triangles re-places the relocated
  // points near the flipped triangles (up to 4 rounds, each a wider region)
  // by a convex-combination solve (Tutte / Floater, mean-value weights;
  // maps_untangle.h) in the new fan unfolded isometrically around v1, the
  // other points and the outer faces fixed, and is taken if nothing flips.
  // MAPS re-locates removed vertices likewise rather than freezing them.
  // Runs that do not stall are unchanged. Measured (session 11,
  // bench_base_domain --base 40; before -> after): armadillo 69 -> 40,
  // camel 72 -> 54 (curve crossings 0 -> 1, from a plain collapse at 63 ->
  // 62 after untangled ones), femur 108 -> 90 (curve failures 6 -> 5),
  // elephant 42 -> 40; parameterization flips 0; bunny00, fandisk, knot1,
  // homer byte-identical; simplify CPU armadillo 9.7 -> 20.4 s, camel 2.4 ->
  // 6.2 s, femur 1.1 -> 3.0 s. The request is still not reached on camel and
  // femur: most solves leave folds (femur at 40: 27 of 1132 tries succeed;
  // in the one case examined the input triangles span the whole star, and a
  // point with neighbours in the outer faces on both sides of a ring vertex
  // cannot be placed inside the fan with both triangles positive), and the
  // shape tests refuse the rest. Off by default: nmc
  // bench --meshes camel,femur --no-meshopt (BD-rate vs draco-cl7) camel
  // -51.5 -> -53.7 % (kept base 144 at 5 levels -> 216 at 4, no 75 dB
  // point), femur -59.3 -> -51.8 % (108 -> 180: the search's ladder starts
  // from the smaller base); with --base-search-steps 0 (the automatic base
  // only) camel -54.4 -> -58.1 % (72 -> 54), femur -59.3 -> -63.2 % (108 ->
  // 90), but the curves end lower (femur no longer reaches 60 dB, camel
  // 65 dB), so those BD ranges differ; nmc remesh --levels 4
  // (rms_rel / non-normal % / flipped faces) camel 6.14e-4 / 10.0 / 96 at
  // 72 -> 8.44e-4 / 12.2 / 80 at 54, femur 6.48e-4 / 11.0 / 158 at 108 ->
  // 1.18e-3 / 12.2 / 159 at 90.
  bool untangle_after_stall = false;
  // Once the simplification has stalled at its loosest thresholds (after
  // pass_unchartable and untangle_after_stall have had their turn), one
  // step beyond: quality ·0.7 once more and no normal-dot tests (the
  // relaxed dots, −0.95 at the loosest step, refuse only near-folds), but
  // every collapse must pass the base-flip test of refuse_base_flips (no
  // new face opposes the input surface it carries). As for the other steps,
  // a pass that collapsed something returns one step stricter. Needs
  // refuse_flips. Runs that do not stall are unchanged. Measured (session
  // 12, bench_base_domain, automatic request 40; base, simplify CPU s):
  // camel 72 (2.0 s) -> 59 alone, 43 (17.4 s) with untangle_after_stall, 41
  // (15.1 s) with untangle and retry_charts 4 (the only setting within 5 %
  // of 40); femur 108 (0.8 s) -> 105, 88 (4.7 s), 86 (4.8 s). Flips,
  // crossings and curve failures 0 in all of these; base_flipped camel 1
  // -> 3, 2, 3, femur 3 -> 2, 3, 5. Femur stays far from 40: its base crowds
  // around its two tiny tunnels (37 of 90 base vertices within 0.04 of one,
  // around 315 input vertices; the mesh is 1 long), where the last pass is
  // refused by param_flip (237) even with untangling. Off by default:
  // downstream (nmc remesh --levels 4, rms_rel / non-normal % / flipped
  // faces) camel 6.14e-4 / 10.0 / 96 at 72 -> 1.29e-3 / 16.8 / 155 at 43
  // (with untangling), 1.05e-3 / 16.0 / 136 at 41 (and retry 4); femur
  // 6.48e-4 / 11.0 / 158 at 108 -> 1.19e-3 / 12.8 / 191 at 88, 1.87e-3 /
  // 13.3 / 196 at 86.
  bool relax_folds_after_stall = false;
  // Once the simplification has stalled for good (after the options above
  // have had their turn), flip edges of the current base mesh: the
  // post-simplification pass of the remesher (improve_base_shape, base_flips.h,
  // with min_gain = stall_flip_min_gain): a flip must round the two faces,
  // keep the link condition (no duplicate edge), the base normals and the
  // level's parameterization (the points of the two faces re-expressed in
  // the flipped pair, in the flat chart of their quad; a batch is kept only
  // if check_parameterization of the level is no worse). Then the collapses
  // resume; again at the next stall, as long as the last flips let some
  // collapse through. Runs that do not stall are unchanged (on the dev set
  // only camel and femur stall at the automatic request; the other six are
  // byte-identical with it on). Measured (session 13, bench_base_domain,
  // automatic request 40; base without -> with, simplify CPU s): alone camel
  // 72 -> 62 (25 flips, 2.4 s), femur 108 -> 106 (9 flips, 1.0 s); with
  // relax_folds_after_stall camel 59 -> 59, femur 105 -> 102; with
  // untangle_after_stall and relax_folds camel 43 -> 43, femur 88 -> 83
  // (crossings 0 -> 12); with those and retry_charts 4 camel 41 -> 40
  // (base_flipped 3, 17.7 s), femur 86 -> 80 (crossings 0 -> 12,
  // base_flipped 5, 12.8 s). Parameterization flips, out-of-range
  // coordinates and curve failures 0 and the Euler characteristic kept in
  // all. So the request is reached on camel (with the other stall options)
  // but not on femur, whose last pass is still refused by param_flip (204 of
  // 222) around its tunnels. stall_flip_min_gain 1.01: camel 63, femur 106;
  // 0.9: 61, 106 (102 and 182 flips); 0.7 did not finish in 10 min on camel; without
  // the crease guard: camel 67 (crossings 6), femur 105. Off by default:
  // downstream (nmc remesh --levels 4, rms_rel / non-normal % / flipped
  // faces / self-intersections) camel 6.14e-4 / 10.07 / 94 / 406 at 72 ->
  // 6.18e-4 / 10.36 / 77 / 416 at 62 (alone), 1.05e-3 / 16.0 / 136 / 655 at
  // 41 -> 1.23e-3 / 16.9 / 129 / 806 at 40 (with the other stall options);
  // femur 6.48e-4 / 10.98 / 158 / 483 at 108 -> 6.49e-4 / 11.15 / 163 / 553
  // at 106 (alone), 1.87e-3 / 13.3 / 196 / 959 at 86 -> 3.41e-3 / 15.9 / 242
  // / 1195 at 80.
  bool flip_after_stall = false;
  double stall_flip_min_gain = 1.1;
  // Why femur's tunnels keep their clusters (session 14, automatic request
  // 40; traced with the dumps on branch h3-diagnostics): the level
  // vertices within 0.04 of the main cluster's centre (a handle: the input
  // there holds an angle deficit of -1.07·4π within 0.06) go 240 -> 145 in
  // the first 8 passes and then stay at 145 from pass 8 to 22 (nv 881 ->
  // 398), all at relax step 0: the region is more curved than the strict
  // shape tests allow (per pass there about 320 outer_dot, 160 self_flip,
  // 120 left_dot, 80 quality refusals), and the thresholds relax only when
  // the whole mesh is stuck. When they do, the region's stars are small next
  // to huge neighbours and are refused by param_flip. Over all of femur's
  // 22,929 collapse checks that reach the flip test, the refusal rate
  // follows the angle sum Σθ at v0: 25 % for Σθ in [0.9, 1.1)·2π, 77 % in
  // [1.1, 1.3), 94 % in [1.3, 1.5), 97 % above; 59 % in [0.7, 0.9), 83 %
  // below (the last pass's cluster stars range from 0.26·2π, needle tips
  // on the thin bridge, to 1.58·2π, saddles); and the number of points
  // relocated: 25 % below 5, 94 % from 200. The flipped triangles are well
  // shaped (median quality 0.74), mostly with one relocated vertex, charted
  // by a run of faces around a level vertex (maps_orient.h rule 3): the z^a
  // chart scales every angle at v0 by 2π/Σθ while the check's charts are
  // isometric, so the shear between the two across the new fan's edges grows
  // with |Σθ - 2π|. The two options below address the two halves; neither
  // empties the main cluster (base vertices within 0.04 of a point: 45, 17,
  // 10, 9 at 108; 43, 17, 12, 5 at 98 with lag_relax 3; 35, 14, 12, 5 at 86
  // with both).
  //
  // Local relaxation: a collapse whose star's faces are on average
  // lag_relax^r times smaller (3D area) than the level's mean face is judged
  // with the thresholds of relax step r (at most max_relax_steps) when the
  // pass's own step is lower, so regions the strict thresholds leave behind
  // coarsen with the rest (femur's cluster region: 41 level vertices at nv
  // 149 with lag_relax 2, against 58 at 150 without). 0 = off. Measured
  // (bench_base_domain, automatic request; base without -> with 3): camel
  // 72 -> 69, femur 108 -> 98, elephant 48 -> 52 (now stalls), bunny00,
  // armadillo, fandisk, knot1, homer the same size but every base changes
  // (homer base_flipped 1 -> 2, bunny00 min quality 0.201 -> 0.150); flips
  // and crossings 0 on the dev set, but genus_slab(3, 3) at 24 ends at 32
  // with 4 parameterization flips (collapses on stale answers, as with
  // recheck off; not traced). lag_relax 2: femur 107 (1 flip, 1 curve
  // failure); 1.5: femur 110 (6 flips, 6 crossings), camel 52; 4: femur 105
  // (9 crossings); 8: femur 124. Off by default: downstream (nmc remesh
  // --levels 4, rms_rel / non-normal % / flipped faces / self-intersections)
  // camel 6.14e-4 / 10.07 / 94 / 406 at 72 -> 5.71e-4 / 7.02 / 53 / 168 at
  // 69, but femur 6.48e-4 / 10.98 / 158 / 483 at 108 -> 8.50e-4 / 15.46 /
  // 346 / 2194 at 98 (lag_relax 2: camel 9.43e-4 / 7.48 / 72 / 122 at 67,
  // femur 7.90e-4 / 12.39 / 236 / 1018 at 107).
  double lag_relax = 0;
  // Once the simplification has stalled at its loosest thresholds with
  // param_flip refusals (after retry_charts, before pass_unchartable), a
  // collapse whose z^a chart flips input triangles also tries the new fan
  // from v1 unfolded isometrically around v1, v0 at the area centroid of
  // the ring polygon there (if every old face (v0, r_k, r_{k+1}) and new
  // face is counter-clockwise): the level charts that check the relocated
  // points unfold the same faces isometrically, so the new side adds no
  // shear and the old star's faces take all the distortion. Runs that do
  // not stall are unchanged. Measured (bench_base_domain, automatic
  // request): femur 108 -> 102 (flips and crossings 0, base_flipped 3 ->
  // 4), camel 72 (byte-identical), the other six byte-identical;
  // genus_slab(3, 3) at 24: 26 -> 24; with lag_relax 3: camel 69 -> 63,
  // femur 98 -> 86, elephant 52 -> 48 (flips, crossings 0; base_flipped
  // camel 2, femur 2), armadillo another base of the same size, the rest as
  // with lag_relax alone; with the other stall options
  // (untangle_after_stall, relax_folds_after_stall, flip_after_stall,
  // retry_charts 4) femur 80 -> 74 (crossings 12 -> 7), camel 40. Tried
  // from the first pass on (whenever the z^a chart flips): camel 52 but 2
  // crossings and 1 curve failure, femur 104 with 13 crossings. Off by
  // default: downstream (as above) femur 6.48e-4 / 10.98 / 158 / 483 at 108
  // -> 7.09e-4 / 12.66 / 170 / 662 at 102; with lag_relax 3 camel 5.98e-4 /
  // 9.10 / 76 / 232 at 63 (better than at 72), femur 8.59e-4 / 15.79 / 262
  // / 861 at 86.
  bool fan_chart_after_stall = false;
  // Two more charts for a stalled collapse whose z^a chart (and fan chart,
  // if on) flips input triangles, tried in this order once the
  // simplification has stalled again with param_flip refusals. Why the z^a
  // chart flips there: the flip check must stay as it is (it is the final
  // check's definition, maps_orient.h, so check_parameterization counts
  // what it lets through), but the chart the points are relocated in is
  // free: any chart with counter-clockwise old faces and a valid fan maps
  // the old star onto the new fan bijectively. The closer the chart is to
  // the check's isometric unfoldings, the fewer flips it shows.
  // harmonic_fan_chart_after_stall: the fan chart with v0 at the
  // cotangent-weighted mean of its ring (the place that distorts the old
  // faces least, in the Dirichlet sense) instead of the ring's centroid.
  // weighted_chart_after_stall: the z^a angles at v0 scaled unevenly
  // (θ_k·exp(λ/(1 + n_k)), n_k the removed vertices old face k carries,
  // radii linear), so the faces that carry points keep nearly their 3D
  // shape and the empty ones absorb the cone angle.
  // Which refusals bijectivity needs (session 15): every one the check
  // makes. In the z^a chart itself a collapse moves no point of the star
  // (the relocation is the identity there), so a check in that chart would
  // refuse almost nothing, and nothing refusing is what --no-flip-check
  // measures: femur and camel then reach 40, with 314 and 500 flipped
  // triangles, 42 and 31 curve crossings and 32 and 11 curve failures in
  // check_parameterization, whose charts are the isometric unfoldings
  // across base faces. So the mismatch is not an artefact of the check:
  // it is the relocation chart's shear, and only the chart can change.
  // Runs that never stall at the loosest thresholds are unchanged
  // (bench_base_domain, automatic request: bunny00, armadillo, fandisk,
  // knot1, homer, elephant byte-identical; so are icosphere6, torus, slab3,
  // two_comp5; bumpy6 stalls for a while, still reaches 164, another base:
  // base_flipped 1 -> 0, min quality 0.088 -> 0.103, simplify CPU 17.7 ->
  // 19.4 s). Measured (base 29571e0 -> both options; base vertices, all
  // with parameterization flips, out-of-range coordinates, crossings and
  // curve failures 0 and the Euler characteristic kept; simplify CPU femur
  // 0.90 -> 0.96 s, camel 2.00 -> 2.00 s): femur 108 -> 103 harmonic alone,
  // 102 weighted alone, 93 both, 90 with fan_chart_after_stall too; camel
  // 72 -> 69, 70, 69, 69; with lag_relax 3 and fan_chart_after_stall femur
  // 86 -> 81, camel 63 -> 54; with those and retry_charts 4 femur 85 -> 84,
  // camel 52 -> 45 (the closest to 40 with every invariant holding; with
  // untangle_after_stall and relax_folds_after_stall as well camel 40 but
  // 1 crossing, femur 66 with 8). g_k = 1 / (1 + n_k)^2 instead: femur 103
  // alone, 82 with the others; camel 69, 54. Femur's last pass is still
  // refused mostly by param_flip (136 with both, 94 with all), almost all
  // of them triangles with a relocated point. Off by default: downstream
  // (nmc remesh --levels 4; base / rms_rel / hausdorff_rel / non-normal % /
  // flipped faces / self-intersections) femur 108 / 6.49e-4 / 9.02e-3 /
  // 10.05 / 157 / 445 -> 93 / 8.38e-4 / 1.13e-2 / 11.04 / 177 / 578 (both),
  // camel 72 / 6.12e-4 / 8.77e-3 / 9.57 / 93 / 392 -> 69 / 6.59e-4 / 8.77e-3
  // / 10.20 / 82 / 264; with lag_relax 3 and fan_chart_after_stall femur 86
  // / 8.54e-4 / 1.45e-2 / 14.48 / 258 / 840 -> 81 / 8.86e-4 / 1.27e-2 /
  // 17.11 / 338 / 1615, camel 63 / 5.97e-4 / 8.70e-3 / 8.42 / 73 / 205 ->
  // 54 / 8.06e-4 / 1.13e-2 / 12.27 / 130 / 689; with retry_charts 4 too
  // camel 52 / 9.29e-4 / 1.65e-2 / 8.43 / 72 / 236 -> 45 / 1.04e-3 /
  // 1.44e-2 / 10.60 / 73 / 337: the smaller bases remesh worse.
  bool harmonic_fan_chart_after_stall = false;
  bool weighted_chart_after_stall = false;
  // Surface-area balance (MAPS, Lee et al. 1998, §3.2, whose priority mixes
  // area and curvature): the quadric error of a collapse gets
  // area_weight·A²·(S/A)^area_power added, A = the component's surface area
  // over its requested base faces, S = the input surface area the heaviest
  // new face would carry (estimated). The quadric alone lets nearly flat
  // regions grow a few huge base faces, whose chord error at uniform
  // refinement dominates the remesh error. 0 = the quadric alone.
  double area_weight = 0;
  double area_power = 2;
  // Legality cap: refuse a collapse whose heaviest new face would carry more
  // than area_cap·A (unless the star already had such a face); 0 = no cap.
  // When no collapse is legal and the cap refused some, the cap grows
  // ·area_cap_relax per step (at most max_area_relax_steps steps) before the
  // shape thresholds relax, and returns one step after each pass that
  // collapsed something. Measured on the dev set at 4 levels (session 4;
  // geometric-mean RMS / remesh flipped faces): none 7.3e-4 / 530, cap 2
  // 6.3e-4 / 483, cap 4 6.5e-4 / 552; but on the codec's bases (nmc bench,
  // elephant + femur, BD-rate vs Draco cl7) none -29.3%, cap 2 -27.9%
  // (elephant at 96 base vertices worse), cap 4 -31.5%. area_weight
  // (0.01–1, with or without the cap) added flips. Off by default: on all
  // eight dev meshes (full nmc bench) cap 4 averaged -48.4% against -50.1%
  // without (camel -46.5 -> -34.3%, homer -54.7 -> -47.5%), cap 2 -49.6%,
  // and both added remesh self-intersections (4 levels: 2080 -> 2489 pairs
  // over the dev set at cap 4; homer 146 -> 287, fandisk 0 -> 8).
  double area_cap = 0;
  double area_cap_relax = 1.5;
  int max_area_relax_steps = 12;
  // Flat-fan validity: fan triangles must have area > fan_area_epsilon in
  // the z^a chart, whose radii are normalised to at most 1.
  double fan_area_epsilon = 1e-10;
  // The flip check's charts (maps_orient.h) unfold the shortest run of faces
  // around a level vertex; on a tie, true takes the run starting at the least
  // vertex id, as check_parameterization always does, false the first in the
  // level's ring order (OpenMesh's, which starts elsewhere than the base's).
  // So with false some accepted collapses are counted as flips at the end.
  // Measured (session 5, bench_base_domain, request 40): true takes dev-set
  // parameterization flips 17 -> 3 (camel 8 -> 0, femur 3 -> 0, armadillo
  // 3 -> 1, homer 1 -> 0, elephant 2), base_flipped 5 -> 12, femur base
  // 117 -> 110, camel 72 -> 71, and changes the base of 6 meshes (not
  // bunny00, knot1). Off by default because downstream it came out worse
  // there: nmc remesh --levels 4 rms_rel femur 1.14e-3 -> 1.21e-3, camel
  // 8.17e-4 -> 8.47e-4, fandisk 1.04e-3 -> 1.46e-3 (self-intersections 0 ->
  // 50), homer +2 %, better on elephant (-5 %) and armadillo (-10 %); nmc
  // bench BD-rate vs Draco cl7 femur -38.2 -> -37.3 %, camel -46.5 -> -40.4 %.
  // On since session 6: issue 3 asks for 0 parameterization flips, which
  // needs the simplification and the final check to use the same charts
  // (with wide_flip_check: dev set 21 -> 0 flips, crossings 0).
  bool id_ties = true;
  // The flip check (refuse_flips) looks at the input triangles with a
  // relocated vertex or a vertex at the collapse's ring, and, with
  // wide_flip_check, also at those carried by any other face around a ring
  // vertex: rule 3 of the level charts (maps_orient.h) unfolds the run of
  // faces around a level vertex, and the collapse changes the ring of every
  // ring vertex, so such a triangle can flip although none of its points
  // moves (session 5's "hole": mended collapses later showed flips there).
  // Measured (session 6, bench_base_domain --base 40, with id_ties): dev set
  // param flips 0 and crossings 0 (without it: homer 10 crossings); simplify
  // CPU about 1.8x (bunny00 10 -> 17 s, camel 2.1 -> 3.7 s). A collapse taken
  // on a stale answer can still flip one (recheck; two_components(3) at 50).
  // Downstream (with id_ties on; before = 891e2c0): nmc remesh --levels 4
  // rms_rel femur 1.14e-3 -> 7.10e-4, elephant 1.89e-3 -> 9.72e-4, camel
  // 8.17e-4 -> 7.10e-4, homer 1.03e-3 -> 9.11e-4, knot1 4.56e-4 -> 7.41e-4,
  // others within 2 %; self-intersections armadillo 95 -> 478, camel 368 ->
  // 691, femur 1286 -> 794. (The nmc bench side is still to measure: the
  // session-6 run mixed in the encoder's new base search.)
  bool wide_flip_check = true;
  // Mending flips instead of refusing (refuse_flips): when relocating a
  // collapse's carried vertices flips an input triangle, up to this many
  // rounds move the relocated vertices of the flipped triangles to the mean
  // chart position of their input neighbours (4 Gauss–Seidel sweeps a round)
  // and check again. 0 = refuse at once. Off: measured (session 5,
  // bench_base_domain, request 40, with the ring-start and ray-chart fixes)
  // 3 rounds: femur 110 -> 86 base vertices, camel 71 -> 59, elephant 48;
  // parameterization flips femur 0 -> 1, camel 0, elephant 0 -> 1; but curve
  // crossings femur 0 -> 14, camel 0 -> 10 (with recheck: femur 98, camel
  // 61, flips 1 / 0, crossings 31 / 0). The request is still not reached:
  // the last pass is refused mostly by param_flip and outer_dot.
  int flip_repair_rounds = 0;
  // Once the simplification has stalled at its loosest thresholds with
  // collapses refused because the z^a chart of the star would flip input
  // triangles (param_flip), such a collapse also tries the same angles with
  // the radii to other powers — 0.75, then 0.5, 0.25, 0 — up to
  // retry_charts of them, and takes the first chart that flips none: the
  // carried points land elsewhere in the new fan. Every chart with a valid
  // fan maps the old star onto the new fan bijectively, so the MAPS
  // bookkeeping holds. Runs that do not stall are unchanged (byte-identical
  // on bunny00, fandisk, knot1, homer, armadillo, elephant with the
  // automatic request). Not with the area cap (mass_ok uses the chart
  // legal() ends with). 0 = off. Measured (session 8, bench_base_domain;
  // before = retry 0): retry 1: armadillo --base 40 103 -> 101, femur
  // (auto, 40) 108 -> 104, camel (auto, 40) 72 -> 71, flips and crossings
  // 0; retry 4: armadillo 100 but 1 curve crossing, femur 99 (base_flipped
  // 3 -> 5), camel 70, elephant --base 40 42 -> 40 (retry 1: 41). The
  // request is still far: the last pass is refused by param_flip and
  // outer_dot as before. Off by default: downstream (nmc remesh --levels 4,
  // rms_rel / non_normal % / flipped faces) femur 8.33e-4 / 11.8 / 171 ->
  // 8.88e-4 / 12.0 / 168 with retry 1, 8.96e-4 / 13.0 / 210 with retry 4;
  // camel 6.99e-4 / 11.1 / 98 -> 6.99e-4 / 11.0 / 103 (1), 7.01e-4 / 10.8
  // / 101 (4): the few extra collapses on thin parts make the remesh worse.
  int retry_charts = 0;
  // Ask legality again for each vertex taken from the decimater's heap
  // before collapsing it: OpenMesh's DecimaterT re-asks only the ring of a
  // collapsed vertex, but the legality tests reach two rings further, so a
  // collapse can run on a stale answer. Session 3 (12efe3d) had 0 flips but
  // curve crossings and 1.5x CPU; session 5 (with the ring-start fix): dev
  // set flips 3 -> 0 (armadillo 1 -> 0, elephant 2 -> 0), but crossings
  // femur 0 -> 18, camel 0 -> 6, armadillo 0 -> 3, base femur 110 -> 114,
  // camel 71 -> 79, armadillo CPU 6.8 -> 11 s. Off until those crossings
  // are understood. Session 20 (bench_base_domain --recheck, automatic
  // request): crossings femur 18, armadillo 3, the other six 0; all of
  // femur's in input triangles whose corners lie in two or three base faces
  // around one base vertex. With BaseCharts::ray_chart's angles scaled to sum
  // to 2π (tried, not kept) femur 11, armadillo 0 (base 104 -> 190), and the
  // 11 all on one curve (84-85) that wanders through the stars of two base
  // vertices; without recheck that chart changes no development base. Worth
  // fixing: most of the simplification's time is heap builds (bear_loop 4.0
  // of 4.4 s), which a legality asked only when a vertex leaves the heap,
  // as recheck does, would mostly skip: lazy_legality below (session 21),
  // whose crossings the checks after the run catch instead. (With
  // lazy_legality, recheck changes nothing: every pop is asked again.)
  bool recheck = false;
  // Lazy legality: a pass's heap is keyed by each vertex's least quadric
  // priority over the half-edges decimater_legal allows (a lower bound of
  // what judging it would give), and the MAPS legality is asked only when a
  // vertex leaves the heap, as recheck does: most vertices of a pass are
  // locked by a neighbour's collapse (ModIndependentSetsT) before they are
  // reached, so they are never judged. The heap is built on one thread
  // (threads then does not matter). Every answer is fresh, so a run can
  // stall where the eager heap's stale answers let a few more collapses
  // through (femur, camel at 40), or trace crossing curves (femur: 7 at 121
  // base vertices); build_base_domain then builds the eager run too and keeps
  // the better (see clean_fallback). Measured (session 21,
  // bench_base_domain, automatic request, idle 2-core machine, against
  // --no-lazy): the dev set plus bear_loop 25.3 -> 11.4 s CPU, 14.4 -> 11.1
  // s wall; bear_loop's simplification 4.46 -> 3.33 s wall (8.34 -> 3.35 s
  // CPU; 414k legality tests -> 90k); femur 0.36 -> 0.89 s and elephant
  // 0.23 -> 0.40 s (both runs). Bases bunny00 151, armadillo 195 -> 199,
  // fandisk 40, knot1 76 -> 70, camel 147 -> 174, homer 160 -> 157 (new
  // bases, every check passed); femur 108 and elephant 123 the eager run's
  // (lazy: femur 7 crossings and an untraced curve, elephant no size within
  // automatic_max_deviation). --base 40: elephant 42 -> 40, armadillo 69 ->
  // 68, camel 72 and femur 108 (eager). The encoder keeps the eager heap
  // (encoder_domain_defaults); nmc remesh: docs/remesh-results.md.
  bool lazy_legality = true;
  // The checks of build_base_domain (and of build_base_domains, per
  // request): a component's base that fails check_parameterization (flipped
  // input triangles, crossing or untraced curves) or, with lazy_legality,
  // stalled above its request or found no size within
  // automatic_max_deviation, is built again with the eager heap, and the
  // better kept (passes the check, then within the bound, then smaller).
  // One that still fails takes the smallest of the next clean_fallback
  // larger sizes of its run whose base passes. 0 = no checks (the run's own
  // base, as it is).
  size_t clean_fallback = 32;
  // Threads for the simplification's heap builds (2 at most are used); the
  // base does not depend on it.
  int threads = 2;
  // Keep the per-collapse flip check's rule-3 charts of unmoved triangles
  // around vertices outside the star until their points or that vertex's
  // ring change (remesh/src/maps_module.hh, still_around_vertex); the base
  // is the same either way. 0 off, 1 on, 2 on and every reuse checked
  // against a fresh value (a mismatch fails the build as a bookkeeping
  // mismatch).
  int chart_memo = 1;
  // Keep Snapshots of intermediate levels (later stages need them): after
  // the first level whose vertex count is at most snapshot_shrink times that
  // of the previous snapshot (the input for the first), and the base.
  // snapshot_shrink = 1 keeps every level (memory: one BaryPoint per input
  // vertex per snapshot).
  bool keep_snapshots = true;
  double snapshot_shrink = 0.5;
  // An input vertex whose angle deficit (2π minus the sum of its face
  // angles, angle_deficits) exceeds this many degrees is never the removed
  // vertex of a collapse (it can be the kept one), so spike tips stay base
  // vertices: the normal mesh interpolates base vertices, and without them
  // it cuts the tip off at every level (femur: input vertex 428, valence 3,
  // deficit 269°, is femur's Hausdorff). 0 = off. Measured (session 14,
  // bench_base_domain, automatic request): only camel (1 vertex above 180°,
  // none above 240°) and femur (17 above 180°, 3 above 240°, 2 above 260°)
  // have such vertices; the other six are byte-identical at 180 and 240.
  // Base camel 72 -> 71 at 180; femur 108 -> 144 (180), 112 (240), 111
  // (260), 115 (265: vertex 428 alone). Locking changes the collapse order
  // everywhere, so the base changes far from the tips. Off by default:
  // downstream (nmc remesh --levels 4, base / rms_rel / hausdorff_rel /
  // non-normal % / flipped faces) femur 108 / 6.49e-4 / 9.02e-3 / 10.05 /
  // 157 -> 144 / 6.91e-4 / 1.63e-2 / 9.57 / 208 (180), 112 / 7.75e-4 /
  // 1.47e-2 / 10.38 / 166 (240: the tip's error is gone, but the worst
  // point is now at wild non-normal vertices by a tunnel cluster, and a
  // patch of 970x the median area), 111 / 7.78e-4 / 9.95e-3 / 10.22 / 173
  // (260), 115 / 6.44e-4 / 8.46e-3 / 10.26 / 197 (265; self-intersections
  // 445 -> 644); at 5 levels 108 / 3.39e-4 / 9.02e-3 / 6.45 / 623 -> 144 /
  // 4.95e-4 / 1.54e-2 / 6.39 / 833 (180), 115 / 3.29e-4 / 7.95e-3 / 6.78 /
  // 755 (265); camel at 180, 4 levels 6.12e-4 / 8.77e-3 / 9.57 / 93 ->
  // 6.73e-4 / 1.15e-2 / 10.33 / 91, 5 levels 2.38e-4 / 7.09e-3 / 5.25 /
  // 256 -> 2.75e-4 / 6.89e-3 / 5.69 / 259.
  double keep_spike_deficit_deg = 0;
};

struct BaseDomain {
  // Base mesh. Base vertices ARE input vertices (half-edge collapses never
  // move a vertex); positions are copies of the input positions. Faces are
  // oriented like the input.
  TriMesh base;
  std::vector<uint32_t> base_to_input;        // base vertex → input vertex
  std::vector<uint32_t> input_to_base;        // input vertex → base vertex, or kNotBase
  static constexpr uint32_t kNotBase = 0xffffffffu;
  // The MAPS map Π: input vertex → (base face, barycentrics), exactly one per
  // input vertex. A base vertex is at a corner (b = 1) of one of its faces.
  std::vector<BaryPoint> input_param;
  std::vector<uint32_t> base_face_component;  // base face → input component (order of first face)

  // Net of curves: the image on the input surface of base edge (a, c), a < c
  // (base vertex ids), from the input vertex of a to that of c. Its points lie
  // on input edges (or at input vertices); consecutive points share an input
  // triangle. Curves of different base edges do not cross.
  struct CurvePoint {
    uint32_t u = 0, v = 0;  // input edge (u, v); u == v: at input vertex u
    double t = 0;           // position (1 - t)·P[u] + t·P[v]
  };
  struct Curve {
    uint32_t a = 0, c = 0;            // base vertices, a < c
    std::vector<Vec3> points;         // polyline on the input surface, a → c
    std::vector<CurvePoint> where;    // same length as points
    std::vector<uint32_t> faces;      // input face of segment i (points i, i+1)
  };
  std::vector<Curve> curves;          // one per base edge, sorted by (a, c)
  size_t curve_failures = 0;          // base edges whose curve could not be traced (should be 0)

  // The hierarchy: snapshots of simplification levels (see
  // BaseDomainOptions::snapshot_shrink), finest first; the last one equals
  // the base. Level meshes use their own vertex numbering. With several
  // components, snapshot k merges each component's k-th snapshot (its last
  // one if it has fewer).
  struct Snapshot {
    int level = 0;                    // simplification passes done (max over components)
    TriMesh mesh;                     // level mesh K_j (positions = input positions)
    std::vector<uint32_t> to_input;   // level vertex → input vertex
    // Input vertex → (face of `mesh`, barycentrics): the MAPS map from the
    // input onto this level (vertices still present sit at a corner).
    std::vector<BaryPoint> input_param;
  };
  std::vector<Snapshot> snapshots;

  int levels = 0;                     // simplification passes (max over components)
  size_t stall_flips = 0;             // base edges flipped at stalls (BaseDomainOptions::flip_after_stall)
  // Why the simplification stopped above the request (empty if it did not):
  // refusals per legality test in the last, most relaxed pass that found no
  // legal collapse, summed over components; index = test, named by
  // kRefusalNames (counted per evaluated half-edge, its first failed test).
  std::vector<size_t> stall_refusals;
  static constexpr const char* kRefusalNames[16] = {
      "boundary", "ring",       "link",      "valence",   "valence_v1", "patch_flip",    "flat_fan",  "quality",
      "degenerate", "self_flip", "outer_dot", "left_dot", "right_dot", "fan_dot",    "param_flip", "area_cap"};
  std::vector<std::pair<std::string, double>> stage_seconds;  // "simplify", "assemble", "curves"
  // What the simplification aimed at over all components: the request, or
  // the automatic size it chose (BaseDomainOptions::automatic_max_deviation).
  size_t target_vertices = 0;
  double deviation = 0;  // base_deviation(input, *this) as built (base flips or splits later do not update it)
};

// Precondition: `input` is a closed, consistently oriented 2-manifold
// (validate_closed_manifold; the caller checks). It may have several
// components: each gets its own base domain, merged into one base mesh.
// Fails with kCorrupt if the genus of the base differs from the
// input's, which the link condition should rule out.
StatusOr<BaseDomain> build_base_domain(const TriMesh& input, const BaseDomainOptions& options = {});

// Several base sizes from one simplification (the encoder's base search):
// result k equals build_base_domain(input, options with base_vertices =
// requests[k]) (stage_seconds aside: each gets the shared simplify time).
// The simplification is greedy and does not depend on the request — each
// pass runs the same collapses in the same order and is only cut off at the
// target — so a run to the smallest request passes through the state a run
// to a larger one ends in, and a run that stalls above a request stalls
// there for it too. With the area terms on (area_weight, area_cap: they use
// the request), each request runs on its own.
StatusOr<std::vector<BaseDomain>> build_base_domains(const TriMesh& input, const std::vector<size_t>& requests,
                                                     const BaseDomainOptions& options = {});

// How far a base is from the surface it carries: the RMS over the input
// surface (vertices weighted by a third of their faces' areas) of
// |x − Π(x)|, x an input vertex and Π(x) its point on the base (input_param),
// each distance divided by the edge length of an equilateral triangle with
// the area of x's base face. Scale-free; a dense base of a smooth surface is
// near 0 (bunny00 at 151 base vertices 0.10, at 400 0.06), one that cuts
// across thin parts is large (camel at 72: 0.24).
double base_deviation(const TriMesh& input, const BaseDomain& domain);

// Recomputes domain.curves (and curve_failures) from domain.base and
// domain.input_param; build_base_domain calls it, later stages may call it
// after changing the parameterization.
void compute_curves(const TriMesh& input, BaseDomain& domain);

// Files a person can look at: <prefix>_patches.ply (input, vertices coloured
// by base face, ASCII PLY), <prefix>_curves.obj (the net as OBJ 'l'
// polylines), <prefix>_base.obj (the base mesh).
Status write_parameterization_visualization(const TriMesh& input, const BaseDomain& domain,
                                            const std::string& out_prefix);

// Properties of the parameterization, for tests and reports. A triangle
// spread over several base faces is checked in the first chart that holds
// all three vertices: the two faces beside a base edge unfolded
// isometrically, the z^a chart of a base vertex's 1-ring, or a strip of base
// faces unfolded across shared edges.
struct ParamCheck {
  size_t vertices_outside = 0;    // bad face index, a coordinate outside [0,1] by > 1e-9, or sum ≠ 1
  size_t flipped_triangles = 0;   // input triangles with negative area in the parameter domain
  size_t degenerate_triangles = 0;  // zero area there (|area| ≤ 1e-14 of the chart)
  size_t unchecked_triangles = 0;   // vertices in base faces more than 8 face steps apart (no chart)
  size_t crossing_curves = 0;     // pairs of curve segments of different base edges that cross
  size_t base_flipped_faces = 0;  // base faces whose normal opposes their patch's input normal
  double min_base_quality = 0;    // min over base faces of 4√3·area / Σ edge²
  int base_euler = 0, input_euler = 0;
};
ParamCheck check_parameterization(const TriMesh& input, const BaseDomain& domain);

// Input surface area carried by each base face: every input triangle gives a
// third of its area to the base face of each of its vertices (a base
// vertex's third is shared equally by its base faces). The max/median ratio
// measures how unevenly uniform refinement will sample the surface.
std::vector<double> base_face_surface_areas(const TriMesh& input, const BaseDomain& domain);

// --- building blocks, exposed for unit tests -------------------------------

// MAPS z^a flattening of a 1-ring (algorithm.md §2.2): centre at the origin,
// neighbours ring[k] (counter-clockwise) to z_k = (|r_k - c|/max)^a ·
// exp(i·a·Σ_{l<k} θ_l), a = 2π/Σθ. Returns false if a scaled angle a·θ_k
// is ≥ π or a ring edge is degenerate. xy gets 2·K coordinates.
// Per input vertex: 2π minus the sum of its face angles (radians).
std::vector<double> angle_deficits(const TriMesh& mesh);

bool flatten_one_ring(const Vec3& centre, const std::vector<Vec3>& ring, std::vector<double>& xy,
                      std::vector<double>* scaled_angles = nullptr);

}  // namespace nmc
