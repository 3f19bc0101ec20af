// The normal remesher driver (Guskov, Vidimče, Sweldens, Schröder, "Normal
// Meshes", SIGGRAPH 2000, §3 stages 5–7; design algorithm.md §4, §7, §8).
//
//  * Stage 5: the input is cut along the net into one patch per base face and
//    each patch's interior is re-solved with Floater weights, boundary fixed.
//  * Stage 6: level by level, every edge is pierced (piercing.cpp); a hit
//    passing the aperture becomes a normal vertex stored exactly as s + c·n,
//    otherwise the parametric midpoint is used (a non-normal vertex).
//  * Stage 7: a new vertex's parameter is that of the surface point it takes,
//    so the shared curve runs u(a) → u(q) → u(c), and level j+1 is the
//    quadrisection through those points in the parameter plane. Simplification
//    (named in docs/remesh-results.md): the patches are not re-solved with q at
//    the side midpoint; instead a child face that would fold in the parameter
//    plane (area below a fraction of its parent's quarter) has its most
//    off-centre normal midpoint moved back to the parametric midpoint, which
//    always leaves a valid quadrisection.
#include "nmc/remesh/normal_remesh.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <stdexcept>
#include <thread>

#include "floater.h"
#include "input_tree.h"
#include "nmc/codec/base_mesh.h"
#include "nmc/codec/transform.h"
#include "param_charts.h"
#include "param_overlay.h"
#include "piercing.h"

namespace nmc {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Runs body(i) for i in [0, n) on up to `threads` threads; rethrows the first exception.
template <typename F>
void parallel_for(size_t n, int threads, F body) {
  threads = std::max(1, std::min<int>(threads, static_cast<int>(n / 256) + 1));
  if (threads == 1) {
    for (size_t i = 0; i < n; ++i) body(i);
    return;
  }
  std::vector<std::thread> pool;
  std::vector<std::exception_ptr> errors(threads);
  for (int t = 0; t < threads; ++t)
    pool.emplace_back([&, t] {
      try {
        for (size_t i = t; i < n; i += threads) body(i);
      } catch (...) {
        errors[t] = std::current_exception();
      }
    });
  for (auto& th : pool) th.join();
  for (auto& e : errors)
    if (e) std::rethrow_exception(e);
}

// A child face must keep this fraction of its share (1/4) of the parent's
// parameter area; below it the quadrisection is considered folding.
constexpr double kMinChildAreaFraction = 0.1;

Vec3 detail_in_frame(const Frame& fr, const Vec3& d) { return {dot(d, fr.n), dot(d, fr.t1), dot(d, fr.t2)}; }

}  // namespace

double aperture_for_level(const NormalRemeshOptions& options, int j) {
  if (!options.kappa.empty())
    return options.kappa[std::min<size_t>(static_cast<size_t>(std::max(j, 0)), options.kappa.size() - 1)];
  // Default (measured, docs/remesh-results.md): 0.3, 0.5, 0.7 on levels 0–2,
  // accept-all from level 3 and always on the finest level.
  if (j >= options.levels - 1 || j >= 3) return 1.0;
  return 0.3 + 0.2 * j;
}

