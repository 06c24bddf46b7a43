// Native muscles on OpenSim's running IAA setup (data/running_hamner2010_subject02_iaa): the 92
// Thelen2003 muscles of the v232 model at the CMC states of its IAA frames. BM_MuscleForces is one
// frame's muscle work: forward kinematics, every muscle's active points, path length, lengthening
// speed, tendon force from its fiber-length state, and its generalized-force column. It alternates
// between two stance frames so that no frame repeats (Data's joint cache serves only a repeated q).
// BM_MuscleForwardKinematics is the kinematics alone, the baseline the muscle work adds to.

#include <benchmark/benchmark.h>

#include <stance/algorithm/kinematics.hpp>
#include <stance/trial/native_muscles.hpp>

#include <string>

namespace {

struct MuscleFrames {
  stance::io::OsimModel osim;
  stance::io::Table states;
  stance::trial::TrialKinematics kinematics;
  stance::trial::NativeMuscles muscles;
  Eigen::Index rows[2] = {10, 11};  // near t = 0.85 s: left foot in stance

  MuscleFrames()
      : osim(stance::io::read_osim(std::string(STANCE_DATA_DIR) +
                                   "/running_hamner2010_subject02_iaa/subject02_running_RRA_cycle02_sim02_07_v232.osim")),
        states(stance::io::read_storage(std::string(STANCE_DATA_DIR) +
                                        "/running_hamner2010_subject02_iaa/subject02_running_CMC_states_at_IAA_times.sto")),
        kinematics(stance::trial::kinematics_from_states(osim.model, states)),
        muscles(osim) {
    muscles.use_states(states);
  }
};

const MuscleFrames& frames() {
  static const MuscleFrames f;
  return f;
}

void BM_MuscleForces(benchmark::State& state) {
  const MuscleFrames& f = frames();
  stance::trial::NativeMuscles::Evaluator evaluator(f.muscles);
  const Eigen::Index n = f.osim.model.nv(), m = static_cast<Eigen::Index>(f.muscles.size());
  Eigen::MatrixXd F(n, m);
  const Eigen::VectorXd q[2] = {f.kinematics.q.row(f.rows[0]).transpose(), f.kinematics.q.row(f.rows[1]).transpose()};
  const Eigen::VectorXd u[2] = {f.kinematics.u.row(f.rows[0]).transpose(), f.kinematics.u.row(f.rows[1]).transpose()};
  int i = 0;
  for (auto _ : state) {
    evaluator.evaluate(q[i], u[i], f.kinematics.time[static_cast<std::size_t>(f.rows[i])], f.rows[i]);
    evaluator.columns(F);
    benchmark::DoNotOptimize(F.data());
    benchmark::ClobberMemory();
    i = 1 - i;
  }
  state.counters["muscles"] = static_cast<double>(m);
  state.counters["nonzeros"] = static_cast<double>((F.array() != 0.0).count());
}

void BM_MuscleForwardKinematics(benchmark::State& state) {
  const MuscleFrames& f = frames();
  stance::Data<double> data(f.osim.model);
  const Eigen::VectorXd q[2] = {f.kinematics.q.row(f.rows[0]).transpose(), f.kinematics.q.row(f.rows[1]).transpose()};
  const Eigen::VectorXd u[2] = {f.kinematics.u.row(f.rows[0]).transpose(), f.kinematics.u.row(f.rows[1]).transpose()};
  int i = 0;
  for (auto _ : state) {
    stance::forward_kinematics(f.osim.model, data, q[i], u[i]);
    benchmark::DoNotOptimize(data.X_GB.data());
    benchmark::ClobberMemory();
    i = 1 - i;
  }
}

}  // namespace

BENCHMARK(BM_MuscleForces);
BENCHMARK(BM_MuscleForwardKinematics);
