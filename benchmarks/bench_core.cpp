// Timings of stance's algorithms on the 37-coordinate reference gait model at its reference pose,
// with random speeds u, accelerations q̈ and forces τ (fixed seed), for Scalar = double and float.
// Every benchmark reuses one model and one Data per scalar type, created once; nothing allocates
// inside the timed loops. The benchmarks that run forward kinematics alternate between two poses
// (q and q2), so that Data's joint cache, which serves a pass at the same q as the last one, never
// turns a repeated call into a cache hit: each timed call evaluates every joint, as a new frame does. Run with --benchmark_format=json for machine-readable output.

#include <benchmark/benchmark.h>

#include <stance/samples/reference_gait_model.hpp>
#include <stance/stance.hpp>

#include <stance/contact/constraint_system.hpp>

#include <random>

namespace {

template <class S> struct Problem {
  stance::Model<S> model;
  stance::Data<S> data;
  stance::VectorX<S> q, q2, u, qdd, tau;
  bool second = false;  ///< which pose the next call uses
  int calcn_r;
  stance::Vector3<S> p_calcn;  ///< a point of calcn_r: its mass centre, body frame
  Eigen::Matrix<S, 3, Eigen::Dynamic> J;

  /// `pose` is q (q2 is a small step from it); `point_body` the body of the point Jacobian.
  Problem(stance::Model<S> m, const Eigen::VectorXd& pose, const std::string& point_body)
      : model(std::move(m)), data(model), calcn_r(model.body_index(point_body)),
        p_calcn(model.body(calcn_r).p_BoBcm_B), J(3, model.nv()) {
    q = pose.cast<S>();
    std::mt19937_64 rng(20100901);
    std::uniform_real_distribution<double> uniform(-1.0, 1.0);
    auto random = [&] {
      stance::VectorX<S> x(model.nv());
      for (int i = 0; i < model.nv(); ++i) x(i) = S(uniform(rng));
      return x;
    };
    u = random();
    qdd = random();
    tau = random();
    tau *= S(50);  // N·m / N, of the order of joint moments in running
    q2 = q + S(0.01) * random();
  }

  /// q and q2 in turn.
  const stance::VectorX<S>& next_q() {
    second = !second;
    return second ? q2 : q;
  }
};

/// A free-floating humanoid of single-axis revolute joints, 29 dof on 24 bodies: pelvis (free),
/// per leg hip yaw, roll and pitch, knee, ankle pitch and roll; a torso yaw; per arm shoulder
/// pitch, roll and yaw, elbow, wrist. The kind of model published per-algorithm timings of other
/// libraries are measured on (a 29-dof humanoid), to separate what the algorithms cost from what the
/// gait model's CustomJoints cost (three rotations each, the knees' spline translations). Masses
/// and lengths are round figures of an adult; each revolute joint that is not the limb segment's
/// last has a light link (0.3–0.5 kg), as in a URDF humanoid.
stance::Model<double> make_revolute_humanoid() {
  using stance::Joint;
  using V = Eigen::Vector3d;
  stance::ModelBuilder<double> builder("revolute_humanoid");
  builder.set_gravity(V(0, 0, -9.81));
  auto mass = [](double m, const V& com, double radius) {  // a point mass spread to a small sphere
    const double I = 0.4 * m * radius * radius;
    return stance::MassProperties<double>::from_moments(m, com, I, I, I, 0.0, 0.0, 0.0);
  };
  auto at = [](const V& p) { return stance::Transform<double>::translation(p); };
  builder.add_body("pelvis", "ground", Joint<double>::free("root", {"rx", "ry", "rz", "tx", "ty", "tz"}),
                   mass(10.0, V(0, 0, 0.05), 0.12));
  for (const char* side : {"l", "r"}) {
    const std::string s(side);
    const double y = s == "l" ? 0.09 : -0.09;
    auto pin = [&](const std::string& joint, const V& axis) { return Joint<double>::pin(joint + "_" + s, joint + "_" + s, axis); };
    builder.add_body("hip_yaw_link_" + s, "pelvis", pin("hip_yaw", V::UnitZ()), mass(0.5, V(0, 0, -0.02), 0.04), at(V(0, y, -0.05)));
    builder.add_body("hip_roll_link_" + s, "hip_yaw_link_" + s, pin("hip_roll", V::UnitX()), mass(0.5, V(0, 0, -0.02), 0.04));
    builder.add_body("thigh_" + s, "hip_roll_link_" + s, pin("hip_pitch", V::UnitY()), mass(7.0, V(0, 0, -0.18), 0.08));
    builder.add_body("shank_" + s, "thigh_" + s, pin("knee", V::UnitY()), mass(3.5, V(0, 0, -0.18), 0.05), at(V(0, 0, -0.42)));
    builder.add_body("ankle_link_" + s, "shank_" + s, pin("ankle_pitch", V::UnitY()), mass(0.3, V(0, 0, 0), 0.03), at(V(0, 0, -0.40)));
    builder.add_body("foot_" + s, "ankle_link_" + s, pin("ankle_roll", V::UnitX()), mass(1.2, V(0.05, 0, -0.04), 0.05));
    builder.add_body("shoulder_pitch_link_" + s, "pelvis", pin("shoulder_pitch", V::UnitY()), mass(0.3, V(0, 0, 0), 0.03),
                     at(V(0, 2.0 * y, 0.50)));
    builder.add_body("shoulder_roll_link_" + s, "shoulder_pitch_link_" + s, pin("shoulder_roll", V::UnitX()), mass(0.3, V(0, 0, 0), 0.03));
    builder.add_body("upper_arm_" + s, "shoulder_roll_link_" + s, pin("shoulder_yaw", V::UnitZ()), mass(2.0, V(0, 0, -0.14), 0.04));
    builder.add_body("forearm_" + s, "upper_arm_" + s, pin("elbow", V::UnitY()), mass(1.2, V(0, 0, -0.12), 0.03), at(V(0, 0, -0.28)));
    builder.add_body("hand_" + s, "forearm_" + s, pin("wrist", V::UnitZ()), mass(0.5, V(0, 0, -0.06), 0.03), at(V(0, 0, -0.26)));
  }
  builder.add_body("torso", "pelvis", Joint<double>::pin("torso_yaw", "torso_yaw", V::UnitZ()), mass(25.0, V(0, 0, 0.25), 0.15),
                   at(V(0, 0, 0.10)));
  return builder.build();
}

enum class Fixture { Gait, Humanoid };

/// The fixture of scalar S on the 37-dof reference gait model (Gait) or the 29-dof revolute
/// humanoid, built on first use and shared by all benchmarks of that scalar and model.
template <class S, Fixture kModel = Fixture::Gait> Problem<S>& problem() {
  if constexpr (kModel == Fixture::Gait) {
    static Problem<S> p(stance::samples::make_reference_gait_model().cast<S>(), stance::samples::reference_gait_pose(),
                        "calcn_r");
    return p;
  } else {
    static Problem<S> p = [] {
      const stance::Model<double> model = make_revolute_humanoid();
      std::mt19937_64 rng(29);
      std::uniform_real_distribution<double> angle(-0.5, 0.5);
      Eigen::VectorXd q(model.nv());
      for (int i = 0; i < model.nv(); ++i) q(i) = angle(rng);
      q(5) += 0.95;  // pelvis height
      return Problem<S>(model.cast<S>(), q, "foot_r");
    }();
    return p;
  }
}

template <class S> void set_counters(benchmark::State& state, const Problem<S>& p) {
  state.counters["nv"] = p.model.nv();
  state.counters["bodies"] = p.model.num_bodies() - 1;
}

template <class S, Fixture kModel = Fixture::Gait> void BM_ForwardKinematics(benchmark::State& state) {
  Problem<S>& p = problem<S, kModel>();
  for (auto _ : state) {
    stance::forward_kinematics(p.model, p.data, p.next_q());
    benchmark::DoNotOptimize(p.data.X_GB.data());
    benchmark::ClobberMemory();
  }
  set_counters(state, p);
}

template <class S, Fixture kModel = Fixture::Gait> void BM_ForwardKinematicsVelocity(benchmark::State& state) {
  Problem<S>& p = problem<S, kModel>();
  for (auto _ : state) {
    benchmark::DoNotOptimize(p.u.data());
    stance::forward_kinematics(p.model, p.data, p.next_q(), p.u);
    benchmark::DoNotOptimize(p.data.a_bias.data());
    benchmark::ClobberMemory();
  }
  set_counters(state, p);
}

template <class S, Fixture kModel = Fixture::Gait> void BM_Crba(benchmark::State& state) {
  Problem<S>& p = problem<S, kModel>();
  for (auto _ : state) {
    benchmark::DoNotOptimize(stance::crba(p.model, p.data, p.next_q()).data());
    benchmark::ClobberMemory();
  }
  set_counters(state, p);
}

template <class S, Fixture kModel = Fixture::Gait> void BM_Rnea(benchmark::State& state) {
  Problem<S>& p = problem<S, kModel>();
  for (auto _ : state) {
    benchmark::DoNotOptimize(p.u.data());
    benchmark::DoNotOptimize(p.qdd.data());
    benchmark::DoNotOptimize(stance::rnea(p.model, p.data, p.next_q(), p.u, p.qdd).data());
    benchmark::ClobberMemory();
  }
  set_counters(state, p);
}

template <class S, Fixture kModel = Fixture::Gait> void BM_Aba(benchmark::State& state) {
  Problem<S>& p = problem<S, kModel>();
  for (auto _ : state) {
    benchmark::DoNotOptimize(p.u.data());
    benchmark::DoNotOptimize(p.tau.data());
    benchmark::DoNotOptimize(stance::aba(p.model, p.data, p.next_q(), p.u, p.tau).data());
    benchmark::ClobberMemory();
  }
  set_counters(state, p);
}

template <class S> void BM_GravityForce(benchmark::State& state) {
  Problem<S>& p = problem<S>();
  for (auto _ : state) {
    benchmark::DoNotOptimize(stance::gravity_force(p.model, p.data, p.next_q()).data());
    benchmark::ClobberMemory();
  }
  set_counters(state, p);
}

/// The Jacobian alone: forward kinematics runs once before the timed loop.
template <class S> void BM_PointJacobian(benchmark::State& state) {
  Problem<S>& p = problem<S>();
  stance::forward_kinematics(p.model, p.data, p.q);
  for (auto _ : state) {
    benchmark::DoNotOptimize(p.p_calcn.data());
    stance::point_jacobian(p.model, p.data, p.calcn_r, p.p_calcn, p.J);
    benchmark::DoNotOptimize(p.J.data());
    benchmark::ClobberMemory();
  }
  set_counters(state, p);
}

template <class S> void BM_CenterOfMassJacobian(benchmark::State& state) {
  Problem<S>& p = problem<S>();
  stance::forward_kinematics(p.model, p.data, p.q);
  for (auto _ : state) {
    benchmark::DoNotOptimize(p.data.X_GB.data());
    stance::center_of_mass_jacobian(p.model, p.data, p.J);
    benchmark::DoNotOptimize(p.J.data());
    benchmark::ClobberMemory();
  }
  set_counters(state, p);
}

}  // namespace

