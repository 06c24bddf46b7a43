// The weighted least-squares solve of docs/design.md#weighted-rows with equality rows and the scale-free
// metric (see weighted_solver.hpp): against a long-double QR solve of the stacked problem with the
// equality rows eliminated through a null-space basis (a different formulation and algorithm),
// superposition, the hard-solve limits, weight-0 rows, redundant and conflicting rows, the λ-only path,
// equality rows held to rounding, invariance under masses × 10 and under metres → centimetres, the
// Rajagopal patella couplers under SinglePoint and MultiPoint contacts, and bad input.

#include "support/data_files.hpp"
#include "support/scalars.hpp"
#include "support/solver_problems.hpp"

#include <stance/algorithm/kinematics.hpp>
#include <stance/algorithm/rnea.hpp>
#include <stance/contact/constraint_system.hpp>
#include <stance/trial/analyze.hpp>
#include <stance/solver/weighted_solver.hpp>

#include <Eigen/QR>
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

using namespace stance;
using stance::testing::Problem;
using stance::testing::relative_error;
using stance::testing::Rng;

namespace {

using MatrixXld = Eigen::Matrix<long double, Eigen::Dynamic, Eigen::Dynamic>;

/// The problem of weighted_solver.hpp written out as a stacked least-squares system A x ≈ r in
/// x = [q̈; λ; μ] (EOM rows w_E L⁻¹(M q̈ − F − CᵀWλ − Hᵀμ), constraint rows w_C D^{-1/2} W (C q̈ − b),
/// regularization rows w_R D^{1/2} λ) subject to H q̈ = b_H, the last h rows of P.C being H. The
/// equality is eliminated by x = x_p + Z y with Z an orthonormal basis of its null space (Householder
/// QR of its transpose), then column-pivoting QR in long double. Returns [q̈; W λ; μ].
Eigen::MatrixXd stacked_reference(const Problem& P, const Eigen::VectorXd& w, const LeastSquaresWeights& lw, int h = 0) {
  const Eigen::Index n = P.n(), m = P.m(), ms = m - h, N = n + m;
  const MatrixXld M = P.M.cast<long double>(), C = P.C.cast<long double>();
  const MatrixXld Cs = C.topRows(ms), H = C.bottomRows(h);
  const MatrixXld W = w.head(ms).cast<long double>().asDiagonal();
  const Eigen::LLT<MatrixXld> llt(M);
  const MatrixXld Linv = llt.matrixL().solve(MatrixXld::Identity(n, n));
  const MatrixXld MinvCt = llt.solve(Cs.transpose());
  Eigen::Matrix<long double, Eigen::Dynamic, 1> sqrt_d(ms);
  for (Eigen::Index i = 0; i < ms; ++i) sqrt_d(i) = std::sqrt(Cs.row(i).dot(MinvCt.col(i)));
  const long double wE = lw.equations, wC = lw.constraints, wR = lw.regularization;
  MatrixXld A = MatrixXld::Zero(n + 2 * ms, N), r = MatrixXld::Zero(n + 2 * ms, P.k());
  A.topLeftCorner(n, n) = wE * Linv * M;
  A.block(0, n, n, ms) = -wE * Linv * Cs.transpose() * W;
  A.block(0, n + ms, n, h) = -wE * Linv * H.transpose();
  A.block(n, 0, ms, n) = wC * sqrt_d.cwiseInverse().asDiagonal() * W * Cs;
  A.block(n + ms, n, ms, ms) = wR * MatrixXld(sqrt_d.asDiagonal());
  r.topRows(n) = wE * Linv * P.F.cast<long double>();
  r.middleRows(n, ms) = wC * sqrt_d.cwiseInverse().asDiagonal() * W * P.B.topRows(ms).cast<long double>();
  MatrixXld Et = MatrixXld::Zero(N, h);
  Et.topRows(n) = H.transpose();
  const Eigen::HouseholderQR<MatrixXld> qr(Et);
  const MatrixXld Q = qr.householderQ() * MatrixXld::Identity(N, N);
  const MatrixXld R1 = qr.matrixQR().topRows(h).template triangularView<Eigen::Upper>();
  // Eᵀ = Q1 R1, so E x = e ⇔ Q1ᵀ x = R1⁻ᵀ e.
  const MatrixXld xp = Q.leftCols(h) * R1.transpose().template triangularView<Eigen::Lower>().solve(
                                           MatrixXld(P.B.bottomRows(h).cast<long double>()));
  const MatrixXld Z = Q.rightCols(N - h);
  MatrixXld x = xp + Z * Eigen::ColPivHouseholderQR<MatrixXld>(A * Z).solve(MatrixXld(r - A * xp));
  x.middleRows(n, ms) = W * x.middleRows(n, ms);
  return x.cast<double>();
}

Eigen::VectorXd random_weights(Rng& rng, Eigen::Index m, int h = 0) {
  Eigen::VectorXd w(m);
  for (Eigen::Index i = 0; i < m; ++i) w(i) = 0.5 + 0.5 * rng.uniform();  // in [0, 1]
  if (m > h) w(0) = 1.0;
  if (m > h + 2) w(2) = 0.0;
  w.tail(h).setOnes();
  return w;
}

template <class S> struct WeightedSolution {
  MatrixX<S> lambda, qdd;
};

template <class S>
WeightedSolution<S> solve_weighted(const Problem& P, const Eigen::VectorXd& w, const LeastSquaresWeights& lw = {}, int h = 0) {
  WeightedConstrainedSolver<S> solver(static_cast<int>(P.n()), static_cast<int>(P.m()), lw);
  solver.factor(P.M.cast<S>(), P.C.cast<S>(), w.cast<S>(), h);
  WeightedSolution<S> out{MatrixX<S>(P.m(), P.k()), MatrixX<S>(P.n(), P.k())};
  const MatrixX<S> F = P.F.cast<S>(), B = P.B.cast<S>();
  solver.solve(F, B, out.lambda, out.qdd);
  return out;
}

/// The rounding bound of the m × m system: its condition number is ≤ 1 + w_C² ‖Ŝ‖² / w_R² with
/// ‖Ŝ‖ ≤ trace Ŝ ≤ m (weighted_solver.hpp), so the relative error is ≲ that times ε, with a factor 10
/// for the rest of the algebra.
double rounding_bound(Eigen::Index m, const LeastSquaresWeights& lw = {}, double eps = std::numeric_limits<double>::epsilon()) {
  const double ratio = lw.constraints / lw.regularization;
  return 10.0 * (1.0 + ratio * ratio * double(m * m)) * eps;
}

}  // namespace

