// The normal remesher driver (Guskov, Vidimče, Sweldens, Schröder, "Normal
// Meshes", SIGGRAPH 2000, §3 stages 3–7; design algorithm.md §3, §4, §7, §8).
//
//  * Stages 3–4 (net_smoothing.cpp): base vertices moved to the centres of
//    their 1-ring disk maps, every base edge's diamond re-solved.
//  * Stage 5: the input is cut along the net into one patch per base face and
//    each patch's interior is re-solved with Floater weights, boundary fixed.
//  * Stage 6: level by level, every edge is pierced (piercing.cpp); a hit
//    passing the aperture becomes a normal vertex stored exactly as s + c·n,
//    otherwise the parametric midpoint is used (a non-normal vertex). On the
//    finest level a line missing both patches takes its nearest hit on the
//    whole input ([NM]: naive piercing on the very fine levels).
//  * Stage 7: a new vertex's parameter is that of the surface point it takes,
//    so the shared curve runs u(a) → u(q) → u(c), and level j+1 is the
//    quadrisection through those points in the parameter plane. Simplification
//    (named in docs/remesh-results.md): the patches are not re-solved with q at
//    the side midpoint; instead a child face that would fold in the parameter
//    plane (area below a fraction of its parent's quarter) has its most
//    off-centre normal midpoint moved back to the parametric midpoint, which
//    always leaves a valid quadrisection. A child face that still faces
//    against the input gets other surface points for its non-normal corners
//    (repair_flips). On the finest level a vertex still non-normal then moves
//    onto its normal line where that passes within a small fraction of the
//    edge of the input (line_fallbacks): a normal vertex just off the surface.
//    NormalRemeshOptions::resolve_patches (patch_resolve.cpp, off: measured
//    worse) re-solves the patches as the paper does instead.
//  * Adaptive refinement (NormalRemeshOptions::adaptive_tolerance): a face
//    whose three new edge vertices all fall within the tolerance of their
//    Butterfly points stops refining; its descendants are not pierced and get
//    zero details. The paper builds its hierarchy "adaptively with the error
//    driven procedure from MAPS" (§3, stage 7), and its Table 1 meshes are
//    "computed adaptively".
#include "nmc/remesh/normal_remesh.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstring>
#include <exception>
#include <memory>
#include <stdexcept>

#include "finest_fit.h"
#include "finest_untangle.h"
#include "floater.h"
#include "input_tree.h"
#include "net_smoothing.h"
#include "nmc/codec/base_mesh.h"
#include "nmc/codec/transform.h"
#include "nmc/remesh/self_intersections.h"
#include "param_charts.h"
#include "param_overlay.h"
#include "parallel_for.h"
#include "patch_resolve.h"
#include "piercing.h"