/// A stance frame of both feet: Rolling at each CoP (a point under each calcaneus), all rows on, with
/// 124 contributor columns (random generalized forces; the bias only in one column, as for
/// "velocity"). The mission's unit of work minus the outputs.
template <class S> struct ContactFrame {
  Problem<S>& p = problem<S>();
  stance::contact::ConstraintSystem<S> contacts;
  stance::MatrixX<S> M, F, B, lambda, qdd;
  std::vector<stance::contact::ContactInput> inputs{2};
  static constexpr int kColumns = 124;

  static stance::contact::ConstraintSystemOptions all_rows_on() {
    stance::contact::ConstraintSystemOptions options;
    options.policy = stance::contact::ActivationPolicy::AllRowsOn;
    return options;
  }

  ContactFrame()
      : contacts(p.model,
                 {stance::contact::Contact<S>::template at_cop<stance::contact::Rolling>("right", "calcn_r"),
                  stance::contact::Contact<S>::template at_cop<stance::contact::Rolling>("left", "calcn_l")},
                 all_rows_on()) {
    stance::forward_kinematics(p.model, p.data, p.q, p.u);
    const char* feet[2] = {"calcn_r", "calcn_l"};
    for (int i = 0; i < 2; ++i) {
      const int body = p.model.body_index(feet[i]);
      const stance::Vector3<S> cop = p.data.X_GB[body].apply(stance::Vector3<S>(S(0.1), S(-0.02), S(0)));
      for (int k = 0; k < 3; ++k) inputs[static_cast<std::size_t>(i)].cop_G(k) = stance::scalar_value(cop(k));
      inputs[static_cast<std::size_t>(i)].force_G = Eigen::Vector3d(0.0, 600.0, 0.0);
    }
    contacts.prepare(p.data, inputs);
    M = stance::crba(p.model, p.data, p.q);
    std::mt19937_64 rng(124);
    std::uniform_real_distribution<double> uniform(-50.0, 50.0);
    F.resize(p.model.nv(), kColumns);
    for (Eigen::Index j = 0; j < F.cols(); ++j)
      for (Eigen::Index i = 0; i < F.rows(); ++i) F(i, j) = S(uniform(rng));
    contacts.settle(M, F.col(0));
    B = stance::MatrixX<S>::Zero(contacts.rows(), kColumns);
    B.col(kColumns - 1) = contacts.bias();
    lambda.resize(contacts.rows(), kColumns);
    qdd.resize(p.model.nv(), kColumns);
  }
};

