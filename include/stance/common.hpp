#pragma once
/// Scalar-generic helpers shared by every layer: fixed-size Eigen aliases, value extraction for
/// autodiff scalars, and the input checks that turn bad input into a clear `std::invalid_argument`.

#include <Eigen/Core>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <sstream>
#include <stdexcept>
#include <string>
#include <type_traits>

namespace stance {

template <class S> using Vector3 = Eigen::Matrix<S, 3, 1>;
template <class S> using Vector6 = Eigen::Matrix<S, 6, 1>;
template <class S> using Matrix3 = Eigen::Matrix<S, 3, 3>;
template <class S> using Matrix6 = Eigen::Matrix<S, 6, 6>;
template <class S> using VectorX = Eigen::Matrix<S, Eigen::Dynamic, 1>;
template <class S> using MatrixX = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>;
/// 6 × (joint dof) motion subspace, stored on the stack: a joint has at most six coordinates.
template <class S> using Matrix6N = Eigen::Matrix<S, 6, Eigen::Dynamic, 0, 6, 6>;
/// (coordinates) × 6: a 6-vector per coordinate, stored as a row.
template <class S> using MatrixX6 = Eigen::Matrix<S, Eigen::Dynamic, 6>;
/// (joint dof) × (joint dof), stack storage.
template <class S> using MatrixNN = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic, 0, 6, 6>;
template <class S> using VectorN = Eigen::Matrix<S, Eigen::Dynamic, 1, 0, 6, 1>;

/// The solvers' matrix arguments: a column-major matrix, block or map of scalar S whose columns are
/// contiguous (inner stride 1), by reference (Eigen::Ref). Every solver function and kernel takes
/// these rather than a template on the caller's expression type, so that each is compiled once per
/// scalar: templates on the expression type instantiated Eigen's product and triangular-solve front
/// ends anew for every distinct block type of every call site, at a large cost in compile time.
/// A `ConstMatrixRef` bound to anything else (another scalar is refused at compile time; a row-major
/// or general expression) is evaluated by Eigen into a temporary, which allocates: pass matrices and
/// blocks. A `MatrixRef` (an output) binds only to column-major storage of S.
template <class S> using MatrixRef = Eigen::Ref<MatrixX<S>, 0, Eigen::OuterStride<>>;
template <class S> using ConstMatrixRef = Eigen::Ref<const MatrixX<S>, 0, Eigen::OuterStride<>>;
/// A contiguous vector of S (a vector or a segment of one), read-only.
template <class S> using ConstVectorRef = Eigen::Ref<const VectorX<S>>;

/// The plain `double` value of a scalar: itself for arithmetic types, the (recursive) value of an
/// autodiff scalar otherwise. Used for checks and branches that must not depend on derivatives.
template <class S> double scalar_value(const S& x) {
  if constexpr (std::is_arithmetic_v<S>) {
    return static_cast<double>(x);
  } else {
    return scalar_value(x.value());
  }
}

template <class S> bool is_finite(const S& x) { return std::isfinite(scalar_value(x)); }

namespace detail {

/// Whether the n values at x are all finite, for float and double: x − x is +0 for a finite x and
/// NaN for ±∞ or NaN, so the OR of the bits of all those differences is zero exactly when every
/// value is finite. kLanes independent ORs, which compilers vectorize, with no chain of dependent
/// floating-point adds (the sum of x · 0 that this replaced waited on each add's latency). Needs
/// IEEE arithmetic (no -ffast-math).
template <class Scalar> bool finite_values(const Scalar* x, Eigen::Index n) {
  static_assert(sizeof(Scalar) == 4 || sizeof(Scalar) == 8, "float or double");
  using Bits = std::conditional_t<sizeof(Scalar) == 4, std::uint32_t, std::uint64_t>;
  constexpr int kLanes = 8;
  Bits any[kLanes] = {};
  Eigen::Index i = 0;
  for (; i + kLanes <= n; i += kLanes)
    for (int b = 0; b < kLanes; ++b) {
      const Scalar difference = x[i + b] - x[i + b];
      Bits bits;
      std::memcpy(&bits, &difference, sizeof(Bits));
      any[b] |= bits;
    }
  for (int b = 0; i < n; ++i, ++b) {
    const Scalar difference = x[i] - x[i];
    Bits bits;
    std::memcpy(&bits, &difference, sizeof(Bits));
    any[b] |= bits;
  }
  Bits all = 0;
  for (int b = 0; b < kLanes; ++b) all |= any[b];
  return all == 0;
}

}  // namespace detail

/// Whether every entry of X is finite (values; an AD scalar's derivatives are not looked at).
/// For float and double stored in memory (a matrix, a block, an Eigen::Ref), one branch-free pass
/// per contiguous run of entries (detail::finite_values): Eigen's allFinite() stops at the first
/// bad entry, which keeps it a scalar loop (perf put it at 35 % of iaa::Engine::analyze's own time,
/// on the 37 × 122 actuator columns). Other expressions: the sum of x · 0, which is NaN exactly
/// when an entry is not finite. Needs IEEE arithmetic (no -ffast-math).
template <class D> bool all_finite(const Eigen::MatrixBase<D>& X) {
  using Scalar = typename D::Scalar;
  if constexpr (std::is_arithmetic_v<Scalar>) {
    if (X.size() == 0) return true;
    if constexpr (std::is_floating_point_v<Scalar> && (sizeof(Scalar) == 4 || sizeof(Scalar) == 8) &&
                  bool(D::Flags & Eigen::DirectAccessBit)) {
      if (X.innerStride() == 1) {
        const Scalar* data = X.derived().data();
        // Columns that happen to be adjacent (a whole matrix, a Ref on one) are one array.
        if (X.outerSize() == 1 || X.outerStride() == X.innerSize()) return detail::finite_values(data, X.size());
        for (Eigen::Index j = 0; j < X.outerSize(); ++j)
          if (!detail::finite_values(data + j * X.outerStride(), X.innerSize())) return false;
        return true;
      }
    }
    const Scalar zeros = (X.array() * Scalar(0)).sum();
    return zeros == zeros;
  } else {
    for (Eigen::Index j = 0; j < X.cols(); ++j)
      for (Eigen::Index i = 0; i < X.rows(); ++i)
        if (!is_finite(X.coeff(i, j))) return false;
    return true;
  }
}

/// Whether x is exactly the constant c: its value equals c and, for an autodiff scalar, every
/// derivative is zero (a coefficient carrying a sensitivity is not a constant).
template <class S> bool is_exactly(const S& x, double c) {
  if constexpr (std::is_arithmetic_v<S>) {
    return static_cast<double>(x) == c;
  } else {
    if (!is_exactly(x.value(), c)) return false;
    for (Eigen::Index i = 0; i < x.derivatives().size(); ++i)
      if (!is_exactly(x.derivatives()(i), 0.0)) return false;
    return true;
  }
}

/// Converts a scalar to another scalar type, dropping derivatives (used by `Model::cast`).
template <class To, class From> To scalar_cast(const From& x) {
  if constexpr (std::is_same_v<To, From>) {
    return x;
  } else {
    return To(scalar_value(x));
  }
}

namespace detail {

template <class... Parts> std::string concat(const Parts&... parts) {
  std::ostringstream out;
  (out << ... << parts);
  return out.str();
}

// The throwing half of `require`, kept out of line and marked cold, so that a check in a hot loop
// costs a compare and a not-taken branch instead of a call with every message part as an argument.
#if defined(__GNUC__) || defined(__clang__)
#define STANCE_COLD __attribute__((noinline, cold))
#define STANCE_UNLIKELY(x) __builtin_expect(!!(x), 0)
#elif defined(_MSC_VER)
#define STANCE_COLD __declspec(noinline)
#define STANCE_UNLIKELY(x) (x)
#else
#define STANCE_COLD
#define STANCE_UNLIKELY(x) (x)
#endif

// STANCE_INLINE marks the small spatial-algebra operations (a few dozen flops on 6-vectors): out of
// line, GCC returns their result through memory, written as two 3-vector halves and read back as
// 2-wide pairs, and the pair that straddles the halves misses store forwarding on every call;
// inlined, the vectors stay in registers (BENCHMARKS.md). Forcing it costs compile time: define
// STANCE_NO_FORCE_INLINE to leave the choice to the compiler, as the tests do (inlining changes no
// result).
#if defined(STANCE_NO_FORCE_INLINE)
#define STANCE_INLINE inline
#elif defined(__GNUC__) || defined(__clang__)
#define STANCE_INLINE inline __attribute__((always_inline))
#elif defined(_MSC_VER)
#define STANCE_INLINE __forceinline
#else
#define STANCE_INLINE inline
#endif

template <class... Parts> [[noreturn]] STANCE_COLD void fail(const Parts&... parts) {
  throw std::invalid_argument(concat(parts...));
}

}  // namespace detail

/// Throws `std::invalid_argument` with a message built from `parts` when `condition` is false.
template <class... Parts> inline void require(bool condition, const Parts&... parts) {
  if (STANCE_UNLIKELY(!condition)) detail::fail(parts...);
}

/// Checks the size and finiteness of an input vector; the message names the algorithm, the argument
/// and the offending entry.
template <class Derived>
void check_vector(const Eigen::MatrixBase<Derived>& x, Eigen::Index expected_size, const char* where,
                  const char* what) {
  require(x.size() == expected_size, where, ": ", what, " has size ", x.size(), ", expected ",
          expected_size);
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    require(is_finite(x(i)), where, ": ", what, "[", i, "] is not finite (", scalar_value(x(i)), ")");
  }
}

}  // namespace stance