namespace nmc {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// A child face must keep this fraction of its share (1/4) of the parent's
// parameter area; below it the quadrisection is considered folding.
constexpr double kMinChildAreaFraction = 0.1;

Vec3 detail_in_frame(const Frame& fr, const Vec3& d) { return {dot(d, fr.n), dot(d, fr.t1), dot(d, fr.t2)}; }

// NormalRemeshOptions::closest_midpoint: a non-normal vertex takes the point
// of R nearest the 3D edge midpoint m only where the parametric midpoint's
// surface point stands off m by more than kOffMidpoint·|a − c| and the near
// point is at most kNearGain times as far from m. Measured on the 8 dev meshes
// at 4 levels (`nmc remesh --report`): taking it for every non-normal vertex
// lowered flips but raised RMS on armadillo and homer by 7 %; with these
// limits RMS moves by < 2 % except knot1 -11 % and homer +6 %, flipped faces
// 530 -> 487 and self-intersecting pairs 2080 -> 1723 over the 8 meshes.
constexpr double kOffMidpoint = 0.3;
constexpr double kNearGain = 0.5;

bool prefer_near(const detail::PierceResult& r, const Vec3& a, const Vec3& c) {
  const Vec3 m = (a + c) * 0.5;
  const double off = norm(r.mid - m);
  return off > kOffMidpoint * norm(a - c) && norm(r.near - m) < kNearGain * off;
}

using detail::NewVertexFaces;
using detail::new_vertex_faces;

// Non-normal vertices are free in space (their details are 3-vectors): where
// a child face still faces against the input — typically all three corners
// are parametric midpoints over a folded stretch of the parameterization —
// try other surface points for its non-normal corners (the input point
// closest to the edge midpoint, to the Butterfly point, the rejected hit) and
// keep the first one leaving the fewest flipped faces around the vertex.
// Only points on the input: the edge midpoint or the Butterfly point itself,
// once tried last, stood up to 4 % of the diagonal off the surface for no
// fewer flips overall (armadillo without them: RMS 1.38e-3 -> 9.1e-4,
// Hausdorff 4.1e-2 -> 1.3e-2; docs/remesh-results.md). Greedy, in edge order, so the result does not
// depend on the thread count.
template <typename Facing>
void repair_flips(const Level& next, uint32_t Vj, const Level& lev, const std::vector<Vec3>& points,
                  const std::vector<detail::PierceResult>& pr, const std::vector<uint8_t>& normal,
                  std::vector<Vec3>& place, Facing facing_against, const detail::InputTree& tree, int threads,
                  const NewVertexFaces& around) {
  const uint32_t nF = next.face_count();
  const std::vector<uint32_t>& start = around.start;
  const std::vector<uint32_t>& items = around.items;
  std::vector<uint8_t> flipped(nF);
  for (int pass = 0; pass < 3; ++pass) {
    detail::parallel_for(nF, threads, [&](size_t cf) { flipped[cf] = facing_against(uint32_t(cf)); });
    std::vector<uint32_t> todo;
    for (uint32_t cf = 0; cf < nF; ++cf)
      if (flipped[cf])
        for (uint32_t v : next.faces[cf])
          if (v >= Vj && !normal[v - Vj]) todo.push_back(v - Vj);
    std::sort(todo.begin(), todo.end());
    todo.erase(std::unique(todo.begin(), todo.end()), todo.end());
    if (todo.empty()) return;
    bool changed = false;
    for (uint32_t e : todo) {
      auto count = [&] {
        int n = 0;
        for (uint32_t i = start[e]; i < start[e + 1]; ++i) n += facing_against(items[i]);
        return n;
      };
      int best = count();
      if (best == 0) continue;
      const Vec3 a = points[lev.edges[e].a], c = points[lev.edges[e].c];
      Vec3 cands[3] = {tree.closest_point((a + c) * 0.5), tree.closest_point(pr[e].s), pr[e].q};
      const int ncand = pr[e].hit ? 3 : 2;
      Vec3 keep = place[e];
      for (int k = 0; k < ncand && best > 0; ++k) {
        place[e] = cands[k];
        const int n = count();
        if (n < best) {
          best = n;
          keep = cands[k];
          changed = true;
        }
      }
      place[e] = keep;
    }
    if (!changed) return;
  }
}

// NormalRemeshOptions::finest_line_tolerance, on the finest level after
// repair_flips: a vertex still non-normal moves to the point x of its normal
// line s + t·n nearest the input (alternating projections: x onto the line,
// its closest input point, back onto the line; from its fallback point), and
// becomes normal (not where the aperture rejected a hit: κ = 0 asks for a
// parameterization remesh), if x lies within `tolerance`·|a − c| of the input
// and within `max_shift`·|a − c| of the fallback point (if max_shift > 0) and no
// more child faces around it face against the input (count_against(e): the
// child faces around e facing against the input). Then every pair of finest
// faces that intersects only after these moves puts the moved corners of both
// faces back (only pairs with a face around a moved vertex can be new, so
// only those are tested), and a moved neighbour whose faces that turns
// against the input goes back too if that helps them (up to 3 passes). The
// lines are searched in parallel and the moves taken in edge order, so the
// result does not depend on the thread count. Returns the number of vertices
// moved.
template <typename CountAgainst, typename Position>
size_t line_fallbacks(const Level& next, uint32_t Vj, const Level& lev, const std::vector<Vec3>& points,
                      std::vector<detail::PierceResult>& pr, std::vector<uint8_t>& normal,
                      const std::vector<Vec3>& place, CountAgainst count_against, Position position,
                      const detail::InputTree& tree, int threads, double tolerance, double max_shift) {
  const uint32_t E = lev.edge_count();
  std::vector<Vec3> on_line(E);
  std::vector<uint8_t> close(E, 0);
  detail::parallel_for(E, threads, [&](size_t ei) {
    const uint32_t e = uint32_t(ei);
    const detail::PierceResult& r = pr[e];
    if (normal[e] || (r.hit && !r.accepted)) return;  // the aperture's choice stands
    Vec3 x = r.s + r.n * dot(place[e] - r.s, r.n);
    for (int it = 0; it < 4; ++it) x = r.s + r.n * dot(tree.closest_point(x) - r.s, r.n);
    const double len = norm(points[lev.edges[e].a] - points[lev.edges[e].c]);
    close[e] = norm(tree.closest_point(x) - x) <= tolerance * len &&
               (max_shift <= 0 || norm(x - place[e]) <= max_shift * len);
    on_line[e] = x;
  });
  std::vector<uint32_t> moved;
  std::vector<Vec3> was_q(E);  // to put a moved vertex's rejected hit back
  for (uint32_t e = 0; e < E; ++e) {
    if (!close[e]) continue;
    const int before = count_against(e);
    was_q[e] = pr[e].q;
    pr[e].q = on_line[e];
    normal[e] = 1;
    if (count_against(e) > before) {
      normal[e] = 0;
      pr[e].q = was_q[e];
      continue;
    }
    moved.push_back(e);
  }
  if (moved.empty()) return 0;
  auto level_mesh = [&] {
    TriMesh m{std::vector<Vec3>(next.vertex_count), next.faces};
    for (uint32_t v = 0; v < next.vertex_count; ++v) m.points[v] = position(v);
    return m;
  };
  for (uint32_t e : moved) normal[e] = 0;
  const TriMesh before = level_mesh();
  for (uint32_t e : moved) normal[e] = 1;
  TriMesh now = level_mesh();
  const NewIntersections guard(before, now);
  auto put_back = [&](uint32_t e) {
    normal[e] = 0;
    close[e] = 0;
    pr[e].q = was_q[e];
  };
  for (int pass = 0; pass < 3; ++pass) {
    for (uint32_t e : moved) now.points[Vj + e] = position(Vj + e);
    const auto fresh = guard.fresh(now);
    bool changed = false;
    for (const auto& [f, g] : fresh)
      for (uint32_t cf : {f, g})
        for (uint32_t v : next.faces[cf])
          if (v >= Vj && close[v - Vj] && normal[v - Vj]) put_back(v - Vj), changed = true;
    if (!changed) break;
    // A vertex put back may leave a moved neighbour's faces facing against
    // the input: such a neighbour goes back too if that helps them.
    for (uint32_t e : moved) {
      if (!normal[e]) continue;
      const int with = count_against(e);
      normal[e] = 0;
      const int without = count_against(e);
      normal[e] = 1;
      if (without < with) put_back(e);
    }
  }
  size_t count = 0;
  for (uint32_t e : moved) {
    if (!normal[e]) continue;
    pr[e].q_offset = dot(pr[e].q - pr[e].s, pr[e].n);
    ++count;
  }
  return count;
}

}  // namespace

