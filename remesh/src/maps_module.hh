// ModMapsT: an OpenMesh decimater module for half-edge collapses with MAPS
// bookkeeping (Lee, Sweldens, Schröder, Cowsar, Dobkin, "MAPS", SIGGRAPH
// 1998; stage 1 of Guskov et al., "Normal Meshes", SIGGRAPH 2000, §3;
// algorithm.md §2).
//
// collapse_priority (binary; legal() changes nothing but memos): flattens star(v0)
// with the z^a map (or a less distorting chart where that one flips an input
// triangle), requires the fan from z(v1) to be valid
// (counter-clockwise, area > ε), the link condition, and well-shaped,
// unflipped faces after the collapse. With the quadric module set
// (set_priority_module) it answers "legal" only for the half-edge the
// decimater would pick among v0's, checking candidates in priority order,
// and keeps that answer until a collapse within kDirtyRadius steps (or a
// change of thresholds). MapsDecimater asks again before each collapse.
// preprocess_collapse re-expresses v0 and every original vertex
// carried by v0's faces as (face, barycentrics) of the surviving faces;
// postprocess_collapse attaches them. Faces other than the two beside v0v1
// survive an OpenMesh collapse with v1 in place of v0, so face handles stay
// valid; each assignment also records the face's vertex triple.
#pragma once

#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <OpenMesh/Tools/Decimater/BaseDecimaterT.hh>
#include <OpenMesh/Tools/Decimater/ModBaseT.hh>
#include <OpenMesh/Tools/Utils/HeapT.hh>
#include <algorithm>
#include <array>
#include <cfloat>
#include <cstddef>
#include <cstdlib>
#include <cstdio>
#include <vector>

#include "maps_geometry.h"
#include "maps_orient.h"

namespace nmc::maps {

struct MapsTraits : OpenMesh::DefaultTraits {
  typedef OpenMesh::Vec3d Point;
  typedef OpenMesh::Vec3d Normal;
};
using MapsMesh = OpenMesh::TriMesh_ArrayKernelT<MapsTraits>;

// Where an original vertex lies in the current mesh.
struct Assignment {
  int face = -1;                    // face index; -1 while the vertex is still in the mesh
  std::array<uint32_t, 3> tri{};    // the face's vertices when assigned
  std::array<double, 3> b{};        // barycentrics on tri
};

struct MapsState {
  std::vector<Assignment> assign;              // per mesh vertex
  std::vector<std::vector<uint32_t>> carried;  // per face: removed vertices inside it
  double min_quality = 0.2, min_dot = 0.2, fan_epsilon = 1e-10;
  size_t inconsistent = 0;  // bookkeeping mismatches (should stay 0)
  size_t collapses = 0;
  size_t refused[16] = {};  // per legality test, counted per evaluation (diagnostics)

  // Input triangles (vertex ids of the mesh) and, per vertex, the ones
  // around it (tri_list[tri_begin[v] .. tri_begin[v+1]]): a collapse that
  // would flip one of them in the level charts is refused. Empty: no check.
  std::vector<std::array<uint32_t, 3>> tris;
  std::vector<uint32_t> tri_begin, tri_list;
  std::vector<char> degenerate;  // zero area in 3D: cannot be kept positive

  void init(size_t n_vertices, size_t n_faces) {
    assign.assign(n_vertices, Assignment{});
    carried.assign(n_faces, {});
  }
};

inline Vec3 to_vec(const OpenMesh::Vec3d& p) { return Vec3(p[0], p[1], p[2]); }

template <class MeshT>
class ModMapsT : public OpenMesh::Decimater::ModBaseT<MeshT> {
 public:
  DECIMATING_MODULE(ModMapsT, MeshT, Maps);
  explicit ModMapsT(MeshT& mesh) : Base(mesh, true) {}
  void set_state(MapsState* state) { state_ = state; }

  // The decimater's priority module (the quadric), to skip needless checks.
  void set_priority_module(OpenMesh::Decimater::ModBaseT<MeshT>* m) { prio_ = m; }

