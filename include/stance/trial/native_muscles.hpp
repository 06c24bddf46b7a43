#pragma once
/// Muscles as contributors of an induced acceleration analysis, computed by stance alone
/// (docs/muscles.md#muscles-in-the-iaa): every muscle of an .osim file applies its tension T along its
/// own path, τ_m = T·g(q), with g the path's unit-tension generalized force on every mobility
/// (muscle/path_kinematics.hpp; wrapping over the model's wrap objects as OpenSim 4.5 and later,
/// muscle/path_wrapping.hpp) and T from the muscle's force model (muscle/muscle_model.hpp).
///
/// As OpenSim's InducedAccelerations, a muscle's own column is computed with u = 0, so its path does
/// not lengthen (L̇ = 0), while `total` has the measured u. The two tensions differ only for a
/// rigid-tendon Millard muscle, whose force depends on its fiber velocity. OpenSim puts that part in
/// `total` only, so that its contributions do not add up to its total; stance gives it a column of its
/// own, `rigid_tendon_velocity` (the sum over those muscles of (T(L̇) − T(0))·g), so superposition
/// still holds and the size of the gap is in the outputs.
///
/// Where the tensions come from (`TensionSource`):
///  - the muscle states of the states table the kinematics were read from: the fiber length (and, for
///    a rigid tendon, the activation) by column name in every labelling OpenSim writes
///    (io::muscle_state_columns). A missing column is an error naming the muscles and the labels
///    accepted, unless `MuscleDefaults::OpenSim` asks for OpenSim's fallback (the state's default
///    value, reported by `warnings()`). A non-finite state, or a fiber length that is not positive,
///    is an error naming the file, the line, the column and the time;
///  - a table of muscle forces (N): a Static Optimization `_StaticOptimization_force.sto` or a CMC
///    `_Actuation_force.sto`, one column per muscle, interpolated linearly at the frame times;
///  - 1 N for every muscle (OpenSim's compute_potentials_only).
/// A muscle that does not apply force in its file (<appliesForce>false, <isDisabled>true) keeps its
/// column, with zero tension, as OpenSim keeps it among the actuators.
///
/// Needs pugixml (through io/osim.hpp): use it through the `stance::osim` target.

#include "stance/algorithm/kinematics.hpp"
#include "stance/io/osim.hpp"
#include "stance/io/storage.hpp"
#include "stance/muscle/muscle_model.hpp"
#include "stance/muscle/path_kinematics.hpp"
#include "stance/muscle/path_wrapping.hpp"
#include "stance/trial/analyze.hpp"
#include "stance/trial/kinematics.hpp"
#include "stance/trial/muscles.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cstddef>
#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace stance::trial {

/// What to do when a states table lacks a muscle state column.
enum class MuscleDefaults {
  Refuse,  ///< an error naming the muscles and the columns (default)
  OpenSim, ///< the state's default value, as OpenSim's AnalyzeTool (it warns "Assuming its default value")
};

enum class TensionSource {
  None,        ///< not chosen yet: no tensions, so no contributor columns
  States,      ///< from the muscle states through each muscle's force model
  ForceTable,  ///< from a table of muscle forces
  Unit,        ///< 1 N each (compute_potentials_only)
};

inline const char* to_string(TensionSource s) {
  switch (s) {
    case TensionSource::States: return "muscle states";
    case TensionSource::ForceTable: return "a muscle force table";
    case TensionSource::Unit: return "1 N each (potentials)";
    case TensionSource::None: break;
  }
  return "none";
}

/// The column of the rigid-tendon muscles' velocity-dependent force (see the top of this file).
inline const char* const kRigidTendonVelocityColumn = "rigid_tendon_velocity";

