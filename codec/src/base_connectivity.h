// Base-mesh connectivity traversal (internal; normative in spec/02-base-mesh.md §7).
//
// A cut-border machine in the Edgebreaker family (J. Rossignac, "Edgebreaker:
// Connectivity compression for triangle meshes", IEEE TVCG 1999; S. Gumhold,
// W. Straßer, "Real time compression of triangle mesh connectivity", SIGGRAPH
// 1998): the processed faces are bounded by cyclic loops of vertices; the gate
// is the edge from the last to the first vertex of the current loop and every
// operation attaches the one face across it. C adds a new vertex, L and R glue
// to the loop's neighbour, E closes, S splits a loop and M merges two (handles).
// Encoder and decoder share this state machine, so the encoder's output order is
// by construction the decoder's.
#pragma once

#include <cstdint>
#include <deque>
#include <vector>

#include "nmc/codec/base_mesh.h"
#include "nmc/codec/mesh.h"
#include "nmc/format/status.h"

namespace nmc {
namespace base_traversal {

// On-disk symbol values (spec/02 §7.3): never renumber.
enum Op : uint8_t { kC = 0, kL = 1, kR = 2, kE = 3, kS = 4, kM = 5 };
constexpr int kOpCount = 6;

// The largest V0 method 2 accepts: bounds the decoder's work on hostile data
// (a split or merge copies at most a loop).
constexpr uint32_t kMaxTraversalVertices = 4096;

// One loop element: a vertex and the third vertex of the processed face on the
// boundary edge from this element to the next.
struct Corner {
  uint32_t v, opp;
};
using Loop = std::deque<Corner>;

class State {
 public:
  explicit State(uint32_t vertex_count) : vertex_count_(vertex_count) {}

  bool idle() const { return stack_.empty(); }
  uint32_t vertices() const { return next_vertex_; }
  const std::vector<Face>& faces() const { return faces_; }
  const Loop& current() const { return stack_.back(); }
  size_t loop_count() const { return stack_.size(); }
  // Loop s below the current one (s = 0: directly below).
  const Loop& below(uint32_t s) const { return stack_[stack_.size() - 2 - s]; }

  // Starts a component with face (v, v+1, v+2), v the next new vertex. Precondition: idle().
  Status start_component();
  // Attaches the face across the gate. s and j are the operands of S (j) and M (s, j).
  // Every precondition on the data is checked: kCorrupt when it fails.
  Status apply(Op op, uint32_t s = 0, uint32_t j = 0);

 private:
  uint32_t vertex_count_;
  uint32_t next_vertex_ = 0;
  std::vector<Loop> stack_;  // back() is the current loop
  std::vector<Face> faces_;
};

// One step of an encoder traversal.
struct Step {
  bool start = false;  // a new component (three new vertices), else the op below
  Op op = kC;
  uint32_t s = 0, j = 0;
};

// The traversal of a closed, oriented, manifold mesh (the encoder's side):
// components start at their lowest unprocessed face, kept as rotated.
// On success *steps replays it on a State, *new_to_old[i] is the old index of
// the new vertex i and *faces the faces in the decoder's order and rotation.
// Returns false if the mesh is not one the traversal can code (never for a
// mesh decode_base_mesh accepts, with V0 ≤ kMaxTraversalVertices).
bool traverse(const std::vector<Face>& faces, uint32_t vertex_count, std::vector<Step>* steps,
              std::vector<uint32_t>* new_to_old, std::vector<Face>* new_faces);

// Method 2 body (spec/02 §7): the range-coded traversal with the positions of
// new vertices interleaved. False if `base` is not in its traversal order
// (traverse() would renumber it) or V0 > kMaxTraversalVertices.
// Positions are the integers q (one per vertex, each < 2^bits): the coarse grid
// of spec/02 §3 when base bits are refined in the bit-plane chunks.
bool encode_body(const TriMesh& base, const std::vector<std::array<uint32_t, 3>>& q, int bits,
                 std::vector<uint8_t>* out);
// Decodes a method 2 body for counts already checked by the caller
// (V0 ≤ kMaxTraversalVertices, F0 even, 3·F0 ≤ 32·V0): faces and points, not
// yet validated as a manifold. kCorrupt on any inconsistency.
// out->faces and *q (the integer positions on the `bits`-bit grid).
Status decode_body(const uint8_t* data, size_t size, uint32_t vertex_count, uint32_t face_count, int bits,
                   TriMesh* out, std::vector<std::array<uint32_t, 3>>* q);

}  // namespace base_traversal
}  // namespace nmc
