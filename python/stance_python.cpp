// The Python module `stance` (pybind11): OpenSim models and the articulated-body algorithms on NumPy
// arrays, and the induced acceleration analysis of a trial from files (docs/python.md).
//
// Arrays returned are float64 and C-contiguous, in SI units, shapes as in each docstring. The
// analysis's arrays are assembled once, when the analysis returns, from its per-frame results (which
// are not contiguous); the attributes then return those arrays, not copies.

#include <stance/stance.hpp>
#include <stance/contact/registry.hpp>
#include <stance/io/actuators.hpp>
#include <stance/io/controls.hpp>
#include <stance/io/file_error.hpp>
#include <stance/io/osim.hpp>
#include <stance/io/storage.hpp>
#include <stance/trial/actuator_forces.hpp>
#include <stance/trial/analyze.hpp>
#include <stance/trial/compare.hpp>
#include <stance/trial/native_muscles.hpp>
#include <stance/trial/ground_reactions.hpp>
#include <stance/trial/kinematics.hpp>
#include <stance/trial/outputs.hpp>
#include <stance/trial/setup.hpp>
#include <stance/trial/trial.hpp>

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace py = pybind11;

namespace stance::python {
namespace {

using Array = py::array_t<double, py::array::c_style>;

/// An OpenSim model read from a file, shared by the analyses that run on it.
struct PyModel {
  std::shared_ptr<const io::OsimModel> osim;
  std::string file;
  const Model<double>& model() const { return osim->model; }
};

/// One (q, ...) evaluation's workspace: Data is cheap next to a Python call, and one per call keeps the
/// functions safe to call from several Python threads.
Data<double> workspace(const PyModel& m) { return Data<double>(m.model()); }

int body_of(const PyModel& m, const py::object& body) {
  if (py::isinstance<py::str>(body)) return m.model().body_index(body.cast<std::string>());
  const int i = body.cast<int>();
  m.model().check_body(i, "point_jacobian");
  return i;
}

Array matrix(const Eigen::MatrixXd& M) {
  Array out({M.rows(), M.cols()});
  auto v = out.mutable_unchecked<2>();
  for (Eigen::Index r = 0; r < M.rows(); ++r)
    for (Eigen::Index c = 0; c < M.cols(); ++c) v(r, c) = M(r, c);
  return out;
}

Array vector(const Eigen::VectorXd& x) {
  Array out(x.size());
  auto v = out.mutable_unchecked<1>();
  for (Eigen::Index i = 0; i < x.size(); ++i) v(i) = x(i);
  return out;
}

/// The result of `induced_accelerations`: the trial's result, the model it ran on, and its arrays.
struct PyAnalysis {
  PyModel model;
  std::shared_ptr<const trial::Trial> built;  ///< the trial it ran on (its output headers)
  trial::TrialResult result;
  std::vector<std::string> warnings, not_computed, notes;
  Array times, com, qdd;
  py::array_t<bool> loaded_mask;
  py::dict reactions, bodies;
  /// Per contact, the measured load at the CoP as reactions are: (frames, 6) [F; M].
  py::dict measured_reactions;

  void assemble() {
    const trial::TrialResult& r = result;
    const py::ssize_t nf = static_cast<py::ssize_t>(r.frames.size());
    const py::ssize_t k = static_cast<py::ssize_t>(r.contributors.size());
    const py::ssize_t n = static_cast<py::ssize_t>(r.coordinates.size());
    times = Array(nf);
    com = Array({nf, k, py::ssize_t{3}});
    auto t = times.mutable_unchecked<1>();
    auto c = com.mutable_unchecked<3>();
    for (py::ssize_t f = 0; f < nf; ++f) {
      const trial::TrialFrame& fr = r.frames[static_cast<std::size_t>(f)];
      t(f) = fr.time;
      for (py::ssize_t j = 0; j < k; ++j)
        for (py::ssize_t a = 0; a < 3; ++a) c(f, j, a) = fr.result.com(a, j);
    }
    if (r.qdd_computed) {
      qdd = Array({nf, k, n});
      auto q = qdd.mutable_unchecked<3>();
      for (py::ssize_t f = 0; f < nf; ++f)
        for (py::ssize_t j = 0; j < k; ++j)
          for (py::ssize_t i = 0; i < n; ++i) q(f, j, i) = r.frames[static_cast<std::size_t>(f)].result.qdd(i, j);
    }
    const py::ssize_t nc = static_cast<py::ssize_t>(r.contacts.size());
    py::array_t<bool> is_loaded({nf, nc});
    auto l = is_loaded.mutable_unchecked<2>();
    for (py::ssize_t ci = 0; ci < nc; ++ci) {
      Array w({nf, k, py::ssize_t{6}});
      Array m({nf, py::ssize_t{6}});
      auto wv = w.mutable_unchecked<3>();
      auto mv = m.mutable_unchecked<2>();
      for (py::ssize_t f = 0; f < nf; ++f) {
        const trial::TrialFrame& fr = r.frames[static_cast<std::size_t>(f)];
        const Eigen::Matrix<double, 6, Eigen::Dynamic>& R = fr.result.reactions[static_cast<std::size_t>(ci)];
        for (py::ssize_t j = 0; j < k; ++j)
          for (py::ssize_t a = 0; a < 3; ++a) {
            wv(f, j, a) = R(3 + a, j);  // force first, as the files' Fx Fy Fz Mx My Mz
            wv(f, j, 3 + a) = R(a, j);
          }
        const contact::ContactInput& in = fr.inputs[static_cast<std::size_t>(ci)];
        for (py::ssize_t a = 0; a < 3; ++a) {
          mv(f, a) = in.force_G(a);
          mv(f, 3 + a) = fr.measured_torque_G[static_cast<std::size_t>(ci)](a);
        }
        l(f, ci) = fr.activation.contacts.at(static_cast<std::size_t>(ci)).loaded;
      }
      reactions[py::str(r.contacts[static_cast<std::size_t>(ci)])] = w;
      measured_reactions[py::str(r.contacts[static_cast<std::size_t>(ci)])] = m;
    }
    loaded_mask = is_loaded;
    for (std::size_t b = 0; b < r.bodies.size(); ++b) {
      Array w({nf, k, py::ssize_t{6}});
      auto wv = w.mutable_unchecked<3>();
      for (py::ssize_t f = 0; f < nf; ++f) {
        const Eigen::Matrix<double, 6, Eigen::Dynamic>& B = r.frames[static_cast<std::size_t>(f)].result.bodies[b];
        for (py::ssize_t j = 0; j < k; ++j)
          for (py::ssize_t a = 0; a < 3; ++a) {
            wv(f, j, a) = B(3 + a, j);  // linear first, as the files' X Y Z Ox Oy Oz
            wv(f, j, 3 + a) = B(a, j);
          }
      }
      bodies[py::str(r.bodies[b])] = w;
    }
  }

