// The OpenSim-style baseline, BM_SimbodyIaaFrame: the running model (running_trial.hpp) rebuilt in
// Simbody 3.7 (tests/support/simbody_tree.hpp: CustomJoints as MobilizedBody::FunctionBased, as
// OpenSim builds them), the loaded foot's active rolling rows as Simbody constraints at the CoP
// (PointInPlane with ground Y, NoSlip1D along ground X and Z, ConstantAngle between ground X and the
// foot axis along ground Z: the equivalence tests/simbody/test_simbody_contact.cpp checks), and per frame what
// OpenSim's InducedAccelerations does: set q and u, then for every one of the 124 contributors set its
// generalized forces (mobility forces), gravity on or off and u (measured or zero), realize
// Stage::Acceleration, and read q̈, the constraint multipliers and the mass-centre acceleration.
//
// In the baseline's favour: the constraints are built once for the frame, outside the timed loop
// (OpenSim moves them to the CoP every frame; PointInPlane's height is a topology-stage parameter
// in Simbody), and u is written only when it changes between contributors.
//
// Debian builds Simbody without NDEBUG and SimTKcommon's StateImpl.h changes class layouts with it,
// so this translation unit is compiled with -UNDEBUG (benchmarks/CMakeLists.txt); EIGEN_NO_DEBUG
// keeps Eigen's inline functions identical to those of the other translation units.

#define EIGEN_NO_DEBUG 1

#include "running_trial.hpp"
#include "support/simbody_tree.hpp"

#include <benchmark/benchmark.h>

#include <stance/algorithm/kinematics.hpp>
#include <stance/contact/activation.hpp>

#include <Simbody.h>

#include <cmath>
#include <memory>

namespace {

using stance::bench::running_trial;
using stance::bench::RunningFrame;
using stance::bench::RunningTrial;

struct SimbodyFrame {
  const RunningTrial& t = running_trial();
  const RunningFrame& f = t.benchmark_frame();
  std::unique_ptr<stance::testing::SimbodyTree> sim;
  Eigen::MatrixXd F;  ///< n × 124 generalized forces: total, the 121 columns, gravity (0), velocity (0)
  int rows = 0;
  Eigen::Vector3d com_gravity_stance, com_total_stance;
  double g = 0.0;

