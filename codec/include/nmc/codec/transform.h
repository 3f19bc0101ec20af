// nmc/codec/transform.h — the unlifted interpolating Butterfly wavelet
// transform of a normal mesh (Guskov et al., "Normal Meshes", SIGGRAPH 2000,
// §10 of the design notes). Old vertices are never updated; the coefficient of
// a level-j edge is the offset of the vertex it creates from its Butterfly
// prediction, in that edge's frame (n, t1, t2) computed on level j.
//
// Synthesis (inverse) is in nmc_decoder, analysis (forward) in nmc_codec.
// Both are normative in spec/03-predictor-transform.md.
#pragma once

#include <vector>

#include "nmc/codec/hierarchy.h"
#include "nmc/codec/mesh.h"

namespace nmc {

struct NormalMesh {
  TriMesh base;    // level-0 points and faces
  int levels = 0;  // L
  // details[j][e], j in [0, levels), e in [0, E_j): offset of the vertex made by
  // level-j edge e from its Butterfly prediction, in that edge's frame:
  // x = normal (n), y = t1, z = t2. A normal vertex has y = z = 0.
  std::vector<std::vector<Vec3>> details;
};

// ---- Synthesis (nmc_decoder) ----

// The normative placement of a vertex from its prediction and detail
// (spec/03 §5): s ⊕ ((n ⊗ d.x ⊕ t1 ⊗ d.y) ⊕ t2 ⊗ d.z). The remesher and the
// encoder use it too, so a normal vertex s + c·n has the decoder's exact bits.
Vec3 apply_detail(const Vec3& prediction, const Frame& frame, const Vec3& detail);
// Frame coordinates of an offset from the prediction (analysis, spec/03 §6):
// (dot(δ, n), dot(δ, t1), dot(δ, t2)).
Vec3 detail_in_frame(const Vec3& offset, const Frame& frame);

// Extends `points` from level j to level j+1: resizes to V_{j+1} and writes
// points[V_j + e] = predict + n·d.x + t1·d.y + t2·d.z for every level-j edge e,
// with predictor and frame from points[0 .. V_j). `points` must hold at least
// the V_j level-j points (extra entries are overwritten). details_j[e] for
// e ≥ details_j.size() counts as zero.
void synthesize_level(const Hierarchy& h, int j, const std::vector<Vec3>& details_j, std::vector<Vec3>& points);

// All vertices up to level `up_to_level` (≤ nm.levels, ≤ h.depth()), in
// canonical order (V_{up_to_level} points).
std::vector<Vec3> synthesize(const NormalMesh& nm, const Hierarchy& h, int up_to_level);

// Same with details given per level as separate arrays (details[j], j <
// up_to_level), e.g. the progressive decoder's dequantized coefficients.
// Missing levels (j ≥ details.size()) and missing entries count as zero;
// up_to_level is clamped to [0, h.depth()].
std::vector<Vec3> synthesize(const std::vector<Vec3>& base_points, const std::vector<std::vector<Vec3>>& details,
                             const Hierarchy& h, int up_to_level);

// The same into `points` (its capacity is reused), reading only levels
// 0..up_to_level−1 of h: up_to_level is clamped to [0, h.depth() + 1], so a
// decoder needs no edges or rings for its output level (quadrisect_faces).
void synthesize_into(const std::vector<Vec3>& base_points, const std::vector<std::vector<Vec3>>& details,
                     const Hierarchy& h, int up_to_level, std::vector<Vec3>& points);

// In-place synthesis: on entry points[0, V0) holds the base and
// points[V_j + e] the detail of level-j edge e (the index of the vertex that
// edge creates) for every j < up_to_level; each detail is replaced by its
// vertex. points.size() ≥ V_{up_to_level}; h.depth() ≥ up_to_level − 1. The
// same bits as synthesize (a decoder can dequantize straight into its output).
void synthesize_in_place(const Hierarchy& h, int up_to_level, std::vector<Vec3>& points);

// Points and faces of level `up_to_level`.
TriMesh synthesize_mesh(const NormalMesh& nm, const Hierarchy& h, int up_to_level);

// ---- Analysis (nmc_codec) ----

// Detail of every level-j edge: finest-or-level-(j+1) points `points` (at
// least V_{j+1} entries, canonical order) against the prediction and frame
// from points[0 .. V_j). Returns E_j details.
std::vector<Vec3> analyze_level(const Hierarchy& h, int j, const std::vector<Vec3>& points);

// Forward transform of finest-level positions (semi-regular, canonical order,
// V_L points with L = h.depth()). Returns levels = L, base.faces = base.faces,
// base.points = the first V_0 finest points (an interpolating transform never
// moves old vertices; base.points is not read), details for every level.
NormalMesh analyze(const TriMesh& base, const std::vector<Vec3>& finest_points, const Hierarchy& h);

}  // namespace nmc