double aperture_for_level(const NormalRemeshOptions& options, int j) {
  if (!options.kappa.empty())
    return options.kappa[std::min<size_t>(static_cast<size_t>(std::max(j, 0)), options.kappa.size() - 1)];
  // Default (measured, docs/remesh-results.md): 0.3, 0.5, 0.7 on levels 0–2,
  // accept-all from level 3 and always on the finest level.
  if (j >= options.levels - 1 || j >= 3) return 1.0;
  return 0.3 + 0.2 * j;
}

namespace {

// count_flipped_faces against the tree of `reference`, on `threads` threads.
size_t count_flipped(const TriMesh& mesh, const TriMesh& reference, const detail::InputTree& tree, int threads) {
  std::vector<uint8_t> flipped(mesh.faces.size(), 0);
  detail::parallel_for(mesh.faces.size(), threads, [&](size_t i) {
    const Face& f = mesh.faces[i];
    const Vec3 &a = mesh.points[f[0]], &b = mesh.points[f[1]], &c = mesh.points[f[2]];
    flipped[i] = detail::faces_against_input(reference, tree, a, b, c);
  });
  size_t count = 0;
  for (uint8_t x : flipped) count += x;
  return count;
}

}  // namespace

size_t count_flipped_faces(const TriMesh& mesh, const TriMesh& reference) {
  detail::InputTree tree(reference);
  return count_flipped(mesh, reference, tree, 1);
}