class NativeMuscles {
 public:
  /// Every muscle of `osim` (OsimModel::muscles, ForceSet order) whose force model stance has; the
  /// others are listed by `unsupported()`. `osim` must outlive this object.
  explicit NativeMuscles(const io::OsimModel& osim) : osim_(&osim), couplers_(muscle::resolve_couplers(osim.model, osim.couplers)) {
    for (std::size_t i = 0; i < osim.muscles.size(); ++i) {
      const io::OsimMuscle& m = osim.muscles[i];
      if (!m.force) {
        unsupported_.push_back(m.kind + " '" + m.name + "'");
        continue;
      }
      Entry e;
      e.muscle = i;
      e.rigid = muscle::needs_activation(m.force->model);
      e.support = support(osim, m.path);
      any_rigid_ = any_rigid_ || e.rigid;
      entries_.push_back(e);
      names_.push_back(m.name);
      capacity_ = std::max(capacity_, static_cast<int>(m.path.points.size() + 2 * m.path.wraps.size()));
    }
  }

  const io::OsimModel& osim() const { return *osim_; }
  const Model<double>& model() const { return osim_->model; }
  /// The muscles stance computes, in ForceSet order.
  const std::vector<std::string>& names() const { return names_; }
  std::size_t size() const { return names_.size(); }
  /// "<kind> '<name>'" of each muscle whose force model stance does not have.
  const std::vector<std::string>& unsupported() const { return unsupported_; }
  TensionSource source() const { return source_; }
  /// Whether a rigid-tendon muscle takes its tension from the states (then `rigid_tendon_velocity`
  /// is a column).
  bool has_velocity_column() const {
    return source_ == TensionSource::States && any_rigid_;
  }
  /// The contributor columns: the muscles, then `rigid_tendon_velocity` when `has_velocity_column`.
  std::vector<std::string> column_names() const {
    std::vector<std::string> c = names_;
    if (has_velocity_column()) c.push_back(kRigidTendonVelocityColumn);
    return c;
  }
  /// Defaults used for missing state columns (MuscleDefaults::OpenSim), one line per state.
  const std::vector<std::string>& warnings() const { return warnings_; }

  /// Whether `states` has at least one muscle state column of these muscles.
  bool has_muscle_states(const io::Table& states) const {
    for (const Entry& e : entries_) {
      const std::string& name = osim_->muscles[e.muscle].name;
      if (!io::muscle_state_columns(states, name, "fiber_length").empty() ||
          !io::muscle_state_columns(states, name, "activation").empty())
        return true;
    }
    return false;
  }

  /// Tensions from the muscle states of `states`, the table the kinematics are read from (row r of
  /// the kinematics is row r of the table).
  /// @throws io::FileError naming the file: missing state columns (all of them in one message) unless
  ///         `defaults` is OpenSim; a state matched by two columns; a non-finite state or a fiber
  ///         length that is not positive (naming the line, the column and the time).
  void use_states(const io::Table& states, MuscleDefaults defaults = MuscleDefaults::Refuse) {
    const io::FileLocation where = io::detail::table_location(states.file, states.name);
    std::vector<std::string> missing;
    warnings_.clear();
    std::size_t defaulted = 0;
    for (Entry& e : entries_) {
      const io::OsimMuscle& m = osim_->muscles[e.muscle];
      const bool fiber = muscle::needs_fiber_length(m.force->model);
      const std::string state = fiber ? "fiber_length" : "activation";
      const std::vector<Eigen::Index> found = io::muscle_state_columns(states, m.name, state);
      if (found.size() > 1) (void)io::find_muscle_state_column(states, m.name, state);  // throws naming the columns
      Eigen::Index& column = fiber ? e.fiber_length_column : e.activation_column;
      column = found.empty() ? -1 : found[0];
      (fiber ? e.activation_column : e.fiber_length_column) = -1;
      if (column >= 0) {
        check_state_values(states, column, m.name, state, fiber);
        continue;
      }
      if (defaults == MuscleDefaults::Refuse) {
        missing.push_back(m.name + "." + state);
      } else {
        ++defaulted;
        warnings_.push_back(stance::detail::concat("muscle '", m.name, "': no ", state, " column in ", where.file, "; OpenSim's default ",
                                                   fiber ? m.force->default_fiber_length : m.force->default_activation,
                                                   fiber ? " m" : "", " used in every frame (--muscle-defaults opensim)"));
      }
    }
    if (!missing.empty()) {
      const std::string list = first_quoted(missing);
      io::fail_at(where, missing.size(), " of the ", entries_.size(),
                  " muscle states needed are not in the table (", list,
                  "; labels accepted: '<muscle>.<state>', '/forceset/<muscle>/<state>', '<muscle>/<state>'): the muscle "
                  "forces come from these states. Give a states table that has them (e.g. CMC's _states.sto), give the "
                  "forces with --muscle-forces, or use OpenSim's default states with --muscle-defaults opensim");
    }
    states_ = &states;
    force_table_ = nullptr;
    source_ = TensionSource::States;
    description_ = stance::detail::concat("muscle tensions from the muscle states of ", where.file, " through each muscle's force model",
                                          defaulted > 0 ? stance::detail::concat(" (", defaulted, " state(s) missing: OpenSim's defaults)")
                                                        : std::string());
  }