TEMPLATE_LIST_TEST_CASE("Weighted least squares equals a long-double QR solve of the stacked problem", "[weighted]",
                        stance::testing::Scalars) {
  using S = TestType;
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    const Problem P = stance::testing::tree_problem(seed, 1 + static_cast<int>(seed % 3), 40);
    for (int h : {0, 3}) {  // no equality rows; the last point's three rows held exactly
      Rng rng(seed + 77);
      const Eigen::VectorXd w = random_weights(rng, P.m(), h);
      const Eigen::MatrixXd ref = stacked_reference(P, w, LeastSquaresWeights(), h);
      const WeightedSolution<S> got = solve_weighted<S>(P, w, {}, h);
      // float: the same bound with float's ε, which exceeds 1 for m = 9; 2e-2 was measured to hold
      // with room (κ is far below the bound on these frames).
      const double tol = std::is_same_v<S, float> ? 2e-2 : rounding_bound(P.m());
      CAPTURE(seed, h, P.n(), P.m(), tol);
      CHECK(relative_error(got.qdd, ref.topRows(P.n())) < tol);
      CHECK(relative_error(got.lambda, ref.bottomRows(P.m())) < tol);
    }
  }
}

TEMPLATE_LIST_TEST_CASE("Weighted solve: superposition and the λ-only path", "[weighted]", stance::testing::Scalars) {
  using S = TestType;
  const double tol = stance::testing::algebra_tolerance<S>();
  const Problem P = stance::testing::tree_problem(11, 3, 37);
  for (int h : {0, 3}) {
    Rng rng(5);
    const Eigen::VectorXd w = random_weights(rng, P.m(), h);
    WeightedConstrainedSolver<S> solver(static_cast<int>(P.n()), static_cast<int>(P.m()));
    solver.factor(P.M.cast<S>(), P.C.cast<S>(), w.cast<S>(), h);
    CHECK(solver.equality_rows() == h);
    const MatrixX<S> F = P.F.cast<S>(), B = P.B.cast<S>();
    MatrixX<S> lambda(P.m(), P.k()), qdd(P.n(), P.k()), lambda_only(P.m(), P.k());
    solver.solve(F, B, lambda, qdd);
    solver.solve_multipliers(F, B, lambda_only);
    CAPTURE(h);
    CHECK(relative_error(lambda_only, lambda) == 0.0);  // the same operations in the same order

    MatrixX<S> F_sum = F.rowwise().sum(), B_sum = B.rowwise().sum();
    MatrixX<S> lambda_sum(P.m(), 1), qdd_sum(P.n(), 1);
    solver.solve(F_sum, B_sum, lambda_sum, qdd_sum);
    const MatrixX<S> lambda_total = lambda.rowwise().sum(), qdd_total = qdd.rowwise().sum();
    CHECK(relative_error(lambda_sum, lambda_total) < tol);
    CHECK(relative_error(qdd_sum, qdd_total) < tol);
  }
}