  // The decimater (DecimaterT::heap_vertex) asks about the outgoing
  // half-edges of v0 one after another and keeps the legal one of least
  // priority, the first on ties; the answers for the others do not matter.
  // So at the first question of such a round this module finds that winner
  // itself, checking legality in order of priority and stopping at the
  // first legal one, and answers "legal" for it alone: every choice of the
  // decimater is unchanged, and most half-edges are never checked.
  float collapse_priority(const CollapseInfo& ci) override {
    const float illegal = float(Base::ILLEGAL_COLLAPSE), ok = float(Base::LEGAL_COLLAPSE);
    if (!prio_) return legal(ci) ? ok : illegal;
    const MapsState& st = *state_;
    const bool same_round = round_.v0 == ci.v0 && round_.collapses == st.collapses &&
                            round_.min_quality == st.min_quality && round_.min_dot == st.min_dot &&
                            std::find(round_.seen.begin(), round_.seen.end(), ci.v0v1) == round_.seen.end();
    if (!same_round) {
      round_.v0 = ci.v0;
      round_.collapses = st.collapses;
      round_.min_quality = st.min_quality;
      round_.min_dot = st.min_dot;
      round_.seen.clear();
      // The last answer for v0 holds while nothing within kDirtyRadius steps
      // changed and the thresholds are the same.
      const size_t vi = size_t(ci.v0.idx());
      if (cache_.size() < Base::mesh().n_vertices()) cache_.resize(Base::mesh().n_vertices());
      if (dirty_.size() < Base::mesh().n_vertices()) dirty_.resize(Base::mesh().n_vertices(), 0);
      Cached& c = cache_[vi];
      if (c.valid && dirty_[vi] <= c.time && c.min_quality == st.min_quality && c.min_dot == st.min_dot) {
        round_.winner = c.winner;
      } else {
        round_.winner = find_winner(ci.v0);
        c = Cached{true, st.collapses, st.min_quality, st.min_dot, round_.winner};
      }
    }
    round_.seen.push_back(ci.v0v1);
    return ci.v0v1 == round_.winner ? ok : illegal;
  }

  // Whether the collapse is legal in the current mesh (for tests: a
  // decimater must not perform a collapse this refuses).
  bool legal_now(const CollapseInfo& ci) { return legal(ci); }

  // Diagnostics (NMC_MAPS_DEBUG, NMC_MAPS_VERIFY): input triangles flipped
  // in the current level's charts (maps_orient.h), optionally listed.
  size_t level_flips(bool print = false) {
    MeshT& m = Base::mesh();
    const MapsState& st = *state_;
    if (pmark_.size() < st.assign.size()) pmark_.resize(st.assign.size(), 0), pindex_.resize(st.assign.size(), 0);
    ++stamp_;
    std::vector<LevelRing> rings(m.n_vertices());
    std::vector<char> have(m.n_vertices(), 0);
    auto ring = [&](uint32_t c) -> LevelRing* {
      const auto vh = typename MeshT::VertexHandle(int(c));
      if (m.status(vh).deleted()) return nullptr;
      if (!have[c]) {
        have[c] = 1;
        for (auto h = m.cvoh_ccwbegin(vh); h.is_valid(); ++h) rings[c].nb.push_back(uint32_t(m.to_vertex_handle(*h).idx()));
      }
      return &rings[c];
    };
    auto pos = [&](uint32_t v) { return point_of(v); };
    size_t n = 0;
    for (size_t t = 0; t < st.tris.size(); ++t) {
      if (st.degenerate[t]) continue;
      TriplePoint P[3];
      for (int i = 0; i < 3; ++i) P[i] = level_point(st.tris[t][i]);
      const int o = orientation_in_level(P, pos, ring);
      if (o <= 0) {
        ++n;
        if (print) std::fprintf(stderr, "  level flip tri %zu (%u %u %u) o=%d\n", t, st.tris[t][0], st.tris[t][1], st.tris[t][2], o);
      }
    }
    return n;
  }

  void preprocess_collapse(const CollapseInfo& ci) override {
    pending_.clear();
    pending_faces_.clear();
    if (!gather(ci)) {
      ++state_->inconsistent;
      return;
    }
    const size_t K = ring_.size();
    // The chart legal() accepted this collapse in (deterministic, and
    // nothing within two steps of v0 changed since: see postprocess).
    const size_t hi = size_t(ci.v0v1.idx());
    const int chart = hi < chart_of_.size() ? chart_of_[hi] : first_chart(to_vec(ci.p0));
    if (chart < 0 || !flat_chart(to_vec(ci.p0), chart)) ++state_->inconsistent;  // stale check; keep going
    const uint32_t v1 = uint32_t(ci.v1.idx());
    // Surviving fan faces: f_k for k = 1..K-2 become (v1, r_k, r_{k+1}).
    for (size_t k = 1; k + 1 < K; ++k)
      pending_faces_.push_back({faces_[k], {v1, uint32_t(ring_[k]), uint32_t(ring_[k + 1])}});
    relocate_all(ci);
    for (size_t k = 0; k < K; ++k) state_->carried[faces_[k]].clear();
  }

