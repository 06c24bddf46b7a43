#pragma once
/// Zero-phase Butterworth low-pass filtering of sampled coordinates, as OpenSim's InverseDynamicsTool
/// applies it (`lowpass_cutoff_frequency_for_coordinates`), so that stance's inverse dynamics can be
/// compared with OpenSim's own output (docs/design.md#files).
///
/// ## What OpenSim does (read from the OpenSim 4.x sources; implemented here, not copied)
/// - InverseDynamicsTool::run (OpenSim/Tools/InverseDynamicsTool.cpp): when the cutoff is ≥ 0 it calls
///   `Storage::pad(size/2)` and then `Storage::lowpassIIR(cutoff)` on the coordinates as read (still
///   in degrees), converts to radians, and differentiates with `GCVSplineSet(5, storage)` — quintic
///   interpolating GCV splines (gcv_spline.hpp). The frames it reports are the rows of that padded,
///   filtered storage inside its time range (`opensim_tool_frames`), so they can lie before the first
///   IK frame, in the padding.
/// - Storage::pad → Signal::Pad (OpenSim/Common/Storage.cpp, Signal.cpp): every column, the time column
///   included, is extended by `pad` samples at each end by point reflection about the end sample,
///   x₀ − (x_k − x₀) — "reflecting and negating", which keeps the end value and slope. A pad of the
///   signal's length or more is built by repeated reflections.
/// - Storage::lowpassIIR (Storage.cpp) and TableUtilities::filterLowpass (TableUtilities.cpp): with
///   dt_min the smallest time step and dt_avg = (t_last − t_first)/(N − 1), if dt_avg − dt_min > ε
///   (SimTK::Eps, the machine epsilon) the storage is first resampled at dt_min with quintic
///   interpolating GCV splines on the grid t_first, t_first + dt_min, … (accumulated, ≤ t_last;
///   Storage::resample, GCVSplineSet::constructStorage; dt is enlarged if that would exceed 100000
///   rows). Times printed with 8 decimals always trigger this: 60 Hz IK files step 0.01666666 or
///   0.01666667, so the grid steps by 0.01666666 s. Fewer than 4 rows is an error.
/// - Signal::LowpassIIR (Signal.cpp): a 3rd-order Butterworth low-pass, bilinear transform with the
///   cutoff pre-warped, ω_a = tan(π f_c T) with T = dt_min; run forward, then over the time-reversed
///   output (zero phase). Each pass starts by copying its first three input samples to its output.
///   The forward–backward magnitude is |H|² = 1 / (1 + (tan(πfT)/tan(πf_cT))⁶): 1/2 (−6 dB) at f_c;
///   the cutoff is not corrected for the second pass, so the −3 dB point is (√2 − 1)^(1/6) ≈ 0.86 f_c.
///   OpenSim replaces a cutoff ≥ fs/2 by 0.49 fs with a warning; here that is an error.
///
/// Times in seconds, frequencies in Hz; values in any unit (the filter is linear). Plain `double` data.

#include "stance/signal/cubic_spline_fit.hpp"
#include "stance/signal/gcv_spline.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

