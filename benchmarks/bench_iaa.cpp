// Induced acceleration analysis on the real running trial (running_trial.hpp): one frame with and
// without q̈, the whole stance in 1 and 2 threads, and the pieces of a frame. "The frame" is the
// stance frame nearest t = 0.85 s (left foot loaded, rows decided by the engine with the paper's
// policy); the single-frame benchmarks alternate between it and the next stance frame, so that
// Data's joint cache (a pass at the same q as the last reuses the joint transforms) never serves a
// repeated frame: every timed frame is a new q, as in a trial. Times are the mean of the two.

#include "flops.hpp"
#include "running_trial.hpp"

#include <benchmark/benchmark.h>

#include <stance/algorithm/crba.hpp>
#include <stance/algorithm/dynamics_terms.hpp>
#include <stance/algorithm/kinematics.hpp>
#include <stance/algorithm/rnea.hpp>
#include <stance/solver/constrained_solver.hpp>
#include <stance/solver/dense_kernels.hpp>

#include <atomic>
#include <chrono>
#include <memory>
#include <string>
#include <thread>

namespace {

using stance::bench::running_trial;
using stance::bench::RunningFrame;
using stance::bench::RunningTrial;

/// `F_actuators`: the actuator columns of the counted frame (their nonzeros are counted; the total,
/// gravity and velocity columns are dense).
void frame_counters(benchmark::State& state, const stance::iaa::Engine<double>& engine, bool qdd,
                    const Eigen::MatrixXd& F_actuators) {
  const RunningTrial& t = running_trial();
  const int m = engine.constraints().rows();
  const double nonzeros = static_cast<double>((F_actuators.array() != 0.0).count()) + 3.0 * t.model.nv();
  state.counters["nonzeros"] = nonzeros;
  state.counters["nv"] = t.model.nv();
  state.counters["contributors"] = engine.columns();
  state.counters["rows"] = m;
  state.counters["passes"] = engine.constraints().activation().passes;
  const double flops = stance::bench::iaa_frame_flops(t.model, m, engine.columns(), qdd, nonzeros);
  state.counters["flops"] = flops;
  state.counters["flop_rate"] = benchmark::Counter(flops, benchmark::Counter::kIsIterationInvariantRate);
}

/// `entries`: the actuator columns passed by their entries (RunningFrame::entries) instead of the
/// dense matrix. `free_locks`: the model's 8 locked coordinates move (no lock rows).
void run_frame(benchmark::State& state, bool qdd, bool entries = false, bool free_locks = false) {
  const RunningTrial& t = running_trial();
  stance::iaa::EngineOptions options = t.options;
  options.compute_qdd = qdd;
  options.free_locked_coordinates = free_locks;
  stance::iaa::Engine<double> engine(t.model, t.contacts, t.columns, options);
  const RunningFrame& f = t.benchmark_frame();
  const RunningFrame* frames[2] = {&f, &t.stance[t.frame + 1]};
  engine.analyze(f.q, f.u, f.inputs, f.F);  // warm-up
  int i = 0;
  for (auto _ : state) {
    const RunningFrame& g = *frames[i];
    const auto& result = entries ? engine.analyze(g.q, g.u, g.inputs, g.entries) : engine.analyze(g.q, g.u, g.inputs, g.F);
    benchmark::DoNotOptimize(result.com.data());
    benchmark::ClobberMemory();
    i = 1 - i;
  }
  frame_counters(state, engine, qdd, f.F);
  state.counters["time_s"] = f.time;
}

/// The mission's unit of work: kinematics, M and its factor, contact rows and activation, every
/// contributor's multipliers, reactions and mass-centre acceleration; q̈ not formed.
void BM_IaaFrame(benchmark::State& state) { run_frame(state, false); }

/// BM_IaaFrame without the rows of the locked coordinates (EngineOptions::free_locked_coordinates):
/// what the 8 lock rows cost.
void BM_IaaFrameFreeLocks(benchmark::State& state) { run_frame(state, false, false, true); }

/// The same with q̈ of every contributor (n × 124) and the mass centre from it.
void BM_IaaFrameWithQdd(benchmark::State& state) { run_frame(state, true); }

/// BM_IaaFrame and BM_IaaFrameWithQdd with the actuator columns given by their entries, as a caller
/// that knows R's pattern passes them: no pass over the dense n × 122 matrix.
void BM_IaaFrameFromEntries(benchmark::State& state) { run_frame(state, false, true); }
void BM_IaaFrameWithQddFromEntries(benchmark::State& state) { run_frame(state, true, true); }

/// Runs `work(w)` for w = 0 … threads − 1 once per iteration, after `warm_up(w)` once per worker and
/// with `before_iteration()` run before any worker starts: worker 0 is the benchmark's own thread, the
/// others are threads started once per benchmark run and woken per iteration by a spin-wait
/// (std::this_thread::yield), so that an iteration times the work, not thread creation.
template <class Work, class WarmUp, class BeforeIteration>
void on_workers(benchmark::State& state, int threads, Work&& work, WarmUp&& warm_up, BeforeIteration&& before_iteration) {
  for (int w = 0; w < threads; ++w) warm_up(w);
  std::atomic<long> go{0}, finished{0};
  std::atomic<bool> stop{false};
  std::vector<std::thread> helpers;
  for (int w = 1; w < threads; ++w)
    helpers.emplace_back([&, w] {
      long seen = 0;
      while (true) {
        long g;
        while ((g = go.load(std::memory_order_acquire)) == seen && !stop.load(std::memory_order_acquire)) std::this_thread::yield();
        if (stop.load(std::memory_order_acquire)) return;
        seen = g;
        work(w);
        finished.fetch_add(1, std::memory_order_acq_rel);
      }
    });
  long iteration = 0;
  for (auto _ : state) {
    ++iteration;
    before_iteration();
    go.store(iteration, std::memory_order_release);
    work(0);
    while (finished.load(std::memory_order_acquire) < iteration * (threads - 1)) std::this_thread::yield();
  }
  stop.store(true, std::memory_order_release);
  for (std::thread& h : helpers) h.join();
}

/// One Engine per worker, as trial::analyze_trial makes.
std::vector<std::unique_ptr<stance::iaa::Engine<double>>> engines_for(const RunningTrial& t, int threads) {
  std::vector<std::unique_ptr<stance::iaa::Engine<double>>> engines;
  for (int w = 0; w < threads; ++w)
    engines.push_back(std::make_unique<stance::iaa::Engine<double>>(t.model, t.contacts, t.columns, t.options));
  return engines;
}

/// Every stance frame of the file, frames taken by `threads` workers from one shared counter (the
/// next frame to whichever worker is free), each worker with its own Engine, as trial::analyze_trial
/// does. The inputs (q, u, loads, columns) are precomputed.
void BM_IaaTrial(benchmark::State& state) {
  const RunningTrial& t = running_trial();
  const int threads = static_cast<int>(state.range(0));
  const auto engines = engines_for(t, threads);
  std::atomic<double> sink{0.0};
  std::atomic<std::size_t> next{0};
  auto frames_from_counter = [&](int w) {
    double s = 0.0;
    for (std::size_t i; (i = next.fetch_add(1, std::memory_order_relaxed)) < t.stance.size();) {
      const RunningFrame& f = t.stance[i];
      s += engines[static_cast<std::size_t>(w)]->analyze(f.q, f.u, f.inputs, f.F).com(0, 0);
    }
    sink.store(s, std::memory_order_relaxed);
  };
  auto reset = [&] { next.store(0, std::memory_order_relaxed); };
  auto alone_through_all_frames = [&](int w) {  // the warm-up: each engine takes every frame once
    reset();
    frames_from_counter(w);
  };
  on_workers(state, threads, frames_from_counter, alone_through_all_frames, reset);
  benchmark::DoNotOptimize(sink.load());
  state.counters["frames"] = static_cast<double>(t.stance.size());
  state.counters["threads"] = threads;
  state.counters["frames_per_s"] =
      benchmark::Counter(static_cast<double>(t.stance.size()), benchmark::Counter::kIsIterationInvariantRate);
}

/// Every worker analyzes every stance frame with its own Engine: no work is divided and nothing is
/// shared but the read-only inputs, so frames_per_s is what `threads` workers reach when none waits
/// for another, the limit of BM_IaaTrial's speed-up on this machine. `worker<w>_us` is worker w's
/// mean time for the stance: equal workers mean equal cores; on this VM one vCPU has been seen 1.4×
/// slower than the other for minutes (BENCHMARKS.md), which caps BM_IaaTrial's speed-up
/// at 1 + fast/slow whatever the split.
void BM_IaaTrialEveryFrame(benchmark::State& state) {
  const RunningTrial& t = running_trial();
  const int threads = static_cast<int>(state.range(0));
  const auto engines = engines_for(t, threads);
  struct alignas(64) WorkerClock {  // one cache line per worker: no line written by two threads
    double seconds = 0.0, sink = 0.0;
    long runs = 0;
  };
  std::vector<WorkerClock> clocks(static_cast<std::size_t>(threads));
  auto every_frame = [&](int w) {
    WorkerClock& clock = clocks[static_cast<std::size_t>(w)];
    const auto start = std::chrono::steady_clock::now();
    for (const RunningFrame& f : t.stance) clock.sink += engines[static_cast<std::size_t>(w)]->analyze(f.q, f.u, f.inputs, f.F).com(0, 0);
    clock.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    ++clock.runs;
  };
  on_workers(state, threads, every_frame, every_frame, [] {});
  for (int w = 0; w < threads; ++w) {
    const WorkerClock& clock = clocks[static_cast<std::size_t>(w)];
    benchmark::DoNotOptimize(clock.sink);
    state.counters["worker" + std::to_string(w) + "_us"] = 1e6 * clock.seconds / static_cast<double>(clock.runs);
  }
  const double frames = static_cast<double>(t.stance.size()) * threads;
  state.counters["frames"] = frames;
  state.counters["threads"] = threads;
  state.counters["frames_per_s"] = benchmark::Counter(frames, benchmark::Counter::kIsIterationInvariantRate);
}

/// Cost against the number of contributors k (total, k − 3 columns, gravity, velocity): the running
/// frame's columns repeated cyclically, the last one replaced by the remainder that keeps "total" the
/// inverse-dynamics total, so that every k has the frame's real active rows.
void BM_IaaFrameContributors(benchmark::State& state) {
  const RunningTrial& t = running_trial();
  const int k = static_cast<int>(state.range(0));
  const int a = k - 3;
  std::vector<std::string> names;
  const RunningFrame* frames[2] = {&t.benchmark_frame(), &t.stance[t.frame + 1]};
  Eigen::MatrixXd F[2] = {Eigen::MatrixXd(t.model.nv(), a), Eigen::MatrixXd(t.model.nv(), a)};
  for (int j = 0; j < a; ++j) {
    names.push_back("column" + std::to_string(j));
    for (int i = 0; i < 2; ++i) F[i].col(j) = frames[i]->F.col(j % frames[i]->F.cols());
  }
  // (k = 3 has no columns: "total" is gravity and velocity alone, and its rows may differ.)
  if (a > 0)
    for (int i = 0; i < 2; ++i) F[i].col(a - 1) = frames[i]->tau - F[i].leftCols(a - 1).rowwise().sum();
  stance::iaa::Engine<double> engine(t.model, t.contacts, names, t.options);
  engine.analyze(frames[0]->q, frames[0]->u, frames[0]->inputs, F[0]);
  int i = 0;
  for (auto _ : state) {
    const RunningFrame& g = *frames[i];
    benchmark::DoNotOptimize(engine.analyze(g.q, g.u, g.inputs, F[i]).com.data());
    benchmark::ClobberMemory();
    i = 1 - i;
  }
  frame_counters(state, engine, false, F[0]);
}

/// Cost against the number of contacts: Rolling on calcn_l, calcn_r, toes_l, toes_r, all rows on,
/// each loaded with 600 N at a point under the body (synthetic loads at the real frame's pose).
void BM_IaaFrameContacts(benchmark::State& state) {
  const RunningTrial& t = running_trial();
  const int c = static_cast<int>(state.range(0));
  const char* bodies[4] = {"calcn_l", "calcn_r", "toes_l", "toes_r"};
  std::vector<stance::contact::Contact<double>> contacts;
  const RunningFrame& f = t.benchmark_frame();
  stance::Data<double> data(t.model);
  stance::forward_kinematics(t.model, data, f.q);
  std::vector<stance::contact::ContactInput> inputs(static_cast<std::size_t>(c));
  for (int i = 0; i < c; ++i) {
    contacts.push_back(stance::contact::Contact<double>::at_cop<stance::contact::Rolling>(bodies[i], bodies[i]));
    const int b = t.model.body_index(bodies[i]);
    inputs[static_cast<std::size_t>(i)].cop_G = data.X_GB[static_cast<std::size_t>(b)].apply(Eigen::Vector3d(0.05, -0.02, 0.0));
    inputs[static_cast<std::size_t>(i)].force_G = Eigen::Vector3d(0.0, 600.0, 0.0);
  }
  stance::iaa::EngineOptions options = t.options;
  options.contacts.policy = stance::contact::ActivationPolicy::AllRowsOn;
  stance::iaa::Engine<double> engine(t.model, contacts, t.columns, options);
  // The second pose: the frame's q nudged (the synthetic CoPs stay put, under the feet to 1 mm).
  const Eigen::VectorXd q[2] = {f.q, (f.q.array() + 1e-4).matrix()};
  engine.analyze(f.q, f.u, inputs, f.F);
  int k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(engine.analyze(q[k], f.u, inputs, f.F).com.data());
    benchmark::ClobberMemory();
    k = 1 - k;
  }
  frame_counters(state, engine, false, f.F);
  state.counters["contacts"] = c;
}

