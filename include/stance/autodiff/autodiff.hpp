#pragma once
/// Glue for Eigen's forward-mode autodiff scalars. `unsupported/Eigen/AutoDiff` must come after
/// <Eigen/Core>. Fixed-size derivative vectors are used throughout: Eigen's dynamic-size ones write
/// through `const` references.

#include "stance/common.hpp"

#include <unsupported/Eigen/AutoDiff>

namespace stance {

/// A dual number: one directional derivative.
using AutoDiff1 = Eigen::AutoDiffScalar<Eigen::Matrix<double, 1, 1>>;

/// x with derivative `dx` along the single seeded direction.
inline AutoDiff1 seeded(double x, double dx) { return AutoDiff1(x, Eigen::Matrix<double, 1, 1>(dx)); }

/// A vector of duals from values and one direction: x(t) = x + t·dx, at t = 0.
template <class D1, class D2> VectorX<AutoDiff1> seeded(const Eigen::MatrixBase<D1>& x, const Eigen::MatrixBase<D2>& dx) {
  VectorX<AutoDiff1> out(x.size());
  for (Eigen::Index i = 0; i < x.size(); ++i) out(i) = seeded(scalar_value(x(i)), scalar_value(dx(i)));
  return out;
}

/// Values and derivatives of a matrix of duals.
template <class D> Eigen::MatrixXd values(const Eigen::MatrixBase<D>& m) {
  Eigen::MatrixXd out(m.rows(), m.cols());
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index j = 0; j < m.cols(); ++j) out(i, j) = scalar_value(m(i, j));
  return out;
}
template <class D> Eigen::MatrixXd derivatives(const Eigen::MatrixBase<D>& m) {
  Eigen::MatrixXd out(m.rows(), m.cols());
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index j = 0; j < m.cols(); ++j) out(i, j) = m(i, j).derivatives()(0);
  return out;
}

}  // namespace stance
