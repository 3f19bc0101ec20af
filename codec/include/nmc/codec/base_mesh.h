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

// Progressive base precision (spec/02 §3 and §8, format 0.3). The chunk
// stores every coordinate q as its top B − r bits, q >> r; the r low bits are
// refinement bits carried at the start of the bit-plane chunks: refinement
// bit i (i = 0..r−1, bit r−1−i of q) in chunk min(plane[i], P − 1) of the P
// bit-plane chunks present, bit-major (bit i of every coordinate before bit
// i+1). Reconstruction with u low bits still unknown (a pass counts once
// complete): the midpoint of the 2^u grid values left, so a full stream gives
// the format 0.2 positions exactly.
struct BaseRefinement {
  int bits = 0;                // r, 0 ≤ r < B
  std::vector<uint8_t> plane;  // r entries, non-decreasing
};
using GridPoint = std::array<uint32_t, 3>;

// Refinement bits carried by chunk k of `plane_count` (a range [first, end) of i).
void refinement_bits_in_plane(const BaseRefinement& r, int k, int plane_count, int* first, int* end);
// Bytes at the start of chunk k: ceil(3·V0·(end − first) / 8).
uint64_t refinement_bytes_in_plane(const BaseRefinement& r, uint64_t vertices, int k, int plane_count);
// Encoder: the refinement bytes of chunk k for full-precision q (LSB-first
// packing, zero padding).
std::vector<uint8_t> pack_refinement(const std::vector<GridPoint>& q, const BaseRefinement& r, int k,
                                     int plane_count);
// A coordinate whose top bits are `known` (low u bits zero): its position
// origin + (known + (2^u − 1)/2)·step, evaluated as spec/02 §8 says.
double refined_coordinate(const PositionGrid& grid, int axis, uint32_t known, int unknown_bits);
// Positions when the first `known_bits` refinement bits of every coordinate
// are known (known_bits ≥ r: full precision, dequantize_position exactly).
std::vector<Vec3> refined_base_points(const PositionGrid& grid, const std::vector<GridPoint>& q,
                                      const BaseRefinement& r, int known_bits);
// Refinement bits known after `planes` complete chunks of `plane_count`.
int refinement_bits_known(const BaseRefinement& r, int planes, int plane_count);

// The encoder's schedule (informative, spec/02 §8): refinement bit b goes to
// the first plane n whose level-0 threshold 2^n·Δ is at or below
// 2^(b + shift)·step; the bits that plane 0 would carry stay in the chunk.
// At most B − 1 bits are refined; none if plane_count is 0.
BaseRefinement choose_base_refinement(const PositionGrid& grid, double delta, int top_plane, int plane_count,
                                      int shift);

struct BaseMeshEncodeOptions {
  bool allow_zstd = true;   // try zstd and keep it only if strictly smaller
  int zstd_level = 19;      // deterministic for a given libzstd version
  bool allow_traversal = true;  // method 2 when the base is in traversal order and it is strictly smaller
  BaseRefinement refinement;    // r = 0: every bit in the chunk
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
// The points are the reconstruction before any refinement bit.
StatusOr<TriMesh> decode_base_mesh(const uint8_t* data, size_t size, const PositionGrid& grid,
                                   const DecodeLimits& limits);

// The same with what a progressive decoder needs: the coarse integers (top
// B − r bits, already shifted into place: q with its r low bits 0) and the
// refinement schedule (validated: r < B, entries non-decreasing).
struct DecodedBase {
  TriMesh mesh;
  std::vector<GridPoint> q;
  BaseRefinement refinement;
};
StatusOr<DecodedBase> decode_base_chunk(const uint8_t* data, size_t size, const PositionGrid& grid,
                                        const DecodeLimits& limits);

// Decoder side: takes refinement bytes as they arrive, one chunk after the
// other; the positions change once a pass (one bit of every coordinate) is
// complete (O(V0) per pass).
class BaseRefiner {
 public:
  BaseRefiner() = default;
  BaseRefiner(const PositionGrid& grid, DecodedBase base, int plane_count);
  // Bytes of refinement at the start of chunk k.
  uint64_t plane_bytes(int k) const;
  // Feeds up to `size` bytes of chunk k's refinement (k must not decrease;
  // bytes beyond plane_bytes(k) are not taken). Returns the bytes taken in
  // *taken. kCorrupt if a padding bit of the last byte is 1.
  Status feed(int k, const uint8_t* data, size_t size, size_t* taken);
  uint64_t fed(int k) const { return k == plane_ ? fed_ : (k < plane_ ? plane_bytes(k) : 0); }
  const std::vector<Vec3>& points() const { return mesh_.points; }
  const TriMesh& mesh() const { return mesh_; }

 private:
  PositionGrid grid_;
  TriMesh mesh_;
  std::vector<GridPoint> q_;
  BaseRefinement r_;
  int plane_count_ = 0;
  int plane_ = -1;    // chunk being fed
  uint64_t fed_ = 0;  // its bytes fed
};

// Derived, not stored: connected components and Euler characteristic
// (genus of a component = (2 - chi)/2).
struct MeshTopology {
  uint32_t components = 0;
  int64_t euler_characteristic = 0;
};
MeshTopology mesh_topology(const TriMesh& mesh);

}  // namespace nmc