// ---- the pieces of a frame, on the same model and frame ------------------------------------------

struct Pieces {
  const RunningTrial& t = running_trial();
  const RunningFrame& f = t.benchmark_frame();
  const RunningFrame& g = t.stance[t.frame + 1];  ///< the other pose of the kinematics pieces
  bool second = false;
  const RunningFrame& next() {
    second = !second;
    return second ? g : f;
  }
  stance::Data<double> data{t.model};
  stance::contact::ConstraintSystem<double> contacts{t.model, t.contacts, t.options.contacts};
  Eigen::MatrixXd M, C, F, B, lambda, qdd;
  Pieces() {
    stance::forward_kinematics(t.model, data, f.q, f.u);
    contacts.prepare(data, f.inputs);
    M = stance::crba(t.model, data, f.q);
    const int k = static_cast<int>(f.F.cols()) + 3;
    F.setZero(t.model.nv(), k);
    F.middleCols(1, f.F.cols()) = f.F;
    F.col(k - 2) = stance::gravity_force(t.model, data, f.q);
    F.col(k - 1) = stance::velocity_force(t.model, data, f.q, f.u);
    F.col(0) = F.rightCols(k - 1).rowwise().sum();
    stance::forward_kinematics(t.model, data, f.q, f.u);
    contacts.settle(M, F.col(0));
    C = contacts.active_rows();
    B.setZero(C.rows(), k);
    B.col(0) = contacts.bias();
    B.col(k - 1) = contacts.bias();
    lambda.setZero(C.rows(), k);
    qdd.setZero(t.model.nv(), k);
  }
};

