// Least-squares fit of the finest level of a normal mesh (after stage 7 of
// Guskov, Vidimče, Sweldens, Schröder, "Normal Meshes", SIGGRAPH 2000).
//
// Piercing puts every vertex on the input, so the finest level interpolates
// it and its flat faces sag inside convex regions and bulge out of concave
// ones: the error is one-sided. Moving each finest vertex along its frame
// normal by the offset that minimizes the squared distance both ways (what
// `nmc metro` measures) centres the faces on the surface instead. Only the
// normal part of a finest detail changes, so the mesh stays a normal mesh and
// the codec still codes one scalar per normal vertex; no other vertex is
// predicted from the finest level, so nothing else moves.
//
// Each outer iteration linearises around the current surface (closest points
// fixed, face normals fixed) and solves the sparse normal equations by
// conjugate gradients; offsets are bounded by a fraction of the vertex's edge
// length, and an offset that turns one of its faces by more than 60° from its
// pre-fit orientation, or makes it face against the input, or makes it
// intersect another face, goes back to 0.
#include "finest_fit.h"

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/Sparse>

#include <algorithm>
#include <array>
#include <cmath>
#include <iterator>
#include <stdexcept>

#include "nmc/remesh/self_intersections.h"
#include "fit_terms.h"
#include "multilevel_fit.h"
#include "parallel_for.h"
#include "piercing.h"

