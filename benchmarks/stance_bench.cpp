// Timings of stance's algorithms on the 37-coordinate reference gait model at its reference pose,
// with random speeds u, accelerations q̈ and forces τ (fixed seed), for Scalar = double and float.
// Every benchmark reuses one model and one Data per scalar type, created once; nothing allocates
// inside the timed loops. Run with --benchmark_format=json for machine-readable output.

#include <benchmark/benchmark.h>

#include <reference_gait_model.hpp>
#include <stance/stance.hpp>

#include <random>

namespace {

template <class S> struct Problem {
  stance::Model<S> model;
  stance::Data<S> data;
  stance::VectorX<S> q, u, qdd, tau;
  int calcn_r;
  stance::Vector3<S> p_calcn;  ///< a point of calcn_r: its mass centre, body frame
  Eigen::Matrix<S, 3, Eigen::Dynamic> J;

  explicit Problem(stance::Model<S> m)
      : model(std::move(m)), data(model), calcn_r(model.body_index("calcn_r")),
        p_calcn(model.body(calcn_r).p_BoBcm_B), J(3, model.nv()) {
    q = stance::examples::reference_gait_pose().cast<S>();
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
  }
};

/// The fixture of scalar S, built on first use and shared by all benchmarks of that scalar.
template <class S> Problem<S>& problem() {
  static Problem<S> p(stance::examples::make_reference_gait_model().cast<S>());
  return p;
}

template <class S> void set_counters(benchmark::State& state, const Problem<S>& p) {
  state.counters["nv"] = p.model.nv();
  state.counters["bodies"] = p.model.num_bodies() - 1;
}

template <class S> void BM_ForwardKinematics(benchmark::State& state) {
  Problem<S>& p = problem<S>();
  for (auto _ : state) {
    benchmark::DoNotOptimize(p.q.data());
    stance::forward_kinematics(p.model, p.data, p.q);
    benchmark::DoNotOptimize(p.data.X_GB.data());
    benchmark::ClobberMemory();
  }
  set_counters(state, p);
}

template <class S> void BM_ForwardKinematicsVelocity(benchmark::State& state) {
  Problem<S>& p = problem<S>();
  for (auto _ : state) {
    benchmark::DoNotOptimize(p.q.data());
    benchmark::DoNotOptimize(p.u.data());
    stance::forward_kinematics(p.model, p.data, p.q, p.u);
    benchmark::DoNotOptimize(p.data.a_bias.data());
    benchmark::ClobberMemory();
  }
  set_counters(state, p);
}

template <class S> void BM_Crba(benchmark::State& state) {
  Problem<S>& p = problem<S>();
  for (auto _ : state) {
    benchmark::DoNotOptimize(p.q.data());
    benchmark::DoNotOptimize(stance::crba(p.model, p.data, p.q).data());
    benchmark::ClobberMemory();
  }
  set_counters(state, p);
}

template <class S> void BM_Rnea(benchmark::State& state) {
  Problem<S>& p = problem<S>();
  for (auto _ : state) {
    benchmark::DoNotOptimize(p.q.data());
    benchmark::DoNotOptimize(p.u.data());
    benchmark::DoNotOptimize(p.qdd.data());
    benchmark::DoNotOptimize(stance::rnea(p.model, p.data, p.q, p.u, p.qdd).data());
    benchmark::ClobberMemory();
  }
  set_counters(state, p);
}

template <class S> void BM_Aba(benchmark::State& state) {
  Problem<S>& p = problem<S>();
  for (auto _ : state) {
    benchmark::DoNotOptimize(p.q.data());
    benchmark::DoNotOptimize(p.u.data());
    benchmark::DoNotOptimize(p.tau.data());
    benchmark::DoNotOptimize(stance::aba(p.model, p.data, p.q, p.u, p.tau).data());
    benchmark::ClobberMemory();
  }
  set_counters(state, p);
}

template <class S> void BM_GravityForce(benchmark::State& state) {
  Problem<S>& p = problem<S>();
  for (auto _ : state) {
    benchmark::DoNotOptimize(p.q.data());
    benchmark::DoNotOptimize(stance::gravity_force(p.model, p.data, p.q).data());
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
