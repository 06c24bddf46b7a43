// Cross-check against Simbody 3.7: the same random trees are built in stance and in Simbody, and body
// poses and velocities, the mass matrix, generalized gravity, velocity terms, forward dynamics, station
// Jacobians and their J̇u terms are compared at random states, once with Simbody's native mobilizers
// where their q and u mean exactly what stance's do, once with FunctionBased mobilizers throughout.
//
// Simbody 3.7's FunctionBased mobilizer (what OpenSim's CustomJoint uses) has two flaws that the
// Simbody side works around (see AxisFunction and FunctionBasedLayout); for the few trees with a
// Custom joint it cannot represent exactly, V, q̈ and J̇u are not compared with Simbody, and J̇u is
// compared with central differences of stance's own station velocities instead.
//
// This translation unit must be compiled without NDEBUG (see tests/CMakeLists.txt): Debian's Simbody
// is built without it, and SimTKcommon/internal/StateImpl.h changes class layouts with NDEBUG.

#include "support/random_model.hpp"
#include "support/scalars.hpp"
#include "support/simbody_tree.hpp"

#include <Simbody.h>

#include <Eigen/Eigenvalues>

#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

using stance::CoordinateFunction;
using stance::Joint;
using stance::JointKind;
using stance::Model;
using stance::testing::relative_error;

// Entrywise |a − b| / max(1, |a|, |b|) ≤ 1e-10 (stance::testing::relative_error). Both libraries
// evaluate equivalent O(n) recursions in double in different operation orders; the kinematic and
// inverse-dynamic quantities accumulate at most a few hundred roundings of 1.1e-16 over trees of up to
// 40 dof (observed ≤ 1e-13), and forward dynamics adds the conditioning of M: the error of q̈ is about
// cond(M)·ε, and cond(M) reaches ~1e6 on these trees (observed ≤ 4e-11). Any mapping or convention
// error (an axis, a composition order, a frame, a sign, a coordinate permutation) shows up at
// 1e-3..1 instead. The max(1, ·) makes the bound absolute for entries near zero, whose rounding
// follows the scale of the whole quantity (O(1..100) in SI units here) rather than their own.
constexpr double kTolerance = 1e-10;

using stance::testing::SimbodyTree;
using stance::testing::to_eigen;
using stance::testing::to_simtk;
using stance::testing::to_simtk_rotation;

// Central differences of the station velocity along (q ± h u, u) give J̇u with an O(h²) truncation
// error (~1e-10 here) and ~1e-16/h rounding: 1e-6 relative leaves a wide margin and still catches
// any wrong term.
constexpr double kDifferenceTolerance = 1e-6;

