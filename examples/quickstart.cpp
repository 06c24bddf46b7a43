// The README's usage example as a program: a two-link leg, its dynamics, and its autodiff twin.
// Each result is checked against something computed another way (the planar double pendulum's closed
// form, RNEA, finite differences); the program exits 1 if one of them differs. `quickstart --wrong`
// runs the same checks on deliberately wrong results and exits 0 only if every one is caught.
#include <stance/autodiff/autodiff.hpp>
#include <stance/stance.hpp>

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <iostream>

namespace {

using namespace stance;

// The leg's parameters: link lengths and mass centres along each body's −y axis, inertias about z.
constexpr double kM1 = 8.0, kC1 = 0.17, kI1 = 0.12;  // femur: kg, m, kg m² about its mass centre
constexpr double kM2 = 3.3, kC2 = 0.19, kI2 = 0.05;  // tibia
constexpr double kL1 = 0.40;                         // hip to knee (m)

/// |a − b| / max(1, |a|, |b|), worst entry; infinite if an entry is not finite.
double relative_error(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  if (!a.allFinite() || !b.allFinite()) return INFINITY;
  double worst = 0.0;
  for (Eigen::Index i = 0; i < a.size(); ++i)
    worst = std::max(worst, std::abs(a(i) - b(i)) / std::max({1.0, std::abs(a(i)), std::abs(b(i))}));
  return worst;
}

/// What the program computed, and is checked.
struct Results {
  Eigen::VectorXd qdd;         // ABA (rad/s²)
  Eigen::MatrixXd M;           // CRBA (kg m²)
  Eigen::VectorXd jerk;        // d(q̈)/dt along the motion at constant τ, by autodiff (rad/s³)
};

/// The checks, numbered as they print; returns the set of those that failed (bit k for check k).
unsigned check(const Model<double>& model, const Eigen::VectorXd& q, const Eigen::VectorXd& u, const Eigen::VectorXd& tau,
          const Results& r) {
  // Closed form of the planar double pendulum (pins about z, mass centres on the links): with
  // h = m₂ l₁ c₂ sin q₂ and gravity g along −y,
  //   M = [I₁ + I₂ + m₁c₁² + m₂(l₁² + c₂² + 2 l₁c₂ cos q₂),  I₂ + m₂(c₂² + l₁c₂ cos q₂);  ·,  I₂ + m₂c₂²],
  //   G = −g [m₁c₁ sin q₁ + m₂(l₁ sin q₁ + c₂ sin(q₁ + q₂)),  m₂c₂ sin(q₁ + q₂)],
  //   V = [h (2 u₁u₂ + u₂²),  −h u₁²],   and M q̈ = τ + G + V.
  const double g = -model.gravity().y(), c2 = std::cos(q(1)), s1 = std::sin(q(0)), s12 = std::sin(q(0) + q(1));
  Eigen::Matrix2d M;
  M(0, 0) = kI1 + kI2 + kM1 * kC1 * kC1 + kM2 * (kL1 * kL1 + kC2 * kC2 + 2 * kL1 * kC2 * c2);
  M(0, 1) = M(1, 0) = kI2 + kM2 * (kC2 * kC2 + kL1 * kC2 * c2);
  M(1, 1) = kI2 + kM2 * kC2 * kC2;
  const double h = kM2 * kL1 * kC2 * std::sin(q(1));
  const Eigen::Vector2d G(-g * (kM1 * kC1 * s1 + kM2 * (kL1 * s1 + kC2 * s12)), -g * kM2 * kC2 * s12);
  const Eigen::Vector2d V(h * (2 * u(0) * u(1) + u(1) * u(1)), -h * u(0) * u(0));

  // The jerk by central differences of ABA along (q̇, u̇) = (u, q̈), at constant τ.
  Data<double> data(model);
  const double dt = 1e-5;
  const Eigen::VectorXd ahead = aba(model, data, q + dt * u, u + dt * r.qdd, tau);
  const Eigen::VectorXd behind = aba(model, data, q - dt * u, u - dt * r.qdd, tau);
  const Eigen::VectorXd jerk_fd = (ahead - behind) / (2 * dt);

  unsigned failed = 0;
  int k = 0;
  auto report = [&](const char* what, double error, double tolerance) {
    const bool ok = error <= tolerance;
    std::cout << (ok ? "ok     " : "FAILED ") << k << " " << what << ": relative error " << error << " (tolerance " << tolerance
              << ")\n";
    if (!ok) failed |= 1u << k;
    ++k;
  };
  // Tolerances. The entries are O(1)–O(100) (kg m², N m, rad/s²) and each result is a few dozen double
  // operations, so rounding leaves errors of about 1e-14 relative; 1e-12 allows for that a hundred
  // times over and still catches an error of one part in 1e12.
  report("CRBA's M equals the closed form", relative_error(r.M, M), 1e-12);
  // CRBA writes the upper triangle and mirrors it: symmetric exactly.
  const bool spd = r.M.allFinite() && r.M == r.M.transpose() && Eigen::LLT<Eigen::MatrixXd>(r.M).info() == Eigen::Success;
  report("CRBA's M is symmetric positive definite", spd ? 0.0 : 1.0, 0.0);
  report("ABA's q̈ satisfies the closed-form M q̈ = τ + G + V", relative_error(M * r.qdd, tau + G + V), 1e-12);
  report("RNEA(q, u, q̈) reproduces τ", relative_error(rnea(model, data, q, u, r.qdd), tau), 1e-12);
  // Central differences with dt = 1e-5: truncation dt²/6 |d³q̈/dt³| and rounding 1e-16 |q̈| / dt
  // (|q̈| ≈ 44 rad/s²) leave errors of a few 1e-9 of the jerk's O(10) rad/s³ (7.6e-9 on this leg);
  // 1e-6 leaves a margin of 100, and a jerk off by 1e-4 fails.
  report("the autodiff jerk equals central differences of ABA", relative_error(r.jerk, jerk_fd), 1e-6);
  return failed;
}

}  // namespace