TEST_CASE("Equality rows hold to rounding; the same rows as soft rows do not", "[weighted]") {
  const Problem P = stance::testing::tree_problem(61, 3, 12);
  const int h = 3;
  Rng rng(8);
  const Eigen::VectorXd w = random_weights(rng, P.m(), h);
  const WeightedSolution<double> exact = solve_weighted<double>(P, w, {}, h);
  const WeightedSolution<double> soft = solve_weighted<double>(P, w, {}, 0);
  const Eigen::MatrixXd H = P.C.bottomRows(h), BH = P.B.bottomRows(h);
  const Eigen::MatrixXd residual_exact = H * exact.qdd - BH, residual_soft = H * soft.qdd - BH;
  // The hard solve's rounding: H q̈ − b_H = H(q̈_H + G r) − b_H with H G = 0 and H q̈_H = b_H, each to
  // ≲ κ(S_H) ε relative to the terms (‖H‖‖q̈‖), κ(S_H) ≲ 1e3 for three rows of one point.
  const double scale = H.norm() * exact.qdd.norm() + BH.norm();
  CHECK(residual_exact.norm() < 1e-12 * scale);
  // As soft rows of weight 1 they are met only to ≈ w_R²/w_C² = 1e-4 of their demand.
  CHECK(residual_soft.norm() > 1e-8 * scale);
}

