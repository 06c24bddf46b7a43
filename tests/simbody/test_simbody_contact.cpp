// Cross-check of stance's contact rows and ConstrainedSolver against Simbody 3.7 constraints: the same
// random tree is built in both (tests/support/simbody_tree.hpp, native mobilizers, trees whose Simbody
// velocity terms are exact), a random material point P of a random body (the "foot") is held to
// Ground by a contact model in stance and by the equivalent Simbody constraints, and the constrained
// accelerations q̈ and the reaction on the foot at P are compared at random states:
// Rolling, Point and Weld, and the foot-axis models of Dorn et al. 2012 (Ball, Universal, Hinge,
// FootWeld), each against the Simbody constraints of tests/support/simbody_contact.hpp.
// A ConstantAngle or Weld orientation equation is holonomic: differentiated twice its row about the
// frozen axis e' has the bias α·e' = −(ω·a)(ω·b) (a in Ground, b on the foot), where stance's
// paper rows are α·e' = 0 (docs/design.md#acceleration-rows). So at u = 0, or whenever the foot does
// not rotate, the two agree exactly; at a u that turns the foot they agree once stance's bias is
// shifted by Simbody's ω'ω' terms, and Simbody's q̈ violates stance's own rows by exactly those terms.
// With RowOptions::simbody_orientation_rows (the OpenSim policy) stance's angular rows are Simbody's
// equations themselves, and the models agree at every u with no shift
// (docs/contact-models.md#weld-frozen-axes-paper-vs-simbodys-weld-opensim).
// Simbody's constraint geometry depends on the state (the current position of P, the foot's current
// orientation), and constraints must exist before realizeTopology, so the Simbody system is rebuilt
// for every state.
//
// This translation unit must be compiled without NDEBUG (see tests/CMakeLists.txt).

#include "support/random_model.hpp"
#include "support/scalars.hpp"
#include "support/simbody_contact.hpp"
#include "support/simbody_tree.hpp"

#include <stance/contact/models.hpp>
#include <stance/solver/constrained_solver.hpp>

#include <Simbody.h>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <map>
#include <string>
#include <vector>