  void postprocess_collapse(const CollapseInfo& ci) override {
    MeshT& m = Base::mesh();
    // Every fan face must have survived as (v1, r_k, r_{k+1}).
    for (const auto& pf : pending_faces_) {
      const auto fh = m.face_handle(pf.face);
      if (m.status(fh).deleted()) {
        ++state_->inconsistent;
        continue;
      }
      int hits = 0;
      for (auto v : m.fv_range(fh))
        for (uint32_t w : pf.tri) hits += uint32_t(v.idx()) == w;
      if (hits != 3) ++state_->inconsistent;
    }
    for (const Pending& q : pending_) {
      state_->assign[q.vertex] = q.a;
      state_->carried[q.face].push_back(q.vertex);
    }
    pending_.clear();
    ++state_->collapses;
    // NMC_MAPS_VERIFY: recount the whole level after every collapse (slow)
    // and report the collapses that change the count.
    static const bool verify = std::getenv("NMC_MAPS_VERIFY") != nullptr;
    if (verify) {
      const size_t n = level_flips();
      if (n != verify_flips_)
        std::fprintf(stderr, "collapse %zu (%d -> %d, valence %zu): level flips %zu -> %zu\n", state_->collapses,
                     ci.v0.idx(), ci.v1.idx(), ring_.size(), verify_flips_, n);
      verify_flips_ = n;
    }
    // Rings changed at v1 and its neighbours (v0 is gone).
    if (cur_valid_.size() > size_t(ci.v0.idx())) {
      cur_valid_[ci.v0.idx()] = cur_valid_[ci.v1.idx()] = 0;
      for (auto w : m.vv_range(ci.v1)) cur_valid_[w.idx()] = 0;
    }
    // Answers of find_winner within kDirtyRadius steps of v1 are stale.
    ++stamp_;
    if (mark_.size() < m.n_vertices()) mark_.resize(m.n_vertices(), 0);
    if (dirty_.size() < m.n_vertices()) dirty_.resize(m.n_vertices(), 0);
    bfs_.assign(1, uint32_t(ci.v1.idx()));
    mark_[ci.v1.idx()] = stamp_;
    for (size_t begin = 0, d = 0; d <= kDirtyRadius && begin < bfs_.size(); ++d) {
      const size_t end = bfs_.size();
      for (size_t i = begin; i < end; ++i) {
        const auto x = typename MeshT::VertexHandle(int(bfs_[i]));
        dirty_[bfs_[i]] = state_->collapses;
        if (d == kDirtyRadius) continue;
        for (auto w : m.vv_range(x))
          if (mark_[w.idx()] != stamp_) mark_[w.idx()] = stamp_, bfs_.push_back(uint32_t(w.idx()));
      }
      begin = end;
    }
  }

 private:
  struct Pending {
    uint32_t vertex = 0;
    int face = 0;
    Assignment a;
    P2 z;  // image in the flat chart of star(v0)
  };
  struct PendingFace {
    int face;
    std::array<uint32_t, 3> tri;
  };

  // BaseDecimaterT::is_collapse_legal: the half-edges heap_vertex asks about.
  bool decimater_asks(const CollapseInfo& ci) {
    MeshT& m = Base::mesh();
    if (m.status(ci.v0).locked() || !m.is_collapse_ok(ci.v0v1)) return false;
    if (ci.vl.is_valid() && ci.vr.is_valid() && m.find_halfedge(ci.vl, ci.vr).is_valid() &&
        m.valence(ci.vl) == 3 && m.valence(ci.vr) == 3)
      return false;
    if (m.status(ci.v0).feature() && !m.status(m.edge_handle(ci.v0v1)).feature()) return false;
    if (m.is_boundary(ci.v0) && (!m.is_boundary(ci.v1) || (ci.vl.is_valid() && ci.vr.is_valid()))) return false;
    return m.cw_rotated_halfedge_handle(m.cw_rotated_halfedge_handle(ci.v0v1)) != ci.v0v1;
  }
  // The half-edge heap_vertex(v0) would choose (invalid if none): least
  // priority in [0, FLT_MAX) among the legal ones, the first in its
  // circulation order on ties.
  typename MeshT::HalfedgeHandle find_winner(typename MeshT::VertexHandle v0) {
    MeshT& m = Base::mesh();
    candidates_.clear();
    int index = 0;
    for (auto voh = m.voh_iter(v0); voh.is_valid(); ++voh, ++index) {
      CollapseInfo ci(m, *voh);
      if (!decimater_asks(ci)) continue;
      const float q = prio_->collapse_priority(ci);
      if (q >= 0 && q < FLT_MAX) candidates_.push_back({q, index, *voh});
    }
    std::sort(candidates_.begin(), candidates_.end(), [](const Candidate& a, const Candidate& b) {
      return a.q < b.q || (a.q == b.q && a.index < b.index);
    });
    for (const Candidate& c : candidates_)
      if (legal(CollapseInfo(m, c.h))) return c.h;
    return typename MeshT::HalfedgeHandle();
  }

