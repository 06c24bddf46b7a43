#pragma once
/// Measured ground reactions at any time: the ExternalForces of an OpenSim ExternalLoads file, each on
/// its body, interpolated from the loads' data table (docs/design.md#files), as `ExternalWrench`es in
/// ground.
///
/// What OpenSim's ExternalForce does, and therefore what `GrfInterpolation::OpenSim` does: every
/// force, point and torque column is interpolated by GCVSpline(3, …) with the default error variance
/// 0 — a natural cubic interpolating spline — when the data have 4 or more rows, piecewise linearly
/// with 2 or 3 rows (`signal::opensim_external_force_spline`); the force and torque are expressed in
/// `force_expressed_in_body`, the point in `point_expressed_in_body`; without a point the force acts
/// at the body origin; the torque is a free torque. OpenSim evaluates its splines at any time,
/// continuing them past the data; here a time outside the data is an error unless it is within
/// `GroundReactionOptions::extrapolation_limit` of the data's ends.
///
/// stance applies forces, points and torques expressed in ground only: an ExternalForce whose force
/// or point is expressed in a body frame is rejected (OpenSim would move such a point with a
/// kinematics file, `external_loads_model_kinematics_file`, which stance does not do).
///
/// Gaps (NaN or infinite cells, which the storage reader accepts and counts in a warning) in a column
/// that an applied force uses are an error when the GroundReactions are built, naming the data file,
/// the column, the time and the data row, wherever they are, not only inside the analysed frames: the
/// natural cubic spline (OpenSim's interpolation) couples every sample through one global solve, so a
/// NaN anywhere would reach every interpolated value, and filling it (zero, a straight line) would
/// invent a measurement. Trim or fill gaps before the analysis, knowing what the plates saw; columns
/// that no applied force uses (an unused plate, a disabled force) may hold NaN. Empty cells and short
/// rows are the storage reader's errors (file:line:column).
///
/// Any sampling rate works: the data are interpolated at the times asked for, finer or coarser than
/// the kinematics (`mean_rate` says which, for summaries).
///
/// Needs pugixml (the ExternalLoads reader): use it through the `stance::osim` target.

#include "stance/algorithm/inverse_dynamics.hpp"
#include "stance/io/external_loads.hpp"
#include "stance/io/file_error.hpp"
#include "stance/io/storage.hpp"
#include "stance/model/model.hpp"
#include "stance/signal/cubic_spline_fit.hpp"
#include "stance/signal/gcv_spline.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

namespace stance::trial {

/// How ground reaction data are interpolated between their samples.
enum class GrfInterpolation {
  Linear,        ///< straight lines between samples
  NaturalCubic,  ///< natural cubic interpolating spline (`signal::CubicSplineFit`, natural ends)
  /// What OpenSim's ExternalForce does: natural cubic interpolating GCV spline for 4 or more samples,
  /// linear for 2–3 (`signal::opensim_external_force_spline`). For 4 or more samples it is the same
  /// spline as NaturalCubic, computed by another algorithm (they agree to rounding).
  OpenSim,
};

inline const char* to_string(GrfInterpolation interpolation) {
  switch (interpolation) {
    case GrfInterpolation::Linear: return "linear interpolation";
    case GrfInterpolation::NaturalCubic: return "natural cubic interpolating spline";
    case GrfInterpolation::OpenSim:
      return "OpenSim ExternalForce interpolation (GCVSpline degree 3, error variance 0: natural cubic "
             "interpolating spline)";
  }
  return "?";
}

struct GroundReactionOptions {
  GrfInterpolation interpolation = GrfInterpolation::OpenSim;
  /// Seconds. A time at most this far before the first or after the last data row is evaluated by
  /// continuing the interpolant (straight line with the end value and slope, as OpenSim's splines
  /// continue); farther is an error. 0 (default): only times inside the data.
  double extrapolation_limit = 0.0;
};

/// One applied ExternalForce: where it acts and which data columns drive it.
struct GroundReactionSource {
  std::string name;       ///< the ExternalForce's name
  std::string body_name;  ///< the body it is applied to
  int body = -1;          ///< that body's index in the model
  io::ExternalForceColumns columns;  ///< its columns in the data table
  /// The ExternalLoads file and where the `<ExternalForce>` element starts in it.
  io::FileLocation where;