size_t count_flipped_faces(const TriMesh& mesh, const TriMesh& reference) {
  detail::InputTree tree(reference);
  size_t flipped = 0;
  for (const Face& f : mesh.faces) {
    const Vec3 &a = mesh.points[f[0]], &b = mesh.points[f[1]], &c = mesh.points[f[2]];
    Vec3 n = cross(b - a, c - a);
    if (!(squared_norm(n) > 0)) continue;
    const Face& g = reference.faces[tree.closest_face((a + b + c) / 3.0)];
    const Vec3 &p = reference.points[g[0]], &q = reference.points[g[1]], &r = reference.points[g[2]];
    if (dot(n, cross(q - p, r - p)) < 0) ++flipped;
  }
  return flipped;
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

    if (options.naive) {
      // [NM] Figure 9: subdivide and shoot at the whole input, no parameterization.
      t0 = Clock::now();
      detail::InputTree tree(input);
      res.stage_seconds.emplace_back("tree", seconds_since(t0));
      t0 = Clock::now();
      for (int j = 0; j < L; ++j) {
        const Level& lev = h.levels[j];
        auto& det = res.mesh.details[j];
        det.assign(lev.edge_count(), Vec3());
        std::vector<uint8_t> miss(lev.edge_count(), 0);
        parallel_for(lev.edge_count(), options.threads, [&](size_t e) {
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
      detail::BaseCharts charts(domain.base);
      std::vector<BaryPoint> P = domain.input_param;
      for (uint32_t v = 0; v < V0; ++v) {
        const uint32_t f = charts.vertex_faces(v).at(0);
        BaryPoint corner{f, {0, 0, 0}};
        corner.b[charts.corner(f, v)] = 1;
        P.at(domain.base_to_input[v]) = corner;
      }
      detail::Overlay ov = detail::build_overlay(input, charts, P);
      res.stage_seconds.emplace_back("cut_patches", seconds_since(t0));
      t0 = Clock::now();
      if (options.floater) {
        detail::FloaterOptions fo;
        std::vector<detail::FloaterStats> st(ov.patches.size());
        parallel_for(ov.patches.size(), options.threads,
                     [&](size_t f) { detail::floater_solve(ov.patches[f], fo, &st[f]); });
      }
      detail::build_grids(ov);
      res.stage_seconds.emplace_back("floater", seconds_since(t0));

      t0 = Clock::now();
      detail::InputTree tree(input);
      // Parameter point of every semi-regular vertex; base vertices at corners.
      std::vector<BaryPoint> params(V0);
      for (uint32_t v = 0; v < V0; ++v) {
        const uint32_t f = charts.vertex_faces(v).at(0);
        params[v] = BaryPoint{f, {0, 0, 0}};
        params[v].b[charts.corner(f, v)] = 1;
      }
      for (int j = 0; j < L; ++j) {
        const Level& lev = h.levels[j];
        const uint32_t E = lev.edge_count(), Vj = lev.vertex_count;
        const double kappa = aperture_for_level(options, j);
        detail::PierceContext ctx{&charts, &ov, &lev, j, &points, &params};
        std::vector<detail::PierceResult> pr(E);
        parallel_for(E, options.threads, [&](size_t e) { pr[e] = detail::pierce_edge(ctx, uint32_t(e), kappa); });

        params.resize(Vj + E);
        std::vector<uint8_t> normal(E);
        for (uint32_t e = 0; e < E; ++e) {
          normal[e] = pr[e].accepted;
          params[Vj + e] = pr[e].accepted ? pr[e].q_param : pr[e].mid_param;
          if (!pr[e].hit) ++res.no_hit;
          else if (!pr[e].accepted) ++res.rejected_aperture;
        }
        // Stage 7 validity: no child face may fold in the parameter plane, nor
        // face against the input surface where it lies.
        const Level& next = h.levels[j + 1];
        auto position = [&](uint32_t v) -> const Vec3& {
          if (v < Vj) return points[v];
          return normal[v - Vj] ? pr[v - Vj].q : pr[v - Vj].mid;
        };
        // A face needs checking only if it has a normal new corner.
        auto is_bad = [&](uint32_t cf) -> bool {
          const Face& C = next.faces[cf];
          bool any_normal = false;
          for (int k = 0; k < 3; ++k) any_normal |= C[k] >= Vj && normal[C[k] - Vj];
          if (!any_normal) return false;
          const uint32_t F = cf >> (2 * (j + 1));
          const Face& Pf = lev.faces[cf >> 2];
          detail::Vec2 c[3], p[3];
          for (int k = 0; k < 3; ++k) {
            c[k] = detail::chart_point(charts, F, params[C[k]]);
            p[k] = detail::chart_point(charts, F, params[Pf[k]]);
          }
          double parent = detail::signed_area2(p[0], p[1], p[2]);
          bool bad = !(detail::signed_area2(c[0], c[1], c[2]) > kMinChildAreaFraction * parent / 4);
          if (!bad) {
            // Facing against the input at the closest point (the measure
            // count_flipped_faces reports).
            const Vec3 &x0 = position(C[0]), &x1 = position(C[1]), &x2 = position(C[2]);
            const Face& T = input.faces[tree.closest_face((x0 + x1 + x2) / 3.0)];
            Vec3 ni = cross(input.points[T[1]] - input.points[T[0]], input.points[T[2]] - input.points[T[0]]);
            bad = dot(ni, cross(x1 - x0, x2 - x0)) < 0;
          }
          return bad;
        };
        std::vector<uint8_t> check(next.face_count(), 1), bad(next.face_count()), dirty(E);
        for (;;) {
          parallel_for(next.face_count(), options.threads,
                       [&](size_t cf) { bad[cf] = check[cf] && is_bad(static_cast<uint32_t>(cf)); });
          std::fill(dirty.begin(), dirty.end(), 0);
          bool changed = false;
          for (uint32_t cf = 0; cf < next.face_count(); ++cf) {
            if (!bad[cf]) continue;
            const Face& C = next.faces[cf];
            bool touched = false;  // rechecked next pass instead
            for (int k = 0; k < 3; ++k) touched |= C[k] >= Vj && dirty[C[k] - Vj];
            if (touched) continue;
            int worst = -1;
            double worst_ratio = -1;
            for (int k = 0; k < 3; ++k) {
              if (C[k] < Vj || !normal[C[k] - Vj]) continue;
              if (pr[C[k] - Vj].aperture_ratio > worst_ratio) {
                worst_ratio = pr[C[k] - Vj].aperture_ratio;
                worst = k;
              }
            }
            if (worst < 0) continue;
            const uint32_t e = C[worst] - Vj;
            normal[e] = 0;
            dirty[e] = 1;
            params[Vj + e] = pr[e].mid_param;
            ++res.rejected_fold;
            changed = true;
          }
          if (!changed) break;
          for (uint32_t cf = 0; cf < next.face_count(); ++cf) {
            const Face& C = next.faces[cf];
            bool d = false;
            for (int k = 0; k < 3; ++k) d |= C[k] >= Vj && dirty[C[k] - Vj];
            check[cf] = d || bad[cf];
          }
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
            det[e] = detail_in_frame(fr, pr[e].mid - pr[e].s);
            res.non_normal[Vj + e] = 1;
            ++res.non_normal_per_level.back();
          }
        }
        synthesize_level(h, j, det, points);
      }
      res.stage_seconds.emplace_back("piercing", seconds_since(t0));
    }
    for (uint8_t x : res.non_normal) res.non_normal_count += x;
    res.finest_points = std::move(points);
    res.finest_faces = h.finest().faces;
    t0 = Clock::now();
    res.flipped_faces = count_flipped_faces(res.finest_mesh(), input);
    res.stage_seconds.emplace_back("flip_check", seconds_since(t0));
    res.stage_seconds.emplace_back("total", seconds_since(t_all));
    return res;
  } catch (const std::exception& ex) {
    return NMC_FAILURE(kInvalidArgument, "normal remesh: %s", ex.what());
  }
}

}  // namespace nmc
