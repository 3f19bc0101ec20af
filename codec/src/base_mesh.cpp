// The base mesh chunk (spec/02-base-mesh.md): the coarsest level of a normal
// mesh (Guskov, Vidimče, Sweldens, Schröder, "Normal Meshes", SIGGRAPH 2000),
// quantized on the input's bounding-box grid and stored as a plain face list
// (methods 0, 1; algorithm.md §11.5) or as a range-coded traversal (method 2,
// base_connectivity*.cpp). The decoder validates it completely: every finer
// level is built on it, so it must be a closed, oriented 2-manifold.
#include "nmc/codec/base_mesh.h"

#include <zstd.h>

#include <algorithm>
#include <cmath>

#include "base_connectivity.h"
#include "nmc/codec/hierarchy.h"
#include "nmc/format/byte_io.h"

namespace nmc {

namespace {

// Smallest b with 2^b ≥ n (n ≥ 1): bits per vertex index.
int index_bits(uint64_t n) {
  int b = 0;
  while ((uint64_t(1) << b) < n) ++b;
  return b;
}

uint64_t body_bits(uint64_t vertices, uint64_t faces, int position_bits) {
  return 3 * vertices * uint64_t(position_bits) + 3 * faces * uint64_t(index_bits(vertices));
}

std::vector<uint8_t> pack_body(const TriMesh& base, const std::vector<GridPoint>& q, int bits) {
  BitWriter w;
  for (const GridPoint& p : q)
    for (int i = 0; i < 3; ++i) w.write_bits(p[i], bits);
  const int b = index_bits(base.points.size());
  for (const Face& f : base.faces)
    for (int k = 0; k < 3; ++k) w.write_bits(f[k], b);
  return w.finish();
}

// Validates connectivity (spec/02 §4). Face indices are already < V.
Status validate_connectivity(const std::vector<Face>& faces, uint32_t vertex_count, uint32_t max_valence) {
  const size_t F = faces.size();
  for (size_t f = 0; f < F; ++f) {
    const Face& t = faces[f];
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2])
      return NMC_FAILURE(kCorrupt, "base mesh: face %zu is degenerate (%u %u %u)", f, t[0], t[1], t[2]);
  }
  {  // Duplicate faces, in either orientation.
    std::vector<std::pair<Face, uint32_t>> sorted(F);
    for (size_t f = 0; f < F; ++f) {
      Face t = faces[f];
      std::sort(t.begin(), t.end());
      sorted[f] = {t, uint32_t(f)};
    }
    std::sort(sorted.begin(), sorted.end());
    for (size_t i = 1; i < F; ++i)
      if (sorted[i].first == sorted[i - 1].first)
        return NMC_FAILURE(kCorrupt, "base mesh: faces %u and %u use the same vertices", sorted[i - 1].second,
                           sorted[i].second);
  }
  // Directed edges: each must occur once, and its reverse once. Together this
  // is "closed, edge-manifold and consistently oriented".
  std::vector<uint64_t> half(3 * F);
  for (size_t f = 0; f < F; ++f)
    for (int k = 0; k < 3; ++k) half[3 * f + k] = (uint64_t(faces[f][k]) << 32) | faces[f][(k + 1) % 3];
  std::sort(half.begin(), half.end());
  // Repeated directed edges first: a flipped face also leaves a twin missing,
  // and "not closed" would be the wrong diagnosis.
  for (size_t i = 1; i < half.size(); ++i)
    if (half[i] == half[i - 1])
      return NMC_FAILURE(kCorrupt,
                         "base mesh: edge %u->%u is used twice in the same direction (non-manifold or "
                         "inconsistently oriented)",
                         uint32_t(half[i] >> 32), uint32_t(half[i]));
  for (size_t i = 0; i < half.size(); ++i) {
    const uint32_t a = uint32_t(half[i] >> 32), b = uint32_t(half[i]);
    const uint64_t twin = (uint64_t(b) << 32) | a;
    if (!std::binary_search(half.begin(), half.end(), twin))
      return NMC_FAILURE(kCorrupt, "base mesh: edge %u-%u has one face (the mesh is not closed)", a, b);
  }
  // Valence and one fan per vertex. At vertex v of face (v,u,w) the fan has
  // the step u -> w; the steps at v must form a single cycle.
  std::vector<uint32_t> valence(vertex_count, 0);
  for (const Face& t : faces)
    for (int k = 0; k < 3; ++k) ++valence[t[k]];
  for (uint32_t v = 0; v < vertex_count; ++v) {
    if (valence[v] == 0) return NMC_FAILURE(kCorrupt, "base mesh: vertex %u is not used by any face", v);
    if (valence[v] < 3) return NMC_FAILURE(kCorrupt, "base mesh: vertex %u has valence %u < 3", v, valence[v]);
    if (valence[v] > uint32_t(kMaxValence))
      return NMC_FAILURE(kCorrupt, "base mesh: vertex %u has valence %u > %d", v, valence[v], kMaxValence);
    if (valence[v] > max_valence)
      return NMC_FAILURE(kLimitExceeded, "base mesh: vertex %u has valence %u, limit %u", v, valence[v],
                         max_valence);
  }
  std::vector<uint32_t> start(size_t(vertex_count) + 1, 0);
  for (uint32_t v = 0; v < vertex_count; ++v) start[v + 1] = start[v] + valence[v];
  std::vector<std::pair<uint32_t, uint32_t>> steps(start[vertex_count]);
  std::vector<uint32_t> fill(start.begin(), start.end() - 1);
  for (const Face& t : faces)
    for (int k = 0; k < 3; ++k) steps[fill[t[k]]++] = {t[(k + 1) % 3], t[(k + 2) % 3]};
  for (uint32_t v = 0; v < vertex_count; ++v) {
    const uint32_t lo = start[v], k = valence[v];
    const uint32_t first = steps[lo].first;
    uint32_t cur = first;
    for (uint32_t n = 1; n <= k; ++n) {
      uint32_t next = UINT32_MAX;
      for (uint32_t i = lo; i < lo + k; ++i)
        if (steps[i].first == cur) {
          next = steps[i].second;
          break;
        }
      // The edge checks above make the steps a permutation, so next exists.
      if (next == UINT32_MAX) return NMC_FAILURE(kCorrupt, "base mesh: vertex %u has a broken fan", v);
      cur = next;
      if (cur == first && n < k)
        return NMC_FAILURE(kCorrupt, "base mesh: vertex %u is non-manifold (its faces form more than one fan)", v);
    }
  }
  return Status::ok();
}

}  // namespace