  // Where v0 and every vertex carried by star(v0) go in the fan from v1
  // (ring_, faces_, z_ set up): pending_, one entry per vertex, with its
  // image in the flat chart.
  void relocate_all(const CollapseInfo& ci) {
    pending_.clear();
    const size_t K = ring_.size();
    const uint32_t v0 = uint32_t(ci.v0.idx()), v1 = uint32_t(ci.v1.idx());
    auto relocate = [&](uint32_t who, P2 p) {
      // Signed-area location in the fan; the triangle whose smallest
      // coordinate is largest wins (ties and near-misses), then clamp.
      double best = -1e300;
      size_t bk = 1;
      double bl[3] = {1, 0, 0};
      for (size_t k = 1; k + 1 < K; ++k) {
        const P2 A = z_[0], B = z_[k], C = z_[k + 1];
        const double area = orient2(A, B, C);
        if (!(area > 0)) continue;
        const double l1 = orient2(A, p, C) / area, l2 = orient2(A, B, p) / area, l0 = 1 - l1 - l2;
        const double mn = std::min(l0, std::min(l1, l2));
        if (mn > best) {
          best = mn;
          bk = k;
          bl[0] = l0, bl[1] = l1, bl[2] = l2;
        }
      }
      double s = 0;
      for (double& l : bl) s += (l = std::max(0.0, l));
      if (!(s > 0)) bl[0] = 1, bl[1] = bl[2] = 0, s = 1;
      Pending q;
      q.vertex = who;
      q.face = faces_[bk];
      q.a.face = faces_[bk];
      q.a.tri = {v1, uint32_t(ring_[bk]), uint32_t(ring_[bk + 1])};
      q.a.b = {bl[0] / s, bl[1] / s, bl[2] / s};
      q.z = p;
      pending_.push_back(q);
    };
    relocate(v0, P2{0, 0});  // v0 is the centre of the polar map
    for (size_t k = 0; k < K; ++k) {
      const int f = faces_[k];
      const uint32_t corner[3] = {v0, uint32_t(ring_[k]), uint32_t(ring_[(k + 1) % K])};
      for (uint32_t who : state_->carried[f]) {
        const Assignment& a = state_->assign[who];
        // Barycentrics in the order (v0, r_k, r_{k+1}), matched by vertex id.
        double b[3] = {0, 0, 0};
        int found = 0;
        for (int j = 0; j < 3; ++j)
          for (int i = 0; i < 3; ++i)
            if (a.tri[j] == corner[i]) b[i] += a.b[j], ++found;
        if (found != 3 || a.face != f) ++state_->inconsistent;
        relocate(who, b[1] * z_[k] + b[2] * z_[(k + 1) % K]);
      }
    }
  }

  // A point of the level after the collapse: pending (relocated), in an
  // unchanged face, or a level vertex.
  TriplePoint level_point(uint32_t w) {
    TriplePoint out;
    if (pmark_[w] == stamp_) {
      const Pending& q = pending_[pindex_[w]];
      out.tri = q.a.tri;
      out.b = q.a.b;
    } else if (state_->assign[w].face >= 0) {
      out.tri = state_->assign[w].tri;
      out.b = state_->assign[w].b;
    } else {
      out.tri = {w, w, w};
      out.b = {1, 0, 0};
    }
    return out;
  }
  Vec3 point_of(uint32_t v) { return to_vec(Base::mesh().point(typename MeshT::VertexHandle(int(v)))); }
  // Neighbours of level vertex c counter-clockwise after collapsing v0 into v1.
  bool ring_after(const CollapseInfo& ci, uint32_t c, std::vector<uint32_t>& out) {
    MeshT& m = Base::mesh();
    out.clear();
    const uint32_t v0 = uint32_t(ci.v0.idx()), v1 = uint32_t(ci.v1.idx());
    if (c == v0) return false;
    const auto vh = typename MeshT::VertexHandle(int(c));
    if (m.status(vh).deleted()) return false;
    const auto h0 = m.halfedge_handle(vh);
    if (!h0.is_valid()) return false;
    bool has_v0 = false, has_v1 = false;
    auto h = h0;
    do {
      const uint32_t w = uint32_t(m.to_vertex_handle(h).idx());
      out.push_back(w);
      has_v0 |= w == v0;
      has_v1 |= w == v1;
      h = m.ccw_rotated_halfedge_handle(h);
    } while (h != h0 && out.size() < 4096);
    if (!has_v0) return true;
    const size_t at = size_t(std::find(out.begin(), out.end(), v0) - out.begin());
    if (c == v1) {  // v0 becomes r_2 .. r_{K-2}
      out.erase(out.begin() + at);
      out.insert(out.begin() + at, ring_.begin() + 2, ring_.end() - 1);
    } else if (has_v1) {  // vl or vr: the edge to v0 disappears
      out.erase(out.begin() + at);
    } else {
      out[at] = v1;
    }
    return true;
  }

