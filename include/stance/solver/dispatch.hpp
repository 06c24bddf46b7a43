#pragma once
/// A run-time size turned into a compile-time one, for kernels that keep small operands in registers
/// (fixed-size arrays and loops the compiler unrolls) and take a general path beyond them.

#include <Eigen/Core>

#include <type_traits>

namespace stance {

namespace detail {

template <int N, int Max, class Index, class F> decltype(auto) dispatch_from(Index n, F& f) {
  if constexpr (N > Max) {
    return f(std::integral_constant<int, Eigen::Dynamic>{});
  } else {
    if (n == N) return f(std::integral_constant<int, N>{});
    return dispatch_from<N + 1, Max>(n, f);
  }
}

}  // namespace detail

/// Calls f(std::integral_constant<int, N>{}) with N = n for 0 ≤ n ≤ Max, and
/// f(std::integral_constant<int, Eigen::Dynamic>{}) otherwise (n < 0 or n > Max): the run-time path,
/// which reads n itself. Every N from 0 to Max is instantiated, so f must compile for each (use
/// `if constexpr` for sizes it does not handle), and every call must return the same type, which
/// dispatch_fixed returns. The branches are a chain of comparisons on n; inside each, N is a constant
/// expression.
template <int Max, class Index, class F> decltype(auto) dispatch_fixed(Index n, F&& f) {
  static_assert(std::is_integral_v<Index>, "dispatch_fixed: n must be an integer");
  static_assert(Max >= 0, "dispatch_fixed: Max must be >= 0");
  return detail::dispatch_from<0, Max>(n, f);
}

}  // namespace stance