// Shifts the coarse integers into place and reconstructs the points with no
// refinement bit known.
static void finish_coarse(const PositionGrid& grid, DecodedBase* b) {
  for (GridPoint& p : b->q)
    for (uint32_t& c : p) c <<= b->refinement.bits;
  b->mesh.points = refined_base_points(grid, b->q, b->refinement, 0);
}

PositionGrid make_position_grid(const BoundingBox& input_box, int bits) {
  // The grid of the box the header can store (binary32, rounded outward:
  // spec/01 §4), so the encoder's grid is the decoder's.
  const BoundingBox box = storable_box(input_box);
  PositionGrid g;
  g.origin = box.min;
  g.bits = bits;
  const double dx = box.max.x - box.min.x;
  const double dy = box.max.y - box.min.y;
  const double dz = box.max.z - box.min.z;
  double extent = dx;
  if (dy > extent) extent = dy;
  if (dz > extent) extent = dz;
  const double cells = double(g.max_q());  // 2^bits - 1, exact in binary64
  g.step = extent > 0 ? extent / cells : 1.0;
  return g;
}

PositionGrid position_grid(const FileHeader& header) {
  BoundingBox box;
  box.min = Vec3(header.box_min[0], header.box_min[1], header.box_min[2]);
  box.max = Vec3(header.box_max[0], header.box_max[1], header.box_max[2]);
  return make_position_grid(box, header.position_bits);
}

BoundingBox storable_box(const BoundingBox& box) {
  BoundingBox out;
  for (int i = 0; i < 3; ++i) {
    out.min[i] = round_down_f32(box.min[i]);
    out.max[i] = round_up_f32(box.max[i]);
  }
  return out;
}