  /// Tensions (N) from a table with one column per muscle (a Static Optimization or CMC force file),
  /// interpolated linearly at the frame times.
  /// @throws io::FileError naming the file: a muscle without a column (all of them in one message), a
  ///         non-finite value in a muscle's column.
  void use_force_table(const io::Table& forces) {
    const io::FileLocation where = io::detail::table_location(forces.file, forces.name);
    std::vector<std::string> missing;
    for (Entry& e : entries_) {
      const std::string& name = osim_->muscles[e.muscle].name;
      e.force_column = forces.has(name) ? forces.column(name) : -1;
      if (e.force_column < 0) {
        missing.push_back(name);
        continue;
      }
      for (Eigen::Index r = 0; r < forces.rows(); ++r)
        if (!std::isfinite(forces.values(r, e.force_column)))
          io::fail_at(io::FileLocation{where.file, forces.data_first_line + static_cast<int>(r), 0}, "muscle force '", name,
                      "' at t = ", io::detail::format_time(forces.time[static_cast<std::size_t>(r)]), " s is not finite");
    }
    if (!missing.empty()) {
      const std::string list = first_quoted(missing);
      io::fail_at(where, missing.size(), " of the ", entries_.size(), " muscles of model '", model().name(),
                  "' have no column in the muscle force table (", list, ")");
    }
    force_table_ = &forces;
    states_ = nullptr;
    source_ = TensionSource::ForceTable;
    description_ = "muscle tensions from the force table " + where.file + ", interpolated linearly at the frame times";
  }

  /// 1 N for every muscle (OpenSim's compute_potentials_only).
  void use_unit_tension() {
    states_ = nullptr;
    force_table_ = nullptr;
    source_ = TensionSource::Unit;
    description_ = "muscle tensions of 1 N each (compute_potentials_only: muscle potentials)";
  }

  const std::string& description() const { return description_; }

  /// OpenSim's cylinder wrap of 4.5 and later (default), or of 4.0 (muscle::CylinderAlgorithm), to
  /// compare with outputs of older OpenSim versions.
  void set_wrap_algorithm(muscle::CylinderAlgorithm algorithm) { wrap_algorithm_ = algorithm; }
  muscle::CylinderAlgorithm wrap_algorithm() const { return wrap_algorithm_; }

  /// One frame's muscle quantities, with its own workspaces (one per thread).
  class Evaluator {
   public:
    explicit Evaluator(const NativeMuscles& muscles)
        : m_(&muscles), data_(muscles.model()), ws_(muscles.model(), std::max(muscles.capacity_, 2)),
          G_(Eigen::MatrixXd::Zero(muscles.model().nv(), static_cast<Eigen::Index>(muscles.size()))),
          c_(Eigen::VectorXd::Zero(muscles.model().nv())),
          length_(Eigen::VectorXd::Zero(static_cast<Eigen::Index>(muscles.size()))), speed_(length_), tension_(length_),
          own_tension_(length_) {
      for (const Entry& e : muscles.entries_) wrap_.emplace_back(muscles.osim_->muscles[e.muscle].path);
    }