int main(int argc, char* argv[]) {
  ModelBuilder<double> builder("leg");
  builder.add_body("femur", "ground", Joint<double>::pin("hip", "hip_flexion"),
                   MassProperties<double>::from_moments(kM1, {0, -kC1, 0}, 0.11, 0.03, kI1));
  builder.add_body("tibia", "femur", Joint<double>::pin("knee", "knee_angle"),
                   MassProperties<double>::from_moments(kM2, {0, -kC2, 0}, 0.05, 0.005, kI2),
                   Transform<double>::translation({0, -kL1, 0}));  // knee frame in the femur
  const Model<double> model = builder.build();
  Data<double> data(model);  // every workspace, allocated once

  Eigen::VectorXd q(2), u(2), tau(2);
  q << 0.3, -0.6;
  u << 1.0, -2.0;
  tau << 5.0, 1.0;
  Results r;
  r.qdd = aba(model, data, q, u, tau);  // M q̈ = τ + G + V
  r.M = crba(model, data, q);
  std::cout << "M (kg m^2) =\n" << r.M << "\nqdd = " << r.qdd.transpose() << " rad/s^2\n"
            << "rnea(q, u, qdd) = " << rnea(model, data, q, u, r.qdd).transpose() << " N m (= tau)\n";

  // The same model on an autodiff scalar: d(q̈)/dt along the motion, without finite differences.
  const Model<AutoDiff1> ad_model = model.cast<AutoDiff1>();
  Data<AutoDiff1> ad_data(ad_model);
  const VectorX<AutoDiff1> qdd_ad = aba(ad_model, ad_data, seeded(q, u), seeded(u, r.qdd), tau.cast<AutoDiff1>().eval());
  r.jerk = derivatives(qdd_ad);
  std::cout << "jerk d(qdd)/dt at constant tau = " << r.jerk.transpose() << " rad/s^3\n";

  if (argc == 2 && std::strcmp(argv[1], "--wrong") == 0) {
    // Results off by a little (far above the tolerances, far below what a reader would see), and an
    // indefinite M: each check must fail on the wrong result it is there to catch.
    int missed = 0;
    auto expect_caught = [&](const char* what, const Results& wrong, unsigned must_fail) {
      std::cout << "-- " << what << "\n";
      if ((check(model, q, u, tau, wrong) & must_fail) != must_fail) {
        std::cout << "MISSED: a check that must fail passed\n";
        ++missed;
      }
    };
    Results wrong = r;
    wrong.M(1, 0) *= 1 + 1e-6;
    expect_caught("M(1, 0) off by 1e-6", wrong, 1u << 0 | 1u << 1);
    wrong = r;
    wrong.M(0, 1) = wrong.M(1, 0) = 2 * std::sqrt(r.M(0, 0) * r.M(1, 1));
    expect_caught("M symmetric but indefinite", wrong, 1u << 1);
    wrong = r;
    wrong.qdd(1) *= 1 + 1e-6;
    expect_caught("q̈ off by 1e-6", wrong, 1u << 2 | 1u << 3);
    wrong = r;
    wrong.jerk(0) *= 1 + 1e-4;
    expect_caught("the jerk off by 1e-4", wrong, 1u << 4);
    std::cout << (missed == 0 ? "every wrong result was caught\n" : "some wrong results were not caught\n");
    return missed == 0 ? 0 : 1;
  }
  return check(model, q, u, tau, r) == 0 ? 0 : 1;
}