template <class S> ContactFrame<S>& contact_frame() {
  static ContactFrame<S> frame;
  return frame;
}

/// Contact kinematics and rows at both CoPs, activation and the factorization of M and S = C M⁻¹ Cᵀ
/// (8 rows), from a frame whose forward kinematics and M are done.
template <class S> void BM_ContactRowsAndFactor(benchmark::State& state) {
  ContactFrame<S>& f = contact_frame<S>();
  stance::forward_kinematics(f.p.model, f.p.data, f.p.q, f.p.u);
  for (auto _ : state) {
    f.contacts.prepare(f.p.data, f.inputs);
    f.contacts.settle(f.M, f.F.col(0));
    benchmark::ClobberMemory();
  }
  state.counters["rows"] = f.contacts.rows();
}

/// The factorization alone: Cholesky of M, Y = M⁻¹Cᵀ, S and its pivoted Cholesky.
template <class S> void BM_FactorMassAndSchur(benchmark::State& state) {
  ContactFrame<S>& f = contact_frame<S>();
  stance::ConstrainedSolver<S> solver(f.p.model.nv(), f.contacts.rows());
  const stance::MatrixX<S> C = f.contacts.active_rows();
  for (auto _ : state) {
    solver.factor(f.M, C);
    benchmark::ClobberMemory();
  }
  state.counters["rows"] = static_cast<double>(C.rows());
}