    /// Lengths, lengthening speeds, tensions and unit-tension generalized forces of every muscle at
    /// (q, u), time t (s), row `row` of the kinematics (which reads the states; no tension source:
    /// zero tensions).
    /// @throws std::invalid_argument naming the muscle when its path or force cannot be evaluated
    ///         (fewer than two active points, a fiber length the force model refuses).
    void evaluate(const Eigen::VectorXd& q, const Eigen::VectorXd& u, double t, Eigen::Index row) {
      const Model<double>& model = m_->model();
      model.check_coordinates(u, "NativeMuscles::Evaluator::evaluate", "u");
      // Poses only: the paths need no velocities, since L̇ comes from g below.
      forward_kinematics(model, data_, q);
      for (std::size_t i = 0; i < m_->entries_.size(); ++i) {
        const Entry& e = m_->entries_[i];
        const Eigen::Index k = static_cast<Eigen::Index>(i);
        try {
          const io::OsimMuscle& muscle = m_->osim_->muscles[e.muscle];
          length_(k) = muscle::compute_path(model, data_, muscle.path, m_->osim_->wrap_objects, q, ws_, wrap_[i],
                                              m_->wrap_algorithm_);
          // g is zero outside the path's support (the rest of the column stays as constructed).
          double* g = G_.col(k).data();
          for (int v : e.support.mobilities) g[v] = 0.0;
          muscle::add_generalized_force(model, data_, ws_, 1.0, G_.col(k), e.support);
          // L̇ = −g·u: OpenSim's lengthening speed (moving points' velocities from ∂p/∂q at the raw q,
          // wrap points fixed in their bodies) obeys the moment-arm identity exactly, and the dot
          // product costs a fraction of muscle::lengthening_speed (docs/muscles.md#force).
          speed_(k) = -G_.col(k).dot(u);
        } catch (const std::invalid_argument& error) {
          fail(e.muscle, t, error);
        }
      }
      // The tensions in a loop of their own: the force models' divisions, roots and exponentials of
      // successive muscles then overlap.
      std::pair<Eigen::Index, double> at{0, 0.0};
      if (m_->source_ == TensionSource::ForceTable) at = io::interpolation_at(*m_->force_table_, t, "muscle forces");
      for (std::size_t i = 0; i < m_->entries_.size(); ++i) {
        const Entry& e = m_->entries_[i];
        const io::OsimMuscle& muscle = m_->osim_->muscles[e.muscle];
        const Eigen::Index k = static_cast<Eigen::Index>(i);
        try {
          double total = 0.0, own = 0.0;
          if (muscle.applies_force) switch (m_->source_) {
              case TensionSource::States: {
                const double a = state(e.activation_column, row, muscle.force->default_activation);
                const double l = state(e.fiber_length_column, row, muscle.force->default_fiber_length);
                total = muscle::tendon_force(muscle.force->model, length_(k), speed_(k), a, l);
                own = e.rigid ? muscle::tendon_force(muscle.force->model, length_(k), 0.0, a, l) : total;
                break;
              }
              case TensionSource::ForceTable: own = total = io::interpolate(*m_->force_table_, at, e.force_column); break;
              case TensionSource::Unit: own = total = 1.0; break;
              case TensionSource::None: break;
            }
          tension_(k) = total;
          own_tension_(k) = own;
        } catch (const std::invalid_argument& error) {
          fail(e.muscle, t, error);
        }
      }
    }

    /// Path lengths L (m), lengthening speeds L̇ (m/s) at the measured u, and tendon forces (N) at the
    /// measured u (what OpenSim's Actuation_force reports), per muscle.
    const Eigen::VectorXd& lengths() const { return length_; }
    const Eigen::VectorXd& lengthening_speeds() const { return speed_; }
    const Eigen::VectorXd& tensions() const { return tension_; }
    /// g of each muscle (nv × muscles), the generalized force of 1 N along its path.
    const Eigen::MatrixXd& unit_forces() const { return G_; }

