// Density post-pass on a finished base domain (between stages 2 and 3 of
// Guskov, Vidimče, Sweldens, Schröder, "Normal Meshes", SIGGRAPH 2000, §3):
// base edges split at their parametric midpoint where a base face carries
// far more of the input surface than the others. Uniform quadrisection gives
// every base face the same number of output vertices, so a patch holding a
// large share of the input is sampled coarsely and carries most of the
// remesh error (issues 4 and 7: on femur 25 of 220 patches hold 80 % of the
// surface, since the simplification stalls around the tunnels and leaves
// most base vertices there).
#pragma once

#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "nmc/format/status.h"
#include "nmc/remesh/base_domain.h"

namespace nmc {

struct BaseSplitOptions {
  // Off by default (nmc remesh/encode/bench --base-split). Measured (session
  // 14, before = 7b651ac, nmc remesh --levels L [--base-split
  // --base-split-measure chord], ratio 4, max_added_fraction 0.5, before
  // the flips; rms_rel ×1e-4, automatic base -> split base, then the old
  // binary at --base-vertices of the split base's size, i.e. the same
  // output size):
  //   L4  bunny00   1.11 -> 0.891 (151 -> 226), at 226: 0.703
  //       armadillo 8.87 -> 4.08  (104 -> 155), at 155: 6.32
  //       fandisk   11.2 -> 6.28  (40 -> 60),   at 60:  5.94
  //       knot1     3.13 -> 2.46  (40 -> 60),   at 60:  2.40
  //       camel     6.14 -> 4.57  (72 -> 108),  at 108: 6.49
  //       homer     7.16 -> 6.08  (40 -> 60),   at 60:  6.87
  //       femur     6.48 -> 4.16  (108 -> 162), at 162: 5.55
  //       elephant  9.87 -> 9.28  (48 -> 72),   at 72:  5.91
  //   L5  bunny00 0.355 -> 0.287 (0.240), armadillo 3.93 -> 1.64 (2.59),
  //       fandisk 4.35 -> 2.53 (2.44), knot1 1.27 -> 1.04 (0.981), camel
  //       2.37 -> 2.32 (2.02), homer 2.50 -> 2.30 (2.96), femur 3.43 ->
  //       2.06 (2.75), elephant 4.27 -> 5.02 (2.10).
  // So most of the gain is the added vertices: at the same output size it
  // wins where the simplification crowds its vertices (femur -25 %,
  // armadillo -35 %, homer -12/-22 %, camel -30 % at L4 but +15 % at L5)
  // and loses where it places them well (bunny00 +27 %, elephant +57 % at
  // L4, +139 % at L5); flipped faces and self-intersections grow with it
  // (femur L4 158 -> 219, 483 -> 821; elephant L5 113 -> 136, 502 -> 1131).
  // bench_error_sources --levels 4 on femur: patch max/median area 599 ->
  // 98, no patch above 100x (25 before, 80 % of the area), input area under
  // 0.3 of the mean output density 76 % -> 47 %, rms 6.48e-4 -> 4.16e-4
  // against the balanced estimate 1.52e-4 -> 1.33e-4. The area measure
  // (femur 6.09e-4 at 162) and splitting after the flips (camel 6.14e-4 ->
  // 1.99e-3) came out worse. The encoder's base search runs the pass on
  // every try (improve_base), so a request of N gives up to 1.5N base
  // vertices; nmc bench --meshes femur,elephant,camel,knot1 --no-meshopt
  // --timing-repeats 1 [--base-split --base-split-measure chord] (BD-rate vs
  // draco-cl7, floor dB, kept base): femur -59.2 -> -52.3 %, 65.0 -> 74.5,
  // 108 at 4 levels -> 162 at 5; elephant -37.6 -> -38.7 %, 78.1 -> 80.1;
  // camel -52.4 -> -51.1 %, 79.7 -> 81.8; knot1 -55.9 -> -54.5 %, 79.3 ->
  // 74.6 (40 at 5 levels -> 60 at 4); smaller than Draco from 50 to 75 dB
  // on camel only, as before (femur now from 66.5 dB, elephant 68.1, knot1
  // 72.6 not smaller). bear_loop (55k) --levels 5: 16.2 s CPU off, 17.4 s on.
  bool enabled = false;
  // What a base face is judged by: the input surface area it carries
  // (base_face_surface_areas), or that area times the mean squared distance
  // of its input vertices to the base face's plane (the chord error uniform
  // refinement starts from: about area · h², h the chord height).
  enum class Measure { kArea, kChord };
  Measure measure = Measure::kArea;
  // Split while the heaviest face's measure exceeds max_ratio × the median
  // face's measure (the mean with relative_to_mean).
  double max_ratio = 4;
  bool relative_to_mean = false;
  // At most this share of the base's vertex count is added (rounded down,
  // at least 1 when enabled).
  double max_added_fraction = 0.5;
  // The new base vertex is the input vertex of the two patches nearest the
  // edge's parametric midpoint in their quad's isometric chart, within
  // max_offset × the edge's chart length of it.
  double max_offset = 0.25;
  // Each of the four new faces keeps at least this share of the quad's
  // planar area in that chart (the re-expression is affine per new face).
  double min_area_share = 0.02;
  // New faces keep normal dot > 0 with the old face they came from, and
  // adjacent new faces dot >= min_normal_dot. Not the old pair's dot, as for
  // the flips: m lies on the input, off the old faces where the patch
  // bulges, so the four new faces tent up along the surface (on a
  // hemisphere's big faces the pairs across m–a, m–c come to dot 0.05–0.3
  // from an old 0.8–0.98); the global check's base_flipped_faces guards the
  // rest.
  double min_normal_dot = 0;
  int max_rounds = 20;  // rounds of splits on disjoint face pairs
  // In improve_base: after the edge flips (base_flips.h) instead of before.
  bool after_flips = false;
};

struct BaseSplitStats {
  size_t splits = 0;
  size_t candidates = 0;        // splits that passed the local tests
  size_t refused_by_check = 0;  // then undone: the global check got worse
  int rounds = 0;
  double ratio_before = 0, ratio_after = 0;  // max / median face measure
  // The kept splits in the order they were made, each as the base edge (a, c)
  // it removed; the i-th made base vertex (number of base vertices before + i).
  std::vector<std::pair<uint32_t, uint32_t>> kept;
};

// Splits base edges of `domain` (see BaseSplitOptions): edge (a, c) of faces
// (a,c,b), (c,a,d) becomes the faces (a,m,b), (m,c,b), (c,m,d), (m,a,d)
// around a new base vertex m, an input vertex. Every input vertex of the two
// patches keeps its point of the quad's isometric chart and is written in
// barycentrics of the new face holding it there, so Π stays a bijection onto
// the base (piecewise affine between the old pair and the new four). A
// round of splits is kept only if check_parameterization counts no more
// flipped, degenerate or unchecked input triangles, crossing curves, flipped
// base faces or curve failures than before (bisected otherwise), as for the
// flips (base_flips.h). The curves are re-traced and the last snapshot (the
// base) follows.
Status split_base_edges(const TriMesh& input, BaseDomain& domain, const BaseSplitOptions& options,
                        BaseSplitStats* stats = nullptr);

// The measure of each base face (BaseSplitOptions::measure).
std::vector<double> base_split_measure(const TriMesh& input, const BaseDomain& domain,
                                       BaseSplitOptions::Measure measure);

}  // namespace nmc