TEST_CASE("All weights 1 and a small w_R give the hard solve, shrunk by the stated Tikhonov term", "[weighted]") {
  for (std::uint64_t seed = 21; seed <= 24; ++seed) {
    const Problem P = stance::testing::tree_problem(seed, 2, 10);
    for (int h : {0, 3}) {
      const Eigen::Index ms = P.m() - h;
      const Eigen::VectorXd ones = Eigen::VectorXd::Ones(P.m());
      ConstrainedSolver<double> hard(static_cast<int>(P.n()), static_cast<int>(P.m()));
      hard.factor(P.M, P.C);
      Eigen::MatrixXd lambda_hard(P.m(), P.k()), qdd_hard(P.n(), P.k());
      hard.solve(P.F, P.B, lambda_hard, qdd_hard);

      // In the scaled multipliers λ̃ = D^{1/2} λ, δλ̃ = −w_R² (ŜQŜ)⁻¹ λ̃ to first order, with Q ≈ w_C² I
      // (w_E ≫ w_C‖Ŝ‖) and Ŝ = D^{-1/2}(C_s M⁻¹ C_sᵀ − C_s M⁻¹Hᵀ S_H⁻¹ H M⁻¹ C_sᵀ)D^{-1/2}, the Schur
      // complement of the equality rows: ‖δλ̃‖ ≤ w_R²/(w_C² σ_min(Ŝ)²) ‖λ̃‖, with a factor 2 for the
      // higher orders and the Q ≈ w_C² I step. The equality rows' μ and q̈ follow λ through maps
      // bounded by their norms, checked below on q̈.
      const Eigen::MatrixXd Cs = P.C.topRows(ms), H = P.C.bottomRows(h);
      const Eigen::LLT<Eigen::MatrixXd> llt(P.M);
      const Eigen::MatrixXd S_full = P.C * llt.solve(P.C.transpose());
      Eigen::MatrixXd S_soft = S_full.topLeftCorner(ms, ms);
      if (h > 0)
        S_soft -= S_full.topRightCorner(ms, h) * S_full.bottomRightCorner(h, h).llt().solve(S_full.bottomLeftCorner(h, ms));
      const Eigen::VectorXd sqrt_d = S_full.diagonal().head(ms).cwiseSqrt();
      const Eigen::MatrixXd S_hat = sqrt_d.cwiseInverse().asDiagonal() * S_soft * sqrt_d.cwiseInverse().asDiagonal();
      const double sigma_min = Eigen::JacobiSVD<Eigen::MatrixXd>(S_hat).singularValues().minCoeff();
      // q̈ moves with the scaled reactions through Y = (M⁻¹ − M⁻¹Hᵀ S_H⁻¹ H M⁻¹) C_sᵀ D^{-1/2}, whose
      // norm is ≤ that of M⁻¹ C_sᵀ D^{-1/2}.
      const Eigen::MatrixXd Yn = llt.solve(Cs.transpose()) * sqrt_d.cwiseInverse().asDiagonal();
      const double Y_norm = Eigen::JacobiSVD<Eigen::MatrixXd>(Yn).singularValues()(0);
      for (double w_R : {1e-3, 1.0}) {
        LeastSquaresWeights lw;
        lw.regularization = w_R;
        const WeightedSolution<double> soft = solve_weighted<double>(P, ones, lw, h);
        const double shrink = w_R * w_R / (lw.constraints * lw.constraints * sigma_min * sigma_min);
        CAPTURE(seed, h, w_R, shrink);
        for (Eigen::Index j = 0; j < P.k(); ++j) {
          const Eigen::VectorXd scaled_hard = sqrt_d.asDiagonal() * lambda_hard.col(j).head(ms);
          const Eigen::VectorXd scaled_soft = sqrt_d.asDiagonal() * soft.lambda.col(j).head(ms);
          const double scale = scaled_hard.norm();
          CHECK((scaled_soft - scaled_hard).norm() <= 2.0 * shrink * scale + 1e-10 * scale);
          CHECK((soft.qdd.col(j) - qdd_hard.col(j)).norm() <= Y_norm * 2.0 * shrink * scale + 1e-10 * qdd_hard.col(j).norm());
        }
      }
    }
  }
}

TEST_CASE("A weight-0 row is exactly an absent row: no reaction, no effect on q̈", "[weighted]") {
  const Problem P = stance::testing::tree_problem(31, 3, 8);
  for (int h : {0, 3}) {
    Rng rng(9);
    Eigen::VectorXd w = random_weights(rng, P.m(), h);
    w(4) = 0.0;
    const WeightedSolution<double> with_free_row = solve_weighted<double>(P, w, {}, h);
    CAPTURE(h);
    CHECK(with_free_row.lambda.row(4).cwiseAbs().maxCoeff() == 0.0);

    Problem reduced = P;
    Eigen::VectorXd w_reduced(P.m() - 1);
    reduced.C.resize(P.m() - 1, P.n());
    reduced.B.resize(P.m() - 1, P.k());
    for (Eigen::Index i = 0, j = 0; i < P.m(); ++i) {
      if (i == 4) continue;
      reduced.C.row(j) = P.C.row(i);
      reduced.B.row(j) = P.B.row(i);
      w_reduced(j++) = w(i);
    }
    const WeightedSolution<double> without = solve_weighted<double>(reduced, w_reduced, {}, h);
    CHECK(relative_error(with_free_row.qdd, without.qdd) < 1e-12);
  }
}