void set_header_grid(FileHeader* header, const BoundingBox& input_box, int bits) {
  const BoundingBox box = storable_box(input_box);
  for (int i = 0; i < 3; ++i) {
    header->box_min[i] = box.min[i];
    header->box_max[i] = box.max[i];
  }
  header->position_bits = static_cast<uint8_t>(bits);
}

std::array<uint32_t, 3> quantize_position(const PositionGrid& grid, const Vec3& p) {
  std::array<uint32_t, 3> q{};
  const double top = double(grid.max_q());
  for (int i = 0; i < 3; ++i) {
    const double t = std::floor((p[i] - grid.origin[i]) / grid.step + 0.5);
    if (!(t >= 0)) q[i] = 0;  // also NaN
    else if (t >= top) q[i] = grid.max_q();
    else q[i] = static_cast<uint32_t>(t);
  }
  return q;
}

Vec3 dequantize_position(const PositionGrid& grid, const std::array<uint32_t, 3>& q) {
  Vec3 p;
  for (int i = 0; i < 3; ++i) {
    const double offset = double(q[i]) * grid.step;  // rounded product, then rounded sum
    p[i] = grid.origin[i] + offset;
  }
  return p;
}

void quantize_mesh_positions(TriMesh& mesh, const PositionGrid& grid) {
  for (Vec3& p : mesh.points) p = dequantize_position(grid, quantize_position(grid, p));
}

size_t encode_base_mesh_bound(size_t vertices, size_t faces, int bits) {
  // Counts, method, Refine_Bits and at most 30 Refine_Plane bytes, the raw body.
  return 5 + 5 + 1 + 1 + 30 + static_cast<size_t>((body_bits(vertices, faces, bits) + 7) / 8);
}

std::vector<uint8_t> encode_base_mesh(const TriMesh& base, const PositionGrid& grid,
                                      const BaseMeshEncodeOptions& options) {
  // The chunk's grid: the top B − r bits of every coordinate.
  const BaseRefinement& refine = options.refinement;
  const int coarse_bits = grid.bits - refine.bits;
  std::vector<GridPoint> q(base.points.size());
  for (size_t v = 0; v < q.size(); ++v) {
    q[v] = quantize_position(grid, base.points[v]);
    for (uint32_t& c : q[v]) c >>= refine.bits;
  }
  const std::vector<uint8_t> raw = pack_body(base, q, coarse_bits);
  ByteWriter w;
  w.write_varint(base.points.size());
  w.write_varint(base.faces.size());
  std::vector<uint8_t> body = raw;
  BaseMeshMethod method = BaseMeshMethod::kRaw;
  if (options.allow_zstd && !raw.empty()) {
    std::vector<uint8_t> packed(ZSTD_compressBound(raw.size()));
    const size_t n = ZSTD_compress(packed.data(), packed.size(), raw.data(), raw.size(), options.zstd_level);
    if (!ZSTD_isError(n) && n < raw.size()) {
      packed.resize(n);
      body = std::move(packed);
      method = BaseMeshMethod::kZstd;
    }
  }
  if (options.allow_traversal) {
    std::vector<uint8_t> coded;
    ByteWriter t;
    const bool ok = base_traversal::encode_body(base, q, coarse_bits, &coded);
    t.write_varint(coded.size());
    t.write_bytes(coded);
    if (ok && t.size() < body.size()) {
      body = t.take();
      method = BaseMeshMethod::kTraversal;
    }
  }
  w.write_u8(static_cast<uint8_t>(method));
  w.write_u8(static_cast<uint8_t>(refine.bits));
  for (int i = 0; i < refine.bits; ++i) w.write_u8(refine.plane[i]);
  w.write_bytes(body);
  return w.take();
}

StatusOr<TriMesh> decode_base_mesh(const uint8_t* data, size_t size, const PositionGrid& grid,
                                   const DecodeLimits& limits) {
  NMC_ASSIGN_OR_RETURN(DecodedBase b, decode_base_chunk(data, size, grid, limits));
  return std::move(b.mesh);
}

