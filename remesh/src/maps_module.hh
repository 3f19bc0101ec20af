// ModMapsT: an OpenMesh decimater module for half-edge collapses with MAPS
// bookkeeping (Lee, Sweldens, Schröder, Cowsar, Dobkin, "MAPS", SIGGRAPH
// 1998; stage 1 of Guskov et al., "Normal Meshes", SIGGRAPH 2000, §3;
// algorithm.md §2).
//
// collapse_priority (binary; legal() has no side effects): flattens star(v0)
// with the z^a map, requires the fan from z(v1) to be valid
// (counter-clockwise, area > ε), the link condition, and well-shaped,
// unflipped faces after the collapse. With the quadric module set
// (set_priority_module) it answers "legal" only for the half-edge the
// decimater would pick among v0's, checking candidates in priority order. preprocess_collapse re-expresses v0 and every original vertex
// carried by v0's faces as (face, barycentrics) of the surviving faces;
// postprocess_collapse attaches them. Faces other than the two beside v0v1
// survive an OpenMesh collapse with v1 in place of v0, so face handles stay
// valid; each assignment also records the face's vertex triple.
// relocate_checked can mend a relocation that flips input triangles instead
// of refusing it (BaseDomainOptions::flip_repair_rounds, off), and
// MapsDecimater re-asks legality before each collapse (recheck, off), or
// asks it only then, its heap keyed by the quadric alone (lazy_legality, on).
#pragma once

#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <OpenMesh/Tools/Decimater/ModBaseT.hh>
#include <OpenMesh/Tools/Decimater/BaseDecimaterT.hh>
#include <OpenMesh/Tools/Decimater/ModQuadricT.hh>
#include <OpenMesh/Tools/Utils/HeapT.hh>
#include <algorithm>
#include <array>
#include <cfloat>
#include <cmath>
#include <atomic>
#include <exception>
#include <functional>
#include <thread>
#include <memory>
#include <mutex>
#include <vector>

#include "maps_geometry.h"
#include "maps_orient.h"
#include "maps_untangle.h"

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
  // BaseDomainOptions::lag_relax: a star whose faces are on average
  // lag_relax^r times smaller (3D area) than the level's mean face gets
  // the thresholds of relax step r (at most max_lag_relax) when the pass's
  // own step is lower. quality0 / dot0: the unrelaxed thresholds.
  double lag_relax = 0, mean_face_area = 0, quality0 = 0.2, dot0 = 0.2;
  int relax = 0, max_lag_relax = 5;
  // The shape thresholds of relax step r (BaseDomainOptions::max_relax_steps).
  void relaxed_thresholds(int r, double& quality, double& dot) const {
    quality = quality0 * std::pow(0.7, r);
    dot = std::max(-0.95, dot0 - 0.3 * r);
  }
  int repair_rounds = 0;  // BaseDomainOptions::flip_repair_rounds
  bool id_ties = true;    // BaseDomainOptions::id_ties
  bool wide_check = true; // BaseDomainOptions::wide_flip_check
  bool patch_check = true;  // BaseDomainOptions::refuse_base_flips
  bool pass_unchartable = false;  // BaseDomainOptions::pass_unchartable
  int retry_charts = 0;     // BaseDomainOptions::retry_charts, once the simplification stalled
  bool untangle = false;    // BaseDomainOptions::untangle_after_stall, once the simplification stalled
  bool fan_chart = false;   // BaseDomainOptions::fan_chart_after_stall, once the simplification stalled
  bool harmonic_fan_chart = false;  // BaseDomainOptions::harmonic_fan_chart_after_stall, likewise
  bool weighted_chart = false;      // BaseDomainOptions::weighted_chart_after_stall, likewise
  size_t untangled = 0;     // collapses accepted with untangled points
  size_t other_charts = 0;  // collapses accepted in a chart other than the default
  size_t inconsistent = 0;  // bookkeeping mismatches (should stay 0)
  size_t collapses = 0;
  // flips_ok's memo of rule 3 per triangle and vertex outside the star
  // (BaseDomainOptions::chart_memo): 0 off, 1 on, 2 on and every reuse
  // checked against a fresh value (a mismatch counts as inconsistent).
  // changed[v]: the number of the collapse that last changed mesh vertex
  // v's ring (1-based), 0 never.
  int chart_memo = 1;
  std::vector<size_t> changed;
  size_t refused[16] = {};  // per legality test (BaseDomain::kRefusalNames), counted per evaluation
  // Flips the check found, by kind (NMC_MAPS_DEBUG prints them at a stall):
  // index (no chart ? 2 : 0) + (a point of the triangle moved ? 1 : 0).
  size_t flip_kind[4] = {};

  // Input triangles (vertex ids of the mesh) and, per vertex, the ones
  // around it (tri_list[tri_begin[v] .. tri_begin[v+1]]): a collapse that
  // would flip one of them in the level charts is refused. Empty: no check.
  std::vector<std::array<uint32_t, 3>> tris;
  std::vector<uint32_t> tri_begin, tri_list;
  std::vector<char> degenerate;  // zero area in 3D: cannot be kept positive

  // Surface-area balance (MAPS's area term): mass = input surface area a
  // vertex stands for (a third of its input triangles), face_mass = the mass
  // of the removed vertices a face carries; area_target = component area /
  // requested base faces. ModAreaQuadricT adds area_weight·area_target²·
  // (S/area_target)^area_power to the quadric error, S the estimated mass of
  // the heaviest new fan face; legal() refuses a collapse whose heaviest new
  // face would carry more than area_cap·area_target (0: no cap).
  std::vector<double> mass, face_mass;
  double area_target = 0, area_weight = 0, area_power = 2, area_cap = 0;

  void init(size_t n_vertices, size_t n_faces) {
    assign.assign(n_vertices, Assignment{});
    carried.assign(n_faces, {});
    face_mass.assign(n_faces, 0.0);
    changed.assign(n_vertices, 0);
    if (mass.size() != n_vertices) mass.assign(n_vertices, 0.0);
  }
};

inline Vec3 to_vec(const OpenMesh::Vec3d& p) { return Vec3(p[0], p[1], p[2]); }

// OpenMesh's TriConnectivity::is_collapse_ok, the same answer without its
// cost: the library's version allocates on every call and tags the two
// one-rings in the status flags (a quarter of the simplification's
// instructions on elephant, session 7); this one compares the rings in a
// local buffer.
template <class MeshT>
bool collapse_ok(const MeshT& m, typename MeshT::HalfedgeHandle v0v1) {
  if (m.status(m.edge_handle(v0v1)).deleted()) return false;
  const auto v1v0 = m.opposite_halfedge_handle(v0v1);
  const auto v0 = m.to_vertex_handle(v1v0), v1 = m.to_vertex_handle(v0v1);
  if (m.status(v0).deleted() || m.status(v1).deleted()) return false;
  typename MeshT::VertexHandle vl, vr;
  if (!m.is_boundary(v0v1)) {  // the edges v1-vl and vl-v0 must not both be boundary edges
    const auto h1 = m.next_halfedge_handle(v0v1), h2 = m.next_halfedge_handle(h1);
    vl = m.to_vertex_handle(h1);
    if (m.is_boundary(m.opposite_halfedge_handle(h1)) && m.is_boundary(m.opposite_halfedge_handle(h2))) return false;
  }
  if (!m.is_boundary(v1v0)) {  // nor v0-vr and vr-v1
    const auto h1 = m.next_halfedge_handle(v1v0), h2 = m.next_halfedge_handle(h1);
    vr = m.to_vertex_handle(h1);
    if (m.is_boundary(m.opposite_halfedge_handle(h1)) && m.is_boundary(m.opposite_halfedge_handle(h2))) return false;
  }
  if (vl == vr) return false;
  // The one-rings of v0 and v1 may share only vl and vr.
  int ring1[64];
  size_t n1 = 0;
  bool many = false;
  for (auto w : m.vv_range(v1)) {
    if (n1 == 64) {
      many = true;
      break;
    }
    ring1[n1++] = w.idx();
  }
  for (auto w : m.vv_range(v0)) {
    if (w == vl || w == vr) continue;
    bool shared = false;
    if (many) {
      for (auto u : m.vv_range(v1)) shared |= u == w;
    } else {
      for (size_t i = 0; i < n1 && !shared; ++i) shared = ring1[i] == w.idx();
    }
    if (shared) return false;
  }
  // An edge between two boundary vertices must be a boundary edge.
  if (m.is_boundary(v0) && m.is_boundary(v1) && !m.is_boundary(v0v1) && !m.is_boundary(v1v0)) return false;
  return true;
}

// BaseDecimaterT::is_collapse_legal with collapse_ok: the same answer.
template <class MeshT>
bool decimater_legal(const MeshT& m, const OpenMesh::Decimater::CollapseInfoT<MeshT>& ci) {
  if (m.status(ci.v0).locked() || !collapse_ok(m, ci.v0v1)) return false;
  if (ci.vl.is_valid() && ci.vr.is_valid() && m.valence(ci.vl) == 3 && m.valence(ci.vr) == 3 &&
      m.find_halfedge(ci.vl, ci.vr).is_valid())
    return false;
  if (m.status(ci.v0).feature() && !m.status(m.edge_handle(ci.v0v1)).feature()) return false;
  if (m.is_boundary(ci.v0) && (!m.is_boundary(ci.v1) || (ci.vl.is_valid() && ci.vr.is_valid()))) return false;
  return m.cw_rotated_halfedge_handle(m.cw_rotated_halfedge_handle(ci.v0v1)) != ci.v0v1;
}

