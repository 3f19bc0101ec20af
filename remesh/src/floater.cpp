// Floater shape-preserving weights and the patch solve (see floater.h).
// Weights: flatten the 1-ring with true distances and angles rescaled to 2π;
// for every neighbour l, the flat triangle (q_l, q_r, q_{r+1}) holding the
// origin gives barycentrics; average over l (design/algorithm.md §4).
// Solver: u_i − Σ_interior λ_ij u_j = Σ_boundary λ_ij b_j, a non-symmetric
// M-matrix: BiCGSTAB + incomplete LU from the previous solution, explicit
// tolerance and cap, SparseLU when it does not converge (pitfall §12 #13).
#include "floater.h"

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/Sparse>
#include <Eigen/SparseLU>
#include <cmath>
#include <unordered_map>

namespace nmc::detail {
namespace {

std::vector<double> uniform(size_t d) { return std::vector<double>(d, 1.0 / double(d)); }

std::vector<double> mean_value(const Vec3& p, const std::vector<Vec3>& ring) {
  const size_t d = ring.size();
  std::vector<double> w(d, 0);
  std::vector<double> ang(d);  // angle at p between ring[k] and ring[k+1]
  for (size_t k = 0; k < d; ++k) {
    Vec3 a = ring[k] - p, b = ring[(k + 1) % d] - p;
    ang[k] = std::atan2(norm(cross(a, b)), dot(a, b));
  }
  double sum = 0;
  for (size_t k = 0; k < d; ++k) {
    double r = norm(ring[k] - p);
    if (!(r > 0)) return uniform(d);
    w[k] = (std::tan(ang[(k + d - 1) % d] / 2) + std::tan(ang[k] / 2)) / r;
    sum += w[k];
  }
  if (!(sum > 0) || !std::isfinite(sum)) return uniform(d);
  for (double& x : w) x /= sum;
  return w;
}

}  // namespace

std::vector<double> floater_weights(const Vec3& p, const std::vector<Vec3>& ring) {
  const size_t d = ring.size();
  if (d < 3) return uniform(d);
  std::vector<double> r(d), theta(d);
  double total = 0;
  for (size_t k = 0; k < d; ++k) {
    Vec3 a = ring[k] - p, b = ring[(k + 1) % d] - p;
    r[k] = norm(a);
    if (!(r[k] > 1e-300)) return uniform(d);
    theta[k] = std::atan2(norm(cross(a, b)), dot(a, b));
    total += theta[k];
  }
  if (!(total > 0)) return uniform(d);
  std::vector<Vec2> q(d);
  double phi = 0;
  for (size_t k = 0; k < d; ++k) {
    q[k] = Vec2(std::cos(phi), std::sin(phi)) * r[k];
    double step = theta[k] * 2 * M_PI / total;
    if (step >= M_PI) return mean_value(p, ring);
    phi += step;
  }
  std::vector<double> w(d, 0);
  const Vec2 origin(0, 0);
  for (size_t l = 0; l < d; ++l) {
    bool found = false;
    for (size_t m = 1; m + 1 < d && !found; ++m) {
      size_t a = (l + m) % d, b = (l + m + 1) % d;
      double bc[3];
      if (!barycentric2(origin, q[l], q[a], q[b], bc)) continue;
      if (bc[0] >= -1e-12 && bc[1] >= -1e-12 && bc[2] >= -1e-12) {
        w[l] += bc[0];
        w[a] += bc[1];
        w[b] += bc[2];
        found = true;
      }
    }
    if (!found) return mean_value(p, ring);
  }
  double sum = 0;
  for (double& x : w) {
    x = std::max(x, 0.0);
    sum += x;
  }
  if (!(sum > 0)) return uniform(d);
  for (double& x : w) x /= sum;
  return w;
}

void floater_solve(Patch& pa, const FloaterOptions& options, FloaterStats* stats) {
  const size_t n = pa.uv.size();
  // Ordered fans: for every piece (i, a, b), the pair (a, b) in i's fan, kept
  // in piece order (flat arrays: this runs once per region and patch).
  std::vector<uint32_t> fan_start(n + 1, 0);
  for (const auto& T : pa.tris)
    for (int k = 0; k < 3; ++k) ++fan_start[T[k] + 1];
  for (size_t i = 0; i < n; ++i) fan_start[i + 1] += fan_start[i];
  std::vector<std::pair<uint32_t, uint32_t>> fan(fan_start[n]);
  {
    std::vector<uint32_t> fill(fan_start.begin(), fan_start.end() - 1);
    for (const auto& T : pa.tris)
      for (int k = 0; k < 3; ++k) fan[fill[T[k]]++] = {T[(k + 1) % 3], T[(k + 2) % 3]};
  }
  // A closed ring has as many vertices as its fan has pieces: ring i is
  // stored where its fan is.
  std::vector<int32_t> unknown(n, -1);
  std::vector<uint32_t> rings(fan_start[n]);
  int32_t m = 0;
  for (uint32_t i = 0; i < n; ++i) {
    const uint32_t f0 = fan_start[i], f1 = fan_start[i + 1];
    if (pa.on_boundary[i] || f0 == f1) continue;
    uint32_t size = 0;
    uint32_t start = fan[f0].first, cur = start;
    bool closed = false;
    for (size_t guard = 0; guard <= f1 - f0; ++guard) {
      if (size == f1 - f0) break;  // longer than the fan: not a simple ring
      rings[f0 + size++] = cur;
      uint32_t nxt = UINT32_MAX;
      for (uint32_t e = f0; e < f1; ++e)
        if (fan[e].first == cur) {
          nxt = fan[e].second;
          break;
        }
      if (nxt == UINT32_MAX) break;
      if (nxt == start) {
        closed = true;
        break;
      }
      cur = nxt;
    }
    if (!closed || size != f1 - f0) {
      if (stats) ++stats->pinned;
      continue;
    }
    unknown[i] = m++;
  }
  if (m == 0) return;
  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(size_t(m) + fan_start[n]);
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(m, 2), guess(m, 2);
  std::vector<Vec3> ringpos;
  for (uint32_t i = 0; i < n; ++i) {
    int32_t row = unknown[i];
    if (row < 0) continue;
    const uint32_t* ring = &rings[fan_start[i]];
    const size_t degree = fan_start[i + 1] - fan_start[i];
    ringpos.clear();
    for (size_t k = 0; k < degree; ++k) ringpos.push_back(pa.pos[ring[k]]);
    std::vector<double> w = floater_weights(pa.pos[i], ringpos);
    trip.emplace_back(row, row, 1.0);
    for (size_t k = 0; k < degree; ++k) {
      uint32_t j = ring[k];
      if (unknown[j] >= 0) {
        trip.emplace_back(row, unknown[j], -w[k]);
      } else {
        rhs(row, 0) += w[k] * pa.uv[j].x;
        rhs(row, 1) += w[k] * pa.uv[j].y;
      }
    }
    guess(row, 0) = pa.uv[i].x;
    guess(row, 1) = pa.uv[i].y;
  }
  Eigen::SparseMatrix<double> A(m, m);
  A.setFromTriplets(trip.begin(), trip.end());
  Eigen::MatrixXd x(m, 2);
  bool ok = true;
  {
    Eigen::BiCGSTAB<Eigen::SparseMatrix<double>, Eigen::IncompleteLUT<double>> solver;
    solver.setTolerance(options.tolerance);
    solver.setMaxIterations(options.max_iterations);
    solver.compute(A);
    for (int c = 0; c < 2 && ok; ++c) {
      if (solver.info() != Eigen::Success) {
        ok = false;
        break;
      }
      Eigen::VectorXd col = solver.solveWithGuess(rhs.col(c), guess.col(c));
      ok = solver.info() == Eigen::Success && col.allFinite();
      x.col(c) = col;
    }
  }
  if (ok) {
    if (stats) ++stats->iterative;
  } else {
    Eigen::SparseLU<Eigen::SparseMatrix<double>> lu;
    lu.compute(A);
    if (lu.info() != Eigen::Success) return;  // keep the old parameterization
    x = lu.solve(rhs);
    if (lu.info() != Eigen::Success || !x.allFinite()) return;
    if (stats) ++stats->direct;
  }
  if (stats) ++stats->solved;
  for (uint32_t i = 0; i < n; ++i)
    if (unknown[i] >= 0) pa.uv[i] = Vec2(x(unknown[i], 0), x(unknown[i], 1));
}

}  // namespace nmc::detail
