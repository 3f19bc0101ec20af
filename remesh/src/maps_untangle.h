// Untangling the points a MAPS collapse carries (Lee et al., "MAPS",
// SIGGRAPH 1998, re-locate the removed vertices in the new fan rather than
// freeze them): a convex-combination solve in the flat chart of the
// collapse's star (Tutte, "How to draw a graph", 1963; Floater, "Mean value
// coordinates", CAGD 2003), each free point the weighted mean of its input
// neighbours, those outside the star fixed at their chart positions. With
// positive weights and a convex boundary the result is an embedding
// (Tutte–Floater); here the boundary is only nearly convex, so the caller
// checks the result (ModMapsT::relocate_untangled). Internal to nmc_remesh.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "maps_geometry.h"

namespace nmc::maps {

// A sparse convex-combination system: free point i is
// Σ_j w[j]·(point nb[j]) / Σ_j w[j] over j in [begin[i], begin[i+1]);
// nb[j] < begin.size() - 1 names a free point, else fixed[nb[j] - n_free].
struct ConvexCombination {
  std::vector<uint32_t> begin{0}, nb;
  std::vector<double> w;
  std::vector<P2> fixed;
  size_t n_free() const { return begin.size() - 1; }
};

// Mean-value weight of the edge p→q from triangle (p, q, r): tan(α/2)/|q − p|,
// α the angle at p (Floater 2003, eq. 5.1: a vertex's weight to a neighbour
// is the sum over the two triangles at that edge). Positive for any
// non-degenerate triangle; 0 for a degenerate one.
inline double mean_value_half_weight(const Vec3& p, const Vec3& q, const Vec3& r) {
  const Vec3 a = q - p, b = r - p;
  const double la = norm(a), lb = norm(b);
  if (!(la > 0) || !(lb > 0)) return 0;
  const double s = norm(cross(a, b)), c = dot(a, b);
  // tan(α/2) = sin α / (1 + cos α) = |a×b| / (|a||b| + a·b).
  const double den = la * lb + c;
  if (!(den > 0) || !(s > 0)) return 0;
  return s / den / la;
}

// Gauss–Seidel sweeps over the free points in index order from z (the
// starting positions) until no point moves more than tolerance, at most
// max_sweeps; each update goes through project(i, z) -> P2 (a projected
// Gauss–Seidel: keeps the points in a region). Deterministic. Returns true
// if it converged; a free point without weights keeps its position.
template <class Project>
bool solve_convex_combination(const ConvexCombination& s, std::vector<P2>& z, int max_sweeps, double tolerance,
                              Project&& project) {
  const size_t n = s.n_free();
  for (int sweep = 0; sweep < max_sweeps; ++sweep) {
    double moved = 0;
    for (size_t i = 0; i < n; ++i) {
      P2 sum{0, 0};
      double wsum = 0;
      for (uint32_t j = s.begin[i]; j < s.begin[i + 1]; ++j) {
        const P2 p = s.nb[j] < n ? z[s.nb[j]] : s.fixed[s.nb[j] - n];
        sum = sum + s.w[j] * p;
        wsum += s.w[j];
      }
      if (!(wsum > 0)) continue;
      const P2 next = project(uint32_t(i), (1.0 / wsum) * sum);
      moved = std::max(moved, std::fabs(next.x - z[i].x) + std::fabs(next.y - z[i].y));
      z[i] = next;
    }
    if (moved <= tolerance) return true;
  }
  return false;
}

}  // namespace nmc::maps
