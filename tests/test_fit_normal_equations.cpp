// fit_normal_equations (remesh/src/fit_normal_equations.h), the finest fit's
// normal equations summed column by column: N and rhs must be, to the bit and
// entry for entry, what Eigen gives from the triplets of A (A * At, At * b,
// N += diag(λ)) as the fit built them before, on 1 and 2 threads — the fit's
// offsets stay byte-identical only if they are.
#include <catch2/catch.hpp>

#include <Eigen/Sparse>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include "../remesh/src/fit_normal_equations.h"

using namespace nmc;

namespace {

// The fit's former construction (multilevel_fit.cpp before 708b0cc).
void eigen_normal_equations(const std::vector<detail::FitRow>& rows, const std::vector<double>& lambda_weight,
                            const std::vector<double>& t, Eigen::SparseMatrix<double>& N, Eigen::VectorXd& rhs) {
  const int32_t n_var = int32_t(lambda_weight.size());
  std::vector<Eigen::Triplet<double>> trip;
  Eigen::VectorXd b(Eigen::Index(rows.size()));
  for (size_t r = 0; r < rows.size(); ++r) {
    const double sw = std::sqrt(rows[r].weight);
    b[Eigen::Index(r)] = -sw * rows[r].r;
    for (const auto& [i, c] : rows[r].coef)
      if (c != 0) trip.emplace_back(Eigen::Index(r), i, sw * c);
  }
  Eigen::SparseMatrix<double> A(Eigen::Index(rows.size()), n_var);
  A.setFromTriplets(trip.begin(), trip.end());
  const Eigen::SparseMatrix<double> At = A.transpose();
  N = At * A;
  rhs = At * b;
  const Eigen::VectorXd diag = N.diagonal();
  const double mean_diag = diag.sum() / n_var;
  std::vector<Eigen::Triplet<double>> reg;
  for (int32_t i = 0; i < n_var; ++i) {
    const double lambda = lambda_weight[i] * diag[i] + 1e-9 * mean_diag;
    reg.emplace_back(i, i, lambda);
    rhs[i] -= lambda * t[i];
  }
  Eigen::SparseMatrix<double> R(n_var, n_var);
  R.setFromTriplets(reg.begin(), reg.end());
  N += R;
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof(double)) == 0; }

}  // namespace

TEST_CASE("fit_normal_equations gives Eigen's AᵀA + diag(λ) and Aᵀb to the bit", "[finest_fit]") {
  // 300 unknowns, 2000 rows of 1-12 coefficients each (sorted, each unknown
  // once, some exactly 0), weights over six orders of magnitude; unknowns
  // 290-299 in no row (their diagonal is λ's floor alone), two lambdas.
  const int32_t n_var = 300;
  uint64_t state = 12345;
  auto next = [&] {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return double(state >> 11) / double(uint64_t(1) << 53);
  };
  std::vector<detail::FitRow> rows(2000);
  for (detail::FitRow& row : rows) {
    row.weight = std::pow(10.0, -6 * next());
    row.r = next() - 0.5;
    const int n = 1 + int(next() * 12);
    std::vector<uint8_t> used(n_var, 0);
    for (int k = 0; k < n; ++k) used[size_t(next() * 290)] = 1;
    for (int32_t i = 0; i < n_var; ++i)
      if (used[i]) row.coef.emplace_back(i, next() < 0.05 ? 0.0 : next() * 2 - 1);
  }
  std::vector<double> lambda_weight(n_var), t(n_var);
  for (int32_t i = 0; i < n_var; ++i) lambda_weight[i] = i % 3 == 0 ? 2.0 : 0.5, t[i] = next() - 0.5;

  Eigen::SparseMatrix<double> N0;
  Eigen::VectorXd rhs0;
  eigen_normal_equations(rows, lambda_weight, t, N0, rhs0);
  N0.makeCompressed();
  for (int threads : {1, 2}) {
    Eigen::SparseMatrix<double> N;
    Eigen::VectorXd rhs;
    REQUIRE(detail::fit_normal_equations(rows, lambda_weight, t, threads, N, rhs));
    N.makeCompressed();
    REQUIRE(N.rows() == n_var);
    REQUIRE(N.cols() == n_var);
    REQUIRE(N.nonZeros() == N0.nonZeros());
    size_t differ = 0;
    for (int32_t j = 0; j <= n_var; ++j) REQUIRE(N.outerIndexPtr()[j] == N0.outerIndexPtr()[j]);
    for (Eigen::Index k = 0; k < N.nonZeros(); ++k) {
      REQUIRE(N.innerIndexPtr()[k] == N0.innerIndexPtr()[k]);
      differ += !same_bits(N.valuePtr()[k], N0.valuePtr()[k]);
    }
    CHECK(differ == 0);
    REQUIRE(rhs.size() == n_var);
    differ = 0;
    for (int32_t i = 0; i < n_var; ++i) differ += !same_bits(rhs[i], rhs0[i]);
    CHECK(differ == 0);
    for (int32_t i = 290; i < n_var; ++i) CHECK(N.coeff(i, i) > 0);  // the floor
  }
  // All rows weigh 0: the mean diagonal is 0, no equations.
  for (detail::FitRow& row : rows) row.weight = 0;
  Eigen::SparseMatrix<double> N;
  Eigen::VectorXd rhs;
  CHECK_FALSE(detail::fit_normal_equations(rows, lambda_weight, t, 1, N, rhs));
}