Pieces& pieces() {
  static Pieces p;
  return p;
}

void BM_RunningForwardKinematics(benchmark::State& state) {
  Pieces& p = pieces();
  for (auto _ : state) {
    const RunningFrame& x = p.next();
    stance::forward_kinematics(p.t.model, p.data, x.q, x.u);
    benchmark::ClobberMemory();
  }
}

void BM_RunningCrba(benchmark::State& state) {
  Pieces& p = pieces();
  for (auto _ : state) {
    benchmark::DoNotOptimize(stance::crba(p.t.model, p.data, p.next().q).data());
    benchmark::ClobberMemory();
  }
}

/// G and V, each a pass of its own (the second at the same q: with the joint cache, its joints are
/// served from the first).
void BM_RunningGravityAndVelocityForces(benchmark::State& state) {
  Pieces& p = pieces();
  for (auto _ : state) {
    const RunningFrame& x = p.next();
    benchmark::DoNotOptimize(stance::gravity_force(p.t.model, p.data, x.q).data());
    benchmark::DoNotOptimize(stance::velocity_force(p.t.model, p.data, x.q, x.u).data());
    benchmark::ClobberMemory();
  }
}

/// Kinematics, M, G and V in one forward pass and one backward sweep (what the engine runs).
void BM_RunningDynamicsTerms(benchmark::State& state) {
  Pieces& p = pieces();
  for (auto _ : state) {
    const RunningFrame& x = p.next();
    stance::mass_matrix_and_bias_forces(p.t.model, p.data, x.q, x.u);
    benchmark::DoNotOptimize(p.data.M.data());
    benchmark::ClobberMemory();
  }
}

