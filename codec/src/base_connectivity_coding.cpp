// Method 2 of the base mesh chunk (spec/02-base-mesh.md §7): the traversal's
// operations and, interleaved, the positions of the vertices it creates,
// predicted by the parallelogram rule (C. Touma, C. Gotsman, "Triangle mesh
// compression", Graphics Interface 1998) on the integer grid.
#include <algorithm>

#include "base_connectivity.h"
#include "base_positions.h"

namespace nmc {
namespace base_traversal {

namespace {

using base_coding::ResidualContexts;
constexpr int kAfterStart = kOpCount;  // the operation context after a component start

struct OpContexts {
  OpContexts() {
    std::fill(&first[0][0], &first[0][0] + (kOpCount + 1) * 4, rc::kProbInit);
    s_or_m = rc::kProbInit;
  }
  uint16_t first[kOpCount + 1][4];  // [previous op][decision: not C, not R, not L, not E]
  uint16_t s_or_m;
};

using Q = std::array<uint32_t, 3>;

// Parallelogram prediction a + b − c of the gate, clamped to the grid.
Q parallelogram(const std::vector<Q>& q, const Loop& cur, uint32_t max_q) {
  const Q &a = q[cur.front().v], &b = q[cur.back().v], &c = q[cur.back().opp];
  Q p{};
  for (int i = 0; i < 3; ++i) {
    const int64_t v = int64_t(a[i]) + int64_t(b[i]) - int64_t(c[i]);
    p[i] = static_cast<uint32_t>(std::min<int64_t>(std::max<int64_t>(v, 0), max_q));
  }
  return p;
}

}  // namespace

bool encode_body(const TriMesh& base, const std::vector<Q>& q, int bits, std::vector<uint8_t>* coded) {
  const uint32_t V = static_cast<uint32_t>(base.points.size());
  if (V > kMaxTraversalVertices) return false;
  std::vector<Step> steps;
  std::vector<uint32_t> new_to_old;
  std::vector<Face> faces;
  if (!traverse(base.faces, V, &steps, &new_to_old, &faces) || faces != base.faces) return false;
  for (uint32_t i = 0; i < V; ++i)
    if (new_to_old[i] != i) return false;
  if (q.size() != V || bits < 1 || bits > 31) return false;
  const uint32_t max_q = (uint32_t(1) << bits) - 1;

  base_coding::Sink out;
  OpContexts ops;
  ResidualContexts res;
  const auto delta = [&](uint32_t v, uint32_t from) {
    for (int i = 0; i < 3; ++i)
      out.residual(res, base_coding::kDelta, int64_t(q[v][i]) - int64_t(q[from][i]), bits);
  };
  State st(V);
  int prev = kAfterStart;
  for (const Step& s : steps) {
    if (s.start) {
      const uint32_t v = st.vertices();
      for (int i = 0; i < 3; ++i) out.raw(q[v][i], bits);
      delta(v + 1, v);
      delta(v + 2, v + 1);
      (void)st.start_component();
      prev = kAfterStart;
      continue;
    }
    uint16_t* c = ops.first[prev];
    out.bit(c[0], s.op != kC);
    if (s.op != kC) {
      out.bit(c[1], s.op != kR);
      if (s.op != kR) {
        out.bit(c[2], s.op != kL);
        if (s.op != kL) {
          out.bit(c[3], s.op != kE);
          if (s.op != kE) out.bit(ops.s_or_m, s.op == kM);
        }
      }
    }
    if (s.op == kS) out.uniform(s.j - 2, uint32_t(st.current().size() - 4));
    if (s.op == kM) {
      out.uniform(s.s, uint32_t(st.loop_count() - 1));
      out.uniform(s.j, uint32_t(st.below(s.s).size()));
    }
    if (s.op == kC) {
      const Q p = parallelogram(q, st.current(), max_q);
      const uint32_t x = st.vertices();
      for (int i = 0; i < 3; ++i)
        out.residual(res, base_coding::kParallelogram, int64_t(q[x][i]) - int64_t(p[i]), bits);
    }
    (void)st.apply(s.op, s.s, s.j);  // traverse() applied the same steps
    prev = s.op;
  }
  *coded = out.finish();
  return true;
}

Status decode_body(const uint8_t* data, size_t size, uint32_t vertex_count, uint32_t face_count, int bits,
                   TriMesh* out, std::vector<Q>* q_out) {
  base_coding::Source in(data, size);
  OpContexts ops;
  ResidualContexts res;
  std::vector<Q> q(vertex_count);
  const uint32_t max_q = bits >= 32 ? 0xFFFFFFFFu : (uint32_t(1) << bits) - 1;
  const auto set = [&](uint32_t v, const Q& pred, int kind) -> Status {
    for (int i = 0; i < 3; ++i) {
      int64_t r = 0;
      NMC_RETURN_IF_ERROR(in.residual(res, kind, bits, &r));
      const int64_t value = int64_t(pred[i]) + r;
      if (value < 0 || value > int64_t(max_q))
        return NMC_FAILURE(kCorrupt, "base mesh: vertex %u: coordinate %lld is off the grid", v,
                           static_cast<long long>(value));
      q[v][i] = static_cast<uint32_t>(value);
    }
    return Status::ok();
  };
  State st(vertex_count);
  int prev = kAfterStart;
  for (uint32_t f = 0; f < face_count; ++f) {
    if (st.idle()) {
      NMC_RETURN_IF_ERROR(st.start_component());
      const uint32_t v = st.vertices() - 3;
      for (int i = 0; i < 3; ++i) NMC_RETURN_IF_ERROR(in.raw(bits, &q[v][i]));
      if (q[v][0] > max_q || q[v][1] > max_q || q[v][2] > max_q)
        return NMC_FAILURE(kCorrupt, "base mesh: vertex %u is off the grid", v);
      NMC_RETURN_IF_ERROR(set(v + 1, q[v], base_coding::kDelta));
      NMC_RETURN_IF_ERROR(set(v + 2, q[v + 1], base_coding::kDelta));
      prev = kAfterStart;
      continue;
    }
    uint16_t* c = ops.first[prev];
    int bit = 0;
    Op op = kC;
    NMC_RETURN_IF_ERROR(in.bit(c[0], &bit));
    if (bit) {
      op = kR;
      NMC_RETURN_IF_ERROR(in.bit(c[1], &bit));
      if (bit) {
        op = kL;
        NMC_RETURN_IF_ERROR(in.bit(c[2], &bit));
        if (bit) {
          op = kE;
          NMC_RETURN_IF_ERROR(in.bit(c[3], &bit));
          if (bit) {
            NMC_RETURN_IF_ERROR(in.bit(ops.s_or_m, &bit));
            op = bit ? kM : kS;
          }
        }
      }
    }
    uint32_t s = 0, j = 0;
    if (op == kS) {
      const size_t n = st.current().size();
      if (n < 5) return NMC_FAILURE(kCorrupt, "base mesh: S on a loop of %zu vertices", n);
      NMC_RETURN_IF_ERROR(in.uniform(uint32_t(n - 4), &j));
      j += 2;
    } else if (op == kM) {
      if (st.loop_count() < 2) return NMC_FAILURE(kCorrupt, "base mesh: M with a single loop");
      NMC_RETURN_IF_ERROR(in.uniform(uint32_t(st.loop_count() - 1), &s));
      NMC_RETURN_IF_ERROR(in.uniform(uint32_t(st.below(s).size()), &j));
    } else if (op == kC) {
      if (st.vertices() >= vertex_count)
        return NMC_FAILURE(kCorrupt, "base mesh: more than %u vertices are created", vertex_count);
      NMC_RETURN_IF_ERROR(set(st.vertices(), parallelogram(q, st.current(), max_q), base_coding::kParallelogram));
    }
    NMC_RETURN_IF_ERROR(st.apply(op, s, j));
    prev = op;
  }
  if (!st.idle()) return NMC_FAILURE(kCorrupt, "base mesh: %u faces leave the traversal open", face_count);
  if (st.vertices() != vertex_count)
    return NMC_FAILURE(kCorrupt, "base mesh: the traversal makes %u of %u vertices", st.vertices(), vertex_count);
  NMC_RETURN_IF_ERROR(in.finish());
  out->faces = st.faces();
  *q_out = std::move(q);
  return Status::ok();
}

}  // namespace base_traversal
}  // namespace nmc