/// λ of all 124 columns without q̈ (what the reactions and mass-centre outputs need).
template <class S> void BM_Solve124Multipliers(benchmark::State& state) {
  ContactFrame<S>& f = contact_frame<S>();
  for (auto _ : state) {
    f.contacts.solve_multipliers(f.F, f.B, f.lambda);
    benchmark::DoNotOptimize(f.lambda.data());
    benchmark::ClobberMemory();
  }
  state.counters["columns"] = ContactFrame<S>::kColumns;
}

/// λ and q̈ of all 124 columns.
template <class S> void BM_Solve124WithQdd(benchmark::State& state) {
  ContactFrame<S>& f = contact_frame<S>();
  for (auto _ : state) {
    f.contacts.solve(f.F, f.B, f.lambda, f.qdd);
    benchmark::DoNotOptimize(f.qdd.data());
    benchmark::ClobberMemory();
  }
  state.counters["columns"] = ContactFrame<S>::kColumns;
}

/// The OpenSim-style loop in stance's own algebra: for every column, factor the constrained system
/// again and solve that column alone (what InducedAccelerations does per contributor). The baseline
/// for the ratio the mission is about, measured in the same run.
template <class S> void BM_Solve124OneFactorPerColumn(benchmark::State& state) {
  ContactFrame<S>& f = contact_frame<S>();
  stance::ConstrainedSolver<S> solver(f.p.model.nv(), f.contacts.rows());
  const stance::MatrixX<S> C = f.contacts.active_rows();
  for (auto _ : state) {
    for (int j = 0; j < ContactFrame<S>::kColumns; ++j) {
      solver.factor(f.M, C);
      solver.solve(f.F.col(j), f.B.col(j), f.lambda.col(j), f.qdd.col(j));
    }
    benchmark::DoNotOptimize(f.qdd.data());
    benchmark::ClobberMemory();
  }
  state.counters["columns"] = ContactFrame<S>::kColumns;
}