StatusOr<DecodedBase> decode_base_chunk(const uint8_t* data, size_t size, const PositionGrid& grid,
                                        const DecodeLimits& limits) {
  if (grid.bits < 1 || grid.bits > 31 || !(grid.step > 0) || !std::isfinite(grid.step))
    return NMC_FAILURE(kInvalidArgument, "base mesh: invalid position grid");
  ByteReader r(data, size);
  uint32_t V = 0, F = 0;
  uint8_t method = 0;
  Status s = r.read_varint32(&V);
  if (s) s = r.read_varint32(&F);
  if (s) s = r.read_u8(&method);
  // The chunk is complete and length-delimited: a short read is corruption.
  if (!s) return NMC_FAILURE(kCorrupt, "base mesh: counts: %s", s.message().c_str());
  if (V > limits.max_base_vertices)
    return NMC_FAILURE(kLimitExceeded, "base mesh: %u vertices, limit %u", V, limits.max_base_vertices);
  if (V < 4) return NMC_FAILURE(kCorrupt, "base mesh: %u vertices, a closed mesh needs at least 4", V);
  if (F < 4 || F % 2 != 0)
    return NMC_FAILURE(kCorrupt, "base mesh: %u faces (a closed triangle mesh has an even number >= 4)", F);
  // Every face has 3 corners and each vertex is in at most `valence` faces,
  // so 3F ≤ valence·V. Checked before the face list is allocated.
  const uint64_t valence = std::min<uint64_t>(limits.max_valence, uint64_t(kMaxValence));
  if (3 * uint64_t(F) > valence * V)
    return NMC_FAILURE(kLimitExceeded, "base mesh: %u faces on %u vertices needs a valence above %llu", F, V,
                       static_cast<unsigned long long>(valence));
  if (method == static_cast<uint8_t>(BaseMeshMethod::kTraversal) && V > base_traversal::kMaxTraversalVertices)
    return NMC_FAILURE(kCorrupt, "base mesh: method 2 with %u vertices, at most %u", V,
                       base_traversal::kMaxTraversalVertices);
  // Progressive precision (spec/02 §3): r low bits come in the bit-plane chunks.
  DecodedBase out;
  uint8_t refine_bits = 0;
  if (!r.read_u8(&refine_bits).is_ok()) return NMC_FAILURE(kCorrupt, "base mesh: no Refine_Bits byte");
  if (refine_bits >= grid.bits)
    return NMC_FAILURE(kCorrupt, "base mesh: %u refinement bits on a %d-bit grid (at most %d)", unsigned(refine_bits),
                       grid.bits, grid.bits - 1);
  out.refinement.bits = refine_bits;
  out.refinement.plane.resize(refine_bits);
  for (int i = 0; i < refine_bits; ++i) {
    if (!r.read_u8(&out.refinement.plane[i]).is_ok())
      return NMC_FAILURE(kCorrupt, "base mesh: Refine_Plane %d of %u is missing", i, unsigned(refine_bits));
    if (i > 0 && out.refinement.plane[i] < out.refinement.plane[i - 1])
      return NMC_FAILURE(kCorrupt, "base mesh: Refine_Plane %d is %u, below the previous %u", i,
                         unsigned(out.refinement.plane[i]), unsigned(out.refinement.plane[i - 1]));
  }
  const int coarse_bits = grid.bits - refine_bits;
  if (method == static_cast<uint8_t>(BaseMeshMethod::kTraversal)) {
    // spec/02 §7: the stored size must be what is left, so a cut chunk fails here.
    uint64_t coded = 0;
    if (!r.read_varint64(&coded).is_ok() || coded != r.remaining())
      return NMC_FAILURE(kCorrupt, "base mesh: the traversal body size does not match the %zu bytes left",
                         r.remaining());
    NMC_RETURN_IF_ERROR(
        base_traversal::decode_body(r.cursor(), r.remaining(), V, F, coarse_bits, &out.mesh, &out.q));
    NMC_RETURN_IF_ERROR(validate_connectivity(out.mesh.faces, V, static_cast<uint32_t>(valence)));
    finish_coarse(grid, &out);
    return out;
  }
  const uint64_t bits = body_bits(V, F, coarse_bits);
  const uint64_t body_bytes = (bits + 7) / 8;  // V < 2^32, F ≤ 32V/3: under 2^44
  std::vector<uint8_t> unpacked;
  ByteSpan body{r.cursor(), r.remaining()};
  if (method == static_cast<uint8_t>(BaseMeshMethod::kRaw)) {
    if (r.remaining() != body_bytes)
      return NMC_FAILURE(kCorrupt, "base mesh: body is %zu bytes, %u vertices and %u faces need %llu", r.remaining(),
                         V, F, static_cast<unsigned long long>(body_bytes));
  } else if (method == static_cast<uint8_t>(BaseMeshMethod::kZstd)) {
    // Exactly one zstd frame, decompressing to exactly body_bytes: the output
    // size comes from the (limit-checked) counts, never from the frame.
    const size_t frame = ZSTD_findFrameCompressedSize(body.data, body.size);
    if (ZSTD_isError(frame) || frame != body.size)
      return NMC_FAILURE(kCorrupt, "base mesh: body is not exactly one zstd frame");
    const unsigned long long content = ZSTD_getFrameContentSize(body.data, body.size);
    if (content == ZSTD_CONTENTSIZE_ERROR || (content != ZSTD_CONTENTSIZE_UNKNOWN && content != body_bytes))
      return NMC_FAILURE(kCorrupt, "base mesh: zstd frame holds %llu bytes, %llu expected", content,
                         static_cast<unsigned long long>(body_bytes));
    unpacked.resize(static_cast<size_t>(body_bytes));
    const size_t n = ZSTD_decompress(unpacked.data(), unpacked.size(), body.data, body.size);
    if (ZSTD_isError(n)) return NMC_FAILURE(kCorrupt, "base mesh: zstd: %s", ZSTD_getErrorName(n));
    if (n != body_bytes)
      return NMC_FAILURE(kCorrupt, "base mesh: zstd frame holds %zu bytes, %llu expected", n,
                         static_cast<unsigned long long>(body_bytes));
    body = {unpacked.data(), unpacked.size()};
  } else {
    return NMC_FAILURE(kUnsupportedFeature, "base mesh: unknown method %u", method);
  }

  TriMesh& mesh = out.mesh;
  out.q.resize(V);
  mesh.faces.resize(F);
  BitReader bits_in(body.data, body.size);
  for (uint32_t v = 0; v < V; ++v)
    for (int i = 0; i < 3; ++i) NMC_RETURN_IF_ERROR(bits_in.read_bits(coarse_bits, &out.q[v][i]));
  const int b = index_bits(V);
  for (uint32_t f = 0; f < F; ++f) {
    for (int k = 0; k < 3; ++k) {
      uint32_t idx = 0;
      NMC_RETURN_IF_ERROR(bits_in.read_bits(b, &idx));
      if (idx >= V) return NMC_FAILURE(kCorrupt, "base mesh: face %u: vertex index %u >= %u", f, idx, V);
      mesh.faces[f][k] = idx;
    }
  }
  NMC_RETURN_IF_ERROR(bits_in.expect_zero_padding_and_end("base mesh"));
  NMC_RETURN_IF_ERROR(validate_connectivity(mesh.faces, V, static_cast<uint32_t>(valence)));
  finish_coarse(grid, &out);
  return out;
}

MeshTopology mesh_topology(const TriMesh& mesh) {
  const size_t V = mesh.points.size();
  std::vector<uint32_t> parent(V);
  for (size_t i = 0; i < V; ++i) parent[i] = uint32_t(i);
  auto find = [&](uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  std::vector<uint64_t> edges;
  edges.reserve(mesh.faces.size() * 3);
  std::vector<bool> used(V, false);
  for (const Face& f : mesh.faces) {
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = f[k], b = f[(k + 1) % 3];
      if (a >= V || b >= V) continue;
      used[a] = true;
      parent[find(a)] = find(b);
      edges.push_back(a < b ? (uint64_t(a) << 32 | b) : (uint64_t(b) << 32 | a));
    }
  }
  std::sort(edges.begin(), edges.end());
  const int64_t E = std::unique(edges.begin(), edges.end()) - edges.begin();
  MeshTopology t;
  int64_t used_vertices = 0;
  for (size_t i = 0; i < V; ++i) {
    if (!used[i]) continue;
    ++used_vertices;
    if (find(uint32_t(i)) == i) ++t.components;
  }
  t.euler_characteristic = used_vertices - E + int64_t(mesh.faces.size());
  return t;
}

}  // namespace nmc