TEST_CASE("Redundant and conflicting rows give a unique, finite answer, independent of row order", "[weighted]") {
  // Every row twice, the copies with contradictory biases: m = 2 × 9 rows, a conflict no q̈ satisfies.
  const Problem base = stance::testing::tree_problem(41, 3, 6);
  Problem P = base;
  P.C.resize(2 * base.m(), base.n());
  P.B.resize(2 * base.m(), base.k());
  P.C << base.C, base.C;
  P.B << base.B, base.B + Eigen::MatrixXd::Constant(base.m(), base.k(), 0.5);
  const Eigen::VectorXd w = Eigen::VectorXd::Ones(P.m());
  const WeightedSolution<double> a = solve_weighted<double>(P, w);
  CHECK(a.qdd.allFinite());
  CHECK(a.lambda.allFinite());
  // Duplicated rows make Ŝ singular, so only w_R bounds κ(ŜQŜ + w_R² I) ≤ 1 + w_C² m²/w_R² ≈ 3e6
  // (m = 18): rounding ≲ 1e7 ε ≈ 2e-9 in the worst case.
  CHECK(relative_error(a.qdd, stacked_reference(P, w, {}).topRows(P.n())) < 2e-9);

  Problem swapped = P;  // the copies first: the same answer, with λ permuted
  swapped.C << base.C, base.C;
  swapped.B << base.B + Eigen::MatrixXd::Constant(base.m(), base.k(), 0.5), base.B;
  const WeightedSolution<double> b = solve_weighted<double>(swapped, w);
  CHECK(relative_error(a.qdd, b.qdd) < 2e-9);
  CHECK(relative_error(a.lambda.topRows(base.m()), b.lambda.bottomRows(base.m())) < 2e-9);
}

TEST_CASE("Scale-free: all masses × 10 give the same q̈ and reactions × 10", "[weighted]") {
  // Physics: M q̈ = F + Cᵀλ with M, F × α and the kinematic rows unchanged has the same q̈ and λ × α.
  // Both solves round at ≲ rounding_bound(m) relative (the scaling by 10 is not exact in binary).
  const Problem P = stance::testing::tree_problem(71, 3, 9);
  const int h = 3;
  Rng rng(4);
  const Eigen::VectorXd w = random_weights(rng, P.m(), h);
  Problem heavy = P;
  heavy.M *= 10.0;
  heavy.F *= 10.0;
  const WeightedSolution<double> a = solve_weighted<double>(P, w, {}, h);
  const WeightedSolution<double> b = solve_weighted<double>(heavy, w, {}, h);
  const double tol = rounding_bound(P.m());
  CAPTURE(tol);
  CHECK(relative_error(b.qdd, a.qdd) < tol);
  CHECK(relative_error(b.lambda, Eigen::MatrixXd(10.0 * a.lambda)) < tol);
  // The reactions move by far more than rounding when the metric is not scale-free: weights 10 times
  // smaller on λ alone (what masses × 10 did to the old objective's w_R‖λ‖ against w_E‖M q̈ − …‖).
  LeastSquaresWeights skewed;
  skewed.regularization = 10.0;
  const WeightedSolution<double> c = solve_weighted<double>(P, w, skewed, h);
  CHECK(relative_error(c.lambda, a.lambda) > 1e3 * tol);
}

