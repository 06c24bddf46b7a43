// Scaling of the IAA frame (λ path: compute_qdd = false) with the size of the tree, in the scalar type,
// and the machine's dense-arithmetic limit (an Eigen GEMM) against which the frame's flop rate is set.

#include "flops.hpp"
#include "running_trial.hpp"

#include <benchmark/benchmark.h>

#include <stance/autodiff/autodiff.hpp>
#include <stance/iaa/engine.hpp>

#include <memory>
#include <random>

namespace {

/// A free-floating root with a chain (`tree` false) or a binary tree (`tree` true: body i hangs from
/// body ⌊(i−1)/2⌋) of pin joints about alternating X, Y, Z axes, 1 kg and 0.5 m per body.
stance::Model<double> make_tree(int bodies, bool tree) {
  stance::ModelBuilder<double> b(tree ? "tree" : "chain");
  b.set_gravity(Eigen::Vector3d(0.0, -9.81, 0.0));
  const auto mass = stance::MassProperties<double>::from_moments(1.0, Eigen::Vector3d(0.0, -0.25, 0.0), 0.02, 0.005, 0.02);
  b.add_body("b0", "ground",
             stance::Joint<double>::free("root", {"rx", "ry", "rz", "tx", "ty", "tz"}), mass);
  for (int i = 1; i < bodies; ++i) {
    const int parent = tree ? (i - 1) / 2 : i - 1;
    const std::string name = "b" + std::to_string(i);
    stance::Transform<double> X_PF;
    X_PF.p = Eigen::Vector3d(0.05 * (i % 3 - 1), -0.5, 0.0);
    b.add_body(name, "b" + std::to_string(parent),
               stance::Joint<double>::pin("j" + std::to_string(i), "q" + std::to_string(i), Eigen::Vector3d::Unit(i % 3)), mass,
               X_PF);
  }
  return b.build();
}

template <class S> struct TreeFrame {
  stance::Model<S> model;
  std::vector<std::string> names;
  stance::MatrixX<S> F;
  stance::VectorX<S> q, u, q2;  ///< two configurations, alternated so that no per-q cache serves a repeat
  std::vector<stance::contact::ContactInput> inputs{1};
  std::unique_ptr<stance::iaa::Engine<S>> engine;
  int k = 124;

  TreeFrame(const stance::Model<double>& m, int columns) : model(m.cast<S>()), k(columns) {
    const int n = model.nv();
    std::mt19937_64 rng(2024);
    std::uniform_real_distribution<double> uniform(-1.0, 1.0);
    q.resize(n);
    u.resize(n);
    q2.resize(n);
    for (int i = 0; i < n; ++i) {
      q(i) = S(0.3 * uniform(rng));
      u(i) = S(uniform(rng));
      q2(i) = q(i) + S(0.01 * uniform(rng));
    }
    F.resize(n, k - 3);
    for (Eigen::Index j = 0; j < F.cols(); ++j) {
      names.push_back("c" + std::to_string(j));
      for (int i = 0; i < n; ++i) F(i, j) = S(20.0 * uniform(rng));
    }
    const std::string last = model.body(model.num_bodies() - 1).name;
    stance::iaa::EngineOptions options;
    options.compute_qdd = false;
    options.contacts.policy = stance::contact::ActivationPolicy::AllRowsOn;
    stance::Data<S> data(model);
    stance::forward_kinematics(model, data, q);
    const stance::Vector3<S> cop = data.X_GB[static_cast<std::size_t>(model.num_bodies() - 1)].p;
    for (int i = 0; i < 3; ++i) inputs[0].cop_G(i) = stance::scalar_value(cop(i));
    inputs[0].force_G = Eigen::Vector3d(0.0, 600.0, 0.0);
    engine = std::make_unique<stance::iaa::Engine<S>>(
        model, std::vector<stance::contact::Contact<S>>{stance::contact::Contact<S>::template at_cop<stance::contact::Rolling>("foot", last)},
        names, options);
    engine->analyze(q, u, inputs, F);
  }
};

template <class S> void run_tree(benchmark::State& state, TreeFrame<S>& f, const stance::Model<double>& model) {
  bool second = false;
  for (auto _ : state) {
    benchmark::DoNotOptimize(f.engine->analyze(second ? f.q2 : f.q, f.u, f.inputs, f.F).com.data());
    benchmark::ClobberMemory();
    second = !second;
  }
  const int m = f.engine->constraints().rows();
  const double flops = stance::bench::iaa_frame_flops(model, m, f.k, false, double(model.nv()) * f.k, 1);  // dense columns
  state.counters["nv"] = model.nv();
  state.counters["bodies"] = model.num_bodies() - 1;
  state.counters["rows"] = m;
  state.counters["flops"] = flops;
  state.counters["flop_rate"] = benchmark::Counter(flops, benchmark::Counter::kIsIterationInvariantRate);
}

/// The λ-path frame (124 contributors, one Rolling contact on the last body) on a chain of N bodies.
void BM_ChainIaaFrame(benchmark::State& state) {
  const stance::Model<double> model = make_tree(static_cast<int>(state.range(0)), false);
  TreeFrame<double> f(model, 124);
  run_tree(state, f, model);
}

/// The same on a binary tree of N bodies.
void BM_TreeIaaFrame(benchmark::State& state) {
  const stance::Model<double> model = make_tree(static_cast<int>(state.range(0)), true);
  TreeFrame<double> f(model, 124);
  run_tree(state, f, model);
}

/// BM_IaaFrame's work (the same two alternating frames) in another scalar type (the model cast).
template <class S> void BM_IaaFrameScalar(benchmark::State& state) {
  const stance::bench::RunningTrial& t = stance::bench::running_trial();
  const stance::bench::RunningFrame& f = t.benchmark_frame();
  const stance::bench::RunningFrame& g = t.stance[t.frame + 1];
  const stance::Model<S> model = t.model.cast<S>();
  std::vector<stance::contact::Contact<S>> contacts;
  for (const auto& c : t.contacts)
    contacts.push_back(stance::contact::Contact<S>::template at_cop<stance::contact::Rolling>(c.name, c.body, c.activation));
  stance::iaa::Engine<S> engine(model, contacts, t.columns, t.options);
  const stance::VectorX<S> q[2] = {f.q.cast<S>(), g.q.cast<S>()}, u[2] = {f.u.cast<S>(), g.u.cast<S>()};
  const stance::MatrixX<S> F[2] = {f.F.cast<S>(), g.F.cast<S>()};
  const std::vector<stance::contact::ContactInput>* inputs[2] = {&f.inputs, &g.inputs};
  engine.analyze(q[0], u[0], f.inputs, F[0]);
  int i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(engine.analyze(q[i], u[i], *inputs[i], F[i]).com.data());
    benchmark::ClobberMemory();
    i = 1 - i;
  }
  state.counters["rows"] = engine.constraints().rows();
  state.counters["contributors"] = engine.columns();
}