  // No input triangle with a relocated vertex may end up flipped in the
  // level charts (maps_orient.h): the piecewise-linear maps bend along the
  // new fan edges, which can turn a thin triangle straddling them over.
  bool flips_ok(const CollapseInfo& ci) {
    const MapsState& st = *state_;
    if (st.tri_begin.empty()) return true;
    if (pmark_.size() < st.assign.size()) pmark_.resize(st.assign.size(), 0), pindex_.resize(st.assign.size(), 0);
    if (tmark_.size() < st.tris.size()) tmark_.resize(st.tris.size(), 0);
    ++stamp_;
    for (size_t i = 0; i < pending_.size(); ++i) {
      pmark_[pending_[i].vertex] = stamp_;
      pindex_[pending_[i].vertex] = uint32_t(i);
    }
    auto pos = [&](uint32_t v) { return point_of(v); };
    // Rings after the collapse, walked once per check (the mesh does not
    // change during it) and shared by all triangles.
    if (rstamp_.size() < st.assign.size()) rstamp_.resize(st.assign.size(), 0), rslot_.resize(st.assign.size(), 0);
    rings_used_ = 0;
    // Rings that do not change keep their walk and measurement across
    // checks (cur_rings_, reset in postprocess_collapse around v1).
    if (cur_valid_.size() < st.assign.size()) cur_valid_.resize(st.assign.size(), 0), cur_rings_.resize(st.assign.size());
    if (cmark_.size() < st.assign.size()) cmark_.resize(st.assign.size(), 0);
    cmark_[ci.v1.idx()] = stamp_;
    for (int r : ring_) cmark_[r] = stamp_;
    auto ring = [&](uint32_t c) -> LevelRing* {
      if (cmark_[c] != stamp_) {
        if (c == uint32_t(ci.v0.idx()) || st.assign[c].face >= 0) return nullptr;  // not a level vertex
        if (!cur_valid_[c]) {
          cur_rings_[c].measured = false;
          if (!ring_after(ci, c, cur_rings_[c].nb)) return nullptr;
          cur_valid_[c] = 1;
        }
        return &cur_rings_[c];
      }
      if (rstamp_[c] != stamp_) {
        rstamp_[c] = stamp_;
        if (rings_used_ == rings_.size()) rings_.emplace_back();
        LevelRing& R = rings_[rings_used_];
        R.measured = false;
        rslot_[c] = ring_after(ci, c, R.nb) ? int(rings_used_++) : -1;
      }
      return rslot_[c] < 0 ? nullptr : &rings_[size_t(rslot_[c])];
    };
    // Triangles at v1 and the ring vertices too: no vertex of theirs moves,
    // but the run of faces around the level vertex that charts them can.
    around_.clear();
    for (const Pending& q : pending_) around_.push_back(q.vertex);
    for (int r : ring_) around_.push_back(uint32_t(r));
    for (uint32_t w : around_)
      for (uint32_t j = st.tri_begin[w]; j < st.tri_begin[w + 1]; ++j) {
        const uint32_t t = st.tri_list[j];
        if (st.degenerate[t] || tmark_[t] == stamp_) continue;  // once per triangle
        tmark_[t] = stamp_;
        // All three in one old face and one new face: both maps are affine
        // and orientation-preserving there, so the sign cannot change.
        const auto& T = st.tris[t];
        if (pmark_[T[0]] == stamp_ && pmark_[T[1]] == stamp_ && pmark_[T[2]] == stamp_) {
          const Pending &a = pending_[pindex_[T[0]]], &b = pending_[pindex_[T[1]]], &c = pending_[pindex_[T[2]]];
          const Assignment *oa = &st.assign[T[0]], *ob = &st.assign[T[1]], *oc = &st.assign[T[2]];
          if (oa->face >= 0 && oa->face == ob->face && ob->face == oc->face && a.face == b.face && b.face == c.face)
            continue;
        }
        TriplePoint P[3];
        for (int i = 0; i < 3; ++i) P[i] = level_point(st.tris[t][i]);
        // Three level vertices forming a level face in this orientation:
        // every chart orientation_in_level tries is that face unfolded,
        // counter-clockwise (its 3D area is not zero). Most triangles of the
        // first levels; the answer is the same, without the ring walks.
        if (P[0].is_vertex() && P[1].is_vertex() && P[2].is_vertex()) {
          const LevelRing* R = ring(P[0].tri[0]);
          if (R && follows(R->nb, P[1].tri[0], P[2].tri[0])) continue;
        }
        // 0: spread wider than one star, where no chart checks it; refused too.
        if (orientation_in_level(P, pos, ring) <= 0) return false;
      }
    // Triangles with no vertex in star(v0) or at a ring vertex whose points
    // lie in faces around v1 or a ring vertex c: their chart may be a run
    // of faces around c through the new fan faces (points in faces on both
    // sides of them), which changes with the collapse. Within one
    // unchanged face the chart is that face.
    MeshT& m = Base::mesh();
    if (fmark_.size() < m.n_faces()) fmark_.resize(m.n_faces(), 0);
    for (int k = 0; k <= int(ring_.size()); ++k) {
      const auto c = typename MeshT::VertexHandle(k == int(ring_.size()) ? ci.v1.idx() : ring_[size_t(k)]);
      for (auto f : m.vf_range(c)) {
        if (fmark_[f.idx()] == stamp_) continue;
        fmark_[f.idx()] = stamp_;
        if (std::find(faces_.begin(), faces_.end(), f.idx()) != faces_.end()) continue;  // star(v0): done above
        for (uint32_t w : st.carried[f.idx()])
          for (uint32_t j = st.tri_begin[w]; j < st.tri_begin[w + 1]; ++j) {
            const uint32_t t = st.tri_list[j];
            if (st.degenerate[t] || tmark_[t] == stamp_) continue;
            tmark_[t] = stamp_;
            const auto& T = st.tris[t];
            const int face = st.assign[T[0]].face;
            if (face >= 0 && st.assign[T[1]].face == face && st.assign[T[2]].face == face) continue;
            TriplePoint P[3];
            for (int i = 0; i < 3; ++i) P[i] = level_point(T[i]);
            if (orientation_in_level(P, pos, ring) <= 0) return false;
          }
      }
    }
    return true;
  }