  bool has_force() const { return columns.has_force(); }
  bool has_point() const { return columns.has_point(); }
  bool has_torque() const { return columns.has_torque(); }
};

/// The ground reactions of a trial, to be evaluated at any time inside the data. Immutable after
/// construction; evaluation is thread-safe.
class GroundReactions {
 public:
  /// @param loads  an ExternalLoads read with `io::read_external_loads`.
  /// @param data   its data table (`io::read_storage(loads.datafile)`): N, m, N·m.
  /// @param model  the model the forces act on (bodies are looked up by name).
  /// @throws io::FileError (file:line:column of the `<ExternalForce>` for problems of a force, the
  ///         data file for problems of the data) for: a body or frame that is not in the model
  ///         (`io::check_bodies`); a force or point expressed in a body frame; an identifier that is
  ///         not the prefix of exactly three columns (`io::resolve_columns`); a non-finite value in a
  ///         column a force uses (naming the column and the time); fewer than 2 data rows; times
  ///         that do not increase strictly.
  /// @throws std::invalid_argument for a negative or non-finite extrapolation limit.
  GroundReactions(const io::ExternalLoads& loads, const io::Table& data, const Model<double>& model,
                  GroundReactionOptions options = {})
      : loads_file_(loads.file), data_file_(data.file.empty() ? "<ground reaction table built in code>" : data.file),
        options_(options), time_tolerance_(io::time_tolerance(data.time)) {
    require(std::isfinite(options.extrapolation_limit) && options.extrapolation_limit >= 0.0,
            "GroundReactions: extrapolation limit ", options.extrapolation_limit, " s is not finite and non-negative");
    io::check_bodies(loads, model);
    const io::FileLocation data_where{data_file_, 0, 0};
    const Eigen::Index rows = data.rows();
    if (rows < 2)
      io::fail_at(data_where, "ground reaction data have ", rows, " row(s); at least 2 are needed to interpolate");
    if (data.values.rows() != rows || data.values.cols() != static_cast<Eigen::Index>(data.labels.size()))
      io::fail_at(data_where, "ground reaction table has ", data.values.rows(), " x ", data.values.cols(), " values for ",
                  rows, " times and ", data.labels.size(), " labels");
    for (Eigen::Index r = 0; r < rows; ++r) {
      const double t = data.time[static_cast<std::size_t>(r)];
      if (!std::isfinite(t) || (r > 0 && !(t > data.time[static_cast<std::size_t>(r - 1)])))
        io::fail_at(data_where, "ground reaction times must be finite and increase strictly: row ", r + 1, " has time ", t);
    }

    for (const io::ExternalForceSpec& spec : loads.forces) {
      const io::FileLocation at{spec.file, spec.line, spec.column};
      if (!spec.applies_force) {
        disabled_.push_back(spec.name);
        continue;
      }
      if (!spec.force_in_ground)
        io::fail_at(at, "ExternalForce '", spec.name, "': its force and torque are expressed in body '",
                    spec.force_expressed_in_body, "'; stance applies only forces expressed in ground");
      if (!spec.point_in_ground)
        io::fail_at(at, "ExternalForce '", spec.name, "': its point is expressed in body '", spec.point_expressed_in_body,
                    "'; stance applies only points expressed in ground (OpenSim moves such points with "
                    "<external_loads_model_kinematics_file>, which stance does not do)");
      GroundReactionSource source;
      source.name = spec.name;
      source.body_name = spec.applied_to_body;
      source.body = model.body_index(spec.applied_to_body);  // exists: check_bodies passed
      if (source.body == 0)
        io::fail_at(at, "ExternalForce '", spec.name, "' is applied to ground, which does not move: it would have "
                    "no effect on the model");
      source.columns = io::resolve_columns(spec, data);
      source.where = at;
      sources_.push_back(source);
    }

    // One interpolant over every column the sources use, 9 per source (force, point, torque; zeros for
    // components a source does not have), so that all columns share one factorization.
    times_ = Eigen::Map<const Eigen::VectorXd>(data.time.data(), rows);
    samples_ = Eigen::MatrixXd::Zero(rows, static_cast<Eigen::Index>(9 * sources_.size()));
    for (std::size_t k = 0; k < sources_.size(); ++k) {
      const io::ExternalForceColumns& c = sources_[k].columns;
      const std::array<const std::array<Eigen::Index, 3>*, 3> groups{{&c.force, &c.point, &c.torque}};
      for (std::size_t g = 0; g < 3; ++g) {
        if ((*groups[g])[0] < 0) continue;
        for (std::size_t axis = 0; axis < 3; ++axis) {
          const Eigen::Index column = (*groups[g])[axis];
          for (Eigen::Index r = 0; r < rows; ++r) {
            const double v = data.values(r, column);
            if (!std::isfinite(v))
              io::fail_at(data_where, "column '", data.labels[static_cast<std::size_t>(column)], "' (ExternalForce '",
                          sources_[k].name, "') is ", v, " at time ", data.time[static_cast<std::size_t>(r)], " (row ",
                          r + 1, "); the ground reactions must be finite wherever they are interpolated");
            samples_(r, static_cast<Eigen::Index>(9 * k + 3 * g + axis)) = v;
          }
        }
      }
    }
    if (sources_.empty()) return;
    switch (options_.interpolation) {
      case GrfInterpolation::Linear: break;
      case GrfInterpolation::NaturalCubic:
        cubic_.emplace(times_, samples_, signal::CubicEnd::kNatural, signal::OutOfRange::kExtrapolate);
        break;
      case GrfInterpolation::OpenSim:
        gcv_.emplace(signal::opensim_external_force_spline(times_, samples_, signal::OutOfRange::kExtrapolate));
        break;
    }
  }