namespace {

using stance::Model;
using stance::testing::relative_error;
using stance::testing::SimbodyTree;

// Entrywise |a − b| / max(1, |a|, |b|) ≤ 1e-9. Both sides solve the same well-posed KKT system
// M q̈ − Cᵀλ = f, C q̈ = b in double with backward-stable factorizations (stance: Cholesky of M and
// of S = C M⁻¹ Cᵀ; Simbody: its O(n) articulated-body recursions plus a factorization of G M⁻¹ Gᵀ),
// from inputs (M, f, C, b) that agree to ~1e-13 (tests/simbody/test_simbody.cpp). The forward error is then
// about ε·cond(M)·cond(S) relative to the scale of the solution; the multipliers carry the scale of
// the reaction (O(10..100) N here), hence 10× the unconstrained cross-check's 1e-10. A wrong row,
// sign, axis, bias term or reaction point shows up at 1e-3..1 instead. For the rare ill-conditioned
// tree the tolerance grows to the forward-error bound 10·ε·cond(M)·cond(S)·max(1, |x|∞). Observed
// (cond(M)·cond(S) up to 1.1e9): q̈ ≤ 5.6e-10 (Hinge), every other quantity ≤ 4.7e-11, so the bound
// never widens the 1e-9 on these seeds (the count of comparisons that needed it is printed); with NoTwistY's plain bias (RowOptions::opensim_twist_bias = false)
// the Rolling comparison is off by O(1), i.e. Simbody's ConstantAngle has exactly the −ω_X ω_Z term.
// Likewise the paper rows of Weld, Universal, Hinge and FootWeld miss Simbody's udot by its ω'ω' bias
// (up to 2.7 here, printed), which the pass with RowOptions::simbody_orientation_rows must not.
constexpr double kTolerance = 1e-9;
// At rest (u = 0) the right-hand sides hold no velocity terms (V = 0, every bias 0), so the two sides
// solve the same KKT system from the same inputs, and 1e-10 holds wherever cond(M)·cond(S) is modest.
// It is widened by the same forward-error bound as above for the ill-conditioned trees of these seeds
// (cond(M)·cond(S) up to 1.1e9): there q̈ differs by up to 5.6e-10 relative (Hinge). That is one
// comparison per model at most (q̈ at u = 0 of one state, printed as the count above the floor); the
// multipliers, reactions and rows stay ≤ 4.7e-11 everywhere (the printed worst errors).
constexpr double kAtRestTolerance = 1e-10;

using Kind = stance::testing::SimbodyContact;
using stance::testing::holonomic_angles;
using stance::testing::simbody_angle_bias;
using stance::testing::simbody_multipliers;
using stance::testing::simbody_reaction;

/// The physical reaction on the foot as (moment about P, force), ground axes, from stance's λ; the
/// foot-axis models' λ are along the frozen foot axes R_GB.
stance::Vector6<double> stance_reaction(Kind kind, const Eigen::VectorXd& lambda, const Eigen::Matrix3d& R_GB) {
  stance::Vector6<double> w = stance::Vector6<double>::Zero();
  Eigen::Vector3d moment_foot = Eigen::Vector3d::Zero();
  switch (kind) {
    case Kind::Ball:  // FootLinX, FootLinY, FootLinZ
    case Kind::Universal:  // + FootRotY
    case Kind::Hinge:  // + FootRotX, FootRotY
    case Kind::FootWeld:  // + FootRotX, FootRotY, FootRotZ
      if (kind == Kind::Universal) moment_foot(1) = lambda(3);
      if (kind == Kind::Hinge) moment_foot.head<2>() = lambda.segment<2>(3);
      if (kind == Kind::FootWeld) moment_foot = lambda.segment<3>(3);
      w << R_GB * moment_foot, R_GB * lambda.head<3>();
      break;
    case Kind::Rolling:  // rows NonPenetrate (Fy), NoSlipX (Fx), NoSlipZ (Fz), NoTwistY (My)
      w << 0.0, lambda(3), 0.0, lambda(1), lambda(0), lambda(2);
      break;
    case Kind::Point:  // HoldX, HoldY, HoldZ
      w.tail<3>() = lambda.head<3>();
      break;
    case Kind::Weld:  // HoldX, HoldY, HoldZ, HoldRotX, HoldRotY, HoldRotZ
      w << lambda.segment<3>(3), lambda.head<3>();
      break;
  }
  return w;
}

/// stance's λ in the order and axes of Simbody's (sign-flipped) multipliers:
///   Rolling: PointInPlane (Fy), NoSlip1D X (Fx), NoSlip1D Z (Fz), ConstantAngle (M about b × a = Y):
///            stance's row order exactly;
///   Point:   Ball, force in body 1's frame = Ground: stance's λ;
///   Weld:    three perpendicularity equations between body 2's x, y, z axes and body 1's y, z, x axes
///            (Constraint_Weld.h), i.e. moments about body 1's frame axes, here ground Z, X, Y, then
///            the force in Ground.
///   Ball, Universal, Hinge: Ball (force in Ground), then the ConstantAngles about x', y' (moments
///            about b × a, the frozen foot axes): stance's foot-axis λ with the force turned to Ground;
///   FootWeld: as Weld, with stance's moments already about the frozen foot axes.
Eigen::VectorXd stance_in_simbody_multiplier_order(Kind kind, const Eigen::VectorXd& lambda, const Eigen::Matrix3d& R_GB) {
  Eigen::VectorXd out = lambda;
  switch (kind) {
    case Kind::Rolling:
    case Kind::Point:
      break;
    case Kind::Weld:
      out << lambda(5), lambda(3), lambda(4), lambda.head<3>();
      break;
    case Kind::Ball:
    case Kind::Universal:
    case Kind::Hinge:
      out.head<3>() = R_GB * lambda.head<3>();
      break;
    case Kind::FootWeld:
      out << lambda(5), lambda(3), lambda(4), R_GB * lambda.head<3>();
      break;
  }
  return out;
}

template <class ContactModel> void cross_check_contact(Kind kind, const char* title) {
  constexpr int kRows = ContactModel::kRows;
  constexpr int kTrees = 24;
  constexpr int kStatesPerTree = 3;
  stance::testing::WorstErrors worst;
  int trees = 0, states = 0, skipped_trees = 0, skipped_states = 0, total_dof = 0;
  int widened = 0;  // comparisons above their floor, admitted by the forward-error bound only
  for (int seed = 1; trees < kTrees && seed <= 400; ++seed) {
    const Model<double> model = stance::testing::random_tree(static_cast<std::uint64_t>(seed), 40);
    const int n = model.nv();
    if (n < 6) {
      ++skipped_trees;
      continue;
    }
    {
      const SimbodyTree plain(model, true);
      if (!plain.exact_velocity_terms()) {  // Simbody's Coriolis terms are off for this tree
        ++skipped_trees;
        continue;
      }
    }
    ++trees;
    total_dof += n;
    stance::Data<double> data(model);
    stance::ConstrainedSolver<double> solver(n, kRows);
    stance::testing::Rng rng(5000u + static_cast<std::uint64_t>(seed));

    for (int s = 0; s < kStatesPerTree; ++s) {
      const Eigen::VectorXd q = rng.vector(n), u = rng.vector(n), tau = rng.vector(n, 10.0);
      const Eigen::MatrixXd M = stance::crba(model, data, q);
      const Eigen::VectorXd G = stance::gravity_force(model, data, q);
      stance::forward_kinematics(model, data, q, u);

      // A random foot whose rows have full, well-conditioned rank (Simbody and stance treat redundant
      // rows differently; that is not what this test is about), and a random point on it.
      int foot = -1;
      Eigen::Vector3d p = Eigen::Vector3d::Zero();
      stance::ContactKinematics<double> k(n);
      Eigen::MatrixXd C(kRows, n);
      Eigen::VectorXd b(kRows);
      for (int attempt = 0; attempt < 40 && foot < 0; ++attempt) {
        const int candidate = rng.integer(1, model.num_bodies() - 1);
        const Eigen::Vector3d point = rng.vector(0.5);
        stance::compute_contact_kinematics(model, data, candidate, point, k);
        ContactModel::rows(k, stance::contact::RowOptions(), C, b);
        const Eigen::VectorXd sigma = Eigen::JacobiSVD<Eigen::MatrixXd>(C).singularValues();
        if (sigma(kRows - 1) > 1e-2 * sigma(0)) {
          foot = candidate;
          p = point;
        }
      }
      if (foot < 0) {
        ++skipped_states;
        continue;
      }
      ++states;
      INFO("tree seed " << seed << " (" << model.num_bodies() - 1 << " bodies, " << n << " dof), state " << s
                        << ", foot body " << foot << " (" << model.body(foot).name << "), p_BoP_B " << p.transpose());

      // Simbody, with the constraints built at this configuration (C and the geometry depend on q only).
      SimbodyTree sim(model, true, stance::testing::contact_constraints(kind, foot, p, k.p_GoP_G, k.R_GB));
      REQUIRE(sim.exact_velocity_terms());
      solver.factor(M, C);
      REQUIRE(solver.rank() == kRows);

      // The forward-error bound of the KKT solve (see kTolerance).
      const Eigen::VectorXd eigenvalues = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(M).eigenvalues();
      const double cond_M = eigenvalues.maxCoeff() / eigenvalues.minCoeff();
      const Eigen::MatrixXd S = C * M.llt().solve(C.transpose());
      const Eigen::VectorXd s_eig = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(S).eigenvalues();
      const double cond_S = s_eig.maxCoeff() / s_eig.minCoeff();
      worst.record("(not an error: largest cond(M) cond(S))", cond_M * cond_S);
      double floor = kTolerance;
      auto bound = [&](const Eigen::MatrixXd& x) {
        return std::max(floor, 10.0 * cond_M * cond_S * std::numeric_limits<double>::epsilon() *
                                   std::max(1.0, x.cwiseAbs().maxCoeff()));
      };
      auto check = [&](const std::string& what, const Eigen::MatrixXd& a, const Eigen::MatrixXd& ref, double tolerance) {
        const double e = relative_error(a, ref);
        worst.record(what, e);
        if (e > floor) ++widened;
        INFO(what << ": relative error " << e << " (tolerance " << tolerance << ", cond(M) " << cond_M << ", cond(S) "
                  << cond_S << ")\nstance:\n" << a.transpose() << "\nSimbody:\n" << ref.transpose());
        CHECK(e <= tolerance);
      };

      // Simbody's Weld holds the orientation by three holonomic equations, ConstantAngle-style
      // perpendicularity of body 2's (the foot's) x, y, z axes to body 1's (the Ground frame's) y, z, x
      // axes (Constraint_Weld.h). Differentiated twice (a fixed in Ground, b on the foot:
      // (a·b)¨ = α·(b × a) + a·(ω × (ω × b))) they give α'_z = −ω'_x ω'_y, α'_x = −ω'_y ω'_z and
      // α'_y = −ω'_z ω'_x in the Ground frame's axes (') — ground's for Weld, the frozen foot's for
      // FootWeld — where stance's paper rows (RowOptions() default) are α' = 0. The two agree when the
      // foot does not rotate. So each state of a model with angular rows (Weld, and the foot-axis
      // Universal, Hinge, FootWeld, whose ConstantAngles are the Weld's pairs) is compared
      //  - with the paper rows at the random u, stance's bias shifted by Simbody's ω'ω' terms (rows C,
      //    solver, reaction unchanged), and Simbody's udot missing the paper rows by exactly them;
      //  - with RowOptions::simbody_orientation_rows at the same u, unshifted: stance's rows are then
      //    Simbody's, and their bias is the paper rows' plus exactly those terms;
      //  - with the paper rows at u projected so that the foot's angular velocity is zero.
      // Every model is also compared at rest (u = 0: no velocity terms, no biases) to 1e-10: the
      // same KKT algebra, without the O(|u|²) terms whose rounding the 1e-9 allows for.
      stance::contact::RowOptions simbody_rows;
      simbody_rows.simbody_orientation_rows = true;
      struct Pass {
        std::string label;
        Eigen::VectorXd u;
        stance::contact::RowOptions options;
        bool simbody_weld_bias;  ///< shift the paper rows' bias by Simbody's ω'ω' terms
        double floor;
      };
      std::vector<Pass> passes{{"", u, {}, holonomic_angles(kind), kTolerance},
                               {" [u = 0]", Eigen::VectorXd::Zero(n), {}, false, kAtRestTolerance}};
      if (holonomic_angles(kind)) {
        const Eigen::MatrixXd J_w = k.J.topRows<3>();
        const Eigen::VectorXd u0 = u - J_w.transpose() * (J_w * J_w.transpose()).ldlt().solve(J_w * u);
        passes.push_back({" [foot w = 0]", u0, {}, false, kTolerance});
        passes.push_back({" [Simbody orientation rows]", u, simbody_rows, false, kTolerance});
        passes.front().label = " [paper rows + Simbody's w'w' bias]";
      }
      for (const Pass& pass : passes) {
        INFO("pass" << pass.label);
        floor = pass.floor;
        const Eigen::VectorXd V = stance::velocity_force(model, data, q, pass.u);
        stance::forward_kinematics(model, data, q, pass.u);
        stance::compute_contact_kinematics(model, data, foot, p, k);
        ContactModel::rows(k, pass.options, C, b);
        if (holonomic_angles(kind) && !pass.simbody_weld_bias && !pass.options.simbody_orientation_rows)
          REQUIRE(k.w_GB_G.norm() < 1e-12);
        const Eigen::VectorXd b_stance = b;
        const Eigen::VectorXd shift = simbody_angle_bias(kind, kRows, k.w_GB_G, k.R_GB);
        if (pass.simbody_weld_bias) b += shift;
        if (pass.options.simbody_orientation_rows) {
          // The flag changes the bias by Simbody's ω'ω' terms, and nothing else: double algebra on the
          // same kinematics, so the difference is rounding of the bias sums, ~ε |b| (1e-12 |b| leaves 50×).
          Eigen::MatrixXd C_paper(kRows, n);
          Eigen::VectorXd b_paper(kRows);
          ContactModel::rows(k, stance::contact::RowOptions(), C_paper, b_paper);
          CHECK(C == C_paper);
          check("b(simbody_orientation_rows) - b(paper) = Simbody's w'w' bias" + pass.label, b - b_paper, shift,
                1e-12 * std::max(1.0, b.cwiseAbs().maxCoeff()));
        }

        // stance: M q̈ = τ + G + V + Cᵀλ, C q̈ = b.
        const Eigen::MatrixXd F = tau + G + V, B = b;
        Eigen::MatrixXd lambda(kRows, 1), qdd(n, 1);
        solver.solve(F, B, lambda, qdd);

        sim.set_state(q, pass.u);
        const Eigen::VectorXd udot = sim.constrained_dynamics(tau);

        // Simbody's udot satisfies stance's rows (their bias included).
        check("stance rows C qdd = b at Simbody's udot" + pass.label, C * udot, b, bound(b));
        if (pass.simbody_weld_bias) {
          // What differs, and only that: Simbody's udot misses stance's own rows by its ω'ω' terms.
          check("C udot - b_stance = Simbody's w'w' bias" + pass.label, C * udot - b_stance, shift, bound(b));
          worst.record("(not an error: largest |Simbody's w'w' bias|)", shift.cwiseAbs().maxCoeff());
        }
        check("constrained qdd" + pass.label, qdd, udot, bound(qdd));
        const stance::Vector6<double> w_stance = stance_reaction(kind, lambda.col(0), k.R_GB);
        const stance::Vector6<double> w_simbody =
            simbody_reaction(sim, foot, data.X_GB[static_cast<std::size_t>(foot)].p, k.p_GoP_G);
        check("reaction on the foot at P (moment, force)" + pass.label, w_stance, w_simbody, bound(lambda));
        // Generalized constraint force: Cᵀλ against M udot − (τ + G + V) of Simbody's udot.
        check("generalized constraint force C^T lambda" + pass.label, C.transpose() * lambda, M * udot - F,
              std::max(bound(lambda), bound(F)));
        const Eigen::VectorXd mult = simbody_multipliers(sim);
        REQUIRE(mult.size() == kRows);
        check("multipliers (in Simbody's order and axes, sign-flipped)" + pass.label,
              stance_in_simbody_multiplier_order(kind, lambda.col(0), k.R_GB), mult, bound(lambda));
      }
    }
  }
  worst.print(title);
  std::printf("  %d trees (%d dof in all), %d states compared; skipped %d trees (< 6 dof or inexact\n"
              "  Simbody velocity terms) and %d states without a full-rank foot\n",
              trees, total_dof, states, skipped_trees, skipped_states);
  std::printf("  %d comparisons above their floor (1e-9, or 1e-10 at u = 0), within the cond(M) cond(S) bound\n", widened);
  CHECK(trees >= 20);
  CHECK(states >= 60);
}

}  // namespace