  SimbodyFrame() {
    stance::iaa::Engine<double> engine(t.model, t.contacts, t.columns, t.options);
    const auto& result = engine.analyze(f.q, f.u, f.inputs, f.F);
    const int k = engine.columns();
    com_total_stance = result.com.col(0);
    com_gravity_stance = result.com.col(k - 2);
    const stance::contact::FrameActivation& activation = engine.constraints().activation();
    rows = activation.rows;
    stance::Data<double> data(t.model);
    stance::forward_kinematics(t.model, data, f.q);
    auto add = [&](SimTK::SimbodyMatterSubsystem& matter, const std::vector<SimTK::MobilizedBodyIndex>& mobod) {
      using stance::testing::to_simtk;
      for (std::size_t c = 0; c < t.contacts.size(); ++c) {
        const stance::contact::ContactReport& report = activation.contacts[c];
        if (!report.loaded) continue;
        const int foot = t.model.body_index(t.contacts[c].body);
        const Eigen::Matrix3d& R_GB = data.X_GB[static_cast<std::size_t>(foot)].R;
        const Eigen::Vector3d& p_GoP_G = f.inputs[c].cop_G;
        SimTK::MobilizedBody& ground = matter.updGround();
        SimTK::MobilizedBody& body = matter.updMobilizedBody(mobod[static_cast<std::size_t>(foot)]);
        // Rows in stance's Rolling order: NonPenetrate, NoSlipX, NoSlipZ, NoTwistY.
        if (stance::contact::is_on(report.reasons[0]))
          SimTK::Constraint::PointInPlane(ground, SimTK::UnitVec3(0, 1, 0), p_GoP_G.y(), body, to_simtk(report.p_BoCoP_B));
        if (stance::contact::is_on(report.reasons[1]))
          SimTK::Constraint::NoSlip1D(ground, to_simtk(p_GoP_G), SimTK::UnitVec3(1, 0, 0), ground, body);
        if (stance::contact::is_on(report.reasons[2]))
          SimTK::Constraint::NoSlip1D(ground, to_simtk(p_GoP_G), SimTK::UnitVec3(0, 0, 1), ground, body);
        if (stance::contact::is_on(report.reasons[3])) {
          const Eigen::Vector3d b_B = R_GB.transpose() * Eigen::Vector3d::UnitZ();
          SimTK::Constraint::ConstantAngle(ground, SimTK::UnitVec3(1, 0, 0), body, SimTK::UnitVec3(to_simtk(b_B)));
        }
      }
    };
    sim = std::make_unique<stance::testing::SimbodyTree>(t.model, true, add);
    g = t.model.gravity().norm();
    F.setZero(t.model.nv(), k);
    F.middleCols(1, f.F.cols()) = f.F;
    F.col(0) = f.F.rowwise().sum();
  }
};

void BM_SimbodyIaaFrame(benchmark::State& state) {
  static SimbodyFrame frame;
  SimbodyFrame& s = frame;
  stance::testing::SimbodyTree& sim = *s.sim;
  const int k = static_cast<int>(s.F.cols());
  const SimTK::SimbodyMatterSubsystem& matter = sim.matter();
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(s.t.model.nv());
  double worst_gravity = 0.0, worst_total = 0.0;
  int constraint_rows = 0;
  for (auto _ : state) {
    sim.set_state(s.f.q, s.f.u);
    bool measured_u = true;
    for (int j = 0; j < k; ++j) {
      const bool total = j == 0, gravity = j == k - 2, velocity = j == k - 1;
      const bool want_u = total || velocity;
      if (want_u != measured_u) {
        sim.state().updU() = sim.to_u_vector(want_u ? s.f.u : zero);
        measured_u = want_u;
      }
      sim.gravity().setMagnitude(sim.state(), total || gravity ? s.g : 0.0);
      const Eigen::VectorXd udot = sim.constrained_dynamics(s.F.col(j));
      benchmark::DoNotOptimize(udot.data());
      constraint_rows = 0;
      for (SimTK::ConstraintIndex c(0); c < matter.getNumConstraints(); ++c) {
        const SimTK::Vector lambda = matter.getConstraint(c).getMultipliersAsVector(sim.state());
        constraint_rows += lambda.size();
        benchmark::DoNotOptimize(&lambda[0]);
      }
      const SimTK::Vec3 a_com = matter.calcSystemMassCenterAccelerationInGround(sim.state());
      benchmark::DoNotOptimize(&a_com[0]);
      if (gravity || total) {
        const Eigen::Vector3d& ref = gravity ? s.com_gravity_stance : s.com_total_stance;
        double& worst = gravity ? worst_gravity : worst_total;
        for (int i = 0; i < 3; ++i) worst = std::max(worst, std::abs(a_com[i] - ref(i)));
      }
    }
  }
  state.counters["contributors"] = k;
  state.counters["rows"] = constraint_rows;
  state.counters["stance_rows"] = s.rows;
  // The same problem as BM_IaaFrame: stance's and Simbody's mass-centre accelerations (m/s²) of the
  // gravity column (u = 0) and of the total column (Simbody's FunctionBased velocity terms are
  // approximate for some joint layouts, see simbody_tree.hpp, so "total" may differ more).
  state.counters["com_gravity_diff"] = worst_gravity;
  state.counters["com_total_diff"] = worst_total;
  state.counters["exact_velocity_terms"] = sim.exact_velocity_terms() ? 1 : 0;
}

}  // namespace

BENCHMARK(BM_SimbodyIaaFrame)->Unit(benchmark::kMillisecond);