  // Whether y comes right after x in the cyclic list nb.
  static bool follows(const std::vector<uint32_t>& nb, uint32_t x, uint32_t y) {
    for (size_t k = 0; k < nb.size(); ++k)
      if (nb[k] == x) return nb[(k + 1) % nb.size()] == y;
    return false;
  }

  // Ring r_0 = v1, r_1 = vl, ..., r_{K-1} = vr of v0, counter-clockwise,
  // with faces f_k = (v0, r_k, r_{k+1}) and outer faces across (r_k, r_{k+1}).
  bool gather(const CollapseInfo& ci) {
    MeshT& m = Base::mesh();
    ring_.clear();
    faces_.clear();
    pos_.clear();
    outer_.clear();
    auto h = ci.v0v1;
    do {
      const auto f = m.face_handle(h);
      if (!f.is_valid()) return false;
      ring_.push_back(m.to_vertex_handle(h).idx());
      faces_.push_back(f.idx());
      pos_.push_back(to_vec(m.point(m.to_vertex_handle(h))));
      const auto across = m.face_handle(m.opposite_halfedge_handle(m.next_halfedge_handle(h)));
      if (!across.is_valid()) return false;
      outer_.push_back(across);
      h = m.ccw_rotated_halfedge_handle(h);
      if (ring_.size() > 4096) return false;
    } while (h != ci.v0v1);
    return ring_.size() >= 3;
  }

  // Flat charts of star(v0) in z_ (ring_ and pos_ gathered), in order of
  // preference: the MAPS z^a map; the same scaled angles with the true
  // radii; radii with half the exponent; every neighbour on the unit circle
  // (a convex polygon, where every fan is valid). Any chart with
  // counter-clockwise triangles (0, z_k, z_{k+1}) and a valid fan gives a
  // bijection from the old star onto the new fan faces; the z^a one
  // distorts least in angle, the true radii least along thin parts (a cone
  // with a small total angle, where r^a squeezes the ring's inner points).
  static constexpr int kCharts = 4;
  static double chart_power(int chart) {
    static constexpr double powers[kCharts] = {1.0, -1.0, 0.5, 0.0};  // flatten_ring's radius_power
    return powers[chart];
  }
  // Chart `chart` into z_; false if its fan from z(v1) = z_0 is not valid
  // (or a scaled angle is ≥ π, which no chart mends).
  bool flat_chart(const Vec3& p0, int chart) {
    const size_t K = ring_.size();
    if (!flatten_ring(p0, pos_, z_, nullptr, chart_power(chart))) return false;  // a scaled angle ≥ π
    double scale2 = 0;
    for (const P2& z : z_) scale2 = std::max(scale2, dot2(z, z));
    for (size_t k = 1; k + 1 < K; ++k)
      if (!(orient2(z_[0], z_[k], z_[k + 1]) > 2 * state_->fan_epsilon * scale2)) return false;
    return true;
  }
  // The first chart with a valid fan, -1 if none.
  int first_chart(const Vec3& p0) {
    for (int c = 0; c < kCharts; ++c)
      if (flat_chart(p0, c)) return c;
    return -1;
  }

  Vec3 face_normal(typename MeshT::FaceHandle f) {
    MeshT& m = Base::mesh();
    Vec3 p[3];
    int i = 0;
    for (auto v : m.fv_range(f)) p[i++] = to_vec(m.point(v));
    return unit_normal(p[0], p[1], p[2]);
  }

