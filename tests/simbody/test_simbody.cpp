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
// The whole-body mass centre (position, velocity) and momentum (linear; angular about the mass centre
// and about a ground point) are compared with Simbody's system-level results on the same trees, and
// with the closed form of two point masses on a rod in planar motion.
//
// This translation unit must be compiled without NDEBUG (see tests/CMakeLists.txt): Debian's Simbody
// is built without it, and SimTKcommon/internal/StateImpl.h changes class layouts with NDEBUG.

#include "support/random_model.hpp"
#include "support/scalars.hpp"
#include "support/simbody_tree.hpp"

#include <stance/algorithm/center_of_mass.hpp>
#include <stance/algorithm/momentum.hpp>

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

TEST_CASE("Mass centre and momentum agree with Simbody's system mass centre and momentum", "[simbody][momentum]") {
  // The same 1e-10 as above: sums over ≤ 20 bodies of products of poses and velocities that agree to
  // ~1e-13; no solve, so no conditioning enters. Observed ≤ 1e-13 (printed).
  stance::testing::WorstErrors worst;
  int trees = 0;
  for (std::uint64_t seed = 1; trees < 24 && seed <= 200; ++seed) {
    const Model<double> model = stance::testing::random_tree(seed, 40);
    SimbodyTree sim(model, true);
    ++trees;
    stance::Data<double> data(model);
    stance::testing::Rng rng(9000u + seed);
    std::vector<int> all;
    for (int i = 1; i < model.num_bodies(); ++i) all.push_back(i);
    for (int s = 0; s < 3; ++s) {
      const Eigen::VectorXd q = rng.vector(model.nv()), u = rng.vector(model.nv());
      const Eigen::Vector3d p_GoQ_G = rng.vector(1.0);
      stance::forward_kinematics(model, data, q, u);
      sim.set_state(q, u);
      sim.system().realize(sim.state(), SimTK::Stage::Velocity);
      const SimTK::SimbodyMatterSubsystem& matter = sim.matter();
      INFO("tree seed " << seed << " (" << model.nv() << " dof), state " << s);
      auto check = [&](const std::string& what, const Eigen::Vector3d& a, const Eigen::Vector3d& ref) {
        const double e = relative_error(a, ref);
        worst.record(what, e);
        INFO(what << ": stance " << a.transpose() << ", Simbody " << ref.transpose());
        CHECK(e <= kTolerance);
      };
      check("mass centre position", stance::center_of_mass(model, data),
            to_eigen(matter.calcSystemMassCenterLocationInGround(sim.state())));
      check("mass centre velocity", stance::center_of_mass_velocity(model, data),
            to_eigen(matter.calcSystemMassCenterVelocityInGround(sim.state())));
      const SimTK::SpatialVec central = matter.calcSystemCentralMomentum(sim.state());
      const stance::Momentum<double> h = stance::centroidal_momentum(model, data);
      check("linear momentum", h.linear, to_eigen(central[1]));
      check("angular momentum about the mass centre", h.angular, to_eigen(central[0]));
      // About a ground point Q: Simbody's about the origin, moved (H_Q = H_O − p_GoQ × L).
      const SimTK::SpatialVec origin = matter.calcSystemMomentumAboutGroundOrigin(sim.state());
      const stance::Momentum<double> hq = stance::momentum(model, data, all, p_GoQ_G);
      check("angular momentum about a ground point", hq.angular, to_eigen(origin[0]) - p_GoQ_G.cross(to_eigen(origin[1])));
      check("linear momentum (bodies listed)", hq.linear, to_eigen(origin[1]));
    }
  }
  worst.print("Mass centre and momentum vs Simbody");
  CHECK(trees >= 20);
}

TEST_CASE("Two point masses on a rod in planar motion: mass centre and momentum in closed form", "[momentum]") {
  // Masses m1 at −a and m2 at +b along the rod's x, which turns by θ about ground Z and translates by
  // (x, y) (a Planar joint: rotation first, translations along ground axes). In closed form:
  //   c = (x, y, 0) + R(θ) (m2 b − m1 a)/m e_x,  L = m ċ,  H_c = μ (a + b)² θ̇ e_z with μ = m1 m2 / m,
  //   H_O = H_c + c × L.
  const double m1 = 2.0, m2 = 3.0, a = 0.4, b = 0.7, m = m1 + m2;
  stance::ModelBuilder<double> builder("rod");
  builder.add_body("rod", "ground", Joint<double>::planar("rod", {"theta", "x", "y"}),
                   stance::MassProperties<double>(m1, Eigen::Vector3d(-a, 0, 0), Eigen::Matrix3d::Zero()));
  builder.add_body("tip", "rod", Joint<double>::weld("tip"),
                   stance::MassProperties<double>(m2, Eigen::Vector3d(b, 0, 0), Eigen::Matrix3d::Zero()));
  const Model<double> model = builder.build();
  stance::Data<double> data(model);
  const double theta = 0.8, x = 0.3, y = 1.1, wt = -2.5, vx = 1.7, vy = 0.4;
  stance::forward_kinematics(model, data, Eigen::Vector3d(theta, x, y), Eigen::Vector3d(wt, vx, vy));
  const double d = (m2 * b - m1 * a) / m;
  const Eigen::Vector3d e(std::cos(theta), std::sin(theta), 0.0), e_perp(-std::sin(theta), std::cos(theta), 0.0);
  const Eigen::Vector3d c = Eigen::Vector3d(x, y, 0) + d * e;
  const Eigen::Vector3d c_dot = Eigen::Vector3d(vx, vy, 0) + d * wt * e_perp;
  const Eigen::Vector3d H_c(0, 0, m1 * m2 / m * (a + b) * (a + b) * wt);
  // O(1) quantities from a few dozen roundings: 1e-14.
  CHECK(relative_error(stance::center_of_mass(model, data), c) < 1e-14);
  CHECK(relative_error(stance::center_of_mass_velocity(model, data), c_dot) < 1e-14);
  const stance::Momentum<double> h = stance::centroidal_momentum(model, data);
  CHECK(relative_error(h.linear, (m * c_dot).eval()) < 1e-14);
  CHECK(relative_error(h.angular, H_c) < 1e-14);
  const stance::Momentum<double> ho = stance::momentum(model, data, {1, 2}, Eigen::Vector3d::Zero());
  CHECK(relative_error(ho.angular, (H_c + c.cross(m * c_dot)).eval()) < 1e-14);
  // One body of the two (the tip) about the mass centre: m2 (p2 − c) × v2 for a point mass.
  const Eigen::Vector3d p2 = Eigen::Vector3d(x, y, 0) + b * e, v2 = Eigen::Vector3d(vx, vy, 0) + b * wt * e_perp;
  const stance::Momentum<double> tip = stance::momentum(model, data, {2}, c);
  CHECK(relative_error(tip.angular, (m2 * (p2 - c).cross(v2)).eval()) < 1e-14);
  CHECK(relative_error(tip.linear, (m2 * v2).eval()) < 1e-14);
}