    /// The contributor columns (nv × column_names().size()): each muscle's own tension × g, then the
    /// rigid tendons' velocity-dependent part when NativeMuscles::has_velocity_column. Writes every
    /// entry of F.
    void columns(Eigen::Ref<Eigen::MatrixXd> F) const {
      F.setZero();
      support_columns(F);
    }

    /// The same columns written on each muscle's support only (the velocity column is added to):
    /// with F zero on entry, as ExtraColumns gives it, the same F as `columns`.
    void support_columns(Eigen::Ref<Eigen::MatrixXd> F) const {
      const Eigen::Index n = static_cast<Eigen::Index>(m_->size());
      for (Eigen::Index k = 0; k < n; ++k) {
        const std::vector<int>& support = m_->entries_[static_cast<std::size_t>(k)].support.mobilities;
        const double T = own_tension_(k);
        for (int v : support) F(v, k) = T * G_(v, k);
      }
      if (m_->has_velocity_column())
        for (Eigen::Index k = 0; k < n; ++k) {
          if (tension_(k) == own_tension_(k)) continue;
          const std::vector<int>& support = m_->entries_[static_cast<std::size_t>(k)].support.mobilities;
          const double dT = tension_(k) - own_tension_(k);
          for (int v : support) F(v, n) += dT * G_(v, k);
        }
    }

    /// MuscleAnalysis' moment arm of muscle `k` about coordinate `coordinate` (m, or m/m), c_kᵀ g with
    /// the model's couplers, at the q of the last `evaluate`.
    double moment_arm(Eigen::Index k, int coordinate, const Eigen::VectorXd& q) {
      return muscle::moment_arm(m_->couplers_, q, G_.col(k), coordinate, c_);
    }

   private:
    [[noreturn]] void fail(std::size_t muscle, double t, const std::invalid_argument& error) const {
      throw std::invalid_argument(stance::detail::concat("muscle '", m_->osim_->muscles[muscle].name, "' at t = ",
                                                         io::detail::format_time(t), " s: ", error.what()));
    }

    double state(Eigen::Index column, Eigen::Index row, double fallback) const {
      if (column < 0) return fallback;
      return m_->states_->values(row, column);
    }

    const NativeMuscles* m_;
    Data<double> data_;
    muscle::PathWorkspace<double> ws_;
    std::vector<muscle::WrapWorkspace<double>> wrap_;  ///< per muscle (its wraps' state)
    Eigen::MatrixXd G_;
    Eigen::VectorXd c_, length_, speed_, tension_, own_tension_;
  };

