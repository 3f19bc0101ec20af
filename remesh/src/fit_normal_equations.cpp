// The finest fit's normal equations (fit_normal_equations.h).
#include "fit_normal_equations.h"

#include <algorithm>
#include <cmath>

#include "parallel_for.h"

namespace nmc::detail {
namespace {

using Column = std::vector<std::pair<int32_t, double>>;

// The columns of AᵀA (each sorted by row index) and Aᵀb.
void gram(const std::vector<FitRow>& rows, int32_t n_var, int threads, std::vector<Column>& col,
          Eigen::VectorXd& atb) {
  const size_t nR = rows.size();
  std::vector<double> sw(nR), b(nR);
  std::vector<size_t> start(static_cast<size_t>(n_var) + 1, 0);
  for (size_t r = 0; r < nR; ++r) {
    sw[r] = std::sqrt(rows[r].weight);
    b[r] = -sw[r] * rows[r].r;
    for (const auto& [i, c] : rows[r].coef)
      if (c != 0) ++start[static_cast<size_t>(i) + 1];
  }
  for (int32_t i = 0; i < n_var; ++i) start[i + 1] += start[i];
  std::vector<size_t> at(start.begin(), start.end() - 1);
  std::vector<size_t> col_rows(start.back());  // the rows with a coefficient of each unknown, ascending
  for (size_t r = 0; r < nR; ++r)
    for (const auto& [i, c] : rows[r].coef)
      if (c != 0) col_rows[at[i]++] = r;
  col.assign(n_var, {});
  atb.resize(n_var);
  parallel_for(static_cast<size_t>(n_var), threads, [&](size_t j) {
    thread_local std::vector<double> value;  // by row index; `mask` marks the entries of column j
    thread_local std::vector<uint8_t> mask;
    if (mask.size() < static_cast<size_t>(n_var)) {
      mask.assign(n_var, 0);
      value.resize(n_var);
    }
    std::vector<int32_t> index;
    double bj = 0;
    for (size_t p = start[j]; p < start[j + 1]; ++p) {
      const size_t k = col_rows[p];
      const auto& row = rows[k].coef;
      double ckj = 0;
      for (const auto& [i, c] : row)
        if (i == static_cast<int32_t>(j)) ckj = c;
      const double y = sw[k] * ckj;  // A(k, j)
      bj += y * b[k];
      for (const auto& [i, c] : row) {
        if (c == 0) continue;
        const double x = sw[k] * c;  // A(k, i)
        if (!mask[i]) {
          mask[i] = 1;
          value[i] = x * y;
          index.push_back(i);
        } else {
          value[i] += x * y;
        }
      }
    }
    atb[static_cast<Eigen::Index>(j)] = bj;
    std::sort(index.begin(), index.end());
    Column& out = col[j];
    out.reserve(index.size());
    for (int32_t i : index) {
      out.emplace_back(i, value[i]);
      mask[i] = 0;
    }
  }, 64);
}

}  // namespace

bool fit_normal_equations(const std::vector<FitRow>& rows, const std::vector<double>& lambda_weight,
                          const std::vector<double>& t, int threads, Eigen::SparseMatrix<double>& N,
                          Eigen::VectorXd& rhs) {
  const int32_t n_var = static_cast<int32_t>(lambda_weight.size());
  std::vector<Column> col;
  gram(rows, n_var, threads, col, rhs);
  Eigen::VectorXd diag = Eigen::VectorXd::Zero(n_var);
  size_t nnz = 0;
  for (int32_t j = 0; j < n_var; ++j) {
    for (const auto& [i, v] : col[j])
      if (i == j) diag[j] = v;
    nnz += col[j].size() + 1;
  }
  const double mean_diag = diag.sum() / n_var;
  if (!(mean_diag > 0)) return false;
  std::vector<int> outer(static_cast<size_t>(n_var) + 1, 0), inner;
  std::vector<double> value;
  inner.reserve(nnz);
  value.reserve(nnz);
  for (int32_t j = 0; j < n_var; ++j) {
    const double lambda = lambda_weight[j] * diag[j] + 1e-9 * mean_diag;
    rhs[j] -= lambda * t[j];
    bool placed = false;  // the diagonal entry
    for (const auto& [i, v] : col[j]) {
      if (!placed && i >= j) {
        placed = true;
        if (i == j) {
          inner.push_back(i);
          value.push_back(v + lambda);
          continue;
        }
        inner.push_back(j);
        value.push_back(0.0 + lambda);
      }
      inner.push_back(i);
      value.push_back(v + 0.0);
    }
    if (!placed) {
      inner.push_back(j);
      value.push_back(0.0 + lambda);
    }
    outer[j + 1] = static_cast<int>(inner.size());
  }
  N.resize(n_var, n_var);
  N.resizeNonZeros(static_cast<Eigen::Index>(inner.size()));
  std::copy(outer.begin(), outer.end(), N.outerIndexPtr());
  std::copy(inner.begin(), inner.end(), N.innerIndexPtr());
  std::copy(value.begin(), value.end(), N.valuePtr());
  return true;
}

}  // namespace nmc::detail