/// Contact kinematics and rows at the CoPs, activation (the paper's policy: a solve of "total", and
/// a re-factor of the rows if the decision changes) and factor.
void BM_RunningRowsAndSettle(benchmark::State& state) {
  Pieces& p = pieces();
  stance::forward_kinematics(p.t.model, p.data, p.f.q, p.f.u);
  for (auto _ : state) {
    p.contacts.prepare(p.data, p.f.inputs);
    p.contacts.settle(p.M, p.F.col(0));
    benchmark::ClobberMemory();
  }
  state.counters["rows"] = p.contacts.rows();
  state.counters["passes"] = p.contacts.activation().passes;
}

/// The solver for the running model: the dense factor (M = L Lᵀ) for tree = 0, the model's coordinate
/// tree (M = Lᵀ L, tree_cholesky.hpp) for tree = 1.
stance::ConstrainedSolver<double> running_solver(const Pieces& p, bool tree, int rows) {
  if (tree) return stance::ConstrainedSolver<double>(stance::CoordinateTree(p.t.model), rows);
  return stance::ConstrainedSolver<double>(p.t.model.nv(), rows);
}

/// Cholesky of M alone (a factor with no rows), dense (tree:0) and along the tree (tree:1).
void BM_RunningFactorMass(benchmark::State& state) {
  Pieces& p = pieces();
  stance::ConstrainedSolver<double> solver = running_solver(p, state.range(0) != 0, 0);
  const Eigen::MatrixXd none(0, p.t.model.nv());
  for (auto _ : state) {
    solver.factor(p.M, none);
    benchmark::ClobberMemory();
  }
  state.counters["tree_factor"] = solver.tree_factor() ? 1.0 : 0.0;
}