  /// The contributor columns for `analyze_trial`, reading q and u from `kinematics` (which must
  /// outlive the analysis and, with tensions from the states, hold the same rows as the states table):
  /// one per muscle, or the columns `selection` makes of them (trial/muscles.hpp: chosen muscles,
  /// groups, "other_muscles"), then `rigid_tendon_velocity` when has_velocity_column().
  /// @throws std::invalid_argument when no tension source was chosen, the states table's times are
  ///         not the kinematics', or the selection names a muscle the model lacks (muscle_columns).
  ExtraColumns extra(const TrialKinematics& kinematics, const MuscleSelection& selection = {}) const {
    require(source_ != TensionSource::None, "NativeMuscles::extra: choose the tensions first (use_states, use_force_table, use_unit_tension)");
    if (source_ == TensionSource::States) {
      bool same = states_->time.size() == kinematics.time.size();
      for (std::size_t r = 0; same && r < kinematics.time.size(); ++r) same = states_->time[r] == kinematics.time[r];
      require(same, "NativeMuscles: the muscle states (", states_->file, ") and the kinematics (", kinematics.file,
              ") must be the same rows: the states give each frame's muscle states");
    }
    const bool grouped = !selection.muscles.empty() || !selection.groups.empty();
    auto columns = std::make_shared<const MuscleColumns>(
        muscle_columns(names_, selection, [this](const std::string& muscle, const std::string& column) {
          require(false, "muscle contributors: model '", model().name(), "' has no muscle '", muscle, "' (column '", column, "')");
        }));
    ExtraColumns extra;
    extra.names = columns->names;
    if (has_velocity_column()) extra.names.push_back(kRigidTendonVelocityColumn);
    const NativeMuscles* self = this;
    const TrialKinematics* k = &kinematics;
    extra.make_forces = [self, k, columns, grouped]() -> ExtraColumns::Forces {
      struct Work {
        Evaluator evaluator;
        Eigen::VectorXd q, u;
        Eigen::MatrixXd per_muscle;  ///< n × column_names() when grouped
      };
      const Eigen::Index n = self->model().nv();
      auto w = std::make_shared<Work>(Work{Evaluator(*self), Eigen::VectorXd(self->model().nq()), Eigen::VectorXd(n),
                                           Eigen::MatrixXd::Zero(n, grouped ? static_cast<Eigen::Index>(self->column_names().size()) : 0)});
      return [w, k, columns, grouped, self](double t, Eigen::Index row, Eigen::Ref<Eigen::MatrixXd> F) {
        w->q = k->q.row(row).transpose();
        w->u = k->u.row(row).transpose();
        w->evaluator.evaluate(w->q, w->u, t, row);
        if (!grouped) {
          w->evaluator.support_columns(F);  // F is zero on entry
          return;
        }
        w->evaluator.columns(w->per_muscle);
        for (std::size_t j = 0; j < columns->members.size(); ++j)
          for (std::size_t m : columns->members[j]) F.col(static_cast<Eigen::Index>(j)) += w->per_muscle.col(static_cast<Eigen::Index>(m));
        if (self->has_velocity_column()) F.col(F.cols() - 1) = w->per_muscle.col(w->per_muscle.cols() - 1);
      };
    };
    return extra;
  }

 private:
  struct Entry {
    std::size_t muscle = 0;  ///< index into OsimModel::muscles
    bool rigid = false;      ///< reads activation and L̇, not the fiber length
    Eigen::Index activation_column = -1, fiber_length_column = -1, force_column = -1;
    muscle::PathSupport support;  ///< where the path's g can be nonzero
  };

  /// The support of `path`: the bodies of all its points (active or not) and of its wrap objects,
  /// and its moving points' coordinates.
  static muscle::PathSupport support(const io::OsimModel& osim, const muscle::GeometryPath& path) {
    std::vector<int> bodies, coordinates;
    for (const muscle::PathPoint& p : path.points) {
      bodies.push_back(p.body);
      if (p.kind == muscle::PathPointKind::Moving && p.coordinate >= 0) coordinates.push_back(p.coordinate);
    }
    for (const muscle::PathWrap& w : path.wraps)
      if (w.wrap_object >= 0 && static_cast<std::size_t>(w.wrap_object) < osim.wrap_objects.size() &&
          osim.wrap_objects[static_cast<std::size_t>(w.wrap_object)].body_index >= 0)  // else evaluate refuses the wrap
        bodies.push_back(osim.wrap_objects[static_cast<std::size_t>(w.wrap_object)].body_index);
    return muscle::path_support(osim.model, bodies, coordinates);
  }

  /// The first 8 of `names`, quoted and comma-separated, "…" after them when there are more.
  static std::string first_quoted(const std::vector<std::string>& names) {
    constexpr std::size_t kShown = 8;
    const std::vector<std::string> shown(names.begin(), names.begin() + static_cast<std::ptrdiff_t>(std::min(names.size(), kShown)));
    return io::detail::quoted_list(shown) + (names.size() > kShown ? ", …" : "");
  }