/// C = A B for N × N matrices of doubles: the machine's dense-arithmetic rate with these compiler
/// flags, one thread (Eigen's GEBP kernel; the flop rate counter is 2N³ per iteration).
void BM_EigenGemm(benchmark::State& state) {
  const Eigen::Index n = state.range(0);
  const Eigen::MatrixXd A = Eigen::MatrixXd::Random(n, n), B = Eigen::MatrixXd::Random(n, n);
  Eigen::MatrixXd C(n, n);
  for (auto _ : state) {
    C.noalias() = A * B;
    benchmark::DoNotOptimize(C.data());
    benchmark::ClobberMemory();
  }
  state.counters["flop_rate"] = benchmark::Counter(2.0 * double(n) * double(n) * double(n), benchmark::Counter::kIsIterationInvariantRate);
}

}  // namespace

BENCHMARK(BM_ChainIaaFrame)->ArgName("bodies")->Arg(10)->Arg(20)->Arg(50)->Arg(100)->Arg(200);
BENCHMARK(BM_TreeIaaFrame)->ArgName("bodies")->Arg(10)->Arg(20)->Arg(50)->Arg(100)->Arg(200);
BENCHMARK_TEMPLATE(BM_IaaFrameScalar, double);
BENCHMARK_TEMPLATE(BM_IaaFrameScalar, float);
BENCHMARK_TEMPLATE(BM_IaaFrameScalar, stance::AutoDiff1);
BENCHMARK(BM_EigenGemm)->ArgName("n")->Arg(64)->Arg(128)->Arg(256)->Arg(512);