/// Cholesky of M, Y = M⁻¹Cᵀ, the Schur complement S = C M⁻¹ Cᵀ and its pivoted Cholesky, dense
/// (tree:0) and along the tree (tree:1).
void BM_RunningFactorMassAndSchur(benchmark::State& state) {
  Pieces& p = pieces();
  stance::ConstrainedSolver<double> solver = running_solver(p, state.range(0) != 0, static_cast<int>(p.C.rows()));
  for (auto _ : state) {
    solver.factor(p.M, p.C);
    benchmark::ClobberMemory();
  }
  state.counters["rows"] = static_cast<double>(p.C.rows());
  state.counters["tree_factor"] = solver.tree_factor() ? 1.0 : 0.0;
}

/// The two factor kernels on an n-coordinate chain, where both do the same n³/6 multiply-adds (M is
/// dense): copy of M's lower triangle and dense::cholesky_in_place (tree:0) or TreeFactor::factor,
/// which gathers M's entries into its packed rows (tree:1). Their time ratio is the tree kernel's cost
/// per multiply-add relative to the dense one's: what ConstrainedSolver::kTreeFactorMargin must cover.
void BM_FactorChain(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const bool tree = state.range(1) != 0;
  std::vector<int> parent(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) parent[static_cast<std::size_t>(i)] = i - 1;
  const stance::CoordinateTree chain(parent);
  const Eigen::MatrixXd A = Eigen::MatrixXd::Random(n, n);
  const Eigen::MatrixXd M = A * A.transpose() + double(n) * Eigen::MatrixXd::Identity(n, n);
  Eigen::MatrixXd L = Eigen::MatrixXd::Zero(n, n);
  stance::TreeFactor<double> factor(chain);
  for (auto _ : state) {
    if (tree) {
      factor.factor(M, "BM_FactorChain");
      benchmark::DoNotOptimize(factor.row_entries(0));
    } else {
      L.triangularView<Eigen::Lower>() = M;
      stance::dense::cholesky_in_place<double>(L, "BM_FactorChain");
    }
    benchmark::DoNotOptimize(L.data());
    benchmark::ClobberMemory();
  }
  state.counters["madds"] = chain.factor_cost();
}