namespace stance::signal {

/// Padding applied before filtering (and removed after it by `lowpass_filter`).
enum class Padding {
  kNone,
  /// n/2 samples (integer division) at each end by point reflection about the end sample: what the
  /// InverseDynamicsTool does before filtering. The start-up transients of both passes then fall in
  /// the padding.
  kOddReflectionHalf,
};

/// Relative tolerance of `uniform_step`: steps may differ from the mean step by this fraction.
/// Files print times with 6–8 decimals (at 600 Hz and 8 decimals the steps 0.00166666 and 0.00166667
/// differ by 6e-6 relative); a dropped or repeated frame is a deviation of 100 %.
inline constexpr double kUniformStepTolerance = 1e-3;

/// The mean time step of `t`, after checking that every step is within `relative_tolerance` of it.
/// @throws std::invalid_argument if t has fewer than 2 samples, is not finite and strictly increasing,
///         or a step is not uniform; the message names the first sample that breaks uniformity, its
///         time, its step and the mean step.
inline double uniform_step(const Eigen::VectorXd& t, double relative_tolerance = kUniformStepTolerance) {
  detail::check_knots(t, 2, "uniform_step");
  require(std::isfinite(relative_tolerance) && relative_tolerance >= 0.0, "uniform_step: relative tolerance ",
          relative_tolerance, " is not finite and non-negative");
  const Eigen::Index n = t.size();
  const double mean = (t(n - 1) - t(0)) / static_cast<double>(n - 1);
  for (Eigen::Index i = 1; i < n; ++i) {
    const double step = t(i) - t(i - 1);
    require(std::abs(step - mean) <= relative_tolerance * mean, "uniform_step: sampling is not uniform at t[",
            i, "] = ", t(i), ": step ", step, " s differs from the mean step ", mean, " s by more than ",
            relative_tolerance, " relative");
  }
  return mean;
}

/// OpenSim's Signal::Pad on every column: `pad` rows before and after, by point reflection about the
/// first and the last row (row k before the start is 2 y₀ − y_k). A pad of n rows or more is built by
/// repeated reflections, as Signal::Pad(int, Array&) does.
/// @throws std::invalid_argument if pad is negative, or y has fewer than 2 rows and pad > 0.
inline Eigen::MatrixXd pad_odd_reflection(const Eigen::MatrixXd& y, Eigen::Index pad) {
  require(pad >= 0, "pad_odd_reflection: pad = ", pad, " is negative");
  if (pad == 0) return y;
  require(y.rows() >= 2, "pad_odd_reflection: ", y.rows(), " row(s) cannot be reflected");
  const Eigen::Index target = y.rows() + 2 * pad;
  Eigen::MatrixXd out = y;
  Eigen::Index step = std::min(pad, y.rows() - 1);
  while (out.rows() < target) {
    const Eigen::Index n = out.rows();
    Eigen::MatrixXd next(n + 2 * step, out.cols());
    for (Eigen::Index k = 0; k < step; ++k) {
      next.row(k) = 2.0 * out.row(0) - out.row(step - k);
      next.row(step + n + k) = 2.0 * out.row(n - 1) - out.row(n - 2 - k);
    }
    next.middleRows(step, n) = out;
    out = std::move(next);
    step = std::min((target - out.rows()) / 2, out.rows() - 1);
  }
  return out;
}

/// OpenSim's Signal::LowpassIIR on every column: the 3rd-order Butterworth low-pass run forward and
/// backward over samples `dt` apart, each pass starting from a copy of its first three inputs. No
/// padding, no resampling.
/// Coefficients from the bilinear transform s = (1/ω_a)(z − 1)/(z + 1) of 1/(s³ + 2s² + 2s + 1):
/// numerator ω_a³ (1 + z⁻¹)³, denominator (ω_a + 1)(ω_a² + ω_a + 1) + (3ω_a³ + 2ω_a² − 2ω_a − 3) z⁻¹
/// + (3ω_a³ − 2ω_a² − 2ω_a + 3) z⁻² + (ω_a − 1)(ω_a² − ω_a + 1) z⁻³.
/// @throws std::invalid_argument if y has fewer than 4 rows or a non-finite entry, dt is not finite
///         and positive, or the cutoff is not in (0, 1/(2 dt)).
inline Eigen::MatrixXd opensim_lowpass_iir(const Eigen::MatrixXd& y, double dt, double cutoff_hz) {
  require(std::isfinite(dt) && dt > 0.0, "opensim_lowpass_iir: dt = ", dt, " s is not finite and positive");
  const double nyquist = 0.5 / dt;
  require(std::isfinite(cutoff_hz) && cutoff_hz > 0.0 && cutoff_hz < nyquist, "opensim_lowpass_iir: cutoff ",
          cutoff_hz, " Hz is not in (0, ", nyquist, ") Hz, the open band below the Nyquist frequency");
  const Eigen::Index n = y.rows();
  require(n >= 4, "opensim_lowpass_iir: ", n, " samples, at least 4 are needed");
  detail::check_samples(y, n, "opensim_lowpass_iir");

  const double pi = 3.14159265358979323846;
  const double wa = std::tan(pi * cutoff_hz * dt);
  const double wa2 = wa * wa, wa3 = wa2 * wa;
  const double den = (wa + 1.0) * (wa2 + wa + 1.0);
  const double a0 = wa3 / den, a1 = 3.0 * wa3 / den;
  const double b1 = (3.0 * wa3 + 2.0 * wa2 - 2.0 * wa - 3.0) / den;
  const double b2 = (3.0 * wa3 - 2.0 * wa2 - 2.0 * wa + 3.0) / den;
  const double b3 = (wa - 1.0) * (wa2 - wa + 1.0) / den;

  // One causal pass over x[0 … n−1] into out, OpenSim's start-up: out[0..2] = x[0..2].
  auto pass = [&](const Eigen::VectorXd& x, Eigen::VectorXd& out) {
    out.resize(n);
    for (Eigen::Index i = 0; i < 3; ++i) out(i) = x(i);
    for (Eigen::Index i = 3; i < n; ++i) {
      out(i) = a0 * (x(i) + x(i - 3)) + a1 * (x(i - 1) + x(i - 2)) - b1 * out(i - 1) - b2 * out(i - 2) -
               b3 * out(i - 3);
    }
  };
  Eigen::MatrixXd result(n, y.cols());
  Eigen::VectorXd forward, backward;
  for (Eigen::Index j = 0; j < y.cols(); ++j) {
    pass(y.col(j), forward);
    const Eigen::VectorXd reversed = forward.reverse();
    pass(reversed, backward);
    result.col(j) = backward.reverse();
  }
  return result;
}

/// Zero-phase low-pass of columns sampled at `sample_rate_hz` (OpenSim's filter, with or without its
/// padding). The output has the input's rows: padding is removed after filtering.
/// @throws std::invalid_argument as `opensim_lowpass_iir` (after padding), or if the sample rate is
///         not finite and positive.
inline Eigen::MatrixXd lowpass_filter_at_rate(const Eigen::MatrixXd& y, double sample_rate_hz,
                                              double cutoff_hz,
                                              Padding padding = Padding::kOddReflectionHalf) {
  require(std::isfinite(sample_rate_hz) && sample_rate_hz > 0.0, "lowpass_filter_at_rate: sample rate ",
          sample_rate_hz, " Hz is not finite and positive");
  const Eigen::Index pad = padding == Padding::kOddReflectionHalf ? y.rows() / 2 : 0;
  detail::check_samples(y, y.rows(), "lowpass_filter_at_rate");
  const Eigen::MatrixXd filtered =
      opensim_lowpass_iir(pad_odd_reflection(y, pad), 1.0 / sample_rate_hz, cutoff_hz);
  return filtered.middleRows(pad, y.rows());
}

/// Zero-phase low-pass of columns sampled at times `t`, which must be uniform (`uniform_step`); the
/// step used is the mean step.
/// @throws std::invalid_argument naming the first non-uniform sample, and as `lowpass_filter_at_rate`.
inline Eigen::MatrixXd lowpass_filter(const Eigen::VectorXd& t, const Eigen::MatrixXd& y, double cutoff_hz,
                                      Padding padding = Padding::kOddReflectionHalf) {
  const double dt = uniform_step(t);
  detail::check_samples(y, t.size(), "lowpass_filter");
  return lowpass_filter_at_rate(y, 1.0 / dt, cutoff_hz, padding);
}

/// A table on a uniform time grid.
struct UniformTable {
  Eigen::VectorXd times;  ///< seconds, t_first + k·dt (accumulated as OpenSim does)
  Eigen::MatrixXd values;
  double dt = 0.0;  ///< seconds
};

/// OpenSim's Storage::resample: quintic interpolating GCV splines of every column evaluated on the
/// grid x = t_first, x += dt while x ≤ t_last (the sum accumulated, as GCVSplineSet::constructStorage
/// does, so the grid and its length match OpenSim's). dt is enlarged to span/100000 if the grid would
/// have more rows than that (Storage::MAX_RESAMPLE_SIZE).
/// @throws std::invalid_argument if dt is not finite and positive, and as `GcvSpline` (t strictly
///         increasing, at least 6 samples, finite values).
inline UniformTable resample_uniform(const Eigen::VectorXd& t, const Eigen::MatrixXd& y, double dt) {
  require(std::isfinite(dt) && dt > 0.0, "resample_uniform: dt = ", dt, " s is not finite and positive");
  const GcvSpline spline(t, y, GcvSplineOptions::interpolating(5));
  const double first = t(0), last = t(t.size() - 1);
  constexpr double kMaxRows = 100000.0;
  if ((last - first) / dt > kMaxRows) dt = (last - first) / kMaxRows;
  std::vector<double> grid;
  for (double x = first; x <= last; x += dt) grid.push_back(x);
  UniformTable out;
  out.dt = dt;
  out.times = Eigen::Map<const Eigen::VectorXd>(grid.data(), static_cast<Eigen::Index>(grid.size()));
  out.values = spline.evaluate(out.times, 0);
  return out;
}

/// The coordinates as OpenSim's InverseDynamicsTool filters them before differentiating.
struct OpenSimFilteredTable {
  Eigen::VectorXd times;   ///< padded (and resampled) times, seconds; uniform with step `dt`
  Eigen::MatrixXd values;  ///< filtered values, same units as the input
  double dt = 0.0;         ///< the filter's sample interval T = smallest padded time step, seconds
  Eigen::Index pad = 0;    ///< rows added at each end before resampling (n/2)
  bool resampled = false;  ///< whether the padded table was resampled (non-uniform beyond ε)
};

/// The InverseDynamicsTool's coordinate filtering, step for step (see the header comment): pad n/2 rows
/// by point reflection, time column included; resample at the smallest step with quintic interpolating
/// splines if the steps differ by more than the machine epsilon; 3rd-order Butterworth forward and
/// backward at T = that step. The ID tool then fits `GcvSpline(times, values,
/// GcvSplineOptions::interpolating(5))` and evaluates q, q̇, q̈ at the rows `opensim_tool_frames`
/// selects.
/// @throws std::invalid_argument if t has fewer than 4 samples or is not strictly increasing, y is not
///         finite or has the wrong row count, or the cutoff is not in (0, Nyquist of the smallest step).
inline OpenSimFilteredTable opensim_filter_coordinates(const Eigen::VectorXd& t, const Eigen::MatrixXd& y,
                                                       double cutoff_hz) {
  detail::check_knots(t, 4, "opensim_filter_coordinates");
  detail::check_samples(y, t.size(), "opensim_filter_coordinates");
  OpenSimFilteredTable out;
  out.pad = t.size() / 2;
  const Eigen::VectorXd padded_t = pad_odd_reflection(t, out.pad);
  Eigen::MatrixXd padded_y = pad_odd_reflection(y, out.pad);
  const Eigen::Index n = padded_t.size();
  double dt_min = std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 1; i < n; ++i) dt_min = std::min(dt_min, padded_t(i) - padded_t(i - 1));
  const double dt_avg = (padded_t(n - 1) - padded_t(0)) / static_cast<double>(n - 1);
  if (dt_avg - dt_min > std::numeric_limits<double>::epsilon()) {
    UniformTable grid = resample_uniform(padded_t, padded_y, dt_min);
    out.times = std::move(grid.times);
    padded_y = std::move(grid.values);
    dt_min = grid.dt;
    out.resampled = true;
  } else {
    out.times = padded_t;
  }
  out.dt = dt_min;
  out.values = opensim_lowpass_iir(padded_y, dt_min, cutoff_hz);
  return out;
}

/// The rows an OpenSim tool (InverseDynamicsTool) reports for the time range [t_begin, t_end] of a
/// table with times `times`: from Storage::findIndex(max(t_first, t_begin)) to
/// Storage::findIndex(min(t_last, t_end)), inclusive, where findIndex(t) is the last row whose time is
/// ≤ t (0 if none). Returns {first, last}.
/// @throws std::invalid_argument if times is empty or t_begin > t_end.
inline std::pair<Eigen::Index, Eigen::Index> opensim_tool_frames(const Eigen::VectorXd& times, double t_begin,
                                                                 double t_end) {
  require(times.size() > 0, "opensim_tool_frames: no times");
  require(t_begin <= t_end, "opensim_tool_frames: t_begin = ", t_begin, " is after t_end = ", t_end);
  auto find_index = [&times](double tau) {
    Eigen::Index i = 0;
    while (i < times.size() && !(tau < times(i))) ++i;
    return std::max<Eigen::Index>(i - 1, 0);
  };
  const double start = std::max(times(0), t_begin);
  const double final_time = std::min(times(times.size() - 1), t_end);
  return {find_index(start), find_index(final_time)};
}

}  // namespace stance::signal
