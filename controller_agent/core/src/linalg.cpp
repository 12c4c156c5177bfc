#include "lpz/ctrl/linalg.hpp"

#include <algorithm>

namespace lpz::ctrl::la {

namespace {

// 2x2: [[d, -b], [-c, a]], each element divided by det = a d - b c (not multiplied by 1/det).
void invert2x2(MatrixXd& m) {
  const double a = m(0, 0), b = m(0, 1), c = m(1, 0), d = m(1, 1);
  const double det = a * d - b * c;
  m(0, 0) = d / det;
  m(1, 1) = a / det;
  m(0, 1) = b / -det;
  m(1, 0) = c / -det;
}

// 3x3: adjugate divided by the determinant expanded along row 0 (the reference's expressions).
void invert3x3(MatrixXd& m) {
  double cof[3][3];
  cof[0][0] = m(1, 1) * m(2, 2) - m(1, 2) * m(2, 1);
  cof[0][1] = m(1, 2) * m(2, 0) - m(1, 0) * m(2, 2);
  cof[0][2] = m(1, 0) * m(2, 1) - m(1, 1) * m(2, 0);
  cof[1][0] = m(2, 1) * m(0, 2) - m(0, 1) * m(2, 2);
  cof[1][1] = m(0, 0) * m(2, 2) - m(0, 2) * m(2, 0);
  cof[1][2] = m(0, 1) * m(2, 0) - m(0, 0) * m(2, 1);
  cof[2][0] = m(0, 1) * m(1, 2) - m(1, 1) * m(0, 2);
  cof[2][1] = m(1, 0) * m(0, 2) - m(0, 0) * m(1, 2);
  cof[2][2] = m(0, 0) * m(1, 1) - m(0, 1) * m(1, 0);
  const double det = m(0, 0) * cof[0][0] + m(0, 1) * cof[0][1] + m(0, 2) * cof[0][2];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m(i, j) = cof[j][i] / det;
}

// LU without pivoting (reference quirk: kept for agreement; a pivoted inverse differs slightly).
// Same arithmetic per element as invert_lu_reference_order, with the loops turned so that
// independent elements are updated together (each element still sums over k in ascending order).
void invert_lu_fast(MatrixXd& a, MatrixXd& out) {
  const Index n = a.rows();
  // Crout decomposition: L (with diagonal) in the lower part, unit U above, row 0 normalised.
  for (Index j = 1; j < n; ++j) a(0, j) /= a(0, 0);
  for (Index i = 1; i < n; ++i) {
    const Index below = n - i;
    auto sum = out.col(0).head(below);  // out is free until the final phase: use it as scratch
    sum.setZero();
    for (Index k = 0; k < i; ++k) sum += a.col(k).segment(i, below) * a(k, i);
    a.col(i).segment(i, below) -= sum;
    if (i == n - 1) continue;
    const Index right = n - i - 1;
    auto rsum = out.col(1).head(right);
    rsum.setZero();
    for (Index k = 0; k < i; ++k) rsum += a.row(k).segment(i + 1, right).transpose() * a(i, k);
    for (Index j = 0; j < right; ++j) a(i, i + 1 + j) = (a(i, i + 1 + j) - rsum(j)) / a(i, i);
  }
  // L^-1 column by column (forward substitution, right-looking).
  auto acc = out.col(0);
  for (Index i = 0; i < n; ++i) {
    acc.setZero();
    for (Index k = i; k < n; ++k) {
      const double value = (k == i ? 1.0 : acc(k)) / a(k, k);
      a(k, i) = value;
      const Index below = n - k - 1;
      if (below > 0) acc.segment(k + 1, below) -= a.col(k).segment(k + 1, below) * value;
    }
  }
  // U^-1 row by row (unit diagonal).
  auto uacc = out.col(1);
  for (Index i = 0; i < n; ++i) {
    uacc.setZero();
    for (Index k = i; k < n - 1; ++k) {
      double factor = 1.0;
      if (k != i) {
        factor = -uacc(k);
        a(i, k) = factor;
      }
      const Index right = n - k - 1;
      uacc.segment(k + 1, right) += a.row(k).segment(k + 1, right).transpose() * factor;
    }
    if (i < n - 1) a(i, n - 1) = -uacc(n - 1);
  }
  // inverse = U^-1 L^-1, reading only the factors, k ascending from max(i, j).
  for (Index i = 0; i < n; ++i) {
    auto col = out.col(i);
    col.setZero();
    for (Index k = i; k < n; ++k) {
      const double l = a(k, i);
      col.head(k) += a.col(k).head(k) * l;
      col(k) += l;  // the unit diagonal of U^-1: 1.0 * l
    }
  }
  a = out;
}

}  // namespace

void invert_lu_reference_order(MatrixXd& a) {
  const Index n = a.rows();
  for (Index i = 1; i < n; ++i) a(0, i) /= a(0, 0);
  for (Index i = 1; i < n; ++i) {
    for (Index j = i; j < n; ++j) {
      double sum = 0.0;
      for (Index k = 0; k < i; ++k) sum += a(j, k) * a(k, i);
      a(j, i) -= sum;
    }
    if (i == n - 1) continue;
    for (Index j = i + 1; j < n; ++j) {
      double sum = 0.0;
      for (Index k = 0; k < i; ++k) sum += a(i, k) * a(k, j);
      a(i, j) = (a(i, j) - sum) / a(i, i);
    }
  }
  for (Index i = 0; i < n; ++i)
    for (Index j = i; j < n; ++j) {
      double x = 1.0;
      if (i != j) {
        x = 0.0;
        for (Index k = i; k < j; ++k) x -= a(j, k) * a(k, i);
      }
      a(j, i) = x / a(j, j);
    }
  for (Index i = 0; i < n; ++i)
    for (Index j = i + 1; j < n; ++j) {
      double sum = 0.0;
      for (Index k = i; k < j; ++k) sum += a(k, j) * (i == k ? 1.0 : a(i, k));
      a(i, j) = -sum;
    }
  for (Index i = 0; i < n; ++i)
    for (Index j = 0; j < n; ++j) {
      double sum = 0.0;
      for (Index k = std::max(i, j); k < n; ++k) sum += (j == k ? 1.0 : a(j, k)) * a(k, i);
      a(j, i) = sum;
    }
}

void invert_inplace(MatrixXd& m, MatrixXd& work) {
  eigen_assert(m.rows() == m.cols());
  switch (m.rows()) {
    case 0: return;
    case 1: m(0, 0) = 1.0 / m(0, 0); return;
    case 2: invert2x2(m); return;
    case 3: invert3x3(m); return;
    default: invert_lu_fast(m, work); return;
  }
}

void PseudoInverse::resize(Index rows, Index cols) {
  const Index k = std::min(rows, cols);
  at_.resize(cols, rows);
  gram_.resize(k, k);
  gram_inv_.resize(k, k);
  work_.resize(k, k);
}

void PseudoInverse::compute(const MatrixXd& a, MatrixXd& out) {
  const bool wide = a.rows() <= a.cols();
  transpose_into(at_, a);
  if (wide)
    mul(gram_, a, at_);  // A A^T
  else
    mul(gram_, at_, a);  // A^T A
  gram_inv_ = gram_;
  invert_inplace(gram_inv_, work_);
  if (!gram_inv_.allFinite()) {
    gram_.diagonal().array() += kLambda;
    gram_inv_ = gram_;
    invert_inplace(gram_inv_, work_);
  }
  if (wide)
    mul(out, at_, gram_inv_);
  else
    mul(out, gram_inv_, at_);
}

}  // namespace lpz::ctrl::la
