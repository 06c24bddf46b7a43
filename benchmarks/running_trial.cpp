// Reads and precomputes the running trial of running_trial.hpp.

#include "running_trial.hpp"

#include <stance/trial/native_muscles.hpp>
#include <stance/trial/actuator_forces.hpp>
#include <stance/trial/ground_reactions.hpp>
#include <stance/trial/inverse_dynamics.hpp>
#include <stance/trial/analyze.hpp>
#include <stance/io/actuators.hpp>
#include <stance/io/controls.hpp>
#include <stance/io/osim.hpp>
#include <stance/io/storage.hpp>

#include <cmath>
#include <memory>
#include <stdexcept>
#include <random>

namespace stance::bench {
namespace {

const std::string kDir = std::string(STANCE_DATA_DIR) + "/running_hamner2010_subject02_iaa/";
// The demo's window of the trial (scripts/demo): right stance, flight, left stance, flight.
constexpr double kTimeBegin = 0.72, kTimeEnd = 1.42;
constexpr double kBenchmarkTime = 0.85;  ///< s, mid left stance

RunningTrial* load() {
  auto* t = new RunningTrial;
  t->model_file = kDir + "subject02_running_RRA_cycle02_sim02_07_v232.osim";
  t->coordinates_file = kDir + "subject02_running_arms_ik.mot";
  t->grf_file = kDir + "subject02_grf_HiFreq.xml";
  t->actuator_file = kDir + "gait2392_CMC_Actuators_232.xml";
  t->controls_file = kDir + "subject02_running_CMC_controls.xml";
  const io::OsimModel osim = io::read_osim(t->model_file);
  t->model = osim.model;
  const Model<double>& model = t->model;
  const int n = model.nv();

  // The muscles' own paths (native, trial/native_muscles.hpp) give each column's geometry; the
  // inverse-dynamics frames have no muscle states, so the tensions are seeded (see the header).
  trial::NativeMuscles native(osim);
  trial::NativeMuscles::Evaluator paths(native);
  t->muscles = native.names();
  const Eigen::Index nm = static_cast<Eigen::Index>(t->muscles.size());
  t->max_force.resize(nm);
  t->phase.resize(nm);
  std::mt19937_64 rng(20100902);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  for (Eigen::Index j = 0; j < nm; ++j) {
    t->max_force(j) = 200.0 + 1800.0 * uniform(rng);
    t->phase(j) = 2.0 * M_PI * uniform(rng);
  }

  const io::ControlSet controls = io::read_controls(t->controls_file);
  const io::ActuatorSet set = io::read_actuators(t->actuator_file);
  const trial::ActuatorForces actuators(model, set.actuators, set.file, &controls);
  const auto loads = std::make_shared<const trial::GroundReactions>(trial::GroundReactions::read(t->grf_file, model));

  // Inverse dynamics as the demo runs it (IK, OpenSim's 15 Hz low-pass, quintic splines, the measured
  // ground reactions on the feet): q, u and the generalized forces that, with gravity, velocity and
  // the measured loads, produce the measured motion.
  trial::InverseDynamicsOptions id_options;
  id_options.time_begin = kTimeBegin;
  id_options.time_end = kTimeEnd;
  id_options.lowpass_cutoff_hz = 15.0;
  id_options.ground_reactions = loads;
  const trial::InverseDynamicsResult id = trial::run_inverse_dynamics(model, io::read_storage(t->coordinates_file), id_options);

  t->columns = t->muscles;
  for (const std::string& a : actuators.names()) t->columns.push_back(a);
  t->columns.push_back("inverse_dynamics_remainder");
  const contact::ActivationParameters p{15.0, 0.65, 0.01};
  t->contacts = {contact::Contact<double>::at_cop<contact::Rolling>("right", "calcn_r", p),
                 contact::Contact<double>::at_cop<contact::Rolling>("left", "calcn_l", p)};
  t->options.contacts.policy = contact::ActivationPolicy::Paper;
  t->options.compute_qdd = false;

  iaa::Engine<double> engine(model, t->contacts, t->columns, t->options);
  Data<double> data(model);
  Eigen::MatrixXd F_act;
  const Eigen::Index columns = static_cast<Eigen::Index>(t->columns.size());
  double best = 1e300;
  for (Eigen::Index r = 0; r < id.num_frames(); ++r) {
    RunningFrame f;
    f.row = r;
    f.time = id.times[static_cast<std::size_t>(r)];
    f.q = id.q.row(r).transpose();
    f.u = id.u.row(r).transpose();
    f.tau = id.generalized_forces.row(r).transpose();
    f.inputs.resize(2);
    for (std::size_t c = 0; c < 2; ++c) {
      const ExternalWrench<double> w = loads->wrench(c, f.time);
      f.inputs[c].cop_G = w.p_GoP_G;
      f.inputs[c].force_G = w.force_G;
    }
    f.F.setZero(n, columns);
    paths.evaluate(f.q, f.u, f.time, r);
    for (Eigen::Index j = 0; j < nm; ++j) f.F.col(j) = paths.unit_forces().col(j) * t->tension(j, f.time);
    forward_kinematics(model, data, f.q);
    actuators.forces(data, f.time, F_act);
    f.F.middleCols(nm, F_act.cols()) = F_act;
    f.F.col(columns - 1) = f.tau - f.F.leftCols(columns - 1).rowwise().sum();
    f.entries = SparseColumns<double>(n, static_cast<int>(columns));
    f.entries.set_columns(0, f.F);
    engine.analyze(f.q, f.u, f.inputs, f.F);
    const contact::FrameActivation& activation = engine.constraints().activation();
    f.active_rows = activation.rows;
    t->all.push_back(f);
    if (activation.contacts[1].loaded && !activation.contacts[0].loaded) {
      if (std::abs(f.time - kBenchmarkTime) < best) {
        best = std::abs(f.time - kBenchmarkTime);
        t->frame = t->stance.size();
      }
      t->stance.push_back(f);
    }
  }
  if (t->stance.size() < 2) throw std::runtime_error("running_trial: fewer than two left-stance frames in " + t->coordinates_file);
  if (t->frame + 1 >= t->stance.size()) t->frame = t->stance.size() - 2;
  return t;
}

}  // namespace

double RunningTrial::tension(Eigen::Index j, double t) const {
  return max_force(j) * (0.2 + 0.8 * std::abs(std::sin(9.0 * t + phase(j))));
}

const RunningTrial& running_trial() {
  static const RunningTrial* trial = load();  // never freed: benchmarks read it until exit
  return *trial;
}

}  // namespace stance::bench