  /// Writes the files of `stance-iaa` (trial::write_iaa_outputs) and returns their paths.
  std::vector<std::string> write_opensim(const std::filesystem::path& directory, const std::optional<std::string>& name,
                                         const std::optional<std::string>& format,
                                         const std::optional<std::vector<std::string>>& coordinates,
                                         std::optional<bool> in_degrees, std::optional<bool> reactions_file,
                                         std::optional<int> output_precision) const {
    require(!format || *format == "stance" || *format == "opensim", "write_opensim: format must be 'stance' or 'opensim', got '",
            format.value_or(""), "'");
    // The trial's outputs (its setup's name, format, units, precision; the command's header lines),
    // then what the caller gives.
    trial::OutputOptions o = built ? built->output_options(result) : trial::OutputOptions{};
    if (!built) {  // an analysis of compare_contact_models: its header lines say how it was obtained
      const auto note = [](std::string text) {  // a '=' would read as a header key
        std::replace(text.begin(), text.end(), '=', ':');
        return text;
      };
      o.notes.push_back(note("kinematics: " + result.kinematics));
      o.notes.push_back(note("ground reactions: " + result.ground_reactions));
      o.notes.push_back(note("sampling: " + result.sampling));
      for (const trial::TrialCheck& c : result.checks.checks) o.notes.push_back(note(trial::format_check(c)));
      for (const std::string& w : warnings) o.notes.push_back(note("warning: " + w));
    }
    o.directory = directory.string();
    if (name) o.name = *name;
    o.coordinates = coordinates ? *coordinates : result.coordinates;
    if (in_degrees) o.in_degrees = *in_degrees;
    if (reactions_file) o.constraint_reactions = *reactions_file && !result.contacts.empty();
    if (format) o.format = *format == "opensim" ? trial::OutputFormat::OpenSim : trial::OutputFormat::Stance;
    if (output_precision) o.output_precision = *output_precision;
    return trial::write_iaa_outputs(result, model.model(), o);
  }
};

/// File names arrive as str or os.PathLike (pybind11/stl/filesystem.h); the readers take strings.
using Path = std::filesystem::path;
std::string text(const std::optional<Path>& p) { return p ? p->string() : std::string(); }

trial::Policy policy_of(const std::string& policy) {
  require(policy == "paper" || policy == "opensim", "policy must be 'paper' or 'opensim', got '", policy, "'");
  return policy == "opensim" ? trial::Policy::OpenSim : trial::Policy::Paper;
}

trial::GrfInterpolation grf_of(const std::string& grf) {
  require(grf == "opensim" || grf == "linear" || grf == "cubic", "grf must be 'opensim', 'linear' or 'cubic', got '", grf, "'");
  return grf == "linear" ? trial::GrfInterpolation::Linear
         : grf == "cubic" ? trial::GrfInterpolation::NaturalCubic
                          : trial::GrfInterpolation::OpenSim;
}

/// A trial (trial/trial.hpp), built once and shared by the analyses that run on it.
struct PyTrial {
  std::shared_ptr<const trial::Trial> trial;
  PyModel model() const { return PyModel{std::shared_ptr<const io::OsimModel>(trial, &*trial->osim), trial->model_file}; }
};

/// Builds the trial with the GIL released (reading the files is the slow part).
PyTrial build_trial(trial::TrialInputs in) {
  in.spelling = trial::InputSpelling::Python;
  py::gil_scoped_release release;
  return PyTrial{std::make_shared<const trial::Trial>(std::move(in))};
}

/// `stance.Trial(...)`: the inputs of `stance-iaa`, one keyword per flag (docs/python.md#trial).
PyTrial make_trial(const std::optional<Path>& setup, const std::optional<Path>& model, const std::optional<Path>& states,
                   const std::optional<Path>& coordinates, const std::optional<Path>& q, const std::optional<Path>& u,
                   const std::optional<Path>& udot, const std::optional<Path>& loads, const std::vector<Path>& actuators,
                   const std::optional<Path>& controls, const std::string& contributors, const std::optional<Path>& forces,
                   const std::optional<Path>& moment_arms_dir, const std::optional<std::vector<std::string>>& muscles,
                   const std::optional<py::dict>& groups, const std::optional<Path>& muscle_forces,
                   const std::optional<std::string>& muscle_defaults, std::optional<double> t0, std::optional<double> t1,
                   const std::string& grf, std::optional<double> lowpass, const std::optional<std::string>& contact,
                   std::optional<double> threshold, std::optional<double> mu, std::optional<double> radius,
                   const std::optional<std::string>& policy, bool all_rows_on, bool free_locked_coordinates, bool strict,
                   int max_passes, int threads, std::optional<int> step_interval,
                   const std::optional<std::vector<std::string>>& bodies,
                   const std::optional<std::vector<std::string>>& report_coordinates) {
  trial::TrialInputs in;
  in.setup = text(setup);
  in.model = text(model);
  in.states = text(states);
  in.coordinates = text(coordinates);
  in.q = text(q);
  in.u = text(u);
  in.udot = text(udot);
  in.loads = text(loads);
  for (const Path& a : actuators) in.actuators.push_back(a.string());
  in.controls = text(controls);
  require(contributors == "actuators" || contributors == "joint-moments",
          "contributors must be 'actuators' or 'joint-moments', got '", contributors, "'");
  in.contributors = contributors == "actuators" ? trial::Contributors::Actuators : trial::Contributors::JointMoments;
  in.forces = text(forces);
  in.moment_arms_dir = text(moment_arms_dir);
  in.muscles = muscles;
  if (groups)  // a dict keeps its insertion order: the groups' columns follow it
    for (const auto& [name, members] : *groups)
      in.groups.push_back(trial::MuscleGroup{name.cast<std::string>(), members.cast<std::vector<std::string>>()});
  in.muscle_forces = text(muscle_forces);
  require(!muscle_defaults || *muscle_defaults == "opensim", "muscle_defaults must be None or 'opensim', got '",
          muscle_defaults.value_or(""), "'");
  in.muscle_defaults_opensim = muscle_defaults.has_value();
  in.t0 = t0;
  in.t1 = t1;
  in.grf = grf_of(grf);
  in.lowpass = lowpass;
  in.contact = contact.value_or("");
  in.threshold = threshold;
  in.mu = mu;
  in.radius = radius;
  if (policy) in.policy = policy_of(*policy);
  in.all_rows_on = all_rows_on;
  in.free_locked_coordinates = free_locked_coordinates;
  in.strict = strict;
  in.max_passes = max_passes;
  in.threads = threads;
  in.step_interval = step_interval;
  in.bodies = bodies;
  in.report_coordinates = report_coordinates;
  return build_trial(std::move(in));
}

/// The analysis of `t`, its arrays assembled; `compute_qdd` false skips the coordinate accelerations;
/// `strict_checks` makes a failed sanity check an error even when the trial is not strict.
PyAnalysis analyze(const PyTrial& t, bool compute_qdd, bool strict_checks = false) {
  const trial::Trial& tr = *t.trial;
  PyAnalysis out;
  out.model = t.model();
  out.built = t.trial;
  trial::TrialOptions options = tr.options;
  options.engine.compute_qdd = compute_qdd;
  options.strict_checks = options.strict_checks || strict_checks;
  {
    py::gil_scoped_release release;
    out.result = tr.analyze(options);
    tr.require_strict(out.result);
  }
  out.warnings = tr.kinematics.warnings;
  out.warnings.insert(out.warnings.end(), tr.input_warnings.begin(), tr.input_warnings.end());
  if (!tr.missing_from_total.empty()) out.warnings.push_back(tr.missing_from_total_warning());
  out.not_computed = tr.not_computed;
  out.notes = tr.notes;
  out.assemble();
  return out;
}

/// The muscle tables of `stance-iaa --write-muscle-forces/--write-muscle-lengths/--write-moment-arms`
/// at a trial's frames, as arrays (frames × muscles).
struct PyMuscleTables {
  Array times;
  std::vector<std::string> muscles;
  py::object forces = py::none();  ///< None without muscle tensions
  Array lengths;
  py::dict moment_arms;
};

Array table_values(const io::Table& t) {
  Array out({static_cast<py::ssize_t>(t.values.rows()), static_cast<py::ssize_t>(t.values.cols())});
  auto v = out.mutable_unchecked<2>();
  for (Eigen::Index r = 0; r < t.values.rows(); ++r)
    for (Eigen::Index c = 0; c < t.values.cols(); ++c) v(r, c) = t.values(r, c);
  return out;
}

PyMuscleTables muscle_tables_of(const PyTrial& t, const std::optional<std::vector<std::string>>& coordinates) {
  const trial::Trial& tr = *t.trial;
  std::vector<std::string> names;
  if (coordinates)
    for (const std::string& c : *coordinates) {
      if (c != "all") {
        names.push_back(c);
        continue;
      }
      names.clear();
      for (const Coordinate<double>& x : tr.model().coordinates()) names.push_back(x.name);
      break;
    }
  // The trial's muscles when it computes them (their tensions too), else the model's paths alone.
  std::optional<trial::NativeMuscles> own;
  const trial::NativeMuscles* muscles = tr.native ? &*tr.native : &own.emplace(*tr.osim);
  require(muscles->size() > 0, "muscle_tables: model '", tr.model().name(), "' has no muscles stance computes");
  trial::MuscleTables tables;
  {
    py::gil_scoped_release release;
    tables = trial::muscle_tables(*muscles, tr.kinematics, tr.rows, names);
  }
  PyMuscleTables out;
  out.times = vector(Eigen::Map<const Eigen::VectorXd>(tables.lengths.time.data(),
                                                       static_cast<Eigen::Index>(tables.lengths.time.size())));
  out.muscles = tables.lengths.labels;
  if (muscles->source() != trial::TensionSource::None) out.forces = table_values(tables.forces);
  out.lengths = table_values(tables.lengths);
  for (const auto& [coordinate, table] : tables.moment_arms) out.moment_arms[py::str(coordinate)] = table_values(table);
  return out;
}

/// `induced_accelerations(trial, contact=…, …)`: the trial as built, or rebuilt with the options given.
PyAnalysis induced_accelerations_of_trial(const PyTrial& t, const std::optional<std::string>& contact,
                                          const std::optional<std::string>& policy, std::optional<double> threshold,
                                          std::optional<double> mu, std::optional<double> radius,
                                          std::optional<bool> all_rows_on, std::optional<int> max_passes,
                                          std::optional<int> step_interval, std::optional<int> threads,
                                          std::optional<bool> strict, bool compute_qdd) {
  trial::TrialInputs in = t.trial->inputs();
  bool changed = false;
  const auto use = [&changed](auto& field, auto value) {
    if (field == value) return;
    field = std::move(value);
    changed = true;
  };
  if (contact) use(in.contact, *contact);
  if (policy) use(in.policy, std::optional<trial::Policy>(policy_of(*policy)));
  if (threshold) use(in.threshold, threshold);
  if (mu) use(in.mu, mu);
  if (radius) use(in.radius, radius);
  if (all_rows_on) use(in.all_rows_on, *all_rows_on);
  if (max_passes) use(in.max_passes, *max_passes);
  if (step_interval) use(in.step_interval, step_interval);
  if (threads) use(in.threads, *threads);
  if (strict) use(in.strict, *strict);
  return analyze(changed ? build_trial(std::move(in)) : t, compute_qdd);
}

/// `induced_accelerations(model_file, states=…, …)`: a trial from files and options alone, as
/// `stance-iaa` with flags and no setup; `strict` makes a failed sanity check an error.
PyAnalysis induced_accelerations(const Path& model_path, const std::optional<Path>& states_path,
                                 const std::optional<Path>& coordinates_path, const std::optional<Path>& loads_path,
                                 const std::vector<Path>& actuator_paths, const std::optional<Path>& controls_path,
                                 const std::string& contact_kind, const std::string& policy, double threshold,
                                 std::optional<double> mu, std::optional<double> radius, bool all_rows_on, int max_passes,
                                 int step_interval, std::optional<double> t0, std::optional<double> t1, int threads,
                                 std::optional<double> lowpass, const std::vector<std::string>& bodies, bool compute_qdd,
                                 bool free_locked_coordinates, const std::string& grf, bool strict,
                                 const std::optional<Path>& muscle_forces_path, const std::optional<Path>& forces_path,
                                 const std::optional<Path>& moment_arms_path, const std::optional<std::vector<std::string>>& muscle_names,
                                 const py::dict& groups) {
  trial::TrialInputs in;
  in.model = model_path.string();
  in.states = text(states_path);
  in.coordinates = text(coordinates_path);
  require(!in.states.empty() != !in.coordinates.empty(), "induced_accelerations: give states or coordinates (one of them), ",
          in.states.empty() ? "got neither" : "not both");
  in.loads = text(loads_path);
  for (const Path& a : actuator_paths) in.actuators.push_back(a.string());
  in.controls = text(controls_path);
  // Muscle contributors from files (as stance-iaa --muscle-forces, or --forces with --moment-arms-dir).
  require(forces_path.has_value() == moment_arms_path.has_value(), "induced_accelerations: muscle contributors from moment "
          "arms need both forces (a muscle force table) and moment_arms_dir");
  require(!(muscle_forces_path && forces_path), "induced_accelerations: give muscle_forces (along the model's paths) or forces "
          "with moment_arms_dir (along MuscleAnalysis moment arms), not both");
  in.muscle_forces = text(muscle_forces_path);
  in.forces = text(forces_path);
  in.moment_arms_dir = text(moment_arms_path);
  in.muscles = muscle_names;
  for (const auto& [name, members] : groups)  // in the dict's order, the order of the columns
    in.groups.push_back(trial::MuscleGroup{name.cast<std::string>(), members.cast<std::vector<std::string>>()});
  // The options' names before any file is read: a typo fails at once.
  in.policy = policy_of(policy);
  in.grf = grf_of(grf);
  in.contact = contact_kind;
  contact::contact_model(contact_kind);
  in.threshold = threshold;
  in.mu = mu;
  in.radius = radius;
  in.all_rows_on = all_rows_on;
  in.max_passes = max_passes;
  in.step_interval = step_interval;
  in.t0 = t0;
  in.t1 = t1;
  in.threads = threads;
  in.lowpass = lowpass;
  in.bodies = bodies;
  in.free_locked_coordinates = free_locked_coordinates;
  // Here strict means the checks only: the inputs are used as the caller gave them.
  return analyze(build_trial(std::move(in)), compute_qdd, strict);
}

// ---- the contact-model comparison (stance-compare) and the pandas views ----------------------------

/// pandas, imported on first use: an ImportError that says what to install when it is missing.
py::module_ pandas(const char* who) {
  try {
    return py::module_::import("pandas");
  } catch (py::error_already_set& e) {
    if (!e.matches(PyExc_ImportError)) throw;
    throw py::import_error(std::string(who) + " needs pandas, which is not installed (Debian: apt-get install python3-pandas)");
  }
}

/// Analysis.to_pandas: one row per frame (index "time", s), MultiIndex columns (contributor, axis).
py::object analysis_to_pandas(const PyAnalysis& a, const std::string& what, const std::optional<std::string>& name) {
  py::module_ pd = pandas("Analysis.to_pandas");
  const py::ssize_t nf = static_cast<py::ssize_t>(a.result.frames.size());
  const py::ssize_t k = static_cast<py::ssize_t>(a.result.contributors.size());
  std::vector<std::string> axes;
  Array values;
  std::string axis_name = "axis";
  if (what == "com") {
    require(!name, "Analysis.to_pandas: 'com' takes no name");
    axes = {"X", "Y", "Z"};
    values = a.com;
  } else if (what == "qdd") {
    require(!name, "Analysis.to_pandas: 'qdd' takes no name");
    require(a.result.qdd_computed, "Analysis.to_pandas: no coordinate accelerations (the analysis ran with qdd=False)");
    axes = a.result.coordinates;
    axis_name = "coordinate";
    values = a.qdd;
  } else if (what == "reactions" || what == "bodies") {
    const py::dict& d = what == "reactions" ? a.reactions : a.bodies;
    require(name.has_value(), "Analysis.to_pandas: '", what, "' needs name= (a ", what == "reactions" ? "contact" : "body", ")");
    require(d.contains(py::str(*name)), "Analysis.to_pandas: '", *name, "' is not one of the analysis's ", what);
    axes = what == "reactions" ? std::vector<std::string>{"Fx", "Fy", "Fz", "Mx", "My", "Mz"}
                               : std::vector<std::string>{"X", "Y", "Z", "Ox", "Oy", "Oz"};
    axis_name = "component";
    values = d[py::str(*name)].cast<Array>();
  } else {
    throw std::invalid_argument("Analysis.to_pandas: what must be 'com', 'qdd', 'reactions' or 'bodies', got '" + what + "'");
  }
  const py::ssize_t na = static_cast<py::ssize_t>(axes.size());
  py::object columns = pd.attr("MultiIndex")
                           .attr("from_product")(py::make_tuple(a.result.contributors, axes),
                                                 py::arg("names") = py::make_tuple("contributor", axis_name));
  py::object index = pd.attr("Index")(a.times, py::arg("name") = "time");
  return pd.attr("DataFrame")(values.reshape({nf, k * na}), py::arg("index") = index, py::arg("columns") = columns,
                              py::arg("copy") = true);
}

/// The result of `compare_contact_models`: stance-compare's tables as arrays, one row per contact model.
struct PyComparison {
  PyModel model;
  std::vector<std::string> models, contacts;
  double mass = 0.0, body_weight = 0.0;
  std::string kinematics, ground_reactions, sampling;
  std::vector<std::string> warnings;
  Array rms_difference, rms_simulated, rms_measured, nrmse, late_rms_difference, late_rms_measured, seconds, invariants;
  py::dict contributions, contributors_shown;
  py::dict analyses, muscle_analyses;
  std::vector<std::pair<std::string, trial::TrialCheck>> checks;
  std::vector<std::string> muscle_columns;

