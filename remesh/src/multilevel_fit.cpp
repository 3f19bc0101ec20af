// Joint least-squares fit of the finest levels of a normal mesh (after stage 7
// of Guskov, Vidimče, Sweldens, Schröder, "Normal Meshes", SIGGRAPH 2000).
//
// The finest level alone (K = 1, finest_fit.cpp's default) moves only the
// finest vertices; on a low-poly input the finest level has few vertices per
// input feature, and the coarser level's
// vertices, which still interpolate the input, fix where the finest faces can
// go. Here the normal offsets of the finest K levels are unknowns together.
// With every frame frozen at its current value, each output position is
// linear in all of them (the Butterfly prediction is linear in the coarser
// positions), so one Gauss–Newton step is a sparse linear least-squares
// problem: its normal equations are solved by conjugate gradients. The details
// are then resynthesized with the decoder's arithmetic (a vertex's position is
// its prediction plus its detail in the frame of the decoded coarser level,
// so a normal vertex stays exactly normal) and the problem re-linearised.
// The data term, the Tikhonov term, the bound and the guards (turned faces,
// faces against the input, new self-intersections) are described in
// finest_fit.cpp.
//
// Cost (bear_loop, 5 levels, 448k finest faces): about 5M closest-point
// queries (4 samples a face and the input's vertices and centroids per
// iteration, one per face for the guards), most of the time. Nothing is
// looked up twice for the same point, the normal equations are summed
// column by column (fit_normal_equations.h) and the intersection guard tests
// the whole mesh once (fit_new_intersections.h), with Eigen's and the whole
// tests' results to the bit.
#include "multilevel_fit.h"

#include <Eigen/IterativeLinearSolvers>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <utility>

#include "fit_new_intersections.h"
#include "fit_normal_equations.h"
#include "fit_terms.h"
#include "parallel_for.h"
#include "piercing.h"