TEST_CASE("stance Rolling contact agrees with Simbody PointInPlane + NoSlip1D x2 + ConstantAngle", "[simbody][contact]") {
  cross_check_contact<stance::contact::Rolling>(Kind::Rolling, "Rolling vs PointInPlane + NoSlip1D + ConstantAngle");
}

TEST_CASE("stance Point contact agrees with Simbody Ball", "[simbody][contact]") {
  cross_check_contact<stance::contact::Point>(Kind::Point, "Point vs Ball");
}

TEST_CASE("stance Weld contact agrees with Simbody Weld", "[simbody][contact]") {
  cross_check_contact<stance::contact::Weld>(Kind::Weld, "Weld vs Weld");
}

TEST_CASE("stance Ball (foot axes) agrees with Simbody Ball at every u", "[simbody][contact]") {
  cross_check_contact<stance::contact::Ball>(Kind::Ball, "Ball (foot axes) vs Ball");
}

TEST_CASE("stance Universal agrees with Simbody Ball + ConstantAngle", "[simbody][contact]") {
  cross_check_contact<stance::contact::Universal>(Kind::Universal, "Universal vs Ball + ConstantAngle (y')");
}

TEST_CASE("stance Hinge agrees with Simbody Ball + two ConstantAngles", "[simbody][contact]") {
  cross_check_contact<stance::contact::Hinge>(Kind::Hinge, "Hinge vs Ball + ConstantAngle (x') + ConstantAngle (y')");
}

TEST_CASE("stance FootWeld agrees with Simbody Weld", "[simbody][contact]") {
  cross_check_contact<stance::contact::FootWeld>(Kind::FootWeld, "FootWeld vs Weld");
}
