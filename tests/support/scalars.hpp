#pragma once
// The scalar list every template is instantiated for, and tolerances per scalar.

#include <stance/autodiff/autodiff.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <tuple>

namespace stance::testing {

using Scalars = std::tuple<double, float, AutoDiff1>;

/// Relative tolerance for algebra in scalar S: about 1e4 × machine epsilon of its value type, which
/// leaves room for the O(n) accumulated rounding of recursive algorithms on 40-dof trees.
template <class S> constexpr double algebra_tolerance() {
  if constexpr (std::is_same_v<S, float>) return 2e-3;
  return 1e-10;
}

/// Relative + absolute comparison in the value type: the largest |a − b| / max(1, |a|, |b|) over the
/// entries, to be checked against a tolerance. A non-finite entry on either side is an infinite error
/// (std::max would drop a NaN and let a NaN output pass), and so are different sizes.
template <class A, class B> double relative_error(const Eigen::MatrixBase<A>& a, const Eigen::MatrixBase<B>& b) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) return std::numeric_limits<double>::infinity();
  double worst = 0.0;
  for (Eigen::Index i = 0; i < a.rows(); ++i)
    for (Eigen::Index j = 0; j < a.cols(); ++j) {
      const double x = scalar_value(a(i, j)), y = scalar_value(b(i, j));
      if (!std::isfinite(x) || !std::isfinite(y)) return std::numeric_limits<double>::infinity();
      worst = std::max(worst, std::abs(x - y) / std::max({1.0, std::abs(x), std::abs(y)}));
    }
  return worst;
}

}  // namespace stance::testing