namespace nmc::detail {
namespace {

using Coef = std::pair<int32_t, double>;   // (unknown, coefficient of a residual)
using Grad = std::pair<int32_t, Vec3>;     // (unknown, derivative of a position)

// Sums entries with the same unknown (sorted by unknown, stably: entries
// with the same unknown are summed in their order). `v` is a few sorted lists
// one after the other (a corner's or a stencil vertex's each): its sorted
// runs are merged pairwise, stably, in a buffer kept per thread (the order
// std::stable_sort gives, without its allocation per call).
template <typename T>
void merge_entries(std::vector<std::pair<int32_t, T>>& v) {
  using Entry = std::pair<int32_t, T>;
  thread_local std::vector<size_t> runs, next;  // bounds of the sorted runs
  thread_local std::vector<Entry> buffer;
  runs.clear();
  runs.push_back(0);
  for (size_t i = 1; i < v.size(); ++i)
    if (v[i].first < v[i - 1].first) runs.push_back(i);
  runs.push_back(v.size());
  const auto less = [](const Entry& a, const Entry& b) { return a.first < b.first; };
  while (runs.size() > 2) {
    buffer.resize(v.size());
    next.clear();
    next.push_back(0);
    for (size_t r = 0; r + 1 < runs.size(); r += 2) {  // runs r and r + 1 (the last alone if odd)
      const size_t a = runs[r], m = runs[r + 1], b = r + 2 < runs.size() ? runs[r + 2] : m;
      std::merge(v.begin() + a, v.begin() + m, v.begin() + m, v.begin() + b, buffer.begin() + a, less);
      next.push_back(b);
    }
    v.swap(buffer);
    runs.swap(next);
  }
  size_t out = 0;
  for (size_t i = 0; i < v.size(); ++i) {
    if (out > 0 && v[out - 1].first == v[i].first)
      v[out - 1].second += v[i].second;
    else
      v[out++] = v[i];
  }
  v.resize(out);
}

// The Butterfly weights of the vertex made on `edge` of `level` as (level
// vertex, weight), read off butterfly_predict itself (three unit probes at a
// time in the zero vector `probe`, which it leaves zero), so they are the
// decoder's. The stencil lies in the 1-rings of the edge's four vertices.
std::vector<std::pair<uint32_t, double>> butterfly_stencil(const Level& level, uint32_t edge, std::vector<Vec3>& probe) {
  const Edge& ed = level.edges[edge];
  std::vector<uint32_t> cand;
  for (uint32_t v : {ed.a, ed.c, level.edge_opposite[edge][0], level.edge_opposite[edge][1]}) {
    cand.push_back(v);
    cand.insert(cand.end(), level.ring_of(v), level.ring_of(v) + level.valence(v));
  }
  std::sort(cand.begin(), cand.end());
  cand.erase(std::unique(cand.begin(), cand.end()), cand.end());
  std::vector<std::pair<uint32_t, double>> stencil;
  double sum = 0;
  for (size_t k = 0; k < cand.size(); k += 3) {
    const int n = static_cast<int>(std::min<size_t>(3, cand.size() - k));
    for (int i = 0; i < n; ++i) probe[cand[k + i]][i] = 1;
    const Vec3 w = butterfly_predict(level, probe, edge);
    for (int i = 0; i < n; ++i) {
      probe[cand[k + i]] = Vec3();
      if (w[i] != 0) {
        stencil.emplace_back(cand[k + i], w[i]);
        sum += w[i];
      }
    }
  }
  if (!(std::fabs(sum - 1) < 1e-9)) throw std::logic_error("multilevel fit: Butterfly weights outside the probed rings");
  return stencil;
}


}  // namespace

FinestFitStats fit_finest_levels(const TriMesh& input, const InputTree& input_tree, const Hierarchy& h,
                                 const std::vector<uint8_t>& frozen, const FinestFitOptions& options, int threads,
                                 NormalMesh& mesh, std::vector<Vec3>& finest_points) {
  FinestFitStats stats;
  const int L = mesh.levels;
  if (!options.enabled || L < 1 || input.faces.empty()) return stats;
  const int K = std::clamp(options.levels, 1, L), J0 = L - K;
  if (h.depth() < L || mesh.details.size() < size_t(L) || finest_points.size() != h.levels[L].vertex_count ||
      frozen.size() != h.levels[L - 1].edge_count())
    throw std::invalid_argument("multilevel fit: sizes do not match the hierarchy");
  for (int j = J0; j < L; ++j)
    if (mesh.details[j].size() != h.levels[j].edge_count())
      throw std::invalid_argument("multilevel fit: sizes do not match the hierarchy");
  const std::vector<Face>& faces = h.levels[L].faces;
  const size_t nF = faces.size();
  const uint32_t VL = h.levels[L].vertex_count;

  // Unknowns: the normal offsets of the fitted levels' unfrozen vertices.
  std::vector<int32_t> var(VL, -1);
  std::vector<int> var_level;
  std::vector<uint32_t> var_edge;
  std::vector<double> bound;
  for (int j = J0; j < L; ++j) {
    const Level& lev = h.levels[j];
    for (uint32_t e = 0; e < lev.edge_count(); ++e) {
      const Vec3& d = mesh.details[j][e];
      const bool fixed = j == L - 1 ? frozen[e] != 0
                                    : (d.y != 0 || d.z != 0 || (d == Vec3() && !options.include_stopped));
      if (fixed) continue;
      var[lev.vertex_count + e] = static_cast<int32_t>(var_level.size());
      var_level.push_back(j);
      var_edge.push_back(e);
      bound.push_back(options.max_offset * 0.5 * norm(finest_points[lev.edges[e].a] - finest_points[lev.edges[e].c]));
    }
  }
  const int32_t n_var = static_cast<int32_t>(var_level.size());
  if (n_var == 0) return stats;
  std::vector<double> lambda_weight(n_var);
  for (int32_t i = 0; i < n_var; ++i) lambda_weight[i] = var_level[i] == L - 1 ? options.lambda : options.coarser_lambda;

  // Butterfly stencils of the fitted levels (connectivity only).
  std::vector<std::vector<std::vector<std::pair<uint32_t, double>>>> stencil(K);
  for (int j = J0; j < L; ++j) {
    const Level& lev = h.levels[j];
    stencil[j - J0].resize(lev.edge_count());
    parallel_for(lev.edge_count(), threads, [&](size_t e) {
      thread_local std::vector<Vec3> probe;  // zero (butterfly_stencil leaves it so)
      if (probe.size() < lev.vertex_count) probe.assign(lev.vertex_count, Vec3());
      stencil[j - J0][e] = butterfly_stencil(lev, static_cast<uint32_t>(e), probe);
    }, 64);
  }

  // Positions from offsets, with the decoder's synthesis.
  std::vector<std::vector<Vec3>> original(mesh.details.begin() + J0, mesh.details.begin() + L);
  std::vector<double> t(n_var, 0.0);
  std::vector<Vec3> X;
  auto synthesize_offsets = [&] {
    for (int32_t i = 0; i < n_var; ++i) {
      Vec3& d = mesh.details[var_level[i]][var_edge[i]];
      d = original[var_level[i] - J0][var_edge[i]];
      if (t[i] != 0) d.x += t[i];
    }
    X.assign(finest_points.begin(), finest_points.begin() + h.levels[J0].vertex_count);
    for (int j = J0; j < L; ++j) synthesize_level(h, j, mesh.details[j], X);
  };

  std::vector<Vec3> input_normal(input.faces.size());
  std::vector<double> input_vertex_area(input.points.size(), 0);
  double input_area = 0;
  for (size_t f = 0; f < input.faces.size(); ++f) {
    const Vec3 c = face_cross(input.points, input.faces[f]);
    input_normal[f] = unit_or_zero(c);
    const double a = 0.5 * norm(c);
    input_area += a;
    for (uint32_t v : input.faces[f]) input_vertex_area[v] += a / 3;
  }
  // Whether face fi of `p` (cross product n) faces against the input at its
  // centroid. The closest input face is kept with the centroid it was found
  // for: a face whose centroid has not changed (to the bit) is not looked up
  // again (a turn pass after the first moves only the reverted offsets' faces).
  std::vector<Vec3> centroid(nF);
  std::vector<uint32_t> centroid_face(nF);
  std::vector<uint8_t> centroid_known(nF, 0);
  auto against_input = [&](const std::vector<Vec3>& p, size_t fi, const Vec3& n) {
    const Face& f = faces[fi];
    const Vec3 c = (p[f[0]] + p[f[1]] + p[f[2]]) / 3.0;
    if (!centroid_known[fi] || std::memcmp(&c, &centroid[fi], sizeof(Vec3)) != 0) {
      centroid[fi] = c;
      centroid_face[fi] = input_tree.closest_face(c);
      centroid_known[fi] = 1;
    }
    return dot(n, input_normal[centroid_face[fi]]) < 0;
  };
  std::vector<Vec3> before(nF);
  std::vector<uint8_t> against_before(nF);
  parallel_for(nF, threads, [&](size_t f) {
    before[f] = face_cross(finest_points, faces[f]);
    against_before[f] = against_input(finest_points, f, before[f]);
  }, 64);
  const size_t nI = input.points.size() + input.faces.size();
  auto input_sample = [&](size_t s, double& w) {
    if (s < input.points.size()) {
      w = input_vertex_area[s];
      return input.points[s];
    }
    const Face& f = input.faces[s - input.points.size()];
    w = 0.5 * norm(face_cross(input.points, f));
    return (input.points[f[0]] + input.points[f[1]] + input.points[f[2]]) / 3.0;
  };

  // Derivative of every finest-mesh position by the unknowns, frames frozen.
  std::vector<std::vector<Grad>> G(VL);
  auto linearise = [&] {
    for (int j = J0; j < L; ++j) {
      const Level& lev = h.levels[j];
      parallel_for(lev.edge_count(), threads, [&](size_t e) {
        const uint32_t v = lev.vertex_count + static_cast<uint32_t>(e);
        thread_local std::vector<Grad> g;  // gathered here, then copied once (G[v] keeps its storage)
        g.clear();
        for (const auto& [i, w] : stencil[j - J0][e])
          for (const auto& [k, d] : G[i]) g.emplace_back(k, d * w);
        if (var[v] >= 0) g.emplace_back(var[v], edge_frame(lev, X, static_cast<uint32_t>(e)).n);
        merge_entries(g);
        G[v].assign(g.begin(), g.end());
      }, 64);
    }
  };
  auto residual_coef = [&](const Face& f, const double w[3], const Vec3& n, std::vector<Coef>& coef) {
    thread_local std::vector<Coef> c;  // gathered here, then copied once (rows keep their storage)
    c.clear();
    for (int k = 0; k < 3; ++k)
      for (const auto& [i, d] : G[f[k]]) c.emplace_back(i, w[k] * dot(n, d));
    merge_entries(c);
    coef.assign(c.begin(), c.end());
  };
  // Offsets that move a face go back to 0: its corners' own first, else every
  // offset its corners depend on. True if one moved.
  auto revert_face = [&](uint32_t fi) {
    bool moved = false;
    for (uint32_t v : faces[fi])
      if (var[v] >= 0 && t[var[v]] != 0) {
        t[var[v]] = 0;
        ++stats.reverted;
        moved = true;
      }
    if (moved) return true;
    for (uint32_t v : faces[fi])
      for (const auto& [i, d] : G[v])
        if (t[i] != 0) {
          t[i] = 0;
          ++stats.reverted;
          moved = true;
        }
    return moved;
  };

  synthesize_offsets();
  std::vector<FitRow> rows;
  for (int it = 0; it < options.outer_iterations; ++it) {
    linearise();
    std::vector<double> out_area(nF);
    parallel_for(nF, threads, [&](size_t f) { out_area[f] = 0.5 * norm(face_cross(X, faces[f])); });
    double total_out = 0;
    for (double a : out_area) total_out += a;
    if (!(total_out > 0) || !(input_area > 0)) break;
    const size_t nS = kFitFaceSamples.size();
    rows.resize(nF * nS + nI);  // each row's coefficients reuse the last iteration's storage
    // (a) output-face samples against the input's tangent plane at the
    // closest input face, in chunks of faces; meanwhile one thread builds the
    // output's tree for (b).
    std::unique_ptr<InputTree> out_tree;
    constexpr size_t kChunk = 256;
    parallel_for((nF + kChunk - 1) / kChunk + 1, threads, [&](size_t k) {
      if (k == 0) {
        out_tree = std::make_unique<InputTree>(TriMesh{X, faces});
        return;
      }
      for (size_t fi = (k - 1) * kChunk; fi < std::min(nF, k * kChunk); ++fi) {
        const Face& f = faces[fi];
        for (size_t s = 0; s < nS; ++s) {
          const auto& b = kFitFaceSamples[s];
          const Vec3 y = X[f[0]] * b[0] + X[f[1]] * b[1] + X[f[2]] * b[2];
          const uint32_t T = input_tree.closest_face(y);
          const Face& g = input.faces[T];
          double qb[3];
          closest_on_triangle(y, input.points[g[0]], input.points[g[1]], input.points[g[2]], qb);
          const Vec3 q = input.points[g[0]] * qb[0] + input.points[g[1]] * qb[1] + input.points[g[2]] * qb[2];
          const Vec3 n = distance_direction(y, q, qb, input_normal[T]);
          FitRow& row = rows[fi * nS + s];
          row.weight = (1 - options.input_weight) * out_area[fi] / static_cast<double>(nS) / total_out;
          row.r = dot(n, y - q);
          residual_coef(f, b.data(), n, row.coef);
        }
      }
    }, 1);
    // (b) input samples against the closest output face.
    parallel_for(nI, threads, [&](size_t s) {
      double w = 0;
      const Vec3 p = input_sample(s, w);
      const Face& f = faces[out_tree->closest_face(p)];
      double bary[3];
      closest_on_triangle(p, X[f[0]], X[f[1]], X[f[2]], bary);
      const Vec3 x = X[f[0]] * bary[0] + X[f[1]] * bary[1] + X[f[2]] * bary[2];
      const Vec3 n = distance_direction(x, p, bary, unit_or_zero(face_cross(X, f)));
      FitRow& row = rows[nF * nS + s];
      row.weight = options.input_weight * w / (2 * input_area);  // vertices and centroids each weigh the area once
      row.r = dot(n, x - p);
      residual_coef(f, bary, n, row.coef);
    }, 64);
    out_tree.reset();
    // Normal equations AᵀA δ = Aᵀb of the weighted rows, plus the Tikhonov
    // term on the total offset t + δ.
    Eigen::SparseMatrix<double> N;
    Eigen::VectorXd rhs;
    if (!fit_normal_equations(rows, lambda_weight, t, threads, N, rhs)) break;
    Eigen::ConjugateGradient<Eigen::SparseMatrix<double>, Eigen::Lower | Eigen::Upper> cg;
    cg.setMaxIterations(options.cg_max_iterations);
    cg.setTolerance(options.cg_tolerance);
    cg.compute(N);
    const Eigen::VectorXd delta = cg.solve(rhs);
    if (!delta.allFinite()) break;
    stats.clamped = 0;
    for (int32_t i = 0; i < n_var; ++i) {
      t[i] += delta[i];
      if (std::fabs(t[i]) > bound[i]) {
        t[i] = std::copysign(bound[i], t[i]);
        ++stats.clamped;
      }
    }
    // No face may turn far from its pre-fit orientation, nor come to face
    // against the input.
    for (int pass = 0; pass < 8; ++pass) {
      synthesize_offsets();
      std::vector<uint8_t> turned(nF, 0);
      parallel_for(nF, threads, [&](size_t fi) {
        const Face& f = faces[fi];
        const Vec3 n = face_cross(X, f);
        turned[fi] = !(dot(n, before[fi]) > kFitMinTurnCos * norm(n) * norm(before[fi])) ||
                     (!against_before[fi] && against_input(X, fi, n));
      }, 64);
      bool changed = false;
      for (size_t fi = 0; fi < nF; ++fi)
        if (turned[fi]) changed |= revert_face(static_cast<uint32_t>(fi));
      if (!changed) break;
    }
    synthesize_offsets();
  }

  if (options.no_new_intersections) {
    FitNewIntersections pairs(TriMesh{finest_points, faces}, threads);
    for (int pass = 0; pass < kFitIntersectionPasses; ++pass) {
      synthesize_offsets();
      const auto fresh = pairs.fresh(TriMesh{X, faces});
      bool changed = false;
      for (const auto& [f, g] : fresh) {
        changed |= revert_face(f);
        changed |= revert_face(g);
      }
      if (!changed) break;
    }
  }

  synthesize_offsets();
  double sum = 0;
  for (double x : t)
    if (x != 0) {
      sum += std::fabs(x);
      ++stats.moved;
    }
  if (stats.moved > 0) stats.mean_offset = sum / static_cast<double>(stats.moved);
  finest_points = std::move(X);
  return stats;
}

}  // namespace nmc::detail