// The same algorithms on the 29-dof revolute humanoid (make_revolute_humanoid), double.
BENCHMARK_TEMPLATE(BM_ForwardKinematics, double, Fixture::Humanoid)->Name("BM_HumanoidForwardKinematics");
BENCHMARK_TEMPLATE(BM_ForwardKinematicsVelocity, double, Fixture::Humanoid)->Name("BM_HumanoidForwardKinematicsVelocity");
BENCHMARK_TEMPLATE(BM_Crba, double, Fixture::Humanoid)->Name("BM_HumanoidCrba");
BENCHMARK_TEMPLATE(BM_Rnea, double, Fixture::Humanoid)->Name("BM_HumanoidRnea");
BENCHMARK_TEMPLATE(BM_Aba, double, Fixture::Humanoid)->Name("BM_HumanoidAba");
BENCHMARK_TEMPLATE(BM_ForwardKinematics, double);
BENCHMARK_TEMPLATE(BM_ForwardKinematics, float);
BENCHMARK_TEMPLATE(BM_ForwardKinematicsVelocity, double);
BENCHMARK_TEMPLATE(BM_ForwardKinematicsVelocity, float);
BENCHMARK_TEMPLATE(BM_Crba, double);
BENCHMARK_TEMPLATE(BM_Crba, float);
BENCHMARK_TEMPLATE(BM_Rnea, double);
BENCHMARK_TEMPLATE(BM_Rnea, float);
BENCHMARK_TEMPLATE(BM_Aba, double);
BENCHMARK_TEMPLATE(BM_Aba, float);
BENCHMARK_TEMPLATE(BM_GravityForce, double);
BENCHMARK_TEMPLATE(BM_GravityForce, float);
BENCHMARK_TEMPLATE(BM_PointJacobian, double);
BENCHMARK_TEMPLATE(BM_PointJacobian, float);
BENCHMARK_TEMPLATE(BM_CenterOfMassJacobian, double);
BENCHMARK_TEMPLATE(BM_CenterOfMassJacobian, float);
BENCHMARK_TEMPLATE(BM_ContactRowsAndFactor, double);
BENCHMARK_TEMPLATE(BM_ContactRowsAndFactor, float);
BENCHMARK_TEMPLATE(BM_FactorMassAndSchur, double);
BENCHMARK_TEMPLATE(BM_FactorMassAndSchur, float);
BENCHMARK_TEMPLATE(BM_Solve124Multipliers, double);
BENCHMARK_TEMPLATE(BM_Solve124Multipliers, float);
BENCHMARK_TEMPLATE(BM_Solve124WithQdd, double);
BENCHMARK_TEMPLATE(BM_Solve124WithQdd, float);
BENCHMARK_TEMPLATE(BM_Solve124OneFactorPerColumn, double);