  bool refuse(int why) {
    ++state_->refused[std::min(why, 15)];
    return false;
  }
  bool legal(const CollapseInfo& ci) {
    MeshT& m = Base::mesh();
    if (!ci.fl.is_valid() || !ci.fr.is_valid()) return refuse(0);
    if (!gather(ci)) return refuse(1);
    const size_t K = ring_.size();
    // Link condition: v0 and v1 share exactly the neighbours vl and vr.
    if (mark_.size() < m.n_vertices()) mark_.resize(m.n_vertices(), 0);
    ++stamp_;
    for (int r : ring_) mark_[r] = stamp_;
    int common = 0;
    for (auto w : m.vv_range(ci.v1)) common += mark_[w.idx()] == stamp_;
    if (common != 2) return refuse(2);
    // vl, vr lose an edge and v1 gains K-3: nobody may drop below valence 3.
    if (m.valence(ci.vl) <= 3 || m.valence(ci.vr) <= 3) return refuse(3);
    if (m.valence(ci.v1) + K < 7) return refuse(4);

    // Flat domain: z^a map of star(v0), fan from z(v1) = z_0.
    const int chart0 = first_chart(to_vec(ci.p0));
    if (chart0 < 0) return refuse(6);

    // 3D shape after the collapse (thresholds, or not worse than before).
    const Vec3 p0 = to_vec(ci.p0), p1 = to_vec(ci.p1);
    old_n_.resize(K);
    outer_n_.resize(K);
    double old_q = 1, old_d = 1;
    for (size_t k = 0; k < K; ++k) {
      old_n_[k] = unit_normal(p0, pos_[k], pos_[(k + 1) % K]);
      old_q = std::min(old_q, triangle_quality(p0, pos_[k], pos_[(k + 1) % K]));
      outer_n_[k] = face_normal(outer_[k]);
    }
    for (size_t k = 0; k < K; ++k)
      old_d = std::min({old_d, dot(old_n_[k], old_n_[(k + 1) % K]), dot(old_n_[k], outer_n_[k])});
    const double thr_q = std::min(state_->min_quality, old_q);
    const double thr_d = std::min(state_->min_dot, old_d);
    Vec3 prev_n;
    for (size_t k = 1; k + 1 < K; ++k) {
      const Vec3& a = pos_[k];
      const Vec3& b = pos_[k + 1];
      if (triangle_quality(p1, a, b) < thr_q) return refuse(7);
      const Vec3 n = unit_normal(p1, a, b);
      if (squared_norm(n) == 0) return refuse(8);
      if (dot(n, old_n_[k]) < state_->min_dot) return refuse(9);  // no flip against itself
      if (dot(n, outer_n_[k]) < thr_d) return refuse(10);
      if (k == 1 && dot(n, outer_n_[0]) < thr_d) return refuse(11);          // across (v1, vl)
      if (k + 2 == K && dot(n, outer_n_[K - 1]) < thr_d) return refuse(12);  // across (vr, v1)
      if (k > 1 && dot(n, prev_n) < thr_d) return refuse(13);
      prev_n = n;
    }
    int chart = chart0;
    if (!state_->tri_begin.empty()) {
      // The first chart with a valid fan that flips no input triangle.
      for (; chart < kCharts; ++chart) {
        if (chart != chart0 && !flat_chart(p0, chart)) continue;
        relocate_all(ci);
        if (flips_ok(ci)) break;
      }
      if (chart == kCharts) return refuse(14);
    }
    const size_t hi = size_t(ci.v0v1.idx());
    if (chart_of_.size() <= hi) chart_of_.resize(m.n_halfedges(), -1);
    chart_of_[hi] = int8_t(chart);
    return true;
  }

  MapsState* state_ = nullptr;
  OpenMesh::Decimater::ModBaseT<MeshT>* prio_ = nullptr;
  struct Round {  // collapse_priority: the half-edges of v0 seen since the mesh last changed
    typename MeshT::VertexHandle v0;
    size_t collapses = 0;
    double min_quality = 0, min_dot = 0;
    std::vector<typename MeshT::HalfedgeHandle> seen;
    typename MeshT::HalfedgeHandle winner;
  } round_;
  struct Candidate {
    float q;
    int index;
    typename MeshT::HalfedgeHandle h;
  };
  std::vector<Candidate> candidates_;
  // find_winner's answers (collapse_priority). A collapse changes faces at
  // v1, the rings and valences of v1's neighbours and the assignments in
  // v1's faces; a vertex's legality reads its star, the faces across its
  // ring, its ring vertices' rings and the level charts of input triangles
  // at its ring vertices: all within three steps of v1.
  static constexpr size_t kDirtyRadius = 3;
  struct Cached {
    bool valid = false;
    size_t time = 0;  // state_->collapses when computed
    double min_quality = 0, min_dot = 0;
    typename MeshT::HalfedgeHandle winner;
  };
  std::vector<Cached> cache_;
  std::vector<size_t> dirty_;  // per vertex: state_->collapses after the last collapse within kDirtyRadius
  std::vector<uint32_t> bfs_;
  size_t verify_flips_ = 0;
  std::vector<int8_t> chart_of_;  // per half-edge: the chart of its last legal() answer
  std::vector<int> ring_, faces_;
  std::vector<typename MeshT::FaceHandle> outer_;
  std::vector<Vec3> pos_, old_n_, outer_n_;
  std::vector<P2> z_;
  std::vector<unsigned> mark_, pmark_, tmark_, fmark_;
  std::vector<uint32_t> pindex_, around_;
  std::vector<LevelRing> cur_rings_;  // flips_ok: rings of the current level, walked on demand
  std::vector<char> cur_valid_;
  std::vector<unsigned> cmark_;       // flips_ok: v1 and the ring vertices (rings that change)
  std::vector<unsigned> rstamp_;  // flips_ok: ring of vertex c walked in this check
  std::vector<int> rslot_;        // its index in rings_, -1 if c has no ring
  std::vector<LevelRing> rings_;
  size_t rings_used_ = 0;
  unsigned stamp_ = 0;
  std::vector<Pending> pending_;
  std::vector<PendingFace> pending_faces_;
};

// OpenMesh's DecimaterT with one change: a vertex taken from the heap is
// asked again before its collapse. DecimaterT re-asks only the former ring
// of a collapsed vertex, but ModMapsT's legality reaches two steps further
// (the faces across the ring, the valences and links of the ring vertices,
// the level charts around them), so a vertex nearby could collapse on a
// stale answer: unchecked folds and flipped input triangles. Asking again
// costs little, since ModMapsT keeps answers that nothing changed.
class MapsDecimater : public OpenMesh::Decimater::BaseDecimaterT<MapsMesh> {
 public:
  using Mesh = MapsMesh;
  using VertexHandle = Mesh::VertexHandle;
  using HalfedgeHandle = Mesh::HalfedgeHandle;
  explicit MapsDecimater(Mesh& mesh) : BaseDecimaterT<Mesh>(mesh), mesh_(mesh) {
    mesh_.add_property(target_);
    mesh_.add_property(priority_);
    mesh_.add_property(heap_position_);
  }
  ~MapsDecimater() override {
    mesh_.remove_property(target_);
    mesh_.remove_property(priority_);
    mesh_.remove_property(heap_position_);
  }