  bool passed() const {
    return std::all_of(checks.begin(), checks.end(), [](const auto& c) { return c.second.passed; });
  }

  py::object to_pandas() const {
    py::module_ pd = pandas("Comparison.to_pandas");
    py::list tables, columns;
    const auto add = [&](const char* table, const Array& values, const std::vector<std::string>& names) {
      tables.append(values);
      for (const std::string& n : names) columns.append(py::make_tuple(table, n));
    };
    const std::vector<std::string> six = {"Fx", "Fy", "Fz", "Mx", "My", "Mz"};
    add("rms_difference", rms_difference, six);
    add("rms_simulated", rms_simulated, six);
    add("nrmse", nrmse, {"Fx", "Fy", "Fz", "total"});
    add("late_stance", late_rms_difference, six);
    for (const std::string& c : contacts) {
      Array v = contributions[py::str(c)].cast<Array>();
      const auto names = contributors_shown[py::str(c)].cast<std::vector<std::string>>();
      std::vector<std::string> labels;
      for (const std::string& n : names)
        for (const char* axis : {".X", ".Y", ".Z"}) labels.push_back(n + axis);
      add(("contributions_" + c).c_str(),
          v.reshape({static_cast<py::ssize_t>(models.size()), static_cast<py::ssize_t>(labels.size())}), labels);
    }
    py::object np = py::module_::import("numpy");
    py::object values = np.attr("hstack")(tables);
    py::object index = pd.attr("Index")(models, py::arg("name") = "model");
    py::object mi = pd.attr("MultiIndex").attr("from_tuples")(columns, py::arg("names") = py::make_tuple("table", "column"));
    return pd.attr("DataFrame")(values, py::arg("index") = index, py::arg("columns") = mi);
  }
};

PyAnalysis analysis_of(const PyModel& model, trial::TrialResult result, const std::vector<std::string>& warnings) {
  PyAnalysis a;
  a.model = model;
  a.result = std::move(result);
  a.warnings = warnings;
  a.assemble();
  return a;
}

Array row_of(const Eigen::Matrix<double, 6, 1>& v, double weight, double mass) {
  Array out(6);
  auto o = out.mutable_unchecked<1>();
  for (int k = 0; k < 6; ++k) o(k) = v(k) / (k < 3 ? weight : mass);
  return out;
}

/// stance-compare's pipeline (tools/stance_compare.cpp) from files: the inverse dynamics under the
/// measured loads, then trial::compare_contact_models.
PyComparison compare_contact_models(const py::object& model_arg, const std::optional<Path>& coordinates_path,
                                    const std::optional<Path>& q_path, const std::optional<Path>& u_path,
                                    const std::optional<Path>& udot_path, const Path& loads_path,
                                    std::optional<std::vector<std::string>> models, double threshold, const std::string& policy,
                                    std::optional<std::vector<double>> least_squares, int step_interval, std::optional<double> t0,
                                    std::optional<double> t1, std::optional<double> lowpass, std::optional<bool> in_degrees,
                                    const std::string& grf, int threads, bool free_locked_coordinates,
                                    const std::optional<Path>& muscle_forces, const std::optional<Path>& moment_arms_dir,
                                    const py::dict& groups) {
  const char* who = "compare_contact_models";
  // The options before any file is read: a typo fails at once.
  require(policy == "paper" || policy == "opensim", who, ": policy must be 'paper' or 'opensim', got '", policy, "'");
  require(grf == "opensim" || grf == "linear" || grf == "cubic", who, ": grf must be 'opensim', 'linear' or 'cubic', got '", grf,
          "'");
  require(threshold >= 0.0, who, ": threshold must be >= 0 N, got ", threshold);
  require(threads >= 1, who, ": threads must be >= 1, got ", threads);
  const bool tables = q_path || u_path || udot_path;
  require(tables != coordinates_path.has_value(), who, ": give coordinates or all of q, u and udot, ",
          tables ? "not both" : "got neither");
  require(!lowpass || coordinates_path, who, ": lowpass applies to coordinates only (q, u and udot are used as given)");
  require(!lowpass || *lowpass > 0.0, who, ": lowpass must be > 0 Hz");
  require(muscle_forces || (!moment_arms_dir && groups.empty()), who, ": moment_arms_dir and groups need muscle_forces");
  trial::ComparisonOptions options;
  if (models) {
    require(!models->empty(), who, ": models is empty (None: every contact model)");
    for (const std::string& k : *models) (void)contact::contact_model(k);
    options.models = *models;
  }
  options.force_threshold = threshold;
  options.policy = policy == "opensim" ? contact::ActivationPolicy::OpenSim : contact::ActivationPolicy::Paper;
  if (least_squares) {
    require(least_squares->size() == 3, who, ": least_squares is (equations, constraints, regularization), got ",
            least_squares->size(), " numbers");
    options.least_squares = LeastSquaresWeights{(*least_squares)[0], (*least_squares)[1], (*least_squares)[2]};
    options.least_squares.check();
  }
  options.threads = threads;
  options.free_locked_coordinates = free_locked_coordinates;
  if (muscle_forces) {
    options.muscles.forces_file = muscle_forces->string();
    if (moment_arms_dir) options.muscles.moment_arms_dir = moment_arms_dir->string();
    for (const auto& [name, members] : groups)  // in the dict's order, the order of the columns
      options.muscles.selection.groups.push_back(
          trial::MuscleGroup{name.cast<std::string>(), members.cast<std::vector<std::string>>()});
  }

  // The trial as stance-compare builds it (trial/trial.hpp): model, loads, the inverse dynamics.
  trial::TrialInputs in;
  in.model = py::isinstance<PyModel>(model_arg) ? model_arg.cast<PyModel>().file : model_arg.cast<Path>().string();
  in.loads = loads_path.string();
  in.contributors = trial::Contributors::JointMoments;
  in.grf = grf_of(grf);
  in.grf_extrapolation_limit = trial::kDefaultGrfExtrapolationLimit;
  require(t0.value_or(-std::numeric_limits<double>::infinity()) <= t1.value_or(std::numeric_limits<double>::infinity()), who,
          ": t0 is after t1");
  in.t0 = t0;
  in.t1 = t1;
  if (in_degrees) in.kinematics_angle_units = *in_degrees ? io::AngleUnits::Degrees : io::AngleUnits::Radians;
  in.lowpass = lowpass;
  in.coordinates = text(coordinates_path);
  in.q = text(q_path);
  in.u = text(u_path);
  in.udot = text(udot_path);
  in.step_interval = step_interval;
  in.free_locked_coordinates = free_locked_coordinates;
  const PyTrial t = build_trial(std::move(in));
  PyComparison out;
  out.model = t.model();
  const io::OsimModel& osim = *t.trial->osim;
  const Model<double>& model = osim.model;
  out.mass = model.total_mass();
  out.body_weight = out.mass * model.gravity().norm();

  trial::ContactModelComparison c;
  {
    py::gil_scoped_release release;
    const trial::Trial& tr = *t.trial;
    const trial::InverseDynamicsResult& id = *tr.id;
    c = trial::compare_contact_models(osim, tr.kinematics, tr.rows, tr.loads, id.generalized_forces, options);
    out.kinematics = id.kinematics;
    out.ground_reactions = id.ground_reactions;
    const double inf = std::numeric_limits<double>::infinity();
    if (!free_locked_coordinates) out.warnings = trial::locked_coordinate_warnings(model, tr.kinematics, -inf, inf);
    out.warnings.insert(out.warnings.end(), id.warnings.begin(), id.warnings.end());
  }
  const trial::TrialResult& first = c.runs.front().joints;
  out.sampling = first.sampling;
  out.contacts = first.contacts;
  out.muscle_columns = c.muscle_columns;
  const py::ssize_t nm = static_cast<py::ssize_t>(c.runs.size());
  out.rms_difference = Array({nm, py::ssize_t{6}});
  out.rms_simulated = Array({nm, py::ssize_t{6}});
  out.late_rms_difference = Array({nm, py::ssize_t{6}});
  out.nrmse = Array({nm, py::ssize_t{4}});
  out.seconds = Array(nm);
  out.invariants = Array({nm, py::ssize_t{3}});
  const double w = out.body_weight, m = out.mass;
  out.rms_measured = row_of(c.runs.front().whole.rms_measured, w, m);
  out.late_rms_measured = row_of(c.runs.front().late.rms_measured, w, m);
  auto rd = out.rms_difference.mutable_unchecked<2>(), rs = out.rms_simulated.mutable_unchecked<2>(),
       lr = out.late_rms_difference.mutable_unchecked<2>(), nr = out.nrmse.mutable_unchecked<2>(),
       inv = out.invariants.mutable_unchecked<2>();
  auto sec = out.seconds.mutable_unchecked<1>();
  for (py::ssize_t i = 0; i < nm; ++i) {
    const trial::ContactModelRun& r = c.runs[static_cast<std::size_t>(i)];
    out.models.push_back(r.contact_model);
    for (int k = 0; k < 6; ++k) {
      const double scale = k < 3 ? w : m;
      rd(i, k) = r.whole.rms_difference(k) / scale;
      rs(i, k) = r.whole.rms_simulated(k) / scale;
      lr(i, k) = r.late.rms_difference(k) / scale;
    }
    for (int k = 0; k < 3; ++k) nr(i, k) = r.whole.nrmse(k);
    nr(i, 3) = r.whole.total_force_nrmse;
    sec(i) = r.seconds;
    inv(i, 0) = r.joints.max_superposition_com;
    inv(i, 1) = r.joints.max_superposition_reaction;
    inv(i, 2) = r.joints.max_com_two_way;
    if (r.muscles) {
      inv(i, 0) = std::max(inv(i, 0), r.muscles->max_superposition_com);
      inv(i, 1) = std::max(inv(i, 1), r.muscles->max_superposition_reaction);
      inv(i, 2) = std::max(inv(i, 2), r.muscles->max_com_two_way);
    }
    for (const trial::TrialCheck& k : r.joints.checks.checks) out.checks.emplace_back(r.contact_model, k);
    if (r.muscles)
      for (const trial::TrialCheck& k : r.muscles->checks.checks) out.checks.emplace_back(r.contact_model + " (muscles)", k);
  }
  // Mean mass-centre contributions over each contact's stance: the joint groups shown and gravity,
  // then the muscle columns (stance-compare's contributions_<contact> tables).
  for (std::size_t ci = 0; ci < out.contacts.size(); ++ci) {
    std::vector<std::string> names = c.shown_contributors[ci];
    names.insert(names.end(), c.muscle_columns.begin(), c.muscle_columns.end());
    Array v({nm, static_cast<py::ssize_t>(names.size()), py::ssize_t{3}});
    auto vv = v.mutable_unchecked<3>();
    const bool loaded = trial::contact_timing(first, ci).loaded_frames > 0;
    for (py::ssize_t i = 0; i < nm; ++i) {
      const trial::ContactModelRun& r = c.runs[static_cast<std::size_t>(i)];
      for (std::size_t j = 0; j < names.size(); ++j) {
        const bool muscle = j >= c.shown_contributors[ci].size();
        const Eigen::Vector3d mean = loaded ? trial::mean_com_contribution(muscle ? *r.muscles : r.joints, ci, names[j])
                                            : Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
        for (int a = 0; a < 3; ++a) vv(i, static_cast<py::ssize_t>(j), a) = mean(a);
      }
    }
    out.contributions[py::str(out.contacts[ci])] = v;
    out.contributors_shown[py::str(out.contacts[ci])] = names;
  }
  for (trial::ContactModelRun& r : c.runs) {
    out.analyses[py::str(r.contact_model)] = analysis_of(out.model, std::move(r.joints), out.warnings);
    if (r.muscles) out.muscle_analyses[py::str(r.contact_model)] = analysis_of(out.model, std::move(*r.muscles), out.warnings);
  }
  return out;
}

/// The comparison's bindings and Analysis.to_pandas, after Analysis and Check are registered.
void bind_comparison(py::module_& m) {
  auto analysis = py::reinterpret_borrow<py::class_<PyAnalysis>>(m.attr("Analysis"));
  analysis.def("to_pandas", &analysis_to_pandas, py::arg("what") = "com", py::arg("name") = py::none(),
               R"(A pandas DataFrame (needs pandas; ImportError without it): one row per frame, index 'time' (s),
MultiIndex columns (contributor, axis). what: 'com' (axis X Y Z, m/s^2), 'qdd' (axis = coordinate),
'reactions' with name=<contact> (Fx Fy Fz N, Mx My Mz N*m) or 'bodies' with name=<body> (X Y Z Ox Oy Oz).
df['gravity', 'Y'] is a column; df.xs('Y', axis=1, level='axis') every contributor's vertical one.
The values are a copy.)");

  py::class_<PyComparison>(m, "Comparison",
                           "The result of stance.compare_contact_models: stance-compare's tables, one row per contact model.")
      .def_property_readonly(
          "models", [](const PyComparison& c) { return c.models; }, "Contact model names, the rows (m).")
      .def_property_readonly(
          "contacts", [](const PyComparison& c) { return c.contacts; }, "Contact names (the feet's bodies).")
      .def_property_readonly(
          "mass", [](const PyComparison& c) { return c.mass; }, "Model mass, kg.")
      .def_property_readonly(
          "body_weight", [](const PyComparison& c) { return c.body_weight; }, "mass * |g|, N.")
      .def_property_readonly(
          "rms_difference", [](const PyComparison& c) { return c.rms_difference; },
          "RMS(simulated total reaction - measured) about the CoP over every foot's stance, shape (m, 6): "
          "Fx Fy Fz in body weights, Mx My Mz in N*m/kg (Hamner et al. 2013 Table 2).")
      .def_property_readonly(
          "rms_simulated", [](const PyComparison& c) { return c.rms_simulated; },
          "RMS of the simulated reaction itself, shape (m, 6), units of rms_difference.")
      .def_property_readonly(
          "rms_measured", [](const PyComparison& c) { return c.rms_measured; },
          "RMS of the measured reaction, shape (6,), units of rms_difference.")
      .def_property_readonly(
          "nrmse", [](const PyComparison& c) { return c.nrmse; },
          "RMS difference / peak |measured| of Fx Fy Fz and their vector sum, shape (m, 4) (Dorn et al. "
          "2012 Fig. 6).")
      .def_property_readonly(
          "late_rms_difference", [](const PyComparison& c) { return c.late_rms_difference; },
          "rms_difference over 80-100 % of stance (toe-off), shape (m, 6).")
      .def_property_readonly(
          "late_rms_measured", [](const PyComparison& c) { return c.late_rms_measured; },
          "rms_measured over 80-100 % of stance, shape (6,).")
      .def_property_readonly(
          "contributions", [](const PyComparison& c) { return c.contributions; },
          "Per contact: mean mass-centre acceleration over its stance (m/s^2, ground X Y Z) of the "
          "contributors contributors_shown[contact], shape (m, len(contributors_shown[contact]), 3); NaN "
          "for a contact never loaded (Hamner et al. 2013 Fig. 5).")
      .def_property_readonly(
          "contributors_shown", [](const PyComparison& c) { return c.contributors_shown; },
          "Per contact: the ankle and knee joint groups of its side, gravity, then the muscle columns.")
      .def_property_readonly(
          "muscle_columns", [](const PyComparison& c) { return c.muscle_columns; },
          "The muscle contributors shown (none without muscle_forces).")
      .def_property_readonly(
          "invariants", [](const PyComparison& c) { return c.invariants; },
          "Max over frames and contributors of the superposition error of the mass centre (m/s^2) and of "
          "the reactions (N) and the two-way mass-centre difference (m/s^2), shape (m, 3).")
      .def_property_readonly(
          "seconds", [](const PyComparison& c) { return c.seconds; }, "Wall time per model, s, shape (m,).")
      .def_property_readonly(
          "analyses", [](const PyComparison& c) { return c.analyses; },
          "Per model: its Analysis with the joint groups as contributors (qdd None).")
      .def_property_readonly(
          "muscle_analyses", [](const PyComparison& c) { return c.muscle_analyses; },
          "Per model, with muscle_forces: its Analysis with the muscle columns and "
          "'joint_moments_minus_muscles' (the same total and rows); else empty.")
      .def_property_readonly(
          "checks", [](const PyComparison& c) { return c.checks; },
          "(label, Check) of every analysis: label is the model, or '<model> (muscles)'.")
      .def_property_readonly("passed", &PyComparison::passed, "Every check passed.")
      .def_property_readonly("warnings", [](const PyComparison& c) { return c.warnings; })
      .def_property_readonly(
          "kinematics", [](const PyComparison& c) { return c.kinematics; }, "How q, u and u-dot were obtained.")
      .def_property_readonly("ground_reactions", [](const PyComparison& c) { return c.ground_reactions; })
      .def_property_readonly("sampling", [](const PyComparison& c) { return c.sampling; })
      .def_property_readonly("model", [](const PyComparison& c) { return c.model; })
      .def("to_pandas", &PyComparison::to_pandas,
           R"(A pandas DataFrame (needs pandas): one row per contact model (index 'model'), MultiIndex columns
(table, column): tables rms_difference, rms_simulated, late_stance (columns Fx..Mz), nrmse (Fx Fy Fz
total) and contributions_<contact> (columns '<contributor>.X/.Y/.Z'), as stance-compare prints them.)")
      .def("__repr__", [](const PyComparison& c) {
        return "<stance.Comparison of " + std::to_string(c.models.size()) + " contact models on model '" +
               c.model.model().name() + "'>";
      });

  m.def("compare_contact_models", &compare_contact_models, py::arg("model"), py::kw_only(), py::arg("coordinates") = py::none(),
        py::arg("q") = py::none(), py::arg("u") = py::none(), py::arg("udot") = py::none(), py::arg("loads"),
        py::arg("models") = py::none(), py::arg("threshold") = 5.0, py::arg("policy") = "paper",
        py::arg("least_squares") = py::none(), py::arg("step_interval") = 1, py::arg("t0") = py::none(),
        py::arg("t1") = py::none(), py::arg("lowpass") = py::none(), py::arg("in_degrees") = py::none(),
        py::arg("grf") = "opensim", py::arg("threads") = 1, py::arg("free_locked_coordinates") = false,
        py::arg("muscle_forces") = py::none(), py::arg("moment_arms_dir") = py::none(), py::arg("groups") = py::dict(),
        R"(The contact models compared on one trial, as `stance-compare` with the same flags (its tables as arrays).
model: a .osim path or a stance.Model. Inverse dynamics of coordinates (an IK .mot, optional lowpass in Hz)
or of q, u and udot tables (used as given; in_degrees overrides their header) under the measured loads
(an ExternalLoads XML: the i-th load is the i-th contact) gives the joint moments, grouped by joint as
contributors; then every contact model in models (None: all, stance-compare --list-models) replaces the
measured reaction. least_squares: (equations, constraints, regularization) weights of the weighted models
(default 1000, 100, 1). muscle_forces: a muscle force table applied along the model's paths, or with
moment_arms_dir along MuscleAnalysis moment arms; groups: {name: [muscles]}. The GIL is released during
the analyses; results are identical for any threads. Returns a Comparison (docs/python.md).)");
}

}  // namespace
}  // namespace stance::python