namespace {

/// A leg on a cart, in length unit `unit` (1 for metres, 100 for centimetres; masses in kg, time in s):
/// sliders tx, ty, pins hip and knee, a ball ankle; lengths × unit, inertias × unit².
Model<double> leg(double unit) {
  ModelBuilder<double> b("leg");
  const auto inertia = [&](double a, double c, double e) {
    Eigen::Matrix3d I = Eigen::Matrix3d::Zero();
    I.diagonal() << a, c, e;
    return Eigen::Matrix3d(unit * unit * I);
  };
  b.add_body("cart", "ground", Joint<double>::slider("tx", "tx"), MassProperties<double>(12.0, Eigen::Vector3d(0, 0.05, 0) * unit, inertia(0.2, 0.3, 0.25)));
  b.add_body("pelvis", "cart", Joint<double>::slider("ty", "ty", Eigen::Vector3d::UnitY()),
             MassProperties<double>(10.0, Eigen::Vector3d(0.02, 0.1, 0) * unit, inertia(0.1, 0.09, 0.12)));
  b.add_body("thigh", "pelvis", Joint<double>::pin("hip", "hip"), MassProperties<double>(8.0, Eigen::Vector3d(0, -0.18, 0.01) * unit, inertia(0.12, 0.03, 0.12)),
             Transform<double>(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, -0.07, 0.08) * unit));
  b.add_body("shank", "thigh", Joint<double>::pin("knee", "knee"), MassProperties<double>(3.5, Eigen::Vector3d(0, -0.19, 0) * unit, inertia(0.05, 0.005, 0.05)),
             Transform<double>(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, -0.4, 0) * unit));
  b.add_body("foot", "shank", Joint<double>::ball("ankle", {"ankle_x", "ankle_y", "ankle_z"}),
             MassProperties<double>(1.2, Eigen::Vector3d(0.1, -0.02, 0) * unit, inertia(0.002, 0.005, 0.005)),
             Transform<double>(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, -0.42, 0) * unit));
  return b.build();
}

}  // namespace

TEST_CASE("Scale-free: metres → centimetres gives the converted q̈ and reactions", "[weighted]") {
  // The same leg in m and in cm at the same state (translations × 100). Rows: the foot's angular
  // acceleration (3 rows, rad/s²) and the acceleration of a sole point (3 rows, m/s² → cm/s²), soft
  // with weights, and a coupler ty = f(hip) (a length as a function of an angle) held exactly.
  // Generalized forces: SI values converted (N·m → kg·cm²/s² × 1e4 on pins, N → kg·cm/s² × 100 on
  // sliders). Expected: translations' q̈ × 100, rotations' unchanged; point-row forces × 100,
  // angular-row moments × 1e4, the coupler's force × 100.
  const int n = 7;  // tx, ty, hip, knee, ankle_x, ankle_y, ankle_z
  Eigen::VectorXd q(n), u(n);
  q << 0.1, 0.9, 0.3, -0.5, 0.1, -0.2, 0.05;
  u << 0.4, -0.1, 1.2, -2.0, 0.5, 0.3, -0.7;
  Eigen::MatrixXd F_si(n, 3);
  Rng rng(12);
  for (Eigen::Index j = 0; j < F_si.cols(); ++j) F_si.col(j) = rng.vector(n, 30.0);
  const Eigen::VectorXd w = (Eigen::VectorXd(7) << 1.0, 0.7, 0.3, 1.0, 0.8, 0.5, 1.0).finished();
  const Eigen::Vector3d sole_point(0.12, -0.05, 0.01);
  struct Answer {
    Eigen::MatrixXd qdd, lambda;
  };
  const auto solve_in = [&](double unit) {
    const Model<double> model = leg(unit);
    REQUIRE(model.nv() == n);
    REQUIRE(model.nq() == n);
    Data<double> data(model);
    Eigen::VectorXd length = Eigen::VectorXd::Ones(n);  // per coordinate: × unit for a length
    length(model.coordinate_index("tx")) = unit;
    length(model.coordinate_index("ty")) = unit;
    const Eigen::VectorXd qs = q.cwiseProduct(length), us = u.cwiseProduct(length);
    const Eigen::MatrixXd M = crba(model, data, qs);
    forward_kinematics(model, data, qs, us);
    const int foot = model.body_index("foot");
    Eigen::MatrixXd J(6, n), C(7, n);
    frame_jacobian(model, data, foot, Eigen::Vector3d(sole_point * unit), J);
    C.topRows(6) = J;
    const Vector6<double> jdotu = frame_jdotu(model, data, foot, Eigen::Vector3d(sole_point * unit));
    // Coupler ty = unit (0.9 + 0.02 hip + 0.05 hip²): row e_ty − f'(hip) e_hip, bias f''(hip) u_hip².
    const int ty = model.coordinate_index("ty"), hip = model.coordinate_index("hip");
    C.row(6).setZero();
    C(6, ty) = 1.0;
    C(6, hip) = -unit * (0.02 + 0.1 * q(hip));
    Eigen::MatrixXd B = Eigen::MatrixXd::Zero(7, 3);
    B.col(0).head(6) = -jdotu;
    B(6, 0) = unit * 0.1 * u(hip) * u(hip);
    // F in the unit system: power F·u scales by unit², u by `length`.
    const Eigen::MatrixXd F = (unit * unit) * length.cwiseInverse().asDiagonal() * F_si;
    WeightedConstrainedSolver<double> solver(n, 7);
    solver.factor(M, C, w, 1);
    Answer out{Eigen::MatrixXd(n, 3), Eigen::MatrixXd(7, 3)};
    solver.solve(F, B, out.lambda, out.qdd);
    // Back to SI.
    out.qdd = length.cwiseInverse().asDiagonal() * out.qdd;
    out.lambda.topRows(3) /= unit * unit;
    out.lambda.bottomRows(4) /= unit;
    return out;
  };
  const Answer metres = solve_in(1.0), centimetres = solve_in(100.0);
  // Rounding: the two solves see different floating-point numbers of the same problem, each rounding at
  // ≲ rounding_bound(7) ≈ 1e-9 relative (κ ≤ 1 + 1e4 × 49).
  const double tol = rounding_bound(7);
  CAPTURE(tol);
  CHECK(relative_error(centimetres.qdd, metres.qdd) < tol);
  CHECK(relative_error(centimetres.lambda, metres.lambda) < tol);
}

