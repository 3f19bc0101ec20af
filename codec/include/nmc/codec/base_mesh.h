// The base mesh: its quantization grid and its chunk (spec/02-base-mesh.md).
//
// Positions are B-bit integers on a grid fixed by the input bounding box.
// Methods 0 and 1: a face list at ceil(log2 V0) bits per index and raw
// positions, stored raw or as one zstd frame (design note: algorithm.md
// §11.5). Method 2: an Edgebreaker-class traversal with parallelogram-predicted
// positions, range coded (spec/02 §7); it fixes the vertex and face order, so
// the encoder first renumbers the base (reorder_base_for_coding). The base is
// quantized before remeshing, so the decoder's level 0 is bit-exact.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "nmc/codec/mesh.h"
#include "nmc/format/container.h"
#include "nmc/format/status.h"

namespace nmc {

// The grid (normative, spec/02 §2), in IEEE-754 binary64 in this order:
//   extent = max(max.x - min.x, max.y - min.y, max.z - min.z)   (the three differences, then max)
//   step   = extent / (2^bits - 1)
//   origin = min
//   dequantized coordinate i = origin[i] + double(q[i]) * step  (product rounded, then sum)
struct PositionGrid {
  Vec3 origin;
  double step = 1.0;
  int bits = 12;
  uint32_t max_q() const { return bits >= 32 ? 0xFFFFFFFFu : (uint32_t(1) << bits) - 1; }
};

// Precondition: 1 ≤ bits ≤ 31, box finite with min ≤ max. If the largest side
// is 0 (a point) step is 1.0 (the reader rejects such headers; see spec/02 §2).
PositionGrid make_position_grid(const BoundingBox& input_box, int bits);
// The grid a decoder uses: from the header's box and position_bits (which the
// container reader has validated).
PositionGrid position_grid(const FileHeader& header);
// Also fills the header's box_min/box_max (storable_box of it) and position_bits.
void set_header_grid(FileHeader* header, const BoundingBox& input_box, int bits);
// The box rounded outward to binary32 (round_down_f32/round_up_f32), which
// the header stores; make_position_grid uses it, so an encoder's grid is the
// grid of the stored box. Idempotent.
BoundingBox storable_box(const BoundingBox& box);

// Encoder side (not normative): q = floor((p - origin)/step + 0.5), clamped to
// [0, 2^bits - 1]; NaN maps to 0. Error ≤ step/2 per coordinate inside the box.
// quantize(dequantize(q)) == q for every q on the grid.
std::array<uint32_t, 3> quantize_position(const PositionGrid& grid, const Vec3& p);
Vec3 dequantize_position(const PositionGrid& grid, const std::array<uint32_t, 3>& q);
// Snaps every point to the grid in place. The remesher calls this on the base
// mesh BEFORE building finer levels.
void quantize_mesh_positions(TriMesh& mesh, const PositionGrid& grid);

// Body method byte (on-disk values: never renumber).
enum class BaseMeshMethod : uint8_t { kRaw = 0, kZstd = 1, kTraversal = 2 };

struct BaseMeshEncodeOptions {
  bool allow_zstd = true;   // try zstd and keep it only if strictly smaller
  int zstd_level = 19;      // deterministic for a given libzstd version
  bool allow_traversal = true;  // method 2 when the base is in traversal order and it is strictly smaller
};

// Encodes the base mesh chunk payload. Vertex and face order are kept as
// given (they define the canonical edge order of spec/03): method 2 is used
// only if the base is already in its traversal order (reorder_base_for_coding),
// else the smaller of methods 0 and 1. Deterministic.
// Preconditions: base is closed, manifold, oriented, 4 ≤ V0 < 2^32, indices in
// range (decode_base_mesh would accept the result); positions are quantized
// with quantize_position (already-snapped points round-trip exactly).
std::vector<uint8_t> encode_base_mesh(const TriMesh& base, const PositionGrid& grid,
                                      const BaseMeshEncodeOptions& options = BaseMeshEncodeOptions());
// Renumbers the base's vertices and faces (keeping each face's orientation)
// into the traversal order of method 2, so encode_base_mesh can use it, and
// moves `finest_points` (the finest level of `levels` quadrisections over the
// base, may be null) along, so the normal mesh stays the same surface. Call it
// before the hierarchy is built. Leaves the base as is when method 2 cannot
// code it (V0 > 4096, or not a closed oriented manifold). Idempotent.
// kInvalidArgument if finest_points has the wrong size for `levels`.
Status reorder_base_for_coding(TriMesh* base, std::vector<Vec3>* finest_points = nullptr, int levels = 0);

// Upper bound of encode_base_mesh's size for V vertices, F faces.
size_t encode_base_mesh_bound(size_t vertices, size_t faces, int bits);

// Decodes and validates a base mesh chunk. Safe on untrusted input. Checks,
// before allocating, V0 ≤ limits.max_base_vertices, F0 ≤ valence·V0/3 and both
// against the bytes present; then: indices in range, no degenerate or duplicate
// faces, every vertex used, closed, edge-manifold, consistently oriented,
// vertex-manifold (one fan per vertex), valence 3..min(limits.max_valence,
// kMaxValence). The chunk is complete (length-delimited by the TOC), so a
// body shorter or longer than the counts need is kCorrupt (method 2: its
// stored body size must match, V0 ≤ 4096). Errors: kCorrupt
// (invalid data; the message names the face, edge or vertex), kLimitExceeded,
// kUnsupportedFeature (unknown method byte), kInvalidArgument (bad grid).
StatusOr<TriMesh> decode_base_mesh(const uint8_t* data, size_t size, const PositionGrid& grid,
                                   const DecodeLimits& limits);

// Derived, not stored: connected components and Euler characteristic
// (genus of a component = (2 - chi)/2).
struct MeshTopology {
  uint32_t components = 0;
  int64_t euler_characteristic = 0;
};
MeshTopology mesh_topology(const TriMesh& mesh);

}  // namespace nmc