void cross_check(bool native, const char* title) {
  constexpr int kTrees = 64;
  constexpr int kStatesPerTree = 3;
  const auto start = std::chrono::steady_clock::now();
  stance::testing::WorstErrors worst;
  std::map<JointKind, int> kinds;
  std::map<std::string, int> mobilizers;
  int total_dof = 0, fully_compared = 0;
  for (int seed = 1; seed <= kTrees; ++seed) {
    const Model<double> model = stance::testing::random_tree(static_cast<std::uint64_t>(seed), 40);
    for (int i = 1; i < model.num_bodies(); ++i) ++kinds[model.joints()[static_cast<std::size_t>(i)].kind()];
    total_dof += model.nq();
    stance::Data<double> data(model), data_h(model);
    SimbodyTree sim(model, native);
    for (const auto& [name, count] : sim.mobilizer_counts()) mobilizers[name] += count;
    const bool exact = sim.exact_velocity_terms();
    fully_compared += exact;
    stance::testing::Rng rng(1000u + static_cast<std::uint64_t>(seed));
    const int n = model.nv();

    for (int s = 0; s < kStatesPerTree; ++s) {
      INFO("tree seed " << seed << " (" << model.num_bodies() - 1 << " bodies, " << n << " dof), state " << s);
      const Eigen::VectorXd q = rng.vector(n), u = rng.vector(n), tau = rng.vector(n, 10.0);
      auto check = [&](const std::string& what, const auto& a, const auto& b, double tolerance = kTolerance) {
        const double e = relative_error(a, b);
        worst.record(what, e);
        INFO(what << ": relative error " << e << "\nstance:\n" << a << "\nreference:\n" << b);
        CHECK(e <= tolerance);
      };

      const Eigen::MatrixXd M = stance::crba(model, data, q);
      const Eigen::VectorXd G = stance::gravity_force(model, data, q);
      const Eigen::VectorXd V = stance::velocity_force(model, data, q, u);
      const Eigen::VectorXd qdd = stance::aba(model, data, q, u, tau);
      stance::forward_kinematics(model, data, q, u);

      sim.set_state(q, u);
      // Body poses and velocities first: a kinematic mismatch explains every dynamic one.
      for (int i = 1; i < model.num_bodies(); ++i) {
        INFO("body " << i << ", joint " << stance::to_string(model.joints()[static_cast<std::size_t>(i)].kind()));
        const stance::Transform<double>& X_GB = data.X_GB[static_cast<std::size_t>(i)];
        const stance::Transform<double> X = sim.body_pose(i);
        check("body pose R_GB", X_GB.R, X.R);
        check("body pose p_GoBo", X_GB.p, X.p);
        stance::Vector6<double> V_GB;
        V_GB << X_GB.R * data.v[static_cast<std::size_t>(i)].head<3>(), X_GB.R * data.v[static_cast<std::size_t>(i)].tail<3>();
        check("body velocity (w, v_Bo)", V_GB, sim.body_velocity(i));
      }
      check("mass matrix M", M, sim.mass_matrix());
      check("gravity force G", G, sim.gravity_force());
      if (exact) {
        check("velocity force V", V, sim.velocity_force());
        // q̈ solves M q̈ = f: a backward-stable solver's forward error is bounded norm-wise by
        // cond(M)·ε·‖q̈‖, and both codes make such an error, so the tolerance is 1e-10 unless the
        // random tree's M is ill conditioned or its q̈ large (then 10·cond(M)·ε·‖q̈‖∞).
        const Eigen::VectorXd eigenvalues = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(M).eigenvalues();
        const double condition = eigenvalues.maxCoeff() / eigenvalues.minCoeff();
        const double bound = 10.0 * condition * std::numeric_limits<double>::epsilon() * std::max(1.0, qdd.cwiseAbs().maxCoeff());
        check("forward dynamics qdd", qdd, sim.forward_dynamics(tau), std::max(kTolerance, bound));
      }
      const double h = 1e-5;
      for (int i = 1; i < model.num_bodies(); ++i) {
        INFO("body " << i << ", joint " << stance::to_string(model.joints()[static_cast<std::size_t>(i)].kind()));
        const Eigen::Vector3d p = rng.vector(0.5);
        Eigen::MatrixXd J(3, n);
        stance::point_jacobian(model, data, i, p, J);
        check("station Jacobian J", J, sim.station_jacobian(i, p));
        const Eigen::Vector3d jdotu = stance::point_jdotu(model, data, i, p);
        if (exact) {
          check("station Jdot*u", jdotu, sim.station_bias(i, p));
        } else {
          // Simbody's Coriolis terms are off for this tree: check stance's against differences.
          stance::forward_kinematics(model, data_h, Eigen::VectorXd(q + h * u), u);
          const Eigen::Vector3d v_plus = stance::point_velocity(model, data_h, i, p);
          stance::forward_kinematics(model, data_h, Eigen::VectorXd(q - h * u), u);
          const Eigen::Vector3d v_minus = stance::point_velocity(model, data_h, i, p);
          check("station Jdot*u vs central differences", jdotu, Eigen::Vector3d((v_plus - v_minus) / (2 * h)),
                kDifferenceTolerance);
        }
      }
    }
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  worst.print(title);
  std::printf("  %d trees, %d dof in all, %d states each, %.2f s; %d trees compared in full, the others\n"
              "  without V and qdd, and with Jdot*u against central differences instead of Simbody\n  mobilizers:",
              kTrees, total_dof, kStatesPerTree, seconds, fully_compared);
  for (const auto& [name, count] : mobilizers) std::printf(" %s %d", name.c_str(), count);
  std::printf("\n");
  CHECK(fully_compared >= 50);
  for (JointKind kind : stance::testing::all_joint_kinds()) {
    INFO("joint kind " << stance::to_string(kind));
    CHECK(kinds[kind] > 0);
  }
  if (native) {
    for (const char* name : {"Weld", "Pin", "Slider", "Gimbal", "Universal", "Planar", "Bushing", "FunctionBased"}) {
      INFO("Simbody mobilizer " << name);
      CHECK(mobilizers[name] > 0);
    }
  }
}

}  // namespace

TEST_CASE("stance agrees with Simbody (native mobilizers where they match exactly)", "[simbody]") {
  cross_check(true, "native mobilizers");
}

TEST_CASE("stance agrees with Simbody (FunctionBased mobilizers for every moving joint)", "[simbody]") {
  cross_check(false, "FunctionBased mobilizers");
}