TEST_CASE("Rajagopal, SinglePoint and MultiPoint: the patella couplers hold exactly, superposition holds",
          "[weighted][coupler]") {
  const std::string run = stance::testing::data_path("running_rajagopal2016_subject01/");
  const io::OsimModel osim = io::read_osim(run + "subject01_RRA_Adjusted.osim");
  const Model<double>& model = osim.model;
  REQUIRE(osim.couplers.size() == 2);  // PROVENANCE: the two patellofemoral CoordinateCouplerConstraints
  const std::vector<CoordinateCoupler> couplers = osim.couplers;
  const trial::TrialKinematics kin = trial::kinematics_from_states(model, io::read_storage(run + "cmc_states.sto"));
  const trial::GroundReactions loads = trial::GroundReactions::read(run + "externalLoads_run.xml", model);
  const Eigen::Index row = 200;  // t ≈ 0.984 s, mid right stance (PROVENANCE: 0.868–1.106 s)
  const double t = kin.time[std::size_t(row)];
  std::vector<contact::ContactInput> inputs(2);
  for (std::size_t c = 0; c < 2; ++c) {
    const ExternalWrench<double> wrench = loads.wrench(c, t);
    inputs[c].cop_G = wrench.p_GoP_G;
    inputs[c].force_G = wrench.force_G;
  }
  const Eigen::VectorXd q = kin.q.row(row).transpose(), u = kin.u.row(row).transpose();
  const int n = model.nv();
  Data<double> data(model);
  const Eigen::MatrixXd M = crba(model, data, q);
  // Columns: the total (−bias forces, measured u), two random generalized-force columns and the
  // velocity column (bias only); the last column of B carries the rows' bias.
  Eigen::MatrixXd F(n, 4);
  F.col(0) = -rnea(model, data, q, u, Eigen::VectorXd::Zero(n));
  Rng rng(17);
  F.col(1) = rng.vector(n, 30.0);
  F.col(2) = rng.vector(n, 30.0);
  F.col(3) = F.col(0) - F.col(1) - F.col(2);
  forward_kinematics(model, data, q, u);
  for (const bool single_point : {true, false}) {
    std::vector<contact::Contact<double>> contacts;
    for (int side = 0; side < 2; ++side) {
      const std::string name = side == 0 ? "right" : "left", body = side == 0 ? "calcn_r" : "calcn_l";
      contacts.push_back(single_point
                             ? contact::Contact<double>::time_dependent(name, body, contact::SinglePoint{})
                             : contact::Contact<double>::time_dependent(name, body, contact::MultiPoint::gait2392(side == 1)));
    }
    contact::ConstraintSystem<double> set(model, contacts, {}, couplers);
    REQUIRE(set.weighted());
    set.prepare(data, inputs, q, u);
    set.settle(M, F.col(0));
    const Eigen::Index m = set.rows(), h = 2;
    CAPTURE(single_point, m);
    REQUIRE(m > h);
    REQUIRE(set.weighted_solver().equality_rows() == h);
    Eigen::MatrixXd B = Eigen::MatrixXd::Zero(m, 4), lambda(m, 4), qdd(n, 4);
    B.col(0) = set.bias();
    B.col(3) = set.bias();
    set.solve(F, B, lambda, qdd);
    const Eigen::MatrixXd C = set.active_rows();
    const Eigen::MatrixXd residual = C * qdd - B;
    // The couplers' rows e_dep − f'(q_ind) e_ind hold as in the hard solve: to rounding of the terms
    // (≲ 1e-12 relative to |q̈| for these two-entry rows, κ(S_H) being that of two patella rows).
    for (Eigen::Index j = 0; j < 4; ++j) {
      const double scale = qdd.col(j).cwiseAbs().maxCoeff() + B.col(j).cwiseAbs().maxCoeff();
      CAPTURE(j, scale);
      CHECK(residual.col(j).tail(h).cwiseAbs().maxCoeff() < 1e-12 * scale);
    }
    // The contact rows are weighted, not exact: some residual well above rounding remains in the total.
    CHECK(residual.col(0).head(m - h).cwiseAbs().maxCoeff() > 1e-9 * qdd.col(0).cwiseAbs().maxCoeff());
    // Superposition: column 0 = columns 1 + 2 + 3 (forces and biases add up), to the rounding bound of
    // the m × m system (the map is linear; only rounding separates the two sides).
    const double superposition_qdd = relative_error(Eigen::MatrixXd(qdd.col(1) + qdd.col(2) + qdd.col(3)), Eigen::MatrixXd(qdd.col(0)));
    const double superposition_lambda =
        relative_error(Eigen::MatrixXd(lambda.col(1) + lambda.col(2) + lambda.col(3)), Eigen::MatrixXd(lambda.col(0)));
    CAPTURE(superposition_qdd, superposition_lambda, rounding_bound(m));
    CHECK(superposition_qdd < rounding_bound(m));
    CHECK(superposition_lambda < rounding_bound(m));
  }
}