  static void check_state_values(const io::Table& states, Eigen::Index column, const std::string& muscle, const std::string& state,
                                 bool positive) {
    for (Eigen::Index r = 0; r < states.rows(); ++r) {
      const double v = states.values(r, column);
      if (std::isfinite(v) && (!positive || v > 0.0)) continue;
      io::fail_at(io::FileLocation{states.file, states.data_first_line + static_cast<int>(r), 0}, "muscle '", muscle, "': ", state,
                  " (column '", states.labels[static_cast<std::size_t>(column)], "') at t = ",
                  io::detail::format_time(states.time[static_cast<std::size_t>(r)]), " s is ", v,
                  positive ? ": a fiber length must be a positive number of metres" : ": not a number");
    }
  }

  const io::OsimModel* osim_;
  std::vector<muscle::CouplerIndices> couplers_;
  std::vector<Entry> entries_;
  std::vector<std::string> names_, unsupported_, warnings_;
  int capacity_ = 2;
  bool any_rigid_ = false;  ///< a muscle reads activation and L̇ (a rigid-tendon Millard muscle)
  TensionSource source_ = TensionSource::None;
  const io::Table* states_ = nullptr;
  const io::Table* force_table_ = nullptr;
  std::string description_ = "no muscle tensions";
  muscle::CylinderAlgorithm wrap_algorithm_ = muscle::CylinderAlgorithm::OpenSim45;
};

/// Per-frame muscle tables of the frames `rows` of `kinematics`, as OpenSim's analyses write them:
/// tendon forces (N, Actuation_force), path lengths (m, MuscleAnalysis Length) and, for each
/// coordinate of `coordinates`, the moment arms (m or m/m, MuscleAnalysis MomentArm_<coordinate>).
struct MuscleTables {
  io::Table forces, lengths;
  std::vector<std::pair<std::string, io::Table>> moment_arms;  ///< coordinate, its table
};

/// @throws std::invalid_argument for an unknown coordinate or a row out of range, and as
///         NativeMuscles::Evaluator::evaluate. Forces need a tension source (zero otherwise).
inline MuscleTables muscle_tables(const NativeMuscles& muscles, const TrialKinematics& kinematics,
                                  const std::vector<Eigen::Index>& rows, const std::vector<std::string>& coordinates) {
  const Model<double>& model = muscles.model();
  std::vector<int> coordinate_index;
  for (const std::string& c : coordinates) {
    require(model.has_coordinate(c), "muscle_tables: coordinate '", c, "' is not in model '", model.name(), "'");
    coordinate_index.push_back(model.coordinate_index(c));
  }
  const Eigen::Index m = static_cast<Eigen::Index>(muscles.size()), nr = static_cast<Eigen::Index>(rows.size());
  const auto blank = [&](const std::string& name) {
    io::Table t;
    t.name = name;
    t.labels = muscles.names();
    t.values.setZero(nr, m);
    t.in_degrees = false;
    return t;
  };
  MuscleTables out{blank("Actuation_force"), blank("Length"), {}};
  for (const std::string& c : coordinates) out.moment_arms.emplace_back(c, blank("MomentArm_" + c));
  NativeMuscles::Evaluator evaluator(muscles);
  Eigen::VectorXd q(model.nq()), u(model.nv());
  for (Eigen::Index i = 0; i < nr; ++i) {
    const Eigen::Index r = rows[static_cast<std::size_t>(i)];
    require(r >= 0 && r < static_cast<Eigen::Index>(kinematics.time.size()), "muscle_tables: row ", r, " out of range");
    const double t = kinematics.time[static_cast<std::size_t>(r)];
    q = kinematics.q.row(r).transpose();
    u = kinematics.u.row(r).transpose();
    evaluator.evaluate(q, u, t, r);
    out.forces.time.push_back(t);
    out.lengths.time.push_back(t);
    out.forces.values.row(i) = evaluator.tensions().transpose();
    out.lengths.values.row(i) = evaluator.lengths().transpose();
    for (std::size_t c = 0; c < coordinate_index.size(); ++c) {
      io::Table& table = out.moment_arms[c].second;
      table.time.push_back(t);
      for (Eigen::Index k = 0; k < m; ++k) table.values(i, k) = evaluator.moment_arm(k, coordinate_index[c], q);
    }
  }
  return out;
}

}  // namespace stance::trial