PYBIND11_MODULE(stance, m) {
  using namespace stance;
  using namespace stance::python;
  m.doc() = R"(stance: induced acceleration analysis (IAA) of gait, and the articulated-body algorithms it rests on.

Every array returned is float64 (bool for masks), C-contiguous, in SI units (m, rad, s, kg, N, N*m).
n = model.nv coordinates (q and u have the same size), k contributors, f frames. Errors raise
stance.FileError (a RuntimeError with .file, .line, .column) for bad files, ValueError for bad arguments,
with the library's messages. See docs/python.md.)";

  static py::exception<io::FileError> file_error(m, "FileError", PyExc_RuntimeError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const io::FileError& e) {
      py::object error = py::reinterpret_borrow<py::object>(file_error.ptr())(e.what());
      error.attr("file") = e.where().file;
      error.attr("line") = e.where().line;
      error.attr("column") = e.where().column;
      PyErr_SetObject(file_error.ptr(), error.ptr());
    }
  });

  py::class_<PyModel>(m, "Model", "An OpenSim model read by stance.read_osim (immutable).")
      .def_property_readonly("name", [](const PyModel& s) { return s.model().name(); }, "The model's name.")
      .def_property_readonly("file", [](const PyModel& s) { return s.file; }, "The .osim file it was read from.")
      .def_property_readonly(
          "bodies",
          [](const PyModel& s) {
            std::vector<std::string> names;
            for (int i = 0; i < s.model().num_bodies(); ++i) names.push_back(s.model().body(i).name);
            return names;
          },
          "Body names, ground first (index 0), in the order of the body axis of forward_kinematics.")
      .def_property_readonly(
          "coordinates",
          [](const PyModel& s) {
            std::vector<std::string> names;
            for (const Coordinate<double>& c : s.model().coordinates()) names.push_back(c.name);
            return names;
          },
          "Coordinate names, in q order.")
      .def_property_readonly(
          "muscles",
          [](const PyModel& s) {
            std::vector<std::string> names;
            for (const io::OsimMuscle& mu : s.osim->muscles) names.push_back(mu.name);
            return names;
          },
          "Names of the ForceSet elements with a path (muscles), in ForceSet order: the IAA's muscle contributors.")
      .def_property_readonly("nq", [](const PyModel& s) { return s.model().nq(); }, "Number of coordinates (size of q).")
      .def_property_readonly("nv", [](const PyModel& s) { return s.model().nv(); }, "Number of speeds (size of u; equals nq).")
      .def_property_readonly("total_mass", [](const PyModel& s) { return s.model().total_mass(); }, "Total mass, kg.")
      .def_property_readonly("gravity", [](const PyModel& s) { return vector(s.model().gravity()); },
                             "Gravity in ground, m/s^2, shape (3,).")
      .def("__repr__", [](const PyModel& s) {
        return "<stance.Model '" + s.model().name() + "': " + std::to_string(s.model().nq()) + " coordinates, " +
               std::to_string(s.model().num_bodies() - 1) + " bodies>";
      });

  m.def(
      "read_osim",
      [](const Path& path) {
        return PyModel{std::make_shared<const io::OsimModel>(io::read_osim(path.string())), path.string()};
      },
      py::arg("path"),
      "Reads an OpenSim .osim model (2.x-4.x). Raises stance.FileError naming the file, line and "
      "column for a missing or malformed file.");

  m.def(
      "forward_kinematics",
      [](const PyModel& s, const Eigen::VectorXd& q) {
        Data<double> d = workspace(s);
        forward_kinematics(s.model(), d, q);
        const py::ssize_t nb = s.model().num_bodies();
        Array X({nb, py::ssize_t{4}, py::ssize_t{4}});
        auto v = X.mutable_unchecked<3>();
        for (py::ssize_t b = 0; b < nb; ++b) {
          const Transform<double>& T = d.X_GB[static_cast<std::size_t>(b)];
          for (int r = 0; r < 3; ++r) {
            for (int c = 0; c < 3; ++c) v(b, r, c) = T.R(r, c);
            v(b, r, 3) = T.p(r);
            v(b, 3, r) = 0.0;
          }
          v(b, 3, 3) = 1.0;
        }
        return X;
      },
      py::arg("model"), py::arg("q"),
      "Returns a float64 array of shape (num_bodies, 4, 4).\n\nThe pose of every body in ground, ground first (model.bodies "
      "order), as homogeneous transforms X_GB = [[R_GB, p_GoBo_G], [0, 1]] (m). q: shape (nq,), rad or m.");

  m.def(
      "crba",
      [](const PyModel& s, const Eigen::VectorXd& q) {
        Data<double> d = workspace(s);
        return matrix(crba(s.model(), d, q));
      },
      py::arg("model"), py::arg("q"),
      "Returns a float64 array of shape (nv, nv).\n\nThe symmetric positive-definite joint-space mass matrix M(q) (composite rigid body "
      "algorithm): kg, kg*m, kg*m^2 by coordinate kinds.");

  m.def(
      "rnea",
      [](const PyModel& s, const Eigen::VectorXd& q, const Eigen::VectorXd& u, const Eigen::VectorXd& qdd) {
        Data<double> d = workspace(s);
        return vector(rnea(s.model(), d, q, u, qdd));
      },
      py::arg("model"), py::arg("q"), py::arg("u"), py::arg("qdd"),
      "Returns a float64 array of shape (nv,).\n\nInverse dynamics: tau = M(q) qdd - G(q) - V(q, u), the generalized forces "
      "(N*m or N) that produce qdd under gravity (recursive Newton-Euler).");

  m.def(
      "aba",
      [](const PyModel& s, const Eigen::VectorXd& q, const Eigen::VectorXd& u, const Eigen::VectorXd& tau) {
        Data<double> d = workspace(s);
        return vector(aba(s.model(), d, q, u, tau));
      },
      py::arg("model"), py::arg("q"), py::arg("u"), py::arg("tau"),
      "Returns a float64 array of shape (nv,).\n\nForward dynamics: qdd solving M(q) qdd = tau + G(q) + V(q, u) (articulated "
      "body algorithm); aba(rnea(qdd)) == qdd to rounding.");

  m.def(
      "center_of_mass",
      [](const PyModel& s, const Eigen::VectorXd& q) {
        Data<double> d = workspace(s);
        forward_kinematics(s.model(), d, q);
        return vector(center_of_mass(s.model(), d));
      },
      py::arg("model"), py::arg("q"), "Returns a float64 array of shape (3,).\n\nThe whole-body mass centre in ground, m.");

  m.def(
      "center_of_mass_jacobian",
      [](const PyModel& s, const Eigen::VectorXd& q) {
        Data<double> d = workspace(s);
        forward_kinematics(s.model(), d, q);
        Eigen::MatrixXd J(3, s.model().nv());
        center_of_mass_jacobian(s.model(), d, J);
        return matrix(J);
      },
      py::arg("model"), py::arg("q"),
      "Returns a float64 array of shape (3, nv).\n\nJ_com with v_com = J_com u (ground axes).");

  m.def(
      "point_jacobian",
      // `point` as a dynamic vector, checked here: pybind11's caster of a fixed-size Eigen vector
      // trips GCC 12's -Wmaybe-uninitialized.
      [](const PyModel& s, const Eigen::VectorXd& q, const py::object& body, const Eigen::VectorXd& point) {
        require(point.size() == 3, "point_jacobian: point has size ", point.size(), ", expected 3 (m, body axes)");
        Data<double> d = workspace(s);
        forward_kinematics(s.model(), d, q);
        Eigen::MatrixXd J(3, s.model().nv());
        point_jacobian(s.model(), d, body_of(s, body), point, J);
        return matrix(J);
      },
      py::arg("model"), py::arg("q"), py::arg("body"), py::arg("point") = Eigen::VectorXd::Zero(3).eval(),
      "Returns a float64 array of shape (3, nv).\n\nJ_P with v_GP_G = J_P u: the velocity in ground of "
      "the point fixed in `body` (a name or an index of model.bodies) at `point` (m, body axes).");

  py::class_<trial::TrialCheck>(m, "Check", "One sanity check of an analysis (docs/design.md#physical-checks).")
      .def_readonly("name", &trial::TrialCheck::name)
      .def_readonly("what", &trial::TrialCheck::what, "What is compared.")
      .def_readonly("unit", &trial::TrialCheck::unit)
      .def_readonly("applicable", &trial::TrialCheck::applicable)
      .def_readonly("reason", &trial::TrialCheck::reason, "Why not applicable.")
      .def_readonly("value", &trial::TrialCheck::value, "Worst value over the frames (NaN when not applicable).")
      .def_readonly("tolerance", &trial::TrialCheck::tolerance, "Passes when value <= tolerance.")
      .def_readonly("passed", &trial::TrialCheck::passed)
      .def_readonly("worst_time", &trial::TrialCheck::worst_time, "s, the frame of value.")
      .def_readonly("detail", &trial::TrialCheck::detail)
      .def("__repr__", [](const trial::TrialCheck& c) { return "<stance.Check " + trial::format_check(c) + ">"; });

  py::class_<PyAnalysis>(m, "Analysis", "The result of stance.induced_accelerations: labelled arrays, one row per frame.")
      .def_property_readonly("times", [](const PyAnalysis& a) { return a.times; }, "Frame times, s, shape (f,).")
      .def_property_readonly("contributors", [](const PyAnalysis& a) { return a.result.contributors; },
                             "Contributor names: 'total', the actuators, 'gravity', 'velocity' (k of them).")
      .def_property_readonly("coordinates", [](const PyAnalysis& a) { return a.result.coordinates; }, "Coordinate names (n).")
      .def_property_readonly("contacts", [](const PyAnalysis& a) { return a.result.contacts; }, "Contact names, in load order.")
      .def_property_readonly("com", [](const PyAnalysis& a) { return a.com; },
                             "Whole-body mass-centre accelerations, m/s^2 in ground, shape (f, k, 3).")
      .def_property_readonly(
          "qdd", [](const PyAnalysis& a) -> py::object { return a.result.qdd_computed ? py::object(a.qdd) : py::none(); },
          "Coordinate accelerations, rad/s^2 or m/s^2, shape (f, k, n); None when qdd=False.")
      .def_property_readonly("reactions", [](const PyAnalysis& a) { return a.reactions; },
                             "Per contact name: the reaction on the foot at the measured CoP, shape (f, k, 6), columns "
                             "Fx Fy Fz (N) Mx My Mz (N*m), ground axes.")
      .def_property_readonly("measured", [](const PyAnalysis& a) { return a.measured_reactions; },
                             "Per contact name: the measured load at the CoP, shape (f, 6), Fx Fy Fz Mx My Mz.")
      .def_property_readonly("loaded", [](const PyAnalysis& a) { return a.loaded_mask; },
                             "Whether each contact was loaded (its rows candidates), bool, shape (f, contacts).")
      .def_property_readonly("bodies", [](const PyAnalysis& a) { return a.bodies; },
                             "Per requested body: mass-centre linear (m/s^2) then angular (rad/s^2) acceleration, ground, "
                             "shape (f, k, 6).")
      .def_property_readonly("checks", [](const PyAnalysis& a) { return a.result.checks.checks; }, "The sanity checks (Check).")
      .def_property_readonly("passed", [](const PyAnalysis& a) { return a.result.checks.passed(); }, "Every check passed.")
      .def_property_readonly("warnings", [](const PyAnalysis& a) { return a.warnings; }, "Inputs used as given but suspicious.")
      .def_property_readonly("not_computed", [](const PyAnalysis& a) { return a.not_computed; },
                             "Forces of the model that no contributor computes, and why (the command's 'not computed').")
      .def_property_readonly("notes", [](const PyAnalysis& a) { return a.notes; }, "The command summary's notes.")
      .def_property_readonly("sampling", [](const PyAnalysis& a) { return a.result.sampling; })
      .def_property_readonly("kinematics", [](const PyAnalysis& a) { return a.result.kinematics; }, "How q and u were obtained.")
      .def_property_readonly("model", [](const PyAnalysis& a) { return a.model; })
      .def("write_opensim", &PyAnalysis::write_opensim, py::arg("directory"), py::arg("name") = py::none(),
           py::arg("format") = py::none(), py::arg("coordinates") = py::none(), py::arg("in_degrees") = py::none(),
           py::arg("reactions") = py::none(), py::arg("output_precision") = py::none(),
           "Writes the storage files stance-iaa writes (<name>_InducedAccelerations_*.sto; "
           "docs/opensim-compatibility.md#outputs), with the command's header lines, and returns their paths. "
           "None takes the trial's value (its setup's name, format, in_degrees, report_constraint_reactions and "
           "output_precision; without a setup 'stance', 'stance', True, True, 8). coordinates: the coordinate files to "
           "write (None: all). format 'opensim' writes OpenSim's columns with output_precision decimals; 'stance' "
           "numbers that read back exactly.");

  py::class_<PyMuscleTables>(m, "MuscleTables", "The muscle tables of a Trial (Trial.muscle_tables).")
      .def_readonly("times", &PyMuscleTables::times, "Frame times, s, shape (f,).")
      .def_readonly("muscles", &PyMuscleTables::muscles, "Muscle names, ForceSet order (m).")
      .def_readonly("forces", &PyMuscleTables::forces, "Tendon forces, N, shape (f, m); None without tensions.")
      .def_readonly("lengths", &PyMuscleTables::lengths, "Path lengths, m, shape (f, m).")
      .def_readonly("moment_arms", &PyMuscleTables::moment_arms, "Per coordinate: moment arms, m or m/m, shape (f, m).");

  py::class_<PyTrial>(m, "Trial", R"(A trial of an induced acceleration analysis, built from OpenSim files as `stance-iaa`
builds it: an AnalyzeTool setup with an InducedAccelerations analysis (setup=) and/or files and options, one
keyword per stance-iaa flag (docs/python.md#trial). Every file is read when the Trial is made; bad inputs raise
ValueError or stance.FileError with the library's message.)")
      .def(py::init(&make_trial), py::arg("setup") = py::none(), py::kw_only(), py::arg("model") = py::none(),
           py::arg("states") = py::none(), py::arg("coordinates") = py::none(), py::arg("q") = py::none(),
           py::arg("u") = py::none(), py::arg("udot") = py::none(), py::arg("loads") = py::none(),
           py::arg("actuators") = std::vector<Path>{}, py::arg("controls") = py::none(), py::arg("contributors") = "actuators",
           py::arg("forces") = py::none(), py::arg("moment_arms_dir") = py::none(), py::arg("muscles") = py::none(),
           py::arg("groups") = py::none(), py::arg("muscle_forces") = py::none(), py::arg("muscle_defaults") = py::none(),
           py::arg("t0") = py::none(), py::arg("t1") = py::none(), py::arg("grf") = "opensim", py::arg("lowpass") = py::none(),
           py::arg("contact") = py::none(), py::arg("threshold") = py::none(), py::arg("mu") = py::none(),
           py::arg("radius") = py::none(), py::arg("policy") = py::none(), py::arg("all_rows_on") = false,
           py::arg("free_locked_coordinates") = false, py::arg("strict") = false, py::arg("max_passes") = 1,
           py::arg("threads") = 1, py::arg("step_interval") = py::none(), py::arg("bodies") = py::none(),
           py::arg("report_coordinates") = py::none(),
           R"(Every keyword is the stance-iaa flag of its name (stance-iaa --help); None takes the setup's value, else
stance-iaa's default. setup: AnalyzeTool XML; model: .osim (default the setup's); states (q, u and muscle
states) or coordinates (IK .mot; lowpass Hz), or q, u, udot tables (contributors='joint-moments' by inverse
dynamics); loads: ExternalLoads XML; actuators: extra force set files; controls: ControlSet XML;
contributors: 'actuators' (the model's actuators and muscles) or 'joint-moments' (forces= an inverse dynamics
storage, or computed); forces + moment_arms_dir: a MuscleAnalysis's muscle forces and moment-arm files;
muscles: muscles of their own column; groups: {name: [muscles]}; muscle_forces: SO/CMC forces along the
model's paths; muscle_defaults='opensim' fills missing muscle states; contact: a contact model
(stance-iaa --list-models; default the setup's constraints, else 'rolling'); policy 'paper' or 'opensim'
(default 'opensim' with a setup); strict: every suspicious input, failed check and force missing from
'total' raises.)")
      .def_property_readonly("model", &PyTrial::model, "The model (stance.Model).")
      .def_property_readonly("times", [](const PyTrial& t) {
            std::vector<double> out;
            for (Eigen::Index r : t.trial->rows) out.push_back(t.trial->kinematics.time[static_cast<std::size_t>(r)]);
            return vector(Eigen::Map<const Eigen::VectorXd>(out.data(), static_cast<Eigen::Index>(out.size())));
          }, "The times of the frames to analyse, s, shape (f,).")
      .def_property_readonly("contacts", [](const PyTrial& t) {
            std::vector<std::string> out;
            for (const contact::Contact<double>& c : t.trial->contacts) out.push_back(c.name + " (" + c.body + ")");
            return out;
          }, "The contacts, one per measured load, as 'name (body)'.")
      .def_property_readonly("notes", [](const PyTrial& t) { return t.trial->notes; }, "What the summary of stance-iaa notes.")
      .def_property_readonly("not_computed", [](const PyTrial& t) { return t.trial->not_computed; },
                             "Forces of the model that no contributor computes, and why.")
      .def_property_readonly("warnings", [](const PyTrial& t) {
            std::vector<std::string> out = t.trial->kinematics.warnings;
            out.insert(out.end(), t.trial->input_warnings.begin(), t.trial->input_warnings.end());
            if (!t.trial->missing_from_total.empty()) out.push_back(t.trial->missing_from_total_warning());
            return out;
          }, "Inputs used as given but probably wrong (strict=True raises instead).")
      .def("muscle_tables", &muscle_tables_of, py::arg("coordinates") = py::none(),
           R"(The model's muscles at the trial's frames, as stance-iaa's --write-muscle-forces, --write-muscle-lengths
and --write-moment-arms write them: a MuscleTables with times (f,), muscles (m names, ForceSet order), forces
(f, m) tendon forces in N (None when the trial has no muscle tensions: no muscle states, no muscle_forces),
lengths (f, m) path lengths in m, and moment_arms {coordinate: (f, m)} in m or m/m for coordinates
(a list, or ['all']; None: none).)")
      .def("__repr__", [](const PyTrial& t) {
        return "<stance.Trial model '" + t.trial->model().name() + "', " + std::to_string(t.trial->rows.size()) + " frames, " +
               std::to_string(t.trial->contacts.size()) + " contacts>";
      });

  m.def("induced_accelerations", &induced_accelerations_of_trial, py::arg("trial"), py::kw_only(),
        py::arg("contact") = py::none(), py::arg("policy") = py::none(), py::arg("threshold") = py::none(),
        py::arg("mu") = py::none(), py::arg("radius") = py::none(), py::arg("all_rows_on") = py::none(),
        py::arg("max_passes") = py::none(), py::arg("step_interval") = py::none(), py::arg("threads") = py::none(),
        py::arg("strict") = py::none(), py::arg("qdd") = true,
        R"(The induced acceleration analysis of `trial` (a stance.Trial), as stance-iaa runs it. The keywords given
(not None) replace the trial's own, and the trial is then rebuilt (its files read again). qdd=False skips the
coordinate accelerations. The GIL is released; results are identical for any threads. Returns an Analysis.)");
  m.def("induced_accelerations", &induced_accelerations, py::arg("model_file"), py::kw_only(), py::arg("states") = py::none(),
        py::arg("coordinates") = py::none(), py::arg("loads") = py::none(), py::arg("actuators") = std::vector<Path>{},
        py::arg("controls") = py::none(), py::arg("contact") = "rolling", py::arg("policy") = "paper", py::arg("threshold") = 5.0,
        py::arg("mu") = py::none(), py::arg("radius") = py::none(), py::arg("all_rows_on") = false, py::arg("max_passes") = 1,
        py::arg("step_interval") = 1, py::arg("t0") = py::none(), py::arg("t1") = py::none(), py::arg("threads") = 1,
        py::arg("lowpass") = py::none(), py::arg("bodies") = std::vector<std::string>{}, py::arg("qdd") = true,
        py::arg("free_locked_coordinates") = false, py::arg("grf") = "opensim", py::arg("strict") = false,
        py::arg("muscle_forces") = py::none(), py::arg("forces") = py::none(), py::arg("moment_arms_dir") = py::none(),
        py::arg("muscles") = py::none(), py::arg("groups") = py::dict(),
        R"(The induced acceleration analysis of a trial from OpenSim files, as `stance-iaa` with the same flags:
states (q and u by column) or coordinates (u from splines, optional lowpass in Hz); loads an ExternalLoads
XML, one contact of model `contact` (stance-iaa --list-models) per ExternalForce, named after it;
actuators extra actuator set files beside the model's own, driven by controls (a ControlSet XML);
frames the table rows in [t0, t1] (None: the table's ends), every step_interval-th; mu and radius None:
0.65 and 0.01 m. strict: a failed sanity check raises RuntimeError with its message (name, worst frame's
time, value, tolerance). The model's muscles are contributors when the states carry their states;
muscle_forces: a muscle force table (Static Optimization _force.sto, CMC _Actuation_force.sto) applied
along the model's paths instead (stance-iaa --muscle-forces); forces with moment_arms_dir: a force table
times MuscleAnalysis moment arms, on the coordinates with a moment-arm file (--forces --moment-arms-dir),
muscles= the columns kept. groups: {name: [muscles]} columns summing muscles (the rest: 'other_muscles').
The GIL is released during the analysis; results are identical for any threads.
Returns an Analysis (arrays: docs/python.md).)");

  bind_comparison(m);
}