  /// Reads the ExternalLoads file and its data file (the `<datafile>`, relative to the XML's folder).
  /// @throws io::FileError for either file (as `io::read_external_loads`, `io::read_storage` and the
  ///         constructor), and when the ExternalLoads names no data file.
  static GroundReactions read(const std::string& external_loads_file, const Model<double>& model,
                              GroundReactionOptions options = {}) {
    const io::ExternalLoads loads = io::read_external_loads(external_loads_file);
    if (loads.datafile.empty())
      io::fail_at(io::FileLocation{external_loads_file, 0, 0}, "<ExternalLoads> '", loads.name,
                  "' names no <datafile> with the ground reaction data");
    return GroundReactions(loads, io::read_storage(loads.datafile), model, options);
  }

  /// The applied ExternalForces, in file order.
  const std::vector<GroundReactionSource>& sources() const { return sources_; }
  std::size_t size() const { return sources_.size(); }
  /// Names of the ExternalForces that are disabled in the file (isDisabled / appliesForce false):
  /// read, not applied, as OpenSim does.
  const std::vector<std::string>& disabled() const { return disabled_; }
  GrfInterpolation interpolation() const { return options_.interpolation; }
  const GroundReactionOptions& options() const { return options_; }
  const std::string& loads_file() const { return loads_file_; }
  const std::string& data_file() const { return data_file_; }
  /// Time range of the data (s).
  double first_time() const { return times_(0); }
  double last_time() const { return times_(times_.size() - 1); }
  /// Number of data rows.
  Eigen::Index rows() const { return times_.size(); }
  /// Mean sampling rate of the data (Hz): (rows − 1) / (last − first time).
  double mean_rate() const { return static_cast<double>(rows() - 1) / (last_time() - first_time()); }

  /// Whether `t` can be evaluated: inside the data, or within the extrapolation limit of its ends.
  /// Within `extrapolation_limit` of the data's ends, or within the rounding of printed times
  /// (io::time_tolerance), whichever is larger.
  bool covers(double t) const {
    const double slack = std::max(options_.extrapolation_limit, time_tolerance_);
    return std::isfinite(t) && t >= first_time() - slack && t <= last_time() + slack;
  }

  /// The wrench of source k at time t (s): force (N) at the point (m) plus the free torque (N·m), in
  /// ground, on the source's body. Without a point the force acts at the body origin; without a
  /// force or torque column, that part is zero.
  /// @throws io::FileError naming the data file, its time range and t when `covers(t)` is false.
  /// @throws std::invalid_argument for k out of range.
  ExternalWrench<double> wrench(std::size_t k, double t) const {
    require(k < sources_.size(), "GroundReactions::wrench: source ", k, " out of range (", sources_.size(), " sources)");
    check_time(t);
    ExternalWrench<double> w;
    fill(k, interpolate(t, k), w);
    return w;
  }