TEST_CASE("Weighted solver bad input names the problem", "[weighted]") {
  const Problem P = stance::testing::tree_problem(51, 1, 2);
  WeightedConstrainedSolver<double> solver(static_cast<int>(P.n()), 3);
  Eigen::VectorXd w = Eigen::VectorXd::Ones(3);
  w(1) = 1.5;
  CHECK_THROWS_WITH(solver.factor(P.M, P.C, w), Catch::Contains("weight of row 1 is 1.5"));
  w(1) = -0.1;
  CHECK_THROWS_WITH(solver.factor(P.M, P.C, w), Catch::Contains("weight of row 1 is -0.1"));
  w(1) = 0.5;
  CHECK_THROWS_WITH(solver.factor(P.M, P.C, w, 2), Catch::Contains("weight of row 1 is 0.5, but it is an equality row"));
  CHECK_THROWS_WITH(solver.factor(P.M, P.C, w, 4), Catch::Contains("4 equality rows of 3 rows"));
  CHECK_THROWS_WITH(solver.factor(P.M, P.C, w, -1), Catch::Contains("-1 equality rows of 3 rows"));
  CHECK_THROWS_WITH(solver.factor(P.M, P.C, Eigen::VectorXd::Ones(2)), Catch::Contains("2 weights for 3 rows"));
  Eigen::MatrixXd lambda(3, 2);
  CHECK_THROWS_WITH(solver.solve_multipliers(P.F, P.B, lambda), Catch::Contains("factor() has not succeeded"));
  LeastSquaresWeights bad;
  bad.regularization = 0.0;
  CHECK_THROWS_WITH(WeightedConstrainedSolver<double>(4, 2, bad), Catch::Contains("w_R must be finite and > 0"));
  CHECK_THROWS_WITH(WeightedConstrainedSolver<double>(4, 65), Catch::Contains("max_rows is 65"));
}