StatusOr<NormalRemeshResult> remesh_normal(const TriMesh& input, const BaseDomain& domain,
                                           const NormalRemeshOptions& options) {
  if (options.levels < 0) return NMC_FAILURE(kInvalidArgument, "levels must be >= 0 (got %d)", options.levels);
  if (domain.input_param.size() != input.points.size())
    return NMC_FAILURE(kInvalidArgument, "parameterization has %zu points for %zu input vertices",
                       domain.input_param.size(), input.points.size());
  if (domain.base_to_input.size() != domain.base.points.size())
    return NMC_FAILURE(kInvalidArgument, "base_to_input has %zu entries for %zu base vertices",
                       domain.base_to_input.size(), domain.base.points.size());
  try {
    NormalRemeshResult res;
    auto t_all = Clock::now();
    auto t0 = Clock::now();
    TriMesh base = domain.base;
    std::vector<uint32_t> base_to_input = domain.base_to_input;
    std::vector<BaryPoint> P = domain.input_param;
    detail::BaseCharts charts(domain.base);  // topology only: base positions may move (stage 3)
    const NormalRemeshOptions::Net& net_opt = options.net;
    std::unique_ptr<detail::Overlay> net_overlay;  // the cut stages 3-4 ended with
    if (!options.naive && (net_opt.reposition || net_opt.smooth_curves)) {
      detail::put_base_at_corners(charts, base_to_input, P);
      net_overlay = std::make_unique<detail::Overlay>();
      auto st = detail::smooth_net(input, charts, base, base_to_input, P, net_opt, options.threads, net_overlay.get());
      res.net_moved_vertices = st.moved_vertices;
      res.net_reverted = st.reverted;
      res.stage_seconds.emplace_back("net_smoothing", seconds_since(t0));
      t0 = Clock::now();
    }
    if (options.base_bits > 0) {
      PositionGrid grid = make_position_grid(bounding_box(input.points), options.base_bits);
      quantize_mesh_positions(base, grid);
    }
    const uint32_t V0 = static_cast<uint32_t>(base.points.size());
    NMC_ASSIGN_OR_RETURN(Hierarchy h, build_hierarchy(base.faces, V0, options.levels));
    res.stage_seconds.emplace_back("hierarchy", seconds_since(t0));

    const int L = options.levels;
    std::vector<Vec3> points = base.points;
    res.mesh.base = base;
    res.mesh.levels = L;
    res.mesh.details.resize(L);
    res.non_normal.assign(h.finest().vertex_count, 0);

    std::unique_ptr<detail::InputTree> tree_owner;  // the input's, also for the flip count
    std::vector<uint8_t> finest_stopped;             // the finest level's edges left at their Butterfly point
    if (options.naive) {
      // [NM] Figure 9: subdivide and shoot at the whole input, no parameterization.
      t0 = Clock::now();
      tree_owner = std::make_unique<detail::InputTree>(input);
      const detail::InputTree& tree = *tree_owner;
      res.stage_seconds.emplace_back("tree", seconds_since(t0));
      t0 = Clock::now();
      for (int j = 0; j < L; ++j) {
        const Level& lev = h.levels[j];
        auto& det = res.mesh.details[j];
        det.assign(lev.edge_count(), Vec3());
        std::vector<uint8_t> miss(lev.edge_count(), 0);
        detail::parallel_for(lev.edge_count(), options.threads, [&](size_t e) {
          Vec3 s = butterfly_predict(lev, points, static_cast<uint32_t>(e));
          Vec3 n = edge_normal(lev, points, static_cast<uint32_t>(e));
          auto ts = tree.line_hits(s, n);
          if (ts.empty()) {
            miss[e] = 1;
            return;
          }
          double best = ts[0];
          for (double t : ts)
            if (std::fabs(t) < std::fabs(best)) best = t;
          det[e] = Vec3(best, 0, 0);
        });
        for (uint8_t m : miss) res.no_hit += m;
        synthesize_level(h, j, det, points);
      }
      res.stage_seconds.emplace_back("piercing", seconds_since(t0));
    } else {
      t0 = Clock::now();
      detail::put_base_at_corners(charts, base_to_input, P);
      detail::Overlay ov;
      if (net_overlay) {
        ov = std::move(*net_overlay);
        detail::update_overlay(ov, P, options.threads);
      } else {
        ov = detail::build_overlay(input, charts, P, options.threads);
      }
      res.stage_seconds.emplace_back("cut_patches", seconds_since(t0));
      t0 = Clock::now();
      if (options.floater) {
        detail::FloaterOptions fo;
        std::vector<detail::FloaterStats> st(ov.patches.size());
        // Grain 1: a base has tens to hundreds of patches, each a costly solve.
        detail::parallel_for(
            ov.patches.size(), options.threads, [&](size_t f) { detail::floater_solve(ov.patches[f], fo, &st[f]); },
            1);
      }
      detail::build_grids(ov);
      res.stage_seconds.emplace_back("floater", seconds_since(t0));

      t0 = Clock::now();
      tree_owner = std::make_unique<detail::InputTree>(input);
      const detail::InputTree& tree = *tree_owner;
      // Parameter point of every semi-regular vertex; base vertices at corners.
      std::vector<BaryPoint> params(V0);
      for (uint32_t v = 0; v < V0; ++v) params[v] = charts.vertex_param(v);
      // Adaptive refinement: stopped[f] for the faces of the current level.
      const double stop_distance = options.adaptive_tolerance > 0
                                       ? options.adaptive_tolerance * bounding_box(input.points).diagonal()
                                       : 0;
      std::vector<uint8_t> stopped(h.levels[0].face_count(), 0);
      double resolve_seconds = 0;
      for (int j = 0; j < L; ++j) {
        const Level& lev = h.levels[j];
        const uint32_t E = lev.edge_count(), Vj = lev.vertex_count;
        const double kappa = aperture_for_level(options, j);
        detail::PierceContext ctx{&charts, &ov, &lev, j, &points, &params};
        std::vector<detail::PierceResult> pr(E);
        const bool closest_midpoint = options.closest_midpoint;
        // An edge inside a stopped region (both faces stopped) is not
        // pierced: its vertex is the Butterfly point, a normal vertex with
        // offset 0. Its parameter point is never read again (every face
        // around it is stopped), so it borrows the endpoint's.
        std::vector<uint8_t> edge_stopped(E, 0);
        std::vector<double> off_input(E, 0.0);  // distance to the input of normal vertices the untangling moved
        for (uint32_t e = 0; e < E; ++e)
          edge_stopped[e] = stopped[lev.edge_faces[e][0]] && stopped[lev.edge_faces[e][1]];
        detail::parallel_for(E, options.threads, [&](size_t e) {
          if (!edge_stopped[e]) {
            pr[e] = detail::pierce_edge(ctx, uint32_t(e), kappa, closest_midpoint);
            return;
          }
          detail::PierceResult& r = pr[e];
          r.s = r.q = r.mid = butterfly_predict(lev, points, uint32_t(e));
          r.n = edge_normal(lev, points, uint32_t(e));
          r.hit = r.accepted = true;
          r.q_param = r.mid_param = params[lev.edges[e].a];
        });

        // Naive piercing of the misses on the finest levels
        // (NormalRemeshOptions::naive_finest_levels): the hit nearest s.
        std::vector<uint8_t> naive(E, 0);  // pierced naively: parameter at the midpoint
        if (j >= L - options.naive_finest_levels) {
          detail::parallel_for(E, options.threads, [&](size_t e) {
            detail::PierceResult& r = pr[e];
            if (edge_stopped[e] || r.hit) return;
            const double reach = options.naive_reach * norm(points[lev.edges[e].a] - points[lev.edges[e].c]);
            double best = INFINITY;
            for (double t : tree.line_hits(r.s, r.n))
              if (std::fabs(t) <= reach && (std::fabs(t) < std::fabs(best) || (std::fabs(t) == std::fabs(best) && t < best)))
                best = t;
            if (!std::isfinite(best)) return;
            r.hit = r.accepted = true;
            r.q = r.s + r.n * best;
            r.q_offset = dot(r.q - r.s, r.n);
            r.q_param = r.mid_param;
            r.aperture_ratio = INFINITY;  // the first to go back if a child folds or flips
            naive[e] = 1;
          });
        }
        res.naive_hits_per_level.push_back(0);
        for (uint8_t x : naive) res.naive_hits_per_level.back() += x;
        res.naive_hits += res.naive_hits_per_level.back();
        res.no_hit_per_level.push_back(0);
        res.rejected_aperture_per_level.push_back(0);
        res.rejected_fold_per_level.push_back(0);
        params.resize(Vj + E);
        // near[e]: a non-normal vertex at the point of R nearest the 3D edge
        // midpoint (NormalRemeshOptions::closest_midpoint), not at the
        // parametric midpoint.
        std::vector<uint8_t> normal(E), near(E, 0);
        for (uint32_t e = 0; e < E; ++e) {
          normal[e] = pr[e].accepted;
          near[e] = !normal[e] && pr[e].near_found &&
                    prefer_near(pr[e], points[lev.edges[e].a], points[lev.edges[e].c]);
          params[Vj + e] = pr[e].accepted ? pr[e].q_param : near[e] ? pr[e].near_param : pr[e].mid_param;
          if (!pr[e].hit) ++res.no_hit_per_level.back();
          else if (!pr[e].accepted) ++res.rejected_aperture_per_level.back();
        }
        // Stage 7 validity: no child face may fold in the parameter plane, nor
        // face against the input surface where it lies.
        const Level& next = h.levels[j + 1];
        // Where each new vertex goes: the hit if normal, else `place` (the
        // parametric midpoint's surface point unless repaired below).
        std::vector<Vec3> place(E);
        for (uint32_t e = 0; e < E; ++e) place[e] = near[e] ? pr[e].near : pr[e].mid;
        auto position = [&](uint32_t v) -> const Vec3& {
          if (v < Vj) return points[v];
          return normal[v - Vj] ? pr[v - Vj].q : place[v - Vj];
        };
        // Memoized per child face with the corners it was computed for: the
        // fold and flip passes below ask again about faces none of whose
        // corners moved, and the closest-face query dominates their cost.
        std::vector<std::array<Vec3, 3>> facing_at(next.face_count());
        std::vector<uint8_t> facing_known(next.face_count(), 0), facing_value(next.face_count());
        auto facing_against = [&](uint32_t cf) -> bool {
          const Face& C = next.faces[cf];
          const std::array<Vec3, 3> x = {position(C[0]), position(C[1]), position(C[2])};
          if (facing_known[cf] && std::memcmp(&facing_at[cf], &x, sizeof x) == 0) return facing_value[cf];
          const Face& T = input.faces[tree.closest_face((x[0] + x[1] + x[2]) / 3.0)];
          Vec3 ni = cross(input.points[T[1]] - input.points[T[0]], input.points[T[2]] - input.points[T[0]]);
          const bool against = dot(ni, cross(x[1] - x[0], x[2] - x[0])) < 0;
          facing_at[cf] = x;
          facing_known[cf] = 1;
          facing_value[cf] = against;
          return against;
        };
        // A face needs checking only if it has a new corner off its parametric
        // midpoint (normal or near).
        std::vector<uint8_t> next_stopped(next.face_count(), 0);
        for (uint32_t cf = 0; cf < next.face_count(); ++cf) next_stopped[cf] = stopped[cf >> 2];
        // 0: valid; 1: folds in the parameter plane; 2: faces against the input.
        // The parameters of the finest level's vertices are never read again,
        // so there a fold in the plane matters only through the 3D check
        // (NormalRemeshOptions::finest_fold_check).
        const bool check_area = j < L - 1 || options.finest_fold_check;
        auto is_bad = [&](uint32_t cf) -> uint8_t {
          if (next_stopped[cf]) return 0;  // every corner at its Butterfly point or older
          const Face& C = next.faces[cf];
          bool any_normal = false;
          for (int k = 0; k < 3; ++k) any_normal |= C[k] >= Vj && (normal[C[k] - Vj] || near[C[k] - Vj]);
          if (!any_normal) return 0;
          const uint32_t F = cf >> (2 * (j + 1));
          const Face& Pf = lev.faces[cf >> 2];
          detail::Vec2 c[3], p[3];
          for (int k = 0; k < 3; ++k) {
            c[k] = detail::chart_point(charts, F, params[C[k]]);
            p[k] = detail::chart_point(charts, F, params[Pf[k]]);
          }
          double parent = detail::signed_area2(p[0], p[1], p[2]);
          if (check_area && !(detail::signed_area2(c[0], c[1], c[2]) > kMinChildAreaFraction * parent / 4)) return 1;
          // Facing against the input at the closest point (the measure
          // count_flipped_faces reports).
          return facing_against(cf) ? 2 : 0;
        };
        const NewVertexFaces around = new_vertex_faces(next, Vj, E);
        auto count_against = [&](uint32_t e) {
          int n = 0;
          for (uint32_t i = around.start[e]; i < around.start[e + 1]; ++i) n += facing_against(around.items[i]);
          return n;
        };
        std::vector<uint8_t> check(next.face_count(), 1), bad(next.face_count()), dirty(E);
        for (;;) {
          detail::parallel_for(next.face_count(), options.threads,
                       [&](size_t cf) { bad[cf] = check[cf] ? is_bad(static_cast<uint32_t>(cf)) : 0; });
          std::fill(dirty.begin(), dirty.end(), 0);
          bool changed = false;
          for (uint32_t cf = 0; cf < next.face_count(); ++cf) {
            if (!bad[cf]) continue;
            const Face& C = next.faces[cf];
            bool touched = false;  // rechecked next pass instead
            for (int k = 0; k < 3; ++k) touched |= C[k] >= Vj && dirty[C[k] - Vj];
            if (touched) continue;
            // Corners that may step down, the most off-centre first.
            std::array<std::pair<double, int>, 3> order;
            int n_order = 0;
            for (int k = 0; k < 3; ++k) {
              if (C[k] < Vj) continue;
              const uint32_t ek = C[k] - Vj;
              if (!normal[ek] && !near[ek]) continue;
              if (bad[cf] == 1 && naive[ek]) continue;  // its parameter is the midpoint: not the cause
              const double ratio = normal[ek] ? pr[ek].aperture_ratio : pr[ek].near_ratio;
              order[n_order++] = {-ratio, k};
            }
            std::stable_sort(order.begin(), order.begin() + n_order);
            // Where only the 3D facing is checked, a step down is not taken if
            // it leaves more faces around the vertex facing against the input
            // (NormalRemeshOptions::finest_revert_must_help).
            const bool must_help = bad[cf] == 2 && !check_area && options.finest_revert_must_help;
            for (int o = 0; o < n_order; ++o) {
              // One step down: normal -> near (if found) -> parametric midpoint,
              // which always leaves a valid quadrisection.
              const uint32_t e = C[order[o].second] - Vj;
              const uint8_t was_normal = normal[e], was_near = near[e];
              const Vec3 was_place = place[e];
              const int flips_before = must_help ? count_against(e) : 0;
              if (normal[e]) {
                normal[e] = 0;
                near[e] = pr[e].near_found && prefer_near(pr[e], points[lev.edges[e].a], points[lev.edges[e].c]);
              } else {
                near[e] = 0;
              }
              place[e] = near[e] ? pr[e].near : pr[e].mid;
              if (must_help) {
                // The surface points repair_flips would try count too.
                int best = count_against(e);
                if (best >= flips_before && !normal[e] && !near[e]) {
                  const Vec3 a = points[lev.edges[e].a], c = points[lev.edges[e].c];
                  const Vec3 mid = place[e];
                  const Vec3 cands[2] = {tree.closest_point((a + c) * 0.5), tree.closest_point(pr[e].s)};
                  Vec3 keep = mid;
                  for (const Vec3& x : cands) {
                    place[e] = x;
                    const int n = count_against(e);
                    if (n < best) best = n, keep = x;
                  }
                  place[e] = keep;
                }
                if (best > flips_before) {
                  normal[e] = was_normal, near[e] = was_near, place[e] = was_place;
                  continue;
                }
              }
              if (was_normal) ++res.rejected_fold_per_level.back();
              params[Vj + e] = near[e] ? pr[e].near_param : pr[e].mid_param;
              dirty[e] = 1;
              changed = true;
              break;
            }
          }
          if (!changed) break;
          for (uint32_t cf = 0; cf < next.face_count(); ++cf) {
            const Face& C = next.faces[cf];
            bool d = false;
            for (int k = 0; k < 3; ++k) d |= C[k] >= Vj && dirty[C[k] - Vj];
            check[cf] = d || bad[cf];
          }
        }
        repair_flips(next, Vj, lev, points, pr, normal, place, facing_against, tree, options.threads, around);
        if (j == L - 1 && options.finest_line_tolerance > 0 && kappa > 0)
          res.line_fallbacks = line_fallbacks(next, Vj, lev, points, pr, normal, place, count_against, position, tree,
                                              options.threads, options.finest_line_tolerance,
                                              options.finest_line_max_shift);
        if (detail::untangles_level(options.finest_untangle, j, L)) {
          std::vector<uint8_t> against(next.face_count());
          detail::parallel_for(next.face_count(), options.threads,
                               [&](size_t cf) { against[cf] = facing_against(uint32_t(cf)); });
          // normalize_rest on the finest level only (a coarser vertex's
          // parameter point stays at its midpoint), normal_bound too unless
          // normal_coarse; neither where κ = 0 asks for a parameterization
          // remesh (as finest_line_tolerance).
          FinestUntangleOptions uo = options.finest_untangle;
          uo.normalize_rest = uo.normalize_rest && j == L - 1;
          if ((!uo.normal_coarse && j < L - 1) || !(kappa > 0)) uo.normal_bound = 0;
          std::vector<Vec3> q_before;
          if (stop_distance > 0 && uo.normal_bound > 0)
            for (uint32_t e = 0; e < E; ++e) q_before.push_back(pr[e].q);
          const detail::FinestUntangleStats us = detail::untangle_level(
              input, tree, lev, next, points, pr, around, normal, place, std::move(against), uo, options.threads);
          // A vertex the normal-line round moved is normal but may stand off
          // the input: adaptive refinement below must judge it by the surface.
          for (uint32_t e = 0; e < q_before.size(); ++e)
            if (normal[e] && !(pr[e].q == q_before[e])) off_input[e] = norm(tree.closest_point(pr[e].q) - pr[e].q);
          res.untangle_zero_detail_moves += us.zero_detail_moves;
          res.untangle_normal_line_moves += us.normal_line_moves;
          res.untangle_normalized += us.normalized;
          if (j == L - 1) {
            res.untangle_moved = us.moved;
            res.untangle_flipped_before = us.against_before;
            res.untangle_parent_flipped = us.against_parent_against;
          } else {
            res.untangle_coarse_moved += us.moved;
            res.untangle_coarse_flipped_before += us.against_before;
            res.untangle_coarse_flipped_after += us.against_after;
          }
        }
        // Stage 7's re-solve (NormalRemeshOptions::resolve_patches): the new
        // vertices' parameters go to their midpoints, the input follows.
        if (options.resolve_patches && j < L - 1 && stop_distance == 0 &&
            next.vertex_count <= options.resolve_max_level_ratio * double(input.points.size())) {
          const auto t_resolve = Clock::now();
          const detail::PatchResolveStats rs =
              detail::resolve_patches(input, charts, lev, next, j, params, base_to_input, ov, options.threads,
                                      options.resolve_arc_length);
          res.resolve_free += rs.free;
          res.resolve_unlocated += rs.unlocated;
          res.resolve_inverted_pieces = rs.inverted_after;
          resolve_seconds += seconds_since(t_resolve);
        }
        // Details in the edge frames; the points are then rebuilt exactly as
        // the decoder's synthesis does, so finer levels see what it will see.
        auto& det = res.mesh.details[j];
        det.resize(E);
        res.non_normal_per_level.push_back(0);
        for (uint32_t e = 0; e < E; ++e) {
          if (normal[e]) {
            det[e] = Vec3(pr[e].q_offset, 0, 0);
          } else {
            Frame fr = edge_frame(lev, points, e);
            det[e] = detail_in_frame(fr, place[e] - pr[e].s);
            res.non_normal[Vj + e] = 1;
            ++res.non_normal_per_level.back();
          }
        }
        for (uint8_t x : edge_stopped) res.stopped_vertices += x;
        if (j == L - 1) finest_stopped = edge_stopped;
        res.no_hit += res.no_hit_per_level.back();
        res.rejected_aperture += res.rejected_aperture_per_level.back();
        res.rejected_fold += res.rejected_fold_per_level.back();
        // Faces whose new edge vertices all stayed within the tolerance stop
        // here (their children and everything below). Not on level 0: base
        // edges' midpoints alone say little about a whole base face.
        if (stop_distance > 0 && j >= 1)
          for (uint32_t f = 0; f < lev.face_count(); ++f) {
            if (stopped[f]) continue;
            bool near_enough = true;
            for (uint32_t e : lev.face_edges[f])
              near_enough &= normal[e] && std::fabs(det[e].x) + off_input[e] <= stop_distance;
            stopped[f] = near_enough;
          }
        for (uint32_t cf = 0; cf < next.face_count(); ++cf) next_stopped[cf] = stopped[cf >> 2];
        stopped = std::move(next_stopped);
        synthesize_level(h, j, det, points);
      }
      res.stage_seconds.emplace_back("piercing", seconds_since(t0));
      if (options.resolve_patches) res.stage_seconds.emplace_back("piercing/resolve_patches", resolve_seconds);
    }
    for (uint8_t x : res.non_normal) res.non_normal_count += x;
    if (options.finest_fit.enabled && L >= 1) {
      t0 = Clock::now();
      const uint32_t E = h.levels[L - 1].edge_count();
      if (finest_stopped.size() != E || options.finest_fit.include_stopped) finest_stopped.assign(E, 0);
      const detail::FinestFitStats st = detail::fit_finest_level(input, *tree_owner, h, finest_stopped, options.finest_fit,
                                                                 options.threads, res.mesh, points);
      res.fit_moved = st.moved;
      res.fit_clamped = st.clamped;
      res.fit_reverted = st.reverted;
      res.fit_mean_offset = st.mean_offset / bounding_box(input.points).diagonal();
      res.stage_seconds.emplace_back("finest_fit", seconds_since(t0));
    }
    res.finest_points = std::move(points);
    res.finest_faces = h.finest().faces;
    t0 = Clock::now();
    res.flipped_faces = count_flipped(res.finest_mesh(), input, *tree_owner, options.threads);
    res.stage_seconds.emplace_back("flip_check", seconds_since(t0));
    res.stage_seconds.emplace_back("total", seconds_since(t_all));
    return res;
  } catch (const std::exception& ex) {
    return NMC_FAILURE(kInvalidArgument, "normal remesh: %s", ex.what());
  }
}

}  // namespace nmc