/// λ of all 125 columns (no q̈).
void BM_RunningLambdaSolve(benchmark::State& state) {
  Pieces& p = pieces();
  for (auto _ : state) {
    p.contacts.solve_multipliers(p.F, p.B, p.lambda);
    benchmark::DoNotOptimize(p.lambda.data());
    benchmark::ClobberMemory();
  }
  state.counters["columns"] = static_cast<double>(p.F.cols());
}

/// λ and q̈ of all 125 columns.
void BM_RunningQddSolve(benchmark::State& state) {
  Pieces& p = pieces();
  for (auto _ : state) {
    p.contacts.solve(p.F, p.B, p.lambda, p.qdd);
    benchmark::DoNotOptimize(p.qdd.data());
    benchmark::ClobberMemory();
  }
  state.counters["columns"] = static_cast<double>(p.F.cols());
}

}  // namespace

BENCHMARK(BM_IaaFrame);
BENCHMARK(BM_IaaFrameFreeLocks);
BENCHMARK(BM_IaaFrameWithQdd);
BENCHMARK(BM_IaaFrameFromEntries);
BENCHMARK(BM_IaaFrameWithQddFromEntries);
BENCHMARK(BM_IaaTrial)->Arg(1)->Arg(2)->ArgName("threads")->UseRealTime();
BENCHMARK(BM_IaaTrialEveryFrame)->Arg(1)->Arg(2)->ArgName("threads")->UseRealTime();
BENCHMARK(BM_IaaFrameContributors)->ArgName("k")->Arg(3)->Arg(8)->Arg(16)->Arg(32)->Arg(64)->Arg(124)->Arg(256)->Arg(512)->Arg(1000);
BENCHMARK(BM_IaaFrameContacts)->ArgName("contacts")->DenseRange(1, 4);
BENCHMARK(BM_RunningForwardKinematics);
BENCHMARK(BM_RunningCrba);
BENCHMARK(BM_RunningGravityAndVelocityForces);
BENCHMARK(BM_RunningDynamicsTerms);
BENCHMARK(BM_RunningRowsAndSettle);
BENCHMARK(BM_RunningFactorMass)->ArgName("tree")->Arg(0)->Arg(1);
BENCHMARK(BM_RunningFactorMassAndSchur)->ArgName("tree")->Arg(0)->Arg(1);
BENCHMARK(BM_FactorChain)->ArgNames({"n", "tree"})->ArgsProduct({{37, 64, 200}, {0, 1}});
BENCHMARK(BM_RunningLambdaSolve);
BENCHMARK(BM_RunningQddSolve);
