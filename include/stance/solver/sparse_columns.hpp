#pragma once
/// The nonzero entries of the columns of a generalized-force matrix F (n × k), taken from each frame's
/// dense columns, so that products A F (A dense p × n) cost p multiply-adds per nonzero.
///
/// Why: in an induced acceleration analysis most contributor columns are sparse. A muscle's
/// generalized force R·f is nonzero only on the 1–6 coordinates it spans, a coordinate actuator's on
/// one coordinate: the running trial's 121 actuator columns hold 363 of their 37 × 121 = 4477
/// entries. iaa::Engine's λ path multiplies F by the stacked rows [C M⁻¹; J_com M⁻¹; …] every frame,
/// which as a dense product is most of the frame's per-column work.
///
/// The pattern comes from the values themselves and is checked every frame (`set_column`): nothing
/// has to be declared, and no entry of F can be dropped silently (a pattern declared once would have
/// to be checked every frame anyway). An entry is kept unless it is exactly zero, derivatives
/// included (`is_exactly(x, 0.0)`): an autodiff entry whose value is 0 but whose derivatives are not
/// is kept, so derivatives of the products are exact.

#include "stance/solver/constrained_solver.hpp"
#include "stance/solver/dispatch.hpp"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <type_traits>
#include <vector>

namespace stance {

template <class S> class SparseColumns {
 public:
  SparseColumns() = default;

  /// Storage for columns of `rows` entries, at most `max_cols` of them: every workspace is allocated
  /// here (room for every entry of every column), `set_column` and the products allocate nothing.
  /// @throws std::invalid_argument if rows or max_cols is negative.
  SparseColumns(int rows, int max_cols) : rows_(rows) {
    require(rows >= 0 && max_cols >= 0, "SparseColumns: rows ", rows, " and max_cols ", max_cols, " must be >= 0");
    count_.assign(static_cast<std::size_t>(max_cols), 0);
    index_.resize(static_cast<std::size_t>(rows) * static_cast<std::size_t>(max_cols));
    value_.resize(index_.size());
    if constexpr (kBitTest) {
      outside_.assign(index_.size(), kMagnitudeBits);
      stale_.assign(count_.size(), 0);
    }
  }

  int rows() const { return rows_; }
  int max_cols() const { return static_cast<int>(count_.size()); }
  /// Stored entries in all columns.
  int nonzeros() const {
    int total = 0;
    for (int c : count_) total += c;
    return total;
  }

  /// Every column becomes empty (an all-zero column) and forgets its pattern.
  void clear() {
    std::fill(count_.begin(), count_.end(), 0);
    if constexpr (kBitTest) {
      std::fill(outside_.begin(), outside_.end(), kMagnitudeBits);
      std::fill(stale_.begin(), stale_.end(), 0);
      any_stale_ = false;
    }
  }

  /// Column j becomes x. The column keeps the rows it stored before (its pattern) when every entry of
  /// x that is not exactly zero lies in them: the stored rows are then x's values at those rows, some
  /// possibly zero. Otherwise the pattern is found anew: x's entries that are not exactly zero. So a
  /// column whose nonzeros stay in one set of rows from call to call (a muscle's R·f over a trial)
  /// costs a gather of the stored rows and one branch-free test that the others are zero, rather than
  /// a data-dependent branch per entry, which mispredicts (BENCHMARKS.md measures the difference).
  /// @returns whether every stored entry is finite (a zero is): false still leaves the column
  ///          complete, so the caller can find and name the bad entry in x itself.
  /// @throws std::invalid_argument if x does not have `rows()` entries or j is out of range.
  bool set_column(int j, const ConstVectorRef<S>& x) {
    require(x.size() == rows_, "SparseColumns::set_column: the column has ", x.size(), " entries, expected ", rows_);
    require(j >= 0 && j < max_cols(), "SparseColumns::set_column: column ", j, " is not in [0, ", max_cols(), ")");
    const std::size_t column = static_cast<std::size_t>(j);
    int* index = index_.data() + column * static_cast<std::size_t>(rows_);
    S* value = value_.data() + column * static_cast<std::size_t>(rows_);
    const S* data = x.data();
    const int stored = count_[column];
    if (stored == rows_) {  // a dense column: nothing outside, the rows are 0 … n − 1
      std::copy(data, data + rows_, value);
      return all_finite(x);
    }
    refresh_masks(j, 1);
    bool finite = gather_pattern(j, data);
    // A NaN or an infinity outside the pattern is not zero, so it forces the scan, which tests it.
    if (zero_outside_pattern(data, j)) return finite;
    int used = 0;
    finite = true;
    for (int i = 0; i < rows_; ++i) {
      const S& v = data[i];
      if (is_exactly(v, 0.0)) continue;
      index[used] = i;
      value[used] = v;
      ++used;
      finite = finite && is_finite(v);
    }
    count_[column] = used;
    write_mask(j);
    return finite;
  }

  /// Columns first … first + X.cols() − 1 become X's columns: the same stored entries and the same
  /// result as `set_column` on each column in turn, for less. When X is contiguous (its columns
  /// back to back, as an engine's actuator forces are) the test that every entry outside the stored
  /// patterns is zero runs once over all of X, the patterns' masks being stored back to back too:
  /// one loop over n·k entries, which vectorizes, instead of k calls whose fixed costs (checks, loop
  /// set-up and the horizontal OR of each short column) were most of their time. Only when an entry
  /// outside a pattern is not zero (the first frame, or a moment arm that turned nonzero, or a
  /// non-finite entry) is each column set on its own.
  /// @returns whether every stored entry is finite (see set_column).
  /// @throws std::invalid_argument if X does not have `rows()` rows or the columns are out of range.
  bool set_columns(int first, const ConstMatrixRef<S>& X) {
    require(X.rows() == rows_, "SparseColumns::set_columns: the columns have ", X.rows(), " entries, expected ", rows_);
    require(first >= 0 && first + X.cols() <= max_cols(), "SparseColumns::set_columns: columns [", first, ", ",
            first + X.cols(), ") are not in [0, ", max_cols(), ")");
    const int cols = static_cast<int>(X.cols());
    bool batched = false;
    refresh_masks(first, cols);
    if constexpr (kBitTest) batched = X.outerStride() == rows_ && zero_outside_patterns(X.data(), first, cols);
    if (!batched) {
      bool finite = true;
      for (int j = 0; j < cols; ++j) finite = set_column(first + j, X.col(j)) && finite;
      return finite;
    }
    bool finite = true;
    for (int j = 0; j < cols; ++j) finite = gather_pattern(first + j, X.col(j).data()) && finite;
    return finite;
  }

  /// Column j becomes the `count` entries (rows[e], values[e]): a column whose pattern the caller
  /// knows (a muscle's R·f on the coordinates it spans, a coordinate actuator's one row), so that no
  /// dense column is read and nothing is scanned. Entries may be zero; rows outside them are zero.
  /// @returns whether every value is finite (the column is stored either way).
  /// @throws std::invalid_argument if j is out of range, count is not in [0, rows()], or the rows do
  ///         not increase strictly within [0, rows()) (naming the column and the entry).
  bool set_entries(int j, int count, const int* rows, const S* values) {
    require(j >= 0 && j < max_cols(), "SparseColumns::set_entries: column ", j, " is not in [0, ", max_cols(), ")");
    require(count >= 0 && count <= rows_, "SparseColumns::set_entries: column ", j, " has ", count, " entries, expected 0 … ", rows_);
    const std::size_t offset = static_cast<std::size_t>(j) * static_cast<std::size_t>(rows_);
    bool finite = true;
    for (int e = 0; e < count; ++e) {
      const int row = rows[e];
      if (!(row >= 0 && row < rows_ && (e == 0 || row > rows[e - 1])))
        require(false, "SparseColumns::set_entries: column ", j, ", entry ", e, ": row ", row, " is not in [0, ", rows_,
                ") or not above the entry before it (rows must increase)");
      index_[offset + static_cast<std::size_t>(e)] = row;
      value_[offset + static_cast<std::size_t>(e)] = values[e];
      finite = finite & is_finite(values[e]);
    }
    count_[static_cast<std::size_t>(j)] = count;
    mark_mask_stale(j);
    return finite;
  }

  /// Columns first … first + source.max_cols() − 1 become source's columns (their stored entries).
  /// @returns whether every stored value is finite.
  /// @throws std::invalid_argument if source has another number of rows or the columns are out of range.
  bool set_columns(int first, const SparseColumns& source) {
    const int cols = source.max_cols();
    require(source.rows() == rows_, "SparseColumns::set_columns: the columns have ", source.rows(), " entries, expected ", rows_);
    require(first >= 0 && first + cols <= max_cols(), "SparseColumns::set_columns: columns [", first, ", ", first + cols,
            ") are not in [0, ", max_cols(), ")");
    bool finite = true;
    for (int c = 0; c < cols; ++c) finite = set_entries(first + c, source.count(c), source.row_indices(c), source.values(c)) && finite;
    return finite;
  }

  /// The stored entries of column j: `count(j)` row indices (increasing) and values.
  int count(int j) const { return count_[static_cast<std::size_t>(j)]; }
  const int* row_indices(int j) const { return index_.data() + static_cast<std::size_t>(j) * static_cast<std::size_t>(rows_); }
  const S* values(int j) const { return value_.data() + static_cast<std::size_t>(j) * static_cast<std::size_t>(rows_); }

  /// Z += A X for the first Z.cols() columns X of this matrix: A is p × rows(), Z p × (≤ max_cols).
  /// Column j of Z gains A(:, i) x_ij for each stored entry (i, x_ij), in the order of i.
  /// @throws std::invalid_argument for mismatched sizes.
  void multiply_add(MatrixRef<S> Z, const ConstMatrixRef<S>& A) const {
    require(A.cols() == rows_ && Z.rows() == A.rows() && Z.cols() <= max_cols(), "SparseColumns::multiply_add: Z is ",
            Z.rows(), " x ", Z.cols(), " and A ", A.rows(), " x ", A.cols(), ", expected p x (<= ", max_cols(),
            ") and p x ", rows_);
    const Eigen::Index p = A.rows();
    for (Eigen::Index j = 0; j < Z.cols(); ++j) {
      S* z = Z.col(j).data();
      const int* index = row_indices(static_cast<int>(j));
      const S* value = values(static_cast<int>(j));
      for (int e = 0, count_j = count(static_cast<int>(j)); e < count_j; ++e) {
        const S* a = A.col(index[e]).data();
        const S x = value[e];
        for (Eigen::Index r = 0; r < p; ++r) z[r] += a[r] * x;
      }
    }
  }

  /// Z = A X for the first Z.cols() columns X of this matrix: the sums of multiply_add onto a zero Z,
  /// in the same order (the same bits). For p ≤ kRegisterRows each column of Z is summed in
  /// registers and stored once: multiply_add's axpys into memory chain every nonzero's loads on the
  /// previous one's stores to the same column, and Z needs no zeroing pass first.
  /// @throws std::invalid_argument for mismatched sizes.
  void multiply(MatrixRef<S> Z, const ConstMatrixRef<S>& A) const {
    require(A.cols() == rows_ && Z.rows() == A.rows() && Z.cols() <= max_cols(), "SparseColumns::multiply: Z is ", Z.rows(),
            " x ", Z.cols(), " and A ", A.rows(), " x ", A.cols(), ", expected p x (<= ", max_cols(), ") and p x ", rows_);
    dispatch_fixed<kRegisterRows>(A.rows(), [&](auto rows) {
      constexpr int P = decltype(rows)::value;
      if constexpr (P > 0) {
        multiply_in_registers<P>(Z, A);
      } else {  // p = 0 or p > kRegisterRows
        Z.setZero();
        multiply_add(Z, A);
      }
    });
  }
  /// The largest p that `multiply` sums in registers.
  static constexpr int kRegisterRows = 8;

  /// y += Σ_j X(:, j) over the columns j in [first, first + cols): the row sums of those columns, added
  /// column by column in order.
  /// @throws std::invalid_argument for mismatched sizes.
  void add_column_sum(Eigen::Ref<VectorX<S>> y, int first, int cols) const {
    require(y.size() == rows_ && first >= 0 && cols >= 0 && first + cols <= max_cols(),
            "SparseColumns::add_column_sum: y has ", y.size(), " entries (expected ", rows_, "), columns [", first, ", ",
            first + cols, ") of ", max_cols());
    for (int j = first; j < first + cols; ++j) {
      const int* index = row_indices(j);
      const S* value = values(j);
      for (int e = 0, count_j = count(j); e < count_j; ++e) y(index[e]) += value[e];
    }
  }

 private:
  /// For float and double, the pattern test is an OR of the entries' bits outside the pattern
  /// (sign bit masked, so −0 is zero), which compilers vectorize; the count of a comparison they do
  /// not. Autodiff scalars compare value and derivatives (is_exactly).
  static constexpr bool kBitTest = std::is_floating_point_v<S> && (sizeof(S) == 4 || sizeof(S) == 8);
  using Bits = std::conditional_t<sizeof(S) == 4, std::uint32_t, std::uint64_t>;
  static constexpr Bits kMagnitudeBits = ~Bits(0) >> 1;

  template <int P> void multiply_in_registers(MatrixRef<S> Z, const ConstMatrixRef<S>& A) const {
    static_assert(P <= kRegisterRows, "P rows in registers");
    for (Eigen::Index j = 0; j < Z.cols(); ++j) {
      S z[P];
      for (int r = 0; r < P; ++r) z[r] = S(0);
      const int* index = row_indices(static_cast<int>(j));
      const S* value = values(static_cast<int>(j));
      for (int e = 0, count_j = count(static_cast<int>(j)); e < count_j; ++e) {
        const S* a = A.col(index[e]).data();
        const S x = value[e];
        for (int r = 0; r < P; ++r) z[r] += a[r] * x;
      }
      S* out = Z.col(j).data();
      for (int r = 0; r < P; ++r) out[r] = z[r];
    }
  }

  /// set_entries and the copies store no mask (n writes per column, the scan they exist to avoid):
  /// the column's mask is marked stale and rebuilt only if a dense column is set there later.
  void mark_mask_stale(int j) {
    if constexpr (kBitTest) {
      stale_[static_cast<std::size_t>(j)] = 1;
      any_stale_ = true;
    }
  }
  void refresh_masks(int first, int cols) {
    if constexpr (kBitTest) {
      if (!any_stale_) return;
      for (int j = first; j < first + cols; ++j)
        if (stale_[static_cast<std::size_t>(j)]) write_mask(j);
    } else {
      (void)first;
      (void)cols;
    }
  }
  /// Column j's mask from its stored rows: the magnitude bits outside them, 0 at them.
  void write_mask(int j) {
    if constexpr (kBitTest) {
      Bits* outside = outside_.data() + static_cast<std::size_t>(j) * static_cast<std::size_t>(rows_);
      std::fill(outside, outside + rows_, kMagnitudeBits);
      const int* index = row_indices(j);
      for (int e = 0; e < count(j); ++e) outside[index[e]] = 0;
      stale_[static_cast<std::size_t>(j)] = 0;
    } else {
      (void)j;
    }
  }

  /// Column j's values at its stored rows, read from its new entries `data`.
  /// @returns whether they are all finite.
  bool gather_pattern(int j, const S* data) {
    const std::size_t offset = static_cast<std::size_t>(j) * static_cast<std::size_t>(rows_);
    const int* index = index_.data() + offset;
    S* value = value_.data() + offset;
    // `&`, not `&&`: no branch per entry (the short-circuit one was a fifth of set_column's time).
    bool finite = true;
    for (int e = 0, stored = count_[static_cast<std::size_t>(j)]; e < stored; ++e) {
      const S& v = data[index[e]];
      value[e] = v;
      finite = finite & is_finite(v);
    }
    return finite;
  }

  /// Whether every entry of column j's x outside its stored rows is exactly zero.
  bool zero_outside_pattern(const S* data, int j) const {
    if constexpr (kBitTest) {
      return zero_outside_patterns(data, j, 1);
    } else {
      int nonzero = 0, in_pattern = 0;
      for (int i = 0; i < rows_; ++i) nonzero += is_exactly(data[i], 0.0) ? 0 : 1;
      const int* index = row_indices(j);
      for (int e = 0; e < count(j); ++e) in_pattern += is_exactly(data[index[e]], 0.0) ? 0 : 1;
      return nonzero == in_pattern;
    }
  }

  /// zero_outside_pattern for the columns first … first + cols − 1 of a contiguous block at `data`
  /// (float and double): their masks are contiguous as well, so this is one AND-OR over both, the
  /// loop that compilers vectorize (an integer OR reduction), without a horizontal step per column.
  /// kLanes independent ORs: with one, every vector OR waits on the one before it (a chain of n·k / 2
  /// ORs); in lanes the loop is bound by its two loads per entry.
  bool zero_outside_patterns(const S* data, int first, int cols) const {
    const Bits* outside = outside_.data() + static_cast<std::size_t>(first) * static_cast<std::size_t>(rows_);
    const std::size_t size = static_cast<std::size_t>(cols) * static_cast<std::size_t>(rows_);
    constexpr std::size_t kLanes = 8;
    Bits any[kLanes] = {};
    std::size_t i = 0;
    for (; i + kLanes <= size; i += kLanes)
      for (std::size_t l = 0; l < kLanes; ++l) {
        Bits b;
        std::memcpy(&b, data + i + l, sizeof(Bits));
        any[l] |= b & outside[i + l];
      }
    for (std::size_t l = 0; i < size; ++i, ++l) {
      Bits b;
      std::memcpy(&b, data + i, sizeof(Bits));
      any[l] |= b & outside[i];
    }
    Bits all = 0;
    for (std::size_t l = 0; l < kLanes; ++l) all |= any[l];
    return all == 0;
  }

  int rows_ = 0;
  std::vector<int> count_;  ///< stored entries of column j, at index_/value_[j · rows_ …)
  std::vector<int> index_;  ///< row of each stored entry, increasing within a column
  std::vector<S> value_;
  std::vector<Bits> outside_;  ///< float/double: the magnitude bits at the rows outside each pattern, 0 inside
  std::vector<char> stale_;    ///< float/double: column j's mask is not yet rebuilt for its entries
  bool any_stale_ = false;     ///< some column's mask is stale (a dense set then refreshes them)
};

}  // namespace stance