  /// Every source's wrench at time t, in `sources()` order, written to `out` (resized).
  /// @throws io::FileError as `wrench`.
  void evaluate(double t, std::vector<ExternalWrench<double>>& out) const {
    check_time(t);
    out.resize(sources_.size());
    if (sources_.empty()) return;
    const Eigen::RowVectorXd row = interpolate_all(t);
    for (std::size_t k = 0; k < sources_.size(); ++k) fill(k, row.segment(static_cast<Eigen::Index>(9 * k), 9), out[k]);
  }

  std::vector<ExternalWrench<double>> at(double t) const {
    std::vector<ExternalWrench<double>> out;
    evaluate(t, out);
    return out;
  }

 private:
  void check_time(double t) const {
    if (covers(t)) return;
    if (options_.extrapolation_limit > 0.0)
      io::fail_at(io::FileLocation{data_file_, 0, 0}, "time ", io::detail::format_time(t),
                  " s is outside the ground reaction data's time range [", io::detail::format_time(first_time()), ", ",
                  io::detail::format_time(last_time()), "] s by more than the extrapolation limit ",
                  options_.extrapolation_limit, " s (ExternalLoads ", loads_file_, ")");
    io::fail_at(io::FileLocation{data_file_, 0, 0}, "time ", io::detail::format_time(t),
                " s is outside the ground reaction data's time range [", io::detail::format_time(first_time()), ", ",
                io::detail::format_time(last_time()), "] s (ExternalLoads ", loads_file_, ")");
  }

  /// Piecewise linear value of every column at t, the end segments continued past the data.
  Eigen::RowVectorXd linear(double t) const {
    const Eigen::Index n = times_.size();
    const double* begin = times_.data();
    Eigen::Index i = static_cast<Eigen::Index>(std::upper_bound(begin, begin + n, t) - begin) - 1;
    i = std::clamp<Eigen::Index>(i, 0, n - 2);
    const double s = (t - times_(i)) / (times_(i + 1) - times_(i));
    return (1.0 - s) * samples_.row(i) + s * samples_.row(i + 1);
  }

  Eigen::RowVectorXd interpolate_all(double t) const {
    if (cubic_) return cubic_->evaluate(t);
    if (gcv_) return gcv_->evaluate(t);
    return linear(t);
  }

  Eigen::Matrix<double, 9, 1> interpolate(double t, std::size_t k) const {
    Eigen::Matrix<double, 9, 1> out;
    if (options_.interpolation == GrfInterpolation::Linear) {
      out = linear(t).segment(static_cast<Eigen::Index>(9 * k), 9).transpose();
      return out;
    }
    for (Eigen::Index j = 0; j < 9; ++j) {
      const Eigen::Index column = static_cast<Eigen::Index>(9 * k) + j;
      out(j) = cubic_ ? cubic_->value(t, column) : gcv_->value(t, column);
    }
    return out;
  }

  template <class V> void fill(std::size_t k, const V& values, ExternalWrench<double>& w) const {
    const GroundReactionSource& s = sources_[k];
    w.body = s.body;
    w.force_G = Eigen::Vector3d(values(0), values(1), values(2));
    w.p_GoP_G = Eigen::Vector3d(values(3), values(4), values(5));
    w.torque_G = Eigen::Vector3d(values(6), values(7), values(8));
    w.at_body_origin = !s.has_point();
  }

  std::string loads_file_, data_file_;
  GroundReactionOptions options_;
  double time_tolerance_ = 0.0;  ///< io::time_tolerance of the data's times (s)
  std::vector<GroundReactionSource> sources_;
  std::vector<std::string> disabled_;
  Eigen::VectorXd times_;
  Eigen::MatrixXd samples_;  ///< rows × 9·sources: per source force xyz, point xyz, torque xyz
  std::optional<signal::CubicSplineFit> cubic_;
  std::optional<signal::GcvSpline> gcv_;
};

}  // namespace stance::trial
