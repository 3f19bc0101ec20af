// The normal equations of one Gauss–Newton step of the least-squares fit of
// a normal mesh's finest levels (multilevel_fit.cpp; after stage 7 of Guskov
// et al., "Normal Meshes", SIGGRAPH 2000). Internal to nmc_remesh.
#pragma once

#include <Eigen/Sparse>

#include <cstdint>
#include <utility>
#include <vector>

namespace nmc::detail {

// One linearised residual r + Σ coef·offset, weighted by `weight`
// (coefficients sorted by unknown, each unknown once).
struct FitRow {
  double weight = 0, r = 0;
  std::vector<std::pair<int32_t, double>> coef;
};

// N = AᵀA + diag(λ) and rhs = Aᵀb − λ·t for the rows (A's row k √w_k·coef_k,
// b_k = −√w_k·r_k), λ_i = lambda_weight[i]·(AᵀA)_ii + 1e-9·mean_i (AᵀA)_ii
// (the floor keeps unsampled unknowns at 0): the Tikhonov term on the total
// offset t + δ. False (N, rhs unset) if the mean diagonal is not positive.
//
// The arithmetic is that of Eigen building A from triplets and evaluating
// At * A, At * b and then N += diag(λ) (every entry a sum over the rows in
// ascending order with the first product assigned; a zero coefficient no
// entry; an entry of one summand alone plus 0), so the conjugate gradients
// on N give the same offsets to the bit. Each column is summed on its own,
// on `threads` (the result does not depend on them); A, Aᵀ and the triplets
// are never built.
bool fit_normal_equations(const std::vector<FitRow>& rows, const std::vector<double>& lambda_weight,
                          const std::vector<double>& t, int threads, Eigen::SparseMatrix<double>& N,
                          Eigen::VectorXd& rhs);

}  // namespace nmc::detail