  // At most max_collapses collapses, cheapest first (DecimaterT::decimate).
  size_t decimate(size_t max_collapses) {
    if (!this->is_initialized()) return 0;
    Heap heap(HeapInterface(mesh_, priority_, heap_position_));
    heap_ = &heap;
    heap.reserve(mesh_.n_vertices());
    for (auto v : mesh_.vertices()) {
      heap.reset_heap_position(v);
      if (!mesh_.status(v).deleted()) heap_vertex(v);
    }
    size_t n = 0;
    std::vector<VertexHandle> support;
    while (!heap.empty() && n < max_collapses) {
      const VertexHandle v = heap.front();
      const HalfedgeHandle h = mesh_.property(target_, v);
      const float prio = mesh_.property(priority_, v);
      heap.pop_front();
      CollapseInfo ci(mesh_, h);
      if (!this->is_collapse_legal(ci)) continue;
      // Ask again; if the answer changed, the vertex goes back in the heap.
      heap_vertex(v);
      if (mesh_.property(target_, v) != h || mesh_.property(priority_, v) != prio) continue;
      heap.remove(v);
      support.clear();
      for (auto w : mesh_.vv_range(ci.v0)) support.push_back(w);
      this->preprocess_collapse(ci);
      mesh_.collapse(h);
      ++n;
      this->postprocess_collapse(ci);
      for (VertexHandle w : support) heap_vertex(w);
    }
    heap_ = nullptr;
    return n;
  }

 private:
  class HeapInterface {  // as DecimaterT::HeapInterface
   public:
    HeapInterface(Mesh& mesh, OpenMesh::VPropHandleT<float> prio, OpenMesh::VPropHandleT<int> pos)
        : mesh_(mesh), prio_(prio), pos_(pos) {}
    bool less(VertexHandle a, VertexHandle b) { return mesh_.property(prio_, a) < mesh_.property(prio_, b); }
    bool greater(VertexHandle a, VertexHandle b) { return mesh_.property(prio_, a) > mesh_.property(prio_, b); }
    int get_heap_position(VertexHandle v) { return mesh_.property(pos_, v); }
    void set_heap_position(VertexHandle v, int pos) { mesh_.property(pos_, v) = pos; }

   private:
    Mesh& mesh_;
    OpenMesh::VPropHandleT<float> prio_;
    OpenMesh::VPropHandleT<int> pos_;
  };
  using Heap = OpenMesh::Utils::HeapT<VertexHandle, HeapInterface>;

  // DecimaterT::heap_vertex: the legal half-edge of least priority (the
  // first on ties) becomes v's target, or v leaves the heap.
  void heap_vertex(VertexHandle v) {
    float best = FLT_MAX;
    HalfedgeHandle target;
    for (auto voh = mesh_.voh_iter(v); voh.is_valid(); ++voh) {
      CollapseInfo ci(mesh_, *voh);
      if (!this->is_collapse_legal(ci)) continue;
      const float prio = this->collapse_priority(ci);
      if (prio >= 0 && prio < best) best = prio, target = *voh;
    }
    mesh_.property(target_, v) = target;
    if (target.is_valid()) {
      mesh_.property(priority_, v) = best;
      if (heap_->is_stored(v)) heap_->update(v);
      else heap_->insert(v);
    } else {
      mesh_.property(priority_, v) = -1;
      if (heap_->is_stored(v)) heap_->remove(v);
    }
  }

  Mesh& mesh_;
  Heap* heap_ = nullptr;
  OpenMesh::VPropHandleT<HalfedgeHandle> target_;
  OpenMesh::VPropHandleT<float> priority_;
  OpenMesh::VPropHandleT<int> heap_position_;
};

}  // namespace nmc::maps
