// nmc/codec/encoder.h — a semi-regular normal mesh → a .nmc byte stream.
//
// The base mesh goes first (its positions already on the header's grid), then
// one chunk per coefficient bit-plane (spec/01, spec/02, spec/04). The normal
// component is quantized closed-loop: each level's offset is measured from the
// prediction and normal the decoder will compute from the *reconstructed*
// coarser levels, so decoding the whole stream lands every vertex within half
// a quantization step of the input in each frame component (tangential ones
// too, non-zero only at non-normal vertices). Exception, with
// EncodeOptions::guard_plane_ends: a value moved across a refinement boundary
// so that a plane end does not lose quality is off by at most 1/8 of that
// plane's interval (codec/src/prefix_nudge.cpp; only where a plane end would
// otherwise lose quality).
#pragma once

#include <cstdint>
#include <vector>

#include "nmc/codec/base_mesh.h"
#include "nmc/codec/hierarchy.h"
#include "nmc/codec/transform.h"
#include "nmc/codec/zerotree.h"
#include "nmc/format/container.h"

namespace nmc {

// What the encoder codes: a semi-regular mesh in canonical order (spec/03).
struct EncodeInput {
  TriMesh base;                    // level 0; positions on the grid of (input_box, position_bits)
  std::vector<Vec3> finest_points; // V_L points, canonical order; the first V0 equal base.points
  int levels = 0;                  // L
  // Information about the original input, stored in the header so rates and
  // relative errors can be computed from the file alone.
  uint64_t input_vertices = 0, input_faces = 0;
  BoundingBox input_box;
  int position_bits = 16;
};

struct EncodeOptions {
  ZerotreeOptions coder;                 // quantization step / plane count / γ / tangential
  BaseMeshEncodeOptions base;
  std::vector<RdPoint> rd_table;         // informative table for the header (see encode_with_rd_table)
  // Check every bit-plane end against the end of its sorting pass and move
  // values lying just below or above a refinement boundary across it where the
  // plane end would lose quality (codec/src/prefix_nudge.cpp). false: plain
  // rounding (the stream of earlier versions).
  bool guard_plane_ends = true;
  // Progressive base precision (spec/02 §8): the base's low coordinate bits
  // go into the bit-plane chunks, bit b into the first plane whose level-0
  // threshold is ≤ 2^(b + base_refine_shift) grid steps. false: all in the
  // base chunk (Refine_Bits 0).
  bool progressive_base = true;
  int base_refine_shift = 2;  // measured on the dev set (spec/04 §9): 1 and 2 tie, 0 and 3 lose
};

// An encoded stream before it is laid out as a file: lets callers cut it at a
// byte budget or add a rate–distortion table without re-encoding.
struct EncodedStream {
  FileHeader header;
  std::vector<uint8_t> base_chunk;
  EncodedCoefficients coefficients;
  QuantizedPyramid quantized;  // what the planes code (for the encoder's own reconstructions)
  std::vector<GridPoint> base_q;  // full-precision base coordinates
  BaseRefinement base_refinement; // which chunk carries which of their low bits
};

// The payload of bit-plane chunk k when `plane_count` chunks are written: the
// base refinement bytes (spec/02 §8) then the coefficient plane.
std::vector<uint8_t> plane_chunk_payload(const EncodedStream& stream, int k, int plane_count);

// Validates the input (hierarchy of the base, counts, finite points, base on
// the grid) and encodes. Deterministic: same input and options, same bytes.
// Errors: kInvalidArgument naming the problem.
StatusOr<EncodedStream> encode_stream(const EncodeInput& input, const EncodeOptions& options = {});

// Lays the stream out as a complete file of at most max_bytes bytes (0 = no
// limit): bit-planes that do not fit are dropped and the last one kept may be
// cut, which the TOC marks (chunk flag kChunkFlagPartial) so a decoder knows
// not to expect its tail. kInvalidArgument if not even header, TOC and base
// mesh fit.
StatusOr<std::vector<uint8_t>> write_stream(const EncodedStream& stream, uint64_t max_bytes = 0);

// Byte offsets (counted from the start of the chunk area, as RdPoint counts)
// at which each bit-plane ends, for building a rate–distortion table.
std::vector<uint64_t> plane_end_offsets(const EncodedStream& stream);

// The encoder's own reconstruction after `planes` complete bit-planes, at
// level `level` (≤ L): what a decoder shows at that prefix.
TriMesh reconstruct_at_planes(const EncodedStream& stream, const Hierarchy& h, int planes, int level);

// An already remeshed input (as `nmc remesh` writes it): recognises a mesh
// whose faces are exactly a canonical `levels`-level quadrisection hierarchy.
struct RemeshedInput {
  TriMesh base;
  std::vector<Vec3> finest_points;
  Hierarchy hierarchy;
};
StatusOr<RemeshedInput> recognize_semi_regular(const TriMesh& mesh, int levels);
// Tries every level count from the largest the face count allows down to 1.
StatusOr<RemeshedInput> recognize_semi_regular_any(const TriMesh& mesh, int* levels);

}  // namespace nmc