namespace nmc::detail {
namespace {

// One linearised residual r + Σ_k coef[k]·t(corner k) of an output face,
// weighted by `weight`.
struct Row {
  uint32_t face = 0;
  double weight = 0, r = 0;
  std::array<double, 3> coef{};
};

// Per output face: the 3×3 block and right-hand side its rows add to the
// normal equations (over its three corners).
struct Block {
  std::array<double, 9> m{};
  std::array<double, 3> b{};
  void add(const Row& row) {
    for (int k = 0; k < 3; ++k) {
      for (int l = 0; l < 3; ++l) m[3 * k + l] += row.weight * row.coef[k] * row.coef[l];
      b[k] -= row.weight * row.coef[k] * row.r;
    }
  }
};

}  // namespace

FinestFitStats fit_finest_level(const TriMesh& input, const InputTree& input_tree, const Hierarchy& h,
                                const std::vector<uint8_t>& frozen, const FinestFitOptions& options, int threads,
                                NormalMesh& mesh, std::vector<Vec3>& finest_points) {
  if (options.levels > 1)
    return fit_finest_levels(input, input_tree, h, frozen, options, threads, mesh, finest_points);
  FinestFitStats stats;
  const int L = mesh.levels;
  if (!options.enabled || L < 1 || input.faces.empty()) return stats;
  const Level& lev = h.levels[L - 1];
  const uint32_t Vp = lev.vertex_count, E = lev.edge_count();
  const std::vector<Face>& faces = h.finest().faces;
  const size_t nF = faces.size();
  if (mesh.details.size() < size_t(L) || mesh.details[L - 1].size() != E || finest_points.size() != size_t(Vp) + E ||
      frozen.size() != E)
    throw std::invalid_argument("finest fit: sizes do not match the hierarchy");

  // The direction of every finest vertex: its frame normal, from the level
  // L−1 points exactly as the codec computes it; the bound on its offset.
  const std::vector<Vec3> coarse(finest_points.begin(), finest_points.begin() + Vp);
  std::vector<Vec3> dir(E);
  std::vector<double> bound(E);
  parallel_for(E, threads, [&](size_t e) {
    dir[e] = edge_frame(lev, coarse, uint32_t(e)).n;
    bound[e] = options.max_offset * 0.5 * norm(coarse[lev.edges[e].a] - coarse[lev.edges[e].c]);
  });
  // Unknown of each finest vertex (by vertex index), -1 if it stays.
  std::vector<int32_t> var(finest_points.size(), -1);
  int32_t n_var = 0;
  for (uint32_t e = 0; e < E; ++e)
    if (!frozen[e]) var[Vp + e] = n_var++;
  if (n_var == 0) return stats;
  std::vector<uint32_t> var_edge(n_var);
  for (uint32_t e = 0; e < E; ++e)
    if (var[Vp + e] >= 0) var_edge[var[Vp + e]] = e;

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

  // Whether a face faces against the input at the closest point of its
  // centroid (the measure count_flipped_faces reports).
  auto against_input = [&](const std::vector<Vec3>& p, const Face& f, const Vec3& n) {
    const uint32_t T = input_tree.closest_face((p[f[0]] + p[f[1]] + p[f[2]]) / 3.0);
    return dot(n, input_normal[T]) < 0;
  };
  std::vector<Vec3> before(nF);
  std::vector<uint8_t> against_before(nF);
  parallel_for(nF, threads, [&](size_t f) {
    before[f] = face_cross(finest_points, faces[f]);
    against_before[f] = against_input(finest_points, faces[f], before[f]);
  }, 64);

  std::vector<double> t(n_var, 0.0);
  std::vector<Vec3> X = finest_points;
  auto place = [&] {
    for (int32_t i = 0; i < n_var; ++i) {
      const uint32_t e = var_edge[i];
      X[Vp + e] = finest_points[Vp + e] + dir[e] * t[i];
    }
  };
  // Puts a face's moved corners back to their pierced points; true if one moved.
  auto revert_corners = [&](uint32_t fi) {
    bool moved = false;
    for (uint32_t v : faces[fi])
      if (var[v] >= 0 && t[var[v]] != 0) {
        t[var[v]] = 0;
        ++stats.reverted;
        moved = true;
      }
    return moved;
  };
  auto coef_of = [&](const Face& f, const double w[3], const Vec3& n, Row& row) {
    for (int k = 0; k < 3; ++k) row.coef[k] = var[f[k]] >= 0 ? w[k] * dot(n, dir[f[k] - Vp]) : 0.0;
  };

  // Input samples: every vertex (a third of its faces' area) and every face
  // centroid (its area), as Metro samples vertices and area.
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

  for (int it = 0; it < options.outer_iterations; ++it) {
    std::vector<Block> blocks(nF);
    // (a) output-face samples against the input's tangent plane at the
    // closest input face.
    std::vector<double> out_area(nF);
    parallel_for(nF, threads, [&](size_t f) { out_area[f] = 0.5 * norm(face_cross(X, faces[f])); });
    double total_out = 0;
    for (double a : out_area) total_out += a;
    if (!(total_out > 0) || !(input_area > 0)) break;
    parallel_for(nF, threads, [&](size_t fi) {
      const Face& f = faces[fi];
      for (const auto& b : kFitFaceSamples) {
        const Vec3 y = X[f[0]] * b[0] + X[f[1]] * b[1] + X[f[2]] * b[2];
        const uint32_t T = input_tree.closest_face(y);
        const Face& g = input.faces[T];
        double qb[3];
        closest_on_triangle(y, input.points[g[0]], input.points[g[1]], input.points[g[2]], qb);
        const Vec3 q = input.points[g[0]] * qb[0] + input.points[g[1]] * qb[1] + input.points[g[2]] * qb[2];
        const Vec3 n = distance_direction(y, q, qb, input_normal[T]);
        Row row;
        row.face = uint32_t(fi);
        row.weight = (1 - options.input_weight) * out_area[fi] / kFitFaceSamples.size() / total_out;
        row.r = dot(n, y - q);
        coef_of(f, b.data(), n, row);
        blocks[fi].add(row);
      }
    }, 64);
    // (b) input samples against the closest output face.
    {
      InputTree out_tree(TriMesh{X, faces});
      std::vector<Row> rows(nI);
      parallel_for(nI, threads, [&](size_t s) {
        double w = 0;
        const Vec3 p = input_sample(s, w);
        const uint32_t fi = out_tree.closest_face(p);
        const Face& f = faces[fi];
        double bary[3];
        closest_on_triangle(p, X[f[0]], X[f[1]], X[f[2]], bary);
        const Vec3 x = X[f[0]] * bary[0] + X[f[1]] * bary[1] + X[f[2]] * bary[2];
        const Vec3 n = distance_direction(x, p, bary, unit_or_zero(face_cross(X, f)));
        Row& row = rows[s];
        row.face = fi;
        row.weight = options.input_weight * w / (2 * input_area);  // vertices and centroids each weigh the area once
        row.r = dot(n, x - p);
        coef_of(f, bary, n, row);
      }, 64);
      for (const Row& row : rows) blocks[row.face].add(row);  // in sample order: deterministic
    }
    // Normal equations over the unknowns, with the Tikhonov term on the total
    // offset t + δ.
    std::vector<Eigen::Triplet<double>> trip;
    trip.reserve(9 * nF);
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(n_var), diag = Eigen::VectorXd::Zero(n_var);
    for (size_t fi = 0; fi < nF; ++fi) {
      const Face& f = faces[fi];
      for (int k = 0; k < 3; ++k) {
        const int32_t i = var[f[k]];
        if (i < 0) continue;
        rhs[i] += blocks[fi].b[k];
        diag[i] += blocks[fi].m[4 * k];
        for (int l = 0; l < 3; ++l)
          if (var[f[l]] >= 0) trip.emplace_back(i, var[f[l]], blocks[fi].m[3 * k + l]);
      }
    }
    const double mean_diag = diag.sum() / n_var;
    if (!(mean_diag > 0)) break;
    for (int32_t i = 0; i < n_var; ++i) {
      const double lambda = options.lambda * diag[i] + 1e-9 * mean_diag;  // the floor keeps unsampled vertices at 0
      trip.emplace_back(i, i, lambda);
      rhs[i] -= lambda * t[i];
    }
    Eigen::SparseMatrix<double> A(n_var, n_var);
    A.setFromTriplets(trip.begin(), trip.end());
    Eigen::ConjugateGradient<Eigen::SparseMatrix<double>, Eigen::Lower | Eigen::Upper> cg;
    cg.setMaxIterations(options.cg_max_iterations);
    cg.setTolerance(options.cg_tolerance);
    cg.compute(A);
    const Eigen::VectorXd delta = cg.solve(rhs);
    if (!delta.allFinite()) break;
    stats.clamped = 0;
    for (int32_t i = 0; i < n_var; ++i) {
      const double b = bound[var_edge[i]];
      t[i] += delta[i];
      if (std::fabs(t[i]) > b) {
        t[i] = std::copysign(b, t[i]);
        ++stats.clamped;
      }
    }
    // No face may turn far from its pre-fit orientation, nor come to face
    // against the input: its moved corners go back.
    for (int pass = 0; pass < 8; ++pass) {
      place();
      std::vector<uint8_t> turned(nF, 0);
      parallel_for(nF, threads, [&](size_t fi) {
        const Face& f = faces[fi];
        if (var[f[0]] < 0 && var[f[1]] < 0 && var[f[2]] < 0) return;
        const Vec3 n = face_cross(X, f);
        turned[fi] = !(dot(n, before[fi]) > kFitMinTurnCos * norm(n) * norm(before[fi])) ||
                     (!against_before[fi] && against_input(X, f, n));
      }, 64);
      bool changed = false;
      for (size_t fi = 0; fi < nF; ++fi)
        if (turned[fi]) changed |= revert_corners(static_cast<uint32_t>(fi));
      if (!changed) break;
    }
    place();
  }

  if (options.no_new_intersections) {
    const auto had = self_intersecting_face_pairs(TriMesh{finest_points, faces});
    for (int pass = 0; pass < kFitIntersectionPasses; ++pass) {
      place();
      const auto now = self_intersecting_face_pairs(TriMesh{X, faces});
      std::vector<std::pair<uint32_t, uint32_t>> fresh;
      std::set_difference(now.begin(), now.end(), had.begin(), had.end(), std::back_inserter(fresh));
      bool changed = false;
      for (const auto& [f, g] : fresh) {
        changed |= revert_corners(f);
        changed |= revert_corners(g);
      }
      if (!changed) break;
    }
  }

  // The new details, and the points resynthesized from them as the decoder does.
  std::vector<Vec3>& det = mesh.details[L - 1];
  double sum = 0;
  for (int32_t i = 0; i < n_var; ++i) {
    if (t[i] == 0) continue;
    det[var_edge[i]].x += t[i];
    sum += std::fabs(t[i]);
    ++stats.moved;
  }
  if (stats.moved > 0) stats.mean_offset = sum / static_cast<double>(stats.moved);
  std::vector<Vec3> points = coarse;
  synthesize_level(h, L - 1, det, points);
  finest_points = std::move(points);
  return stats;
}

}  // namespace nmc::detail