template <class MeshT>
class ModMapsT : public OpenMesh::Decimater::ModBaseT<MeshT> {
 public:
  DECIMATING_MODULE(ModMapsT, MeshT, Maps);
  explicit ModMapsT(MeshT& mesh) : Base(mesh, true) {}
  void set_state(MapsState* state) { state_ = state; }

  // The decimater's priority module (the quadric), to skip needless checks.
  void set_priority_module(OpenMesh::Decimater::ModBaseT<MeshT>* m) { prio_ = m; }
  OpenMesh::Decimater::ModBaseT<MeshT>* priority_module() const { return prio_; }

  // What legal() counts (MapsState's refusal, flip-kind and bookkeeping
  // counters). A helper judging part of a heap build on another thread
  // (MapsDecimater) counts into its own and adds them after: sums, so the
  // totals do not depend on who judged what.
  struct Tally {
    size_t refused[16] = {};
    size_t flip_kind[4] = {};
    size_t inconsistent = 0, other_charts = 0, untangled = 0;
    void add_to(MapsState& st) const {
      st.untangled += untangled;
      for (int i = 0; i < 16; ++i) st.refused[i] += refused[i];
      for (int i = 0; i < 4; ++i) st.flip_kind[i] += flip_kind[i];
      st.inconsistent += inconsistent;
      st.other_charts += other_charts;
    }
  };
  // Become a helper of `main` for one heap build: the same state and
  // priority module, its own caches (exact memos, so they give the answers
  // main's would), fresh counters, and the charts it accepts recorded in
  // main's table (preprocess_collapse reads them there), sized for every
  // half-edge first so that the two threads write disjoint entries only.
  // The helper stays main's follower between builds: main's collapses
  // drop the helper's memos as they drop its own (preprocess_collapse,
  // postprocess_collapse, forget), so the helper keeps what nothing changed
  // from one heap build to the next, as main does.
  void help(ModMapsT& main) {
    state_ = main.state_;
    prio_ = main.prio_;
    if (main.chart_of_.size() < size_t(Base::mesh().n_halfedges())) main.chart_of_.resize(Base::mesh().n_halfedges(), -1);
    shared_charts_ = &main.chart_of_;
    own_tally_ = std::make_unique<Tally>();
    main.follower_ = this;
    round_.v0 = typename MeshT::VertexHandle();
    round_.seen.clear();
  }
  void unfollow(ModMapsT& main) {
    if (main.follower_ == this) main.follower_ = nullptr;
  }
  void add_tally() const {
    if (own_tally_) own_tally_->add_to(*state_);
  }
  // The mesh changed other than by a collapse (BaseDomainOptions::
  // flip_after_stall flips base edges and re-assigns the points of their
  // faces): every memo is dropped, so the next heap build asks afresh.
  void forget() {
    std::fill(cur_epoch_.begin(), cur_epoch_.end(), 0);
    std::fill(tval_epoch_.begin(), tval_epoch_.end(), 0);
    std::fill(tfaces_ok_.begin(), tfaces_ok_.end(), 0);
    std::fill(vchart_time_.begin(), vchart_time_.end(), 0);
    std::fill(straddle_ok_.begin(), straddle_ok_.end(), 0);
    std::fill(chart_of_.begin(), chart_of_.end(), int8_t(-1));
    round_.v0 = typename MeshT::VertexHandle();
    round_.seen.clear();
    if (follower_) follower_->forget();
  }
  // MapsDecimater::judge: decimater_legal for v0's outgoing half-edges in
  // circulation order (asked_buffer()), valid until set_asked(v0, nullptr);
  // find_winner asks the same questions about the same mesh.
  std::vector<char>& asked_buffer() { return asked_buffer_; }
  void set_asked(typename MeshT::VertexHandle v0, const std::vector<char>* answers) {
    asked_v0_ = v0;
    asked_ = answers;
  }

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
      round_.winner = find_winner(ci.v0);
    }
    round_.seen.push_back(ci.v0v1);
    return ci.v0v1 == round_.winner ? ok : illegal;
  }

  void preprocess_collapse(const CollapseInfo& ci) override {
    pending_.clear();
    pending_faces_.clear();
    mark_changed(ci.v0);
    if (!gather(ci)) {
      ++state_->inconsistent;
      return;
    }
    const size_t K = ring_.size();
    // The chart legal() accepted (a stale answer whose chart no longer has
    // a valid fan falls back to the default one).
    const int recorded = recorded_chart(ci.v0v1);
    const int chart = recorded >= 0 ? recorded % kUntangled : -1;
    if (!(chart >= 0 && chart_with_power(to_vec(ci.p0), chart) > 0) && flat_chart(to_vec(ci.p0)) < 0)
      ++state_->inconsistent;  // stale check; keep going
    const uint32_t v1 = uint32_t(ci.v1.idx());
    // Surviving fan faces: f_k for k = 1..K-2 become (v1, r_k, r_{k+1}).
    for (size_t k = 1; k + 1 < K; ++k)
      pending_faces_.push_back({faces_[k], {v1, uint32_t(ring_[k]), uint32_t(ring_[k + 1])}});
    // The relocation legal() accepted (mending repeats its checks; without
    // it the plain relocation is the one checked, and checking it again here
    // would double the cost of the simplification).
    if (recorded >= kUntangled) relocate_all(ci), relocate_untangled(ci);
    else if (state_->repair_rounds > 0) relocate_checked(ci);  // false only for a stale answer; keep going
    else relocate_all(ci);
    for (size_t k = 0; k < K; ++k) state_->carried[faces_[k]].clear(), state_->face_mass[faces_[k]] = 0;
    for (int f : faces_) {
      if (size_t(f) < straddle_ok_.size()) straddle_ok_[size_t(f)] = 0;
      if (follower_ && size_t(f) < follower_->straddle_ok_.size()) follower_->straddle_ok_[size_t(f)] = 0;
    }
  }

  void postprocess_collapse(const CollapseInfo& /*ci*/) override {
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
      for (ModMapsT* mod : {this, follower_})
        if (mod && !mod->tfaces_ok_.empty())
          for (uint32_t j = state_->tri_begin[q.vertex]; j < state_->tri_begin[q.vertex + 1]; ++j) {
            mod->tfaces_ok_[state_->tri_list[j]] = 0;
            mod->treassigned_[state_->tri_list[j]] = uint32_t(state_->collapses + 1);
          }
      state_->assign[q.vertex] = q.a;
      state_->carried[q.face].push_back(q.vertex);
      state_->face_mass[q.face] += state_->mass[q.vertex];
    }
    pending_.clear();
    ++state_->collapses;
  }

 private:
  struct Pending {
    uint32_t vertex = 0;
    int face = 0;
    Assignment a;
    P2 z;  // image in the flat chart of star(v0)
    bool moved = false;  // by relocate_checked's mending (no longer an affine image)
  };
  struct PendingFace {
    int face;
    std::array<uint32_t, 3> tri;
  };

  // BaseDecimaterT::is_collapse_legal: the half-edges heap_vertex asks about.
  // Answered from MapsDecimater::judge's answers for v0 when it gave them
  // (set_asked): the same function of the same mesh, asked once.
  bool decimater_asks(const CollapseInfo& ci, int index) {
    if (asked_ && asked_v0_ == ci.v0 && size_t(index) < asked_->size()) return (*asked_)[size_t(index)] != 0;
    return decimater_legal(Base::mesh(), ci);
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
      if (!decimater_asks(ci, index)) continue;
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
    const uint32_t v0 = uint32_t(ci.v0.idx());
    auto relocate = [&](uint32_t who, P2 p) {
      Pending q;
      q.vertex = who;
      place(q, p);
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
        if (found != 3 || a.face != f) ++tally().inconsistent;
        relocate(who, b[1] * z_[k] + b[2] * z_[(k + 1) % K]);
      }
    }
  }

  // q (vertex set) at chart point p of the new fan from v1 = z_0.
  void place(Pending& q, P2 p) {
    const size_t K = ring_.size();
    const uint32_t v1 = uint32_t(ring_[0]);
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
    q.face = faces_[bk];
    q.a.face = faces_[bk];
    q.a.tri = {v1, uint32_t(ring_[bk]), uint32_t(ring_[bk + 1])};
    q.a.b = {bl[0] / s, bl[1] / s, bl[2] / s};
    // The point actually used (after clamping), for later smoothing.
    q.z = q.a.b[0] * z_[0] + q.a.b[1] * z_[bk] + q.a.b[2] * z_[bk + 1];
  }

  // Relocation whose flips can be mended: if the plain relocation flips an
  // input triangle, the relocated vertices of the flipped triangles are
  // moved, a few Gauss–Seidel rounds, to the mean chart position of their
  // input neighbours (Tutte's barycentric rule, which untangles a fold whose
  // surroundings are embedded), and the check runs again. Deterministic, so
  // preprocess_collapse repeats what legal() accepted. Returns flips_ok.
  bool relocate_checked(const CollapseInfo& ci) {
    relocate_all(ci);
    if (state_->tri_begin.empty()) return true;
    if (flips_ok(ci)) return true;
    if (state_->repair_rounds <= 0) return false;
    build_chart_lookup();
    for (int round = 0; round < state_->repair_rounds; ++round) {
      // Movable: relocated vertices of the triangles found flipped.
      movable_.clear();
      for (uint32_t t : flipped_)
        for (uint32_t w : state_->tris[t])
          if (pmark_[w] == stamp_ && std::find(movable_.begin(), movable_.end(), pindex_[w]) == movable_.end())
            movable_.push_back(pindex_[w]);
      if (movable_.empty()) return false;
      std::sort(movable_.begin(), movable_.end());
      for (int sweep = 0; sweep < 4; ++sweep)
        for (uint32_t i : movable_) {
          Pending& q = pending_[i];
          P2 sum{0, 0};
          int n = 0;
          for (uint32_t j = state_->tri_begin[q.vertex]; j < state_->tri_begin[q.vertex + 1]; ++j)
            for (uint32_t w : state_->tris[state_->tri_list[j]]) {
              P2 zw;
              if (w != q.vertex && chart_position(w, zw)) sum = sum + zw, ++n;
            }
          if (n) place(q, (1.0 / n) * sum), q.moved = true;
        }
      if (flips_ok(ci)) return true;
    }
    return false;
  }

  // After a stall (BaseDomainOptions::untangle_after_stall): the plain
  // relocation (pending_, relocate_all's) flips input triangles; the
  // relocated points near them are re-placed by a convex-combination solve
  // (maps_untangle.h) with mean-value weights from the input triangles' 3D
  // angles, in the new fan from v1 unfolded isometrically around v1
  // (fan_layout: there the flip check's charts of one face, or of two faces
  // across an edge, are the layout itself). The free points: the relocated
  // ones within `round` + 1 input edges of a flipped triangle's relocated
  // vertices; every other neighbour stays where it is (relocated points at
  // their places, ring vertices, points of the outer faces unfolded across
  // the ring edges; any further away are left out). Up to kUntangleRounds
  // rounds, each growing the region around the triangles found flipped so
  // far. Each update stays inside the new fan (place() clamps). Returns
  // true if nothing flips (flips_ok). Deterministic, so preprocess_collapse
  // repeats what legal() accepted.
  bool relocate_untangled(const CollapseInfo& ci) {
    const MapsState& st = *state_;
    if (st.tri_begin.empty() || !fan_layout()) return false;
    const size_t K = ring_.size();
    for (Pending& q : pending_) {
      size_t k = 1;
      while (k + 1 < K && faces_[k] != q.face) ++k;
      if (k + 1 >= K) return false;
      q.z = q.a.b[0] * z_[0] + q.a.b[1] * z_[k] + q.a.b[2] * z_[k + 1];
    }
    collect_flips_ = true;  // flips_ok lists up to 16 flipped triangles
    if (flips_ok(ci)) return collect_flips_ = false, true;  // marks pending_ (pmark_, pindex_)
    build_chart_lookup(true);
    const uint32_t n = uint32_t(pending_.size());
    seeds_.clear();
    for (int round = 0; round < kUntangleRounds; ++round) {
      for (uint32_t t : flipped_)
        for (uint32_t w : st.tris[t])
          if (pmark_[w] == stamp_) seeds_.push_back(pindex_[w]);
      // Free: within round + 1 input edges (through relocated points) of a seed.
      free_of_.assign(n, -1);
      free_.clear();
      for (uint32_t i : seeds_)
        if (free_of_[i] < 0) free_of_[i] = 0, free_.push_back(i);
      for (size_t head = 0; head < free_.size(); ++head) {
        const uint32_t i = free_[head];
        if (free_of_[i] > round) continue;
        const uint32_t v = pending_[i].vertex;
        for (uint32_t j = st.tri_begin[v]; j < st.tri_begin[v + 1]; ++j)
          for (uint32_t w : st.tris[st.tri_list[j]])
            if (pmark_[w] == stamp_ && free_of_[pindex_[w]] < 0) free_of_[pindex_[w]] = free_of_[i] + 1, free_.push_back(pindex_[w]);
      }
      if (free_.empty()) return collect_flips_ = false, false;  // only triangles none of whose points moves
      std::sort(free_.begin(), free_.end());
      for (uint32_t f = 0; f < free_.size(); ++f) free_of_[free_[f]] = int(f);
      const uint32_t nf = uint32_t(free_.size());
      maps::ConvexCombination& s = untangle_;
      s.begin.assign(1, 0);
      s.nb.clear(), s.w.clear(), s.fixed.clear();
      auto add = [&](uint32_t w, double weight) {
        if (!(weight > 0)) return;
        P2 zw;
        if (pmark_[w] == stamp_ && free_of_[pindex_[w]] >= 0) {
          s.nb.push_back(uint32_t(free_of_[pindex_[w]]));
        } else if (chart_position(w, zw)) {
          s.nb.push_back(nf + uint32_t(s.fixed.size()));
          s.fixed.push_back(zw);
        } else {
          return;
        }
        s.w.push_back(weight);
      };
      untangle_z_.resize(nf);
      for (uint32_t f = 0; f < nf; ++f) {
        const uint32_t v = pending_[free_[f]].vertex;
        const Vec3 p = point_of(v);
        for (uint32_t j = st.tri_begin[v]; j < st.tri_begin[v + 1]; ++j) {
          const auto& T = st.tris[st.tri_list[j]];
          const int c = T[0] == v ? 0 : T[1] == v ? 1 : 2;
          const uint32_t q = T[size_t((c + 1) % 3)], r = T[size_t((c + 2) % 3)];
          const Vec3 pq = point_of(q), pr = point_of(r);
          add(q, maps::mean_value_half_weight(p, pq, pr));
          add(r, maps::mean_value_half_weight(p, pr, pq));
        }
        s.begin.push_back(uint32_t(s.nb.size()));
        untangle_z_[f] = pending_[free_[f]].z;
      }
      maps::solve_convex_combination(s, untangle_z_, 1000, 1e-12, [&](uint32_t f, P2 z) {
        place(pending_[free_[f]], z);
        return pending_[free_[f]].z;
      });
      for (uint32_t f = 0; f < nf; ++f) {
        place(pending_[free_[f]], untangle_z_[f]);
        pending_[free_[f]].moved = true;
      }
      if (flips_ok(ci)) return collect_flips_ = false, true;
    }
    return collect_flips_ = false, false;
  }
  static constexpr int kUntangleRounds = 4;

  // z_ = the new fan from v1 = r_0 unfolded isometrically around v1 (r_1 on
  // the x axis, each face (v1, r_k, r_{k+1}) with its 3D angle at v1), radii
  // scaled to at most 1; false if the fan's angle at v1 reaches 2π or a face
  // is degenerate.
  bool fan_layout() {
    const size_t K = ring_.size();
    const Vec3 c = pos_[0];
    z_.assign(K, P2{0, 0});
    double phi = 0, rmax = 0;
    for (size_t k = 1; k < K; ++k) rmax = std::max(rmax, norm(pos_[k] - c));
    if (!(rmax > 0)) return false;
    for (size_t k = 1; k < K; ++k) {
      const double r = norm(pos_[k] - c) / rmax;
      z_[k] = P2{r * std::cos(phi), r * std::sin(phi)};
      if (k + 1 == K) break;
      const Vec3 a = pos_[k] - c, b = pos_[k + 1] - c;
      const double theta = std::atan2(norm(cross(a, b)), dot(a, b));
      if (!(theta > 0)) return false;
      phi += theta;
    }
    return phi < 2 * M_PI - 1e-6;
  }

  // Chart positions of the points around the star: ring vertices (z_k) and
  // points carried by the outer faces (each outer face unfolded across its
  // ring edge with its 3D shape).
  // With affine (relocate_untangled), the outer face is unfolded across the
  // ring edge against the new fan face on that edge and carried into the
  // chart by that face's affine map (3D face -> its chart triangle), as the
  // flip check's edge charts unfold the two faces (maps_orient.h rule 2);
  // the outer faces' third vertices then have chart positions too.
  void build_chart_lookup(bool affine = false) {
    const size_t K = ring_.size();
    chart_affine_ = affine;
    MeshT& m = Base::mesh();
    if (cmark_.size() < state_->assign.size()) cmark_.resize(state_->assign.size(), 0), cslot_.resize(state_->assign.size(), 0);
    ++cstamp_;
    for (size_t k = 0; k < K; ++k) cmark_[uint32_t(ring_[k])] = cstamp_, cslot_[uint32_t(ring_[k])] = uint32_t(k);
    outer_z_.resize(K);
    outer_tri_.resize(K);
    for (size_t k = 0; k < K; ++k) {
      // Outer face across (r_k, r_{k+1}): its third vertex o on the right of
      // z_k -> z_{k+1} (the star is on the left: the ring is counter-clockwise).
      const uint32_t a = uint32_t(ring_[k]), b = uint32_t(ring_[(k + 1) % K]);
      uint32_t o = a;
      for (auto v : m.fv_range(outer_[k]))
        if (uint32_t(v.idx()) != a && uint32_t(v.idx()) != b) o = uint32_t(v.idx());
      const Vec3 A = point_of(a), e = point_of(b) - A, ao = point_of(o) - A;
      const double l2 = squared_norm(e);
      const P2 d = z_[(k + 1) % K] - z_[k];
      const P2 right{d.y, -d.x};
      const double t = l2 > 0 ? dot(ao, e) / l2 : 0.5, h = l2 > 0 ? norm(cross(e, ao)) / l2 : 0;
      outer_tri_[k] = {a, b, o};
      outer_z_[k] = {z_[k], z_[(k + 1) % K], z_[k] + t * d + h * right};
      if (!affine || !(l2 > 0)) continue;
      // The new fan face on the ring edge: (v1, r_k, r_{k+1}), or for the
      // edges at v1 (r_0, r_1) and (r_{K-1}, r_0) the faces (v1, r_1, r_2)
      // and (v1, r_{K-2}, r_{K-1}); c = its corner off the edge.
      const size_t c = k == 0 ? 2 : k + 1 == K ? K - 2 : 0;
      const Vec3 ac = pos_[c] - A;
      const double tc = dot(ac, e) / l2, hc = norm(cross(e, ac)) / l2;
      if (!(hc > 0)) continue;
      // o = λc·c + λa·a + λb·b in the unfolding (a at 0, b at 1, c above, o below).
      const double lc = -h / hc, lb = t - lc * tc, la = 1 - lc - lb;
      outer_z_[k][2] = lc * z_[c] + la * z_[k] + lb * z_[(k + 1) % K];
    }
  }
  bool chart_affine_ = false;  // build_chart_lookup(affine)
  bool chart_position(uint32_t w, P2& out) {
    if (pmark_[w] == stamp_) {
      out = pending_[pindex_[w]].z;
      return true;
    }
    if (cmark_[w] == cstamp_) {
      out = z_[cslot_[w]];
      return true;
    }
    const Assignment& a = state_->assign[w];
    if (a.face < 0) {
      if (chart_affine_)
        for (size_t k = 0; k < outer_.size(); ++k)
          if (outer_tri_[k][2] == w) {
            out = outer_z_[k][2];
            return true;
          }
      return false;
    }
    for (size_t k = 0; k < outer_.size(); ++k) {
      if (outer_[k].idx() != a.face) continue;
      out = P2{0, 0};
      for (int j = 0; j < 3; ++j)
        for (int c = 0; c < 3; ++c)
          if (a.tri[j] == outer_tri_[k][c]) out = out + a.b[j] * outer_z_[k][c];
      return true;
    }
    return false;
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
  // The ring of level vertex c as it is now (ring_after of a vertex outside
  // the star), walked and measured once while c's ring does not change
  // (MapsState::changed; with chart_memo off, while the mesh does not).
  LevelRing* current_ring(uint32_t c) {
    const size_t epoch = state_->collapses + 1;
    if (cur_epoch_.size() < state_->assign.size()) {
      cur_epoch_.resize(state_->assign.size(), 0);
      cur_ok_.resize(state_->assign.size(), 0);
      cur_rings_.resize(state_->assign.size());
    }
    if (!current_ring_kept(c)) {
      cur_epoch_[c] = epoch;
      LevelRing& R = cur_rings_[c];
      R.measured = false;
      cur_ok_[c] = walk_ring(c, R.nb);
    } else if (state_->chart_memo == 2 && cur_epoch_[c] != epoch) {  // kept across collapses: check
      const bool ok = walk_ring(c, check_ring_);
      if (ok != bool(cur_ok_[c]) || (ok && check_ring_ != cur_rings_[c].nb)) ++tally().inconsistent;
    }
    return cur_ok_[c] ? &cur_rings_[c] : nullptr;
  }
  bool current_ring_kept(uint32_t c) const {
    const size_t when = c < cur_epoch_.size() ? cur_epoch_[c] : 0;  // collapses + 1 when walked, 0 never
    if (state_->chart_memo <= 0) return when == state_->collapses + 1;
    return when != 0 && when - 1 >= state_->changed[c];
  }
  // Neighbours of level vertex c counter-clockwise, from its half-edge.
  bool walk_ring(uint32_t c, std::vector<uint32_t>& out) {
    MeshT& m = Base::mesh();
    out.clear();
    const auto vh = typename MeshT::VertexHandle(int(c));
    if (m.status(vh).deleted()) return false;
    const auto h0 = m.halfedge_handle(vh);
    if (!h0.is_valid()) return false;
    auto h = h0;
    do {
      out.push_back(uint32_t(m.to_vertex_handle(h).idx()));
      h = m.ccw_rotated_halfedge_handle(h);
    } while (h != h0 && out.size() < 4096);
    return true;
  }
  Vec3 point_of(uint32_t v) { return to_vec(Base::mesh().point(typename MeshT::VertexHandle(int(v)))); }
  // Neighbours of level vertex c counter-clockwise after collapsing v0 into v1.
  bool ring_after(const CollapseInfo& ci, uint32_t c, std::vector<uint32_t>& out) {
    out.clear();
    const uint32_t v0 = uint32_t(ci.v0.idx()), v1 = uint32_t(ci.v1.idx());
    if (c == v0) return false;
    if (!walk_ring(c, out)) return false;
    bool has_v0 = false, has_v1 = false;
    for (uint32_t w : out) has_v0 |= w == v0, has_v1 |= w == v1;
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
    if (tval_.size() < st.tris.size()) {
      tval_.resize(st.tris.size(), 0), tval_epoch_.resize(st.tris.size(), 0);
      tfaces_.resize(st.tris.size(), 0), tfaces_ok_.resize(st.tris.size(), 0);
      treassigned_.resize(st.tris.size(), 0);
      vchart_.resize(9 * st.tris.size(), 0), vchart_time_.resize(9 * st.tris.size(), 0);
    }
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
    // A vertex not in star(v0) keeps its ring: that one is kept across
    // checks until the mesh changes (current_ring).
    if (smark_.size() < st.assign.size()) smark_.resize(st.assign.size(), 0);
    for (int r : ring_) smark_[size_t(r)] = stamp_;
    const uint32_t v0 = uint32_t(ci.v0.idx());
    auto ring = [&](uint32_t c) -> LevelRing* {
      if (rstamp_[c] != stamp_) {
        rstamp_[c] = stamp_;
        if (c != v0 && smark_[c] != stamp_) {
          rslot_[c] = -2;
        } else {
          if (rings_used_ == rings_.size()) rings_.emplace_back();
          LevelRing& R = rings_[rings_used_];
          R.measured = false;
          // Measurements shared with the ring as it is (not with chart_memo
          // 2, which checks the kept values against fresh ones).
          R.like = st.chart_memo == 1 && current_ring_kept(c) && cur_ok_[c] ? &cur_rings_[c] : nullptr;
          rslot_[c] = ring_after(ci, c, R.nb) ? int(rings_used_++) : -1;
        }
      }
      if (rslot_[c] == -2) return current_ring(c);
      return rslot_[c] < 0 ? nullptr : &rings_[size_t(rslot_[c])];
    };
    // Triangles at v1 and the ring vertices too: no vertex of theirs moves,
    // but the run of faces around the level vertex that charts them can.
    flipped_.clear();
    around_.clear();
    for (const Pending& q : pending_) around_.push_back(q.vertex);
    for (int r : ring_) around_.push_back(uint32_t(r));
    // Each triangle once, in the order of first mention (degenerate ones
    // cannot be kept positive and are not checked).
    check_.clear();
    auto add = [&](uint32_t t) {
      if (st.degenerate[t] || tmark_[t] == stamp_) return;
      tmark_[t] = stamp_;
      check_.push_back(t);
    };
    for (uint32_t w : around_)
      for (uint32_t j = st.tri_begin[w]; j < st.tri_begin[w + 1]; ++j) add(st.tri_list[j]);
    // And the triangles carried by (or at the corners of) the other faces
    // around a ring vertex: charted by a run of faces around that vertex
    // (rule 3), which changes with its ring although none of their points
    // moves (BaseDomainOptions::wide_flip_check). Only those not wholly in
    // one face can be charted so (straddling()).
    if (st.wide_check) {
      MeshT& m = Base::mesh();
      if (fmark_.size() < m.n_faces()) fmark_.resize(m.n_faces(), 0);
      for (int f : faces_) fmark_[size_t(f)] = stamp_;
      // A corner's triangles are listed once: the ring vertices' above, any
      // other corner's at its first face (a second scan would add nothing,
      // so the order of first mention is the same).
      if (vmark_.size() < st.assign.size()) vmark_.resize(st.assign.size(), 0);
      for (int r : ring_)
        for (auto f : m.vf_range(typename MeshT::VertexHandle(r))) {
          if (fmark_[size_t(f.idx())] == stamp_) continue;
          fmark_[size_t(f.idx())] = stamp_;
          for (uint32_t t : straddling(f.idx())) add(t);
          for (auto v : m.fv_range(f)) {
            const size_t vi = size_t(v.idx());
            if (smark_[vi] == stamp_ || vmark_[vi] == stamp_) continue;
            vmark_[vi] = stamp_;
            for (uint32_t j = st.tri_begin[vi]; j < st.tri_begin[vi + 1]; ++j) add(st.tri_list[j]);
          }
        }
    }
    for (uint32_t t : check_) {
        const auto& T = st.tris[t];
        const bool m0 = pmark_[T[0]] == stamp_, m1 = pmark_[T[1]] == stamp_, m2 = pmark_[T[2]] == stamp_;
        const bool still = !m0 && !m1 && !m2;
        if (still) {
          // None moves and all three in one face: that face (not of the star,
          // or they would move) keeps its triple, so rule 1 gives the same sign.
          const int f0 = st.assign[T[0]].face;
          if (f0 >= 0 && st.assign[T[1]].face == f0 && st.assign[T[2]].face == f0) continue;
          // Rules 1–2 already known to chart it (tfaces_): the value below
          // whatever the rings, so the points need not be gathered (a value
          // kept in tval_ this epoch is the same one).
          if (tfaces_ok_[t] && tfaces_[t] != 0) {
            if (tfaces_[t] > 0) continue;
            ++tally().flip_kind[0];
            flipped_.push_back(t);
            if ((state_->repair_rounds <= 0 && !collect_flips_) || flipped_.size() >= 16) return false;
            continue;
          }
        }
        // All three in one old face and one new face: both maps are affine
        // and orientation-preserving there, so the sign cannot change.
        if (m0 && m1 && m2) {
          const Pending &a = pending_[pindex_[T[0]]], &b = pending_[pindex_[T[1]]], &c = pending_[pindex_[T[2]]];
          const Assignment *oa = &st.assign[T[0]], *ob = &st.assign[T[1]], *oc = &st.assign[T[2]];
          if (oa->face >= 0 && oa->face == ob->face && ob->face == oc->face && a.face == b.face && b.face == c.face &&
              !a.moved && !b.moved && !c.moved)
            continue;
        }
        TriplePoint P[3];
        for (int i = 0; i < 3; ++i) P[i] = level_point(st.tris[t][i]);
        // 0: spread wider than one star, where no chart checks it; refused too.
        // A triangle none of whose points moves and whose charts use no vertex
        // of star(v0) has its value in the level as it is now (rules 1–2 see
        // only the points, rule 3 the rings of their corners), kept until the
        // mesh changes.
        // Rules 1–2 alone (no rings) are kept so for any unmoved triangle.
        const size_t epoch = state_->collapses + 1;
        bool outside = still;
        for (int i = 0; i < 3 && outside; ++i)
          for (uint32_t c : P[i].tri) outside = outside && c != v0 && smark_[c] != stamp_;
        int o;
        if (outside && tval_epoch_[t] == epoch) {
          o = tval_[t];
        } else if (still) {
          if (!tfaces_ok_[t]) tfaces_ok_[t] = 1, tfaces_[t] = int8_t(orientation_in_faces(P, pos));
          o = tfaces_[t] != 0 ? tfaces_[t] : still_around_vertex(t, P, pos, ring, v0);
          if (outside) tval_epoch_[t] = epoch, tval_[t] = int8_t(o);
        } else {
          o = orientation_in_level(P, pos, ring, state_->id_ties);
        }
        // Not worse than before (BaseDomainOptions::pass_unchartable): a
        // triangle none of whose points moves and that no chart holds after
        // the collapse, none held before it either (rules 1–2 saw the same
        // points; rule 3 with the rings as they are now).
        if (o == 0 && still && st.pass_unchartable) {
          auto before = [&](uint32_t c) { return current_ring(c); };
          if (orientation_around_vertex(P, pos, before, state_->id_ties) == 0) continue;
        }
        if (o <= 0) {
          ++tally().flip_kind[(o == 0 ? 2 : 0) + (still ? 0 : 1)];
          flipped_.push_back(t);
          // Refusing needs one; mending, a few to know what to move.
          if ((state_->repair_rounds <= 0 && !collect_flips_) || flipped_.size() >= 16) return false;
        }
      }
    return flipped_.empty();
  }

  // Rule 3 (orientation_around_vertex) for unmoved input triangle t with
  // points P: around a vertex of star(v0) with its ring after the collapse,
  // around any other with its ring as it is, whose value is kept per
  // triangle and candidate until the triangle's points are reassigned
  // (treassigned_) or that ring changes (MapsState::changed), not only
  // until the mesh changes: a heap build asks the same triangles for many
  // stars, each of which changes the rings of a few corners only.
  template <class Pos, class Ring>
  int still_around_vertex(uint32_t t, const TriplePoint P[3], Pos& pos, Ring& ring, uint32_t v0) {
    const MapsState& st = *state_;
    if (st.chart_memo <= 0) return orientation_around_vertex(P, pos, ring, st.id_ties);
    uint32_t cand[9];
    const int nc = vertex_chart_candidates(P, cand);
    int result = 0;
    for (int ic = 0; ic < nc; ++ic) {
      const uint32_t c = cand[ic];
      if (!vertex_chart_possible(P, c)) continue;
      int o;
      if (c == v0 || smark_[c] == stamp_) {
        o = orientation_at_vertex(P, c, ring(c), pos, st.id_ties);
      } else {
        const size_t slot = 9 * size_t(t) + size_t(ic);
        const uint32_t when = vchart_time_[slot];  // collapses + 1 when computed, 0 never
        const bool kept = when != 0 && when - 1 >= treassigned_[t] && when - 1 >= st.changed[c];
        if (kept && st.chart_memo == 1) {
          o = vchart_[slot];
        } else {
          o = orientation_at_vertex(P, c, ring(c), pos, st.id_ties);
          if (kept && o != vchart_[slot]) ++tally().inconsistent;  // chart_memo 2: a reuse would have differed
          vchart_[slot] = int8_t(o);
          vchart_time_[slot] = uint32_t(st.collapses + 1);
        }
      }
      if (o < 0) return -1;
      if (o > 0) result = 1;
    }
    return result;
  }

  // Before collapsing v0: the rings of v0, v1 and v0's ring change.
  void mark_changed(typename MeshT::VertexHandle v0) {
    MapsState& st = *state_;
    if (st.changed.size() < Base::mesh().n_vertices()) st.changed.resize(Base::mesh().n_vertices(), 0);
    const size_t n = st.collapses + 1;
    st.changed[size_t(v0.idx())] = n;
    for (auto w : Base::mesh().vv_range(v0)) st.changed[size_t(w.idx())] = n;
  }

  // The input triangles with a vertex carried by face f but not all three
  // in f, cached per face: a triangle's vertices change faces only in a
  // collapse whose star holds their old and new faces (preprocess_collapse
  // drops those faces' lists), so a triangle wholly in another face f stays
  // so, and one straddling f keeps a vertex in f.
  const std::vector<uint32_t>& straddling(int f) {
    const MapsState& st = *state_;
    if (straddle_ok_.size() <= size_t(f)) straddle_ok_.resize(st.carried.size(), 0), straddle_.resize(st.carried.size());
    std::vector<uint32_t>& S = straddle_[size_t(f)];
    if (!straddle_ok_[size_t(f)]) {
      S.clear();
      for (uint32_t w : st.carried[size_t(f)])
        for (uint32_t j = st.tri_begin[w]; j < st.tri_begin[w + 1]; ++j) {
          const auto& T = st.tris[st.tri_list[j]];
          if (st.assign[T[0]].face != f || st.assign[T[1]].face != f || st.assign[T[2]].face != f)
            S.push_back(st.tri_list[j]);
        }
      straddle_ok_[size_t(f)] = 1;
    }
    return S;
  }

  // Ring r_0 = v1, r_1 = vl, ..., r_{K-1} = vr of v0, counter-clockwise,
  // with faces f_k = (v0, r_k, r_{k+1}) and outer faces across (r_k, r_{k+1}).
  bool gather(const CollapseInfo& ci) {
    MeshT& m = Base::mesh();
    gathered_v0_ = ci.v0.idx();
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

  // The flat chart of star(v0) in z_ (ring_ and pos_ gathered): the MAPS
  // z^a map if the fan from z(v1) = z_0 is valid in it, else the same angles
  // with the radii flattened towards the unit circle, where the polygon is
  // convex and every fan is valid. Any chart with counter-clockwise
  // triangles (0, z_k, z_{k+1}) and a valid fan gives a bijection from the
  // old star onto the new fan faces; the z^a one distorts least.
  // Deterministic, so preprocess_collapse gets the chart legal() accepted.
  // Returns the radius power used (chart_powers_ index), -1 if none works.
  int flat_chart(const Vec3& p0) {
    for (int i : {0, 2, 4}) {
      const int r = chart_with_power(p0, i);
      if (r < 0) return -1;  // a scaled angle ≥ π: no power helps
      if (r > 0) return i;
    }
    return -1;
  }
  // z_ = the chart of star(v0) with radius power chart_powers_[i]: 1 if its
  // fan from z_0 is valid, 0 if not, -1 if a scaled angle is ≥ π.
  int chart_with_power(const Vec3& p0, int i) {
    if (i == kFanChart) return fan_chart(nullptr);
    if (i == kHarmonicFanChart) return fan_chart(&p0);
    if (i == kWeightedChart) return weighted_chart(p0);
    star_spokes(p0);
    if (!flatten_spokes(theta_, radius_, z_, nullptr, chart_powers_[i])) return -1;
    return fan_from_z0_valid() ? 1 : 0;
  }
  // theta_, radius_ = ring_spokes(p0, pos_) for the star gathered (p0 the
  // position of its centre gathered_v0_): from the spokes kept for the last
  // centre if its ring is the same cycle (rotated to start at ring_[0];
  // each spoke is a function of the positions of the centre and two
  // neighbours, which never move), else measured and kept. The whole
  // cycle is compared: the same centre can come back with another ring of
  // the same size after collapses (a helper kept from one heap build to the
  // next sees main's). With chart_memo 2 kept spokes are checked against
  // fresh ones (a mismatch counts as inconsistent).
  void star_spokes(const Vec3& p0) {
    const size_t K = ring_.size();
    size_t off = 0;
    bool kept = gathered_v0_ == spoke_v0_ && spoke_ring_.size() == K;
    if (kept) {
      while (off < K && spoke_ring_[off] != ring_[0]) ++off;
      kept = off < K;
      for (size_t k = 0; k < K && kept; ++k)
        if (spoke_ring_[(off + k) % K] != ring_[k]) kept = false;
    }
    if (!kept) {
      spoke_v0_ = gathered_v0_;
      spoke_ring_ = ring_;
      ring_spokes(p0, pos_, spoke_theta_, spoke_radius_);
      off = 0;
    }
    theta_.resize(K);
    radius_.resize(K);
    for (size_t k = 0; k < K; ++k) {
      const size_t j = off + k < K ? off + k : off + k - K;
      theta_[k] = spoke_theta_[j];
      radius_[k] = spoke_radius_[j];
    }
    if (kept && state_->chart_memo == 2) {  // kept: check against spokes measured afresh
      ring_spokes(p0, pos_, fresh_theta_, fresh_radius_);
      if (fresh_theta_ != theta_ || fresh_radius_ != radius_) ++tally().inconsistent;
    }
  }
  int gathered_v0_ = -1, spoke_v0_ = -1;  // gather(): the star's centre; star_spokes(): the centre kept
  std::vector<int> spoke_ring_;
  std::vector<double> spoke_theta_, spoke_radius_, theta_, radius_;
  std::vector<double> fresh_theta_, fresh_radius_;  // star_spokes with chart_memo 2: the check's
  // Whether the fan from z_0 over z_ (the new faces after the collapse, in
  // the chart) is counter-clockwise, beyond fan_epsilon of the chart's size.
  bool fan_from_z0_valid() const {
    double scale2 = 0;
    for (const P2& z : z_) scale2 = std::max(scale2, dot2(z, z));
    for (size_t k = 1; k + 1 < z_.size(); ++k)
      if (!(orient2(z_[0], z_[k], z_[k + 1]) > 2 * state_->fan_epsilon * scale2)) return false;
    return true;
  }
  static constexpr double chart_powers_[5] = {1.0, 0.75, 0.5, 0.25, 0.0};
  // BaseDomainOptions::fan_chart_after_stall: the new fan from v1 unfolded
  // isometrically around v1 (fan_layout), v0 at the area centroid of the
  // ring polygon there. The level charts that check the relocated points
  // (maps_orient.h rules 2–3 around v1 and the ring vertices) unfold the
  // same faces isometrically, so the new side adds no distortion; the old
  // star's faces take it all. 1 if the old faces (v0, r_k, r_{k+1}) and the
  // fan are counter-clockwise there, else 0.
  // With p0 (BaseDomainOptions::harmonic_fan_chart_after_stall), v0 goes
  // instead where the old faces are least distorted: the cotangent-weighted
  // mean of the ring (the weights of v0's 3D star), which minimises their
  // Dirichlet energy, 3D face -> chart, over v0's place; the mean-value
  // weights (positive) if the cotangent ones do not sum to a positive number.
  static constexpr int kFanChart = 5, kHarmonicFanChart = 6;
  int fan_chart(const Vec3* p0) {
    const size_t K = ring_.size();
    if (!fan_layout()) return 0;
    P2 c{0, 0};
    if (p0) {
      if (!fan_centre(*p0, c)) return 0;
    } else {
      double a2 = 0, cx = 0, cy = 0;
      for (size_t k = 0; k < K; ++k) {
        const P2 &p = z_[k], &q = z_[(k + 1) % K];
        const double w = p.x * q.y - q.x * p.y;
        a2 += w, cx += (p.x + q.x) * w, cy += (p.y + q.y) * w;
      }
      if (!(a2 > 0)) return 0;
      c = P2{cx / (3 * a2), cy / (3 * a2)};
    }
    double scale2 = 0;
    for (P2& z : z_) z = z - c, scale2 = std::max(scale2, dot2(z, z));
    const double eps = 2 * state_->fan_epsilon * scale2;
    for (size_t k = 0; k < K; ++k)
      if (!(orient2(P2{0, 0}, z_[k], z_[(k + 1) % K]) > eps)) return 0;
    return fan_from_z0_valid() ? 1 : 0;
  }

  // fan_chart's harmonic place of v0 (at p0 in 3D) among z_ (the fan layout).
  bool fan_centre(const Vec3& p0, P2& c) const {
    const size_t K = ring_.size();
    auto cot = [](const Vec3& a, const Vec3& b) {  // cotangent of the angle between a and b
      const double s = norm(cross(a, b));
      return s > 0 ? dot(a, b) / s : 0.0;
    };
    for (int kind = 0; kind < 2; ++kind) {
      double sw = 0;
      P2 sum{0, 0};
      for (size_t k = 0; k < K; ++k) {
        const Vec3 &r = pos_[k], &next = pos_[(k + 1) % K], &prev = pos_[(k + K - 1) % K];
        // Edge (v0, r_k): opposite angles at r_{k+1} and r_{k-1}; or tan(α/2) at v0.
        const double w = kind == 0 ? cot(p0 - next, r - next) + cot(p0 - prev, r - prev)
                                   : maps::mean_value_half_weight(p0, r, next) + maps::mean_value_half_weight(p0, r, prev);
        sw += w;
        sum = sum + w * z_[k];
      }
      if (sw > 0 && std::isfinite(sw)) {
        c = (1.0 / sw) * sum;
        return true;
      }
    }
    return false;
  }

  // BaseDomainOptions::weighted_chart_after_stall: the angles at v0 scaled
  // unevenly (flatten_ring_weighted), g_k = 1 / (1 + n_k) for old face f_k
  // carrying n_k removed vertices, so the faces that carry points keep
  // nearly their 3D shape and the empty ones absorb the cone angle 2π − Σθ.
  // 1 if the fan from z_0 is valid, else 0.
  static constexpr int kWeightedChart = 7;
  int weighted_chart(const Vec3& p0) {
    const size_t K = ring_.size();
    weights_.resize(K);
    for (size_t k = 0; k < K; ++k) weights_[k] = 1.0 / (1.0 + double(state_->carried[faces_[k]].size()));
    if (!flatten_ring_weighted(p0, pos_, weights_, z_)) return 0;
    return fan_from_z0_valid() ? 1 : 0;
  }

  // No new fan face may point against the input surface it will carry
  // (BaseDomainOptions::refuse_base_flips): the input triangles whose three
  // vertices are relocated into fan face (v1, r_k, r_{k+1}) or sit at its
  // corners sum to an area vector the face's normal must not oppose. The
  // shape tests compare the new faces with the old star's faces only, so a
  // face can turn over against its patch in steps over several levels.
  // pending_ as the last flips_ok marked it (pmark_, pindex_).
  bool patches_ok() {
    const MapsState& st = *state_;
    const size_t K = ring_.size();
    patch_.assign(2 * K, Vec3(0, 0, 0));  // per fan face: with, without corner triangles
    for (const Pending& q : pending_) {
      for (uint32_t j = st.tri_begin[q.vertex]; j < st.tri_begin[q.vertex + 1]; ++j) {
        const auto& T = st.tris[st.tri_list[j]];
        // Once per triangle: from its first relocated vertex.
        int first = -1;
        for (int c = 0; c < 3 && first < 0; ++c)
          if (pmark_[T[c]] == stamp_) first = c;
        if (T[size_t(first)] != q.vertex) continue;
        size_t k = 1;
        while (k + 1 < K && faces_[k] != q.face) ++k;
        if (k + 1 >= K) continue;
        const uint32_t corner[3] = {uint32_t(ring_[0]), uint32_t(ring_[k]), uint32_t(ring_[k + 1])};
        bool inside = true, at_corner = false;
        for (uint32_t w : T) {
          const bool c = w == corner[0] || w == corner[1] || w == corner[2];
          at_corner = at_corner || c;
          inside = inside && (pmark_[w] == stamp_ ? pending_[pindex_[w]].face == q.face : c);
        }
        if (!inside) continue;
        const Vec3 a = cross(point_of(T[1]) - point_of(T[0]), point_of(T[2]) - point_of(T[0]));
        patch_[2 * k] += a;
        if (!at_corner) patch_[2 * k + 1] += a;
      }
    }
    // The base assigns a level vertex to one of its faces (extract_level),
    // so a triangle at a corner may count for the face or not: both sums.
    const Vec3 p1 = pos_[0];
    for (size_t k = 1; k + 1 < K; ++k) {
      const Vec3 n = cross(pos_[k] - p1, pos_[k + 1] - p1);
      if (dot(n, patch_[2 * k]) < 0 || dot(n, patch_[2 * k + 1]) < 0) return false;
    }
    return true;
  }

  // The area cap on the relocated vertices (pending_): no new fan face may
  // carry more than area_cap·area_target, unless no face of the old star
  // carried less (then "not heavier than before").
  bool mass_ok() {
    const MapsState& st = *state_;
    const size_t K = ring_.size();
    new_mass_.assign(K, 0.0);
    for (const Pending& q : pending_)
      for (size_t k = 1; k + 1 < K; ++k)
        if (faces_[k] == q.face) new_mass_[k] += st.mass[q.vertex];
    double old_max = 0, new_max = 0;
    for (size_t k = 0; k < K; ++k) old_max = std::max(old_max, st.face_mass[faces_[k]]);
    for (double w : new_mass_) new_max = std::max(new_max, w);
    return new_max <= std::max(st.area_cap * st.area_target, old_max);
  }

  Vec3 face_normal(typename MeshT::FaceHandle f) {
    MeshT& m = Base::mesh();
    Vec3 p[3];
    int i = 0;
    for (auto v : m.fv_range(f)) p[i++] = to_vec(m.point(v));
    return unit_normal(p[0], p[1], p[2]);
  }

  bool refuse(int why) {
    ++tally().refused[std::min(why, 15)];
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
    const int first_chart = flat_chart(to_vec(ci.p0));
    if (first_chart < 0) return refuse(6);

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
    double min_q = state_->min_quality, min_d = state_->min_dot;
    lag_thresholds(p0, min_q, min_d);
    const double thr_q = std::min(min_q, old_q);
    const double thr_d = std::min(min_d, old_d);
    Vec3 prev_n;
    for (size_t k = 1; k + 1 < K; ++k) {
      const Vec3& a = pos_[k];
      const Vec3& b = pos_[k + 1];
      if (triangle_quality(p1, a, b) < thr_q) return refuse(7);
      const Vec3 n = unit_normal(p1, a, b);
      if (squared_norm(n) == 0) return refuse(8);
      if (dot(n, old_n_[k]) < min_d) return refuse(9);  // no flip against itself
      if (dot(n, outer_n_[k]) < thr_d) return refuse(10);
      if (k == 1 && dot(n, outer_n_[0]) < thr_d) return refuse(11);          // across (v1, vl)
      if (k + 2 == K && dot(n, outer_n_[K - 1]) < thr_d) return refuse(12);  // across (vr, v1)
      if (k > 1 && dot(n, prev_n) < thr_d) return refuse(13);
      prev_n = n;
    }
    if (state_->tri_begin.empty() && !(state_->area_cap > 0)) return true;
    bool flat = relocate_checked(ci);
    int chart = first_chart;
    // Flipped input triangles in that chart: other radius powers place the
    // carried points elsewhere in the new fan (BaseDomainOptions::
    // retry_charts); the first that flips nothing is used, and recorded for
    // preprocess_collapse.
    if (!flat && state_->retry_charts > 0 && !(state_->area_cap > 0))
      for (int i = 0; i < 5 && !flat; ++i) {
        if (i > state_->retry_charts) break;
        if (i == first_chart || chart_with_power(to_vec(ci.p0), i) <= 0) continue;
        flat = relocate_checked(ci);
        chart = i;
      }
    // Charts closer to the level charts' isometric unfoldings
    // (BaseDomainOptions::fan_chart_after_stall and the two after it).
    const bool other_chart[3] = {state_->fan_chart, state_->harmonic_fan_chart, state_->weighted_chart};
    for (int i = 0; i < 3 && !flat; ++i) {
      if (!other_chart[i] || state_->area_cap > 0) continue;
      const int which = kFanChart + i;
      if (chart_with_power(to_vec(ci.p0), which) > 0 && (flat = relocate_checked(ci))) chart = which;
      else chart_with_power(to_vec(ci.p0), first_chart);  // z_ back to the default chart
    }
    // Still flipped after a stall (MapsState::untangle): the default chart
    // with the carried points re-placed by a convex-combination solve.
    bool untangled = false;
    if (!flat && state_->untangle && !(state_->area_cap > 0) && chart_with_power(to_vec(ci.p0), first_chart) > 0) {
      relocate_all(ci);
      flat = untangled = relocate_untangled(ci);
      chart = first_chart;
    }
    record_chart(ci.v0v1, flat ? chart + (untangled ? kUntangled : 0) : first_chart);
    if (state_->area_cap > 0 && !mass_ok()) return refuse(15);
    if (!flat) return refuse(14);
    if (state_->patch_check && !patches_ok()) return refuse(5);
    if (chart != first_chart) ++tally().other_charts;
    if (untangled) ++tally().untangled;
    return true;
  }
  // BaseDomainOptions::lag_relax: the relax step of a star that lags
  // behind the level's resolution (pos_ gathered around p0).
  void lag_thresholds(const Vec3& p0, double& min_q, double& min_d) const {
    const MapsState& st = *state_;
    if (!(st.lag_relax > 1) || !(st.mean_face_area > 0)) return;
    const size_t K = ring_.size();
    double star = 0;
    for (size_t k = 0; k < K; ++k) star += 0.5 * norm(cross(pos_[k] - p0, pos_[(k + 1) % K] - p0));
    if (!(star > 0)) return;
    const double lag = double(K) * st.mean_face_area / star;
    if (!(lag > st.lag_relax)) return;
    const int r = std::min(st.max_lag_relax, int(std::floor(std::log(lag) / std::log(st.lag_relax))));
    if (r <= st.relax) return;
    st.relaxed_thresholds(r, min_q, min_d);
  }
  static constexpr int kUntangled = 8;  // record_chart: chart + kUntangled = relocate_untangled's points
  // The chart legal() last accepted for a half-edge (-1: the default one).
  void record_chart(typename MeshT::HalfedgeHandle h, int chart) {
    const size_t i = size_t(h.idx());
    if (shared_charts_) {
      (*shared_charts_)[i] = int8_t(chart);
      return;
    }
    if (chart_of_.size() <= i) chart_of_.resize(Base::mesh().n_halfedges(), -1);
    chart_of_[i] = int8_t(chart);
  }
  int recorded_chart(typename MeshT::HalfedgeHandle h) const {
    const size_t i = size_t(h.idx());
    return i < chart_of_.size() ? chart_of_[i] : -1;
  }

  MapsState* state_ = nullptr;
  OpenMesh::Decimater::ModBaseT<MeshT>* prio_ = nullptr;
  std::vector<char> asked_buffer_;  // set_asked
  const std::vector<char>* asked_ = nullptr;
  typename MeshT::VertexHandle asked_v0_;
  std::vector<int8_t>* shared_charts_ = nullptr;  // help(): main's chart_of_
  ModMapsT* follower_ = nullptr;                  // help(): the helper whose memos main's collapses drop
  std::unique_ptr<Tally> own_tally_;              // help(): this helper's counts
  // Where legal() counts: a helper's own tally, else MapsState.
  struct TallyRef {
    size_t* refused;
    size_t* flip_kind;
    size_t& inconsistent;
    size_t& other_charts;
    size_t& untangled;
  };
  TallyRef tally() {
    if (own_tally_)
      return {own_tally_->refused, own_tally_->flip_kind, own_tally_->inconsistent, own_tally_->other_charts,
              own_tally_->untangled};
    return {state_->refused, state_->flip_kind, state_->inconsistent, state_->other_charts, state_->untangled};
  }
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
  std::vector<int8_t> chart_of_;  // record_chart: per half-edge
  std::vector<double> weights_;   // weighted_chart's g_k
  std::vector<int> ring_, faces_;
  std::vector<typename MeshT::FaceHandle> outer_;
  std::vector<Vec3> pos_, old_n_, outer_n_, patch_;
  std::vector<double> new_mass_;
  std::vector<P2> z_;
  std::vector<unsigned> mark_, pmark_, tmark_, fmark_;
  std::vector<uint32_t> pindex_, around_, flipped_, movable_, check_;
  std::vector<std::vector<uint32_t>> straddle_;  // straddling(): per face
  std::vector<char> straddle_ok_;
  std::vector<unsigned> cmark_;  // relocate_checked: ring vertex marks and slots
  std::vector<uint32_t> cslot_;
  unsigned cstamp_ = 0;
  std::vector<std::array<uint32_t, 3>> outer_tri_;
  std::vector<std::array<P2, 3>> outer_z_;
  std::vector<unsigned> rstamp_;  // flips_ok: ring of vertex c walked in this check
  std::vector<int> rslot_;        // its index in rings_, -1 if c has no ring
  std::vector<LevelRing> rings_;
  size_t rings_used_ = 0;
  std::vector<unsigned> smark_;     // flips_ok: ring vertices of this collapse
  std::vector<unsigned> vmark_;     // flips_ok: corners whose triangles the wide check listed
  std::vector<LevelRing> cur_rings_;  // current_ring: per vertex
  std::vector<uint32_t> check_ring_;  // current_ring with chart_memo 2
  std::vector<size_t> cur_epoch_;     // collapses + 1 when walked, 0 never
  std::vector<char> cur_ok_;
  std::vector<int8_t> tval_;        // flips_ok: a triangle's value in the level as it is
  std::vector<size_t> tval_epoch_;  // collapses + 1 when computed, 0 never
  // flips_ok: orientation_in_faces of an unmoved triangle. Rules 1–2 see
  // only the triangle's points (their triples and barycentrics) and the
  // fixed positions, so the value holds until one of its vertices is
  // reassigned (postprocess_collapse clears tfaces_ok_ there), not only
  // until the mesh changes.
  std::vector<int8_t> tfaces_;
  std::vector<char> tfaces_ok_;
  // still_around_vertex: per triangle, the collapse (1-based) that last
  // reassigned one of its points; per triangle and candidate (9 slots),
  // rule 3's value and collapses + 1 when computed (0 never).
  std::vector<uint32_t> treassigned_;
  std::vector<int8_t> vchart_;
  std::vector<uint32_t> vchart_time_;
  unsigned stamp_ = 0;
  std::vector<Pending> pending_;
  std::vector<PendingFace> pending_faces_;
  maps::ConvexCombination untangle_;  // relocate_untangled
  std::vector<P2> untangle_z_;
  std::vector<uint32_t> seeds_, free_;
  std::vector<int> free_of_;
  bool collect_flips_ = false;  // flips_ok: list up to 16 flips (relocate_untangled), not stop at the first
};

// The decimater's priority: OpenMesh's quadric error plus MAPS's area term
// (Lee et al. 1998, §3.2: λ·area + (1−λ)·curvature), so that flat regions,
// where the quadric error stays near zero, do not end up in a few base faces
// much larger than the rest: uniform refinement samples every base face
// alike, so those faces' chord error dominates the remesh error. S, the mass
// of the heaviest face of the new fan from v1, is estimated as the star's
// mass (v0's and its faces') shared in proportion to the new faces' 3D
// areas, which needs no relocation.
template <class MeshT>
class ModAreaQuadricT : public OpenMesh::Decimater::ModQuadricT<MeshT> {
 public:
  typedef OpenMesh::Decimater::ModQuadricT<MeshT> Quadric;
  DECIMATING_MODULE(ModAreaQuadricT, MeshT, AreaQuadric);
  explicit ModAreaQuadricT(MeshT& mesh) : Quadric(mesh) {}
  void set_state(const MapsState* state) { state_ = state; }

  float collapse_priority(const CollapseInfo& ci) override {
    const float q = Quadric::collapse_priority(ci);
    const MapsState* st = state_;
    if (!(q >= 0) || !st || !(st->area_weight > 0) || !(st->area_target > 0)) return q;
    MeshT& m = Base::mesh();
    double S = st->mass[size_t(ci.v0.idx())], sum = 0, biggest = 0;
    const Vec3 p1 = to_vec(ci.p1);
    // Faces around v0; the fan from v1 reuses all but the two beside v0v1.
    for (auto h : m.voh_range(ci.v0)) {
      const auto f = m.face_handle(h);
      if (!f.is_valid()) continue;
      S += st->face_mass[size_t(f.idx())];
      const auto a = m.to_vertex_handle(h), b = m.to_vertex_handle(m.next_halfedge_handle(h));
      if (a == ci.v1 || b == ci.v1) continue;
      const double area = norm(cross(to_vec(m.point(a)) - p1, to_vec(m.point(b)) - p1));
      sum += area;
      biggest = std::max(biggest, area);
    }
    const double s = (sum > 0 ? S * biggest / sum : S) / st->area_target;
    const double p = double(q) + st->area_weight * st->area_target * st->area_target * std::pow(s, st->area_power);
    return float(std::min(p, 0.5 * double(FLT_MAX)));
  }

 private:
  const MapsState* state_ = nullptr;
};

// OpenMesh's DecimaterT (the same heap operations in the same order, so the
// same collapses), with decimater_legal for BaseDecimaterT::is_collapse_legal
// and one optional change (BaseDomainOptions::recheck): a
// vertex taken from the heap is asked again before its collapse (session 3,
// 12efe3d). DecimaterT re-asks only the former ring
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
  MapsDecimater(Mesh& mesh, bool recheck, bool lazy = false)
      : BaseDecimaterT<Mesh>(mesh), mesh_(mesh), recheck_(recheck), lazy_(lazy) {
    mesh_.add_property(target_);
    mesh_.add_property(priority_);
    mesh_.add_property(heap_position_);
  }
  ~MapsDecimater() override {
    if (helper_ && maps_) helper_->unfollow(*maps_);
    mesh_.remove_property(target_);
    mesh_.remove_property(priority_);
    mesh_.remove_property(heap_position_);
  }

  // Called after each collapse with the number done in this decimate():
  // the mesh and the modules' state are then those a decimate() limited to
  // that many collapses would leave (build_base_domains' stops).
  std::function<void(size_t)> after_collapse;

  // Heap builds on `threads` threads (2 at most), with maps the decimater's
  // MAPS module (its priority module set). The same collapses either way.
  void set_parallel(ModMapsT<Mesh>* maps, int threads) {
    maps_ = maps;
    threads_ = threads;
  }

  // At most max_collapses collapses, cheapest first (DecimaterT::decimate).
  size_t decimate(size_t max_collapses) {
    if (!this->is_initialized()) return 0;
    Heap heap(HeapInterface(mesh_, priority_, heap_position_));
    heap_ = &heap;
    heap.reserve(mesh_.n_vertices());
    if (lazy_ && maps_ && maps_->priority_module()) build_lazy_heap(heap);
    else build_heap(heap);
    size_t n = 0;
    std::vector<VertexHandle> support;
    while (!heap.empty() && n < max_collapses) {
      const VertexHandle v = heap.front();
      const HalfedgeHandle h = mesh_.property(target_, v);
      const float prio = mesh_.property(priority_, v);
      heap.pop_front();
      CollapseInfo ci(mesh_, h);
      if (!decimater_legal(mesh_, ci)) continue;
      if (recheck_ || lazy_) {
        // Ask again; if the answer changed, the vertex goes back in the heap.
        heap_vertex(v);
        if (mesh_.property(target_, v) != h || mesh_.property(priority_, v) != prio) continue;
        heap.remove(v);
      }
      support.clear();
      for (auto w : mesh_.vv_range(ci.v0)) support.push_back(w);
      this->preprocess_collapse(ci);
      mesh_.collapse(h);
      ++n;
      if (mesh_.has_face_normals())
        for (auto f : mesh_.vf_range(ci.v1))
          if (!mesh_.status(f).deleted()) mesh_.set_normal(f, mesh_.calc_face_normal(f));
      this->postprocess_collapse(ci);
      if (after_collapse) after_collapse(n);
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
    const HalfedgeHandle target =
        judge(v, best, maps_, [&](const CollapseInfo& ci) { return this->collapse_priority(ci); });
    enter(v, target, best);
  }
  // v's legal half-edge of least priority(ci) (invalid if none), its priority in best.
  template <class Priority>
  // maps (may be null): the MAPS module priority() asks, told the answers
  // of decimater_legal so that it does not ask them again.
  HalfedgeHandle judge(VertexHandle v, float& best, ModMapsT<Mesh>* maps, Priority&& priority) {
    std::vector<char> own;
    std::vector<char>& asked = maps ? maps->asked_buffer() : own;
    asked.clear();
    for (auto voh = mesh_.voh_iter(v); voh.is_valid(); ++voh) asked.push_back(decimater_legal(mesh_, CollapseInfo(mesh_, *voh)));
    if (maps) maps->set_asked(v, &asked);
    HalfedgeHandle target;
    size_t index = 0;
    for (auto voh = mesh_.voh_iter(v); voh.is_valid(); ++voh, ++index) {
      if (!asked[index]) continue;
      CollapseInfo ci(mesh_, *voh);
      const float prio = priority(ci);
      if (prio >= 0 && prio < best) best = prio, target = *voh;
    }
    if (maps) maps->set_asked(v, nullptr);
    return target;
  }
  // The heap of a pass, as heap_vertex on every vertex in order. Judging the
  // vertices is nearly all of the simplification's time (bunny00 13.5 of
  // 13.8 s in 27 heap builds, refined_elephant 17.4 of 17.8 s in 73; loaded
  // machine, session 9), and the mesh does not change meanwhile: with
  // threads > 1 a helper ModMapsT judges vertices on a second thread, and
  // the targets enter the heap afterwards in vertex order, so the heap is
  // the same. BaseDecimaterT::collapse_priority asks the binary modules (the
  // MAPS one, then ModIndependentSetsT, which allows every collapse), then
  // the priority module: the helper asks its MAPS module, then the same
  // priority module (read-only).
  void build_heap(Heap& heap) {
    const size_t nv = mesh_.n_vertices();
    if (!maps_ || threads_ < 2 || nv < 2 * kBlock) {
      for (auto v : mesh_.vertices()) {
        heap.reset_heap_position(v);
        if (!mesh_.status(v).deleted()) heap_vertex(v);
      }
      return;
    }
    std::vector<HalfedgeHandle> target(nv);
    std::vector<float> best(nv, FLT_MAX);
    if (!helper_) helper_ = std::make_unique<ModMapsT<Mesh>>(mesh_);
    ModMapsT<Mesh>& helper = *helper_;
    helper.help(*maps_);
    OpenMesh::Decimater::ModBaseT<Mesh>* prio = maps_->priority_module();
    // Blocks from the front for this thread, from the back for the helper,
    // until they meet: each keeps judging about the same vertices from one
    // build to the next, where its memos are.
    std::mutex take;
    size_t front = 0, back = (nv + kBlock - 1) / kBlock;
    auto next_block = [&](bool helping, size_t& b) {
      std::lock_guard<std::mutex> lock(take);
      if (front == back) return false;
      b = helping ? --back : front++;
      return true;
    };
    auto run = [&](bool helping) {
      for (size_t b; next_block(helping, b);)
        for (size_t i = b * kBlock; i < std::min(nv, (b + 1) * kBlock); ++i) {
          const VertexHandle v{int(i)};
          if (mesh_.status(v).deleted()) continue;
          if (helping)
            target[i] = judge(v, best[i], &helper, [&](const CollapseInfo& ci) {
              return helper.collapse_priority(ci) < 0 ? float(ModMapsT<Mesh>::ILLEGAL_COLLAPSE)
                                                      : prio->collapse_priority(ci);
            });
          else
            target[i] = judge(v, best[i], maps_, [&](const CollapseInfo& ci) { return this->collapse_priority(ci); });
        }
    };
    std::exception_ptr error;
    std::thread second([&] {
      try {
        run(true);
      } catch (...) {
        error = std::current_exception();
      }
    });
    try {
      run(false);
    } catch (...) {
      second.join();
      throw;
    }
    second.join();
    if (error) std::rethrow_exception(error);
    helper.add_tally();
    for (auto v : mesh_.vertices()) {
      heap.reset_heap_position(v);
      if (!mesh_.status(v).deleted()) enter(v, target[size_t(v.idx())], best[size_t(v.idx())]);
    }
  }
  // The lazy heap (lazy_legality): each vertex keyed by its least priority
  // module answer over the half-edges decimater_legal allows, MAPS legality
  // not asked; recheck asks it when the vertex leaves the heap.
  void build_lazy_heap(Heap& heap) {
    OpenMesh::Decimater::ModBaseT<Mesh>* prio = maps_->priority_module();
    for (auto v : mesh_.vertices()) {
      heap.reset_heap_position(v);
      if (mesh_.status(v).deleted()) continue;
      float best = FLT_MAX;
      HalfedgeHandle target;
      for (auto voh = mesh_.voh_iter(v); voh.is_valid(); ++voh) {
        CollapseInfo ci(mesh_, *voh);
        if (!decimater_legal(mesh_, ci)) continue;
        const float q = prio->collapse_priority(ci);
        if (q >= 0 && q < best) best = q, target = *voh;
      }
      enter(v, target, best);
    }
  }
  void enter(VertexHandle v, HalfedgeHandle target, float best) {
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

  static constexpr size_t kBlock = 64;  // vertices per share of a parallel heap build
  Mesh& mesh_;
  bool recheck_ = false;
  bool lazy_ = false;
  ModMapsT<Mesh>* maps_ = nullptr;  // set_parallel
  int threads_ = 1;
  std::unique_ptr<ModMapsT<Mesh>> helper_;  // build_heap's, kept from one build to the next
  Heap* heap_ = nullptr;
  OpenMesh::VPropHandleT<HalfedgeHandle> target_;
  OpenMesh::VPropHandleT<float> priority_;
  OpenMesh::VPropHandleT<int> heap_position_;
};

}  // namespace nmc::maps
