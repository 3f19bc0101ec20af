// Exact normal meshes for codec tests, made without a remesher: subdivide a
// base mesh with the shared Butterfly predictor and put every new vertex at
// s + offset(s)·n, n the shared coarse-level edge normal (tangential parts 0).
#pragma once

#include <functional>
#include <vector>

#include "nmc/codec/encoder.h"
#include "nmc/codec/hierarchy.h"
#include "nmc/codec/mesh.h"
#include "nmc/codec/transform.h"

namespace nmc::test {

struct ExactNormalMesh {
  NormalMesh mesh;                  // base + details[j][e] = (offset(s), 0, 0)
  std::vector<Vec3> finest_points;  // V_L points, canonical order
  Hierarchy hierarchy;              // over mesh.base.faces, depth = levels
};

// `offset` is evaluated at the Butterfly prediction s of each new vertex.
// Throws std::runtime_error if the base is not a valid base mesh.
ExactNormalMesh make_exact_normal_mesh(const TriMesh& base, int levels, const std::function<double(const Vec3&)>& offset);

// A smooth offset field for such meshes: amplitude · sin(f·x) · cos(f·y) · cos(f·z).
std::function<double(const Vec3&)> smooth_offset(double amplitude = 0.02, double frequency = 3.0);

// An EncodeInput for an exact normal mesh over `raw`: the box of raw's points
// grown by pad_fraction of its size on every side, the base quantized on a
// grid of position_bits over it, then make_exact_normal_mesh(base, levels, offset).
struct ExactEncodeInput {
  EncodeInput input;
  ExactNormalMesh exact;
};
ExactEncodeInput make_exact_encode_input(const TriMesh& raw, int levels, int position_bits, double pad_fraction,
                                         const std::function<double(const Vec3&)>& offset);

}  // namespace nmc::test
