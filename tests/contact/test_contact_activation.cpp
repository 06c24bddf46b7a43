// Activation rules and policies on hand-made loads, boundaries included (Hamner et al. 2013 Eqs. (3)–(6),
// docs/opensim-compatibility.md).

#include <stance/contact/activation.hpp>
#include <stance/contact/models.hpp>

#include <catch2/catch.hpp>

using namespace stance::contact;

namespace {
ContactLoads loads(double Fy_measured, double Fx = 0, double Fy = 0, double Fz = 0, double My = 0) {
  ContactLoads l;
  l.measured_force_G = Eigen::Vector3d(0, Fy_measured, 0);
  l.simulated_force_G = Eigen::Vector3d(Fx, Fy, Fz);
  l.simulated_moment_G = Eigen::Vector3d(0, My, 0);
  l.has_simulated = true;
  return l;
}
// Rolling's primitives in order: NonPenetrate, NoSlipX, NoSlipZ, NoTwistY.
std::array<RowReason, 4> rolling(ActivationPolicy policy, const ContactLoads& l, ActivationParameters p = {}) {
  return decide_rows<Rolling>(policy, p, l);
}
}  // namespace

TEST_CASE("paper policy: the threshold on the measured vertical force, strictly", "[activation]") {
  const ActivationParameters p;  // 5 N, μ 0.65, r 0.01 m
  CHECK(rolling(ActivationPolicy::Paper, loads(5.0))[0] == RowReason::BelowThreshold);  // exactly at threshold: off
  CHECK(rolling(ActivationPolicy::Paper, loads(std::nextafter(5.0, 6.0)))[0] == RowReason::InContact);
  for (RowReason r : rolling(ActivationPolicy::Paper, loads(-100.0))) CHECK(r == RowReason::BelowThreshold);
  // Point, Weld and the foot-axis models: all rows on while F̂_Y > threshold, whatever the reaction.
  for (RowReason r : decide_rows<Weld>(ActivationPolicy::Paper, p, loads(800.0, 1e6, -1e6, 1e6, 1e6))) CHECK(r == RowReason::InContact);
  for (RowReason r : decide_rows<FootWeld>(ActivationPolicy::Paper, p, loads(4.0))) CHECK(r == RowReason::BelowThreshold);
}

TEST_CASE("paper policy: friction cone with the measured normal force and the simulated tangential force", "[activation]") {
  // μ F̂_Y = 0.65 · 1000 = 650 N; |(F_X, F_Z)| = 650 N exactly on the cone: off (strict inequality).
  const auto on_cone = rolling(ActivationPolicy::Paper, loads(1000.0, 390.0, 1200.0, 520.0));
  CHECK(on_cone[0] == RowReason::InContact);
  CHECK(on_cone[1] == RowReason::OutsideFrictionCone);
  CHECK(on_cone[2] == RowReason::OutsideFrictionCone);
  CHECK(on_cone[3] == RowReason::NoSlipOff);
  const auto inside = rolling(ActivationPolicy::Paper, loads(1000.0, 389.0, 1200.0, 520.0));
  CHECK(inside[1] == RowReason::InContact);
  CHECK(inside[2] == RowReason::InContact);
  // The simulated normal force does not matter in the paper policy.
  CHECK(rolling(ActivationPolicy::Paper, loads(1000.0, 0.0, -50.0, 0.0))[0] == RowReason::InContact);
}

TEST_CASE("paper policy: twist friction r μ F̂_Y against |M_Y|", "[activation]") {
  // r μ F̂_Y = 0.01 · 0.65 · 1000 = 6.5 N·m.
  CHECK(rolling(ActivationPolicy::Paper, loads(1000.0, 0, 1000, 0, 6.4))[3] == RowReason::InContact);
  CHECK(rolling(ActivationPolicy::Paper, loads(1000.0, 0, 1000, 0, -6.4))[3] == RowReason::InContact);
  // Exactly on the cap (binary-exact parameters: r μ F̂_Y = 0.25 · 0.5 · 1000 = 125 N·m): off.
  ActivationParameters exact;
  exact.friction_coefficient = 0.5;
  exact.contact_radius = 0.25;
  CHECK(decide_rows<Rolling>(ActivationPolicy::Paper, exact, loads(1000.0, 0, 1000, 0, 125.0))[3] == RowReason::TwistExceeded);
  CHECK(decide_rows<Rolling>(ActivationPolicy::Paper, exact, loads(1000.0, 0, 1000, 0, std::nextafter(125.0, 0.0)))[3] == RowReason::InContact);
  CHECK(rolling(ActivationPolicy::Paper, loads(1000.0, 0, 1000, 0, -6.6))[3] == RowReason::TwistExceeded);
  ActivationParameters wide;
  wide.contact_radius = 0.02;
  CHECK(decide_rows<Rolling>(ActivationPolicy::Paper, wide, loads(1000.0, 0, 1000, 0, -6.6))[3] == RowReason::InContact);
}

TEST_CASE("OpenSim policy: 3-D norm threshold, simulated normal force, signed twist test", "[activation]") {
  ActivationParameters p;
  p.force_threshold = 15.0;
  ContactLoads l = loads(0.0, 0, 500, 0, 0);
  l.measured_force_G = Eigen::Vector3d(12.0, 9.0, 0.0);  // |F̂| = 15 exactly: off; F̂_Y alone would be below too
  CHECK(decide_rows<Rolling>(ActivationPolicy::OpenSim, p, l)[0] == RowReason::BelowThreshold);
  l.measured_force_G = Eigen::Vector3d(12.0, 9.01, 0.0);
  CHECK(decide_rows<Rolling>(ActivationPolicy::OpenSim, p, l)[0] == RowReason::InContact);
  // Normal force from the simulated reaction: N ≤ 0 turns every row off.
  l.simulated_force_G = Eigen::Vector3d(0, 0.0, 0);
  for (RowReason r : decide_rows<Rolling>(ActivationPolicy::OpenSim, p, l)) CHECK(r == RowReason::NoNormalForce);
  // Cone with the simulated N and ≤: exactly on the cone stays on.
  l.measured_force_G = Eigen::Vector3d(0, 1000, 0);
  l.simulated_force_G = Eigen::Vector3d(390, 1000 * 650.0 / 650.0, 520);  // N = 1000, μN = 650 = |(390, 520)|
  CHECK(decide_rows<Rolling>(ActivationPolicy::OpenSim, ActivationParameters(), l)[1] == RowReason::InContact);
  // Signed twist: −M_Y ≤ r μ N. A large positive M_Y passes; a large negative one fails.
  l.simulated_force_G = Eigen::Vector3d(0, 1000, 0);
  l.simulated_moment_G = Eigen::Vector3d(0, 50.0, 0);
  CHECK(decide_rows<Rolling>(ActivationPolicy::OpenSim, ActivationParameters(), l)[3] == RowReason::InContact);
  l.simulated_moment_G = Eigen::Vector3d(0, -6.6, 0);
  CHECK(decide_rows<Rolling>(ActivationPolicy::OpenSim, ActivationParameters(), l)[3] == RowReason::TwistExceeded);
}

TEST_CASE("all-rows-on policy and the first pass before any solve", "[activation]") {
  for (RowReason r : rolling(ActivationPolicy::AllRowsOn, loads(1000.0, 1e5, -1e5, 1e5, 1e5))) CHECK(r == RowReason::AllRowsOn);
  for (RowReason r : rolling(ActivationPolicy::AllRowsOn, loads(1.0))) CHECK(r == RowReason::BelowThreshold);
  ContactLoads first = loads(1000.0);
  first.has_simulated = false;
  for (RowReason r : rolling(ActivationPolicy::Paper, first)) CHECK(r == RowReason::InContact);
  CHECK(std::string(to_string(RowReason::OutsideFrictionCone)) == "outside friction cone");
}

TEST_CASE("bad activation parameters name the contact and the value", "[activation][errors]") {
  ActivationParameters p;
  p.friction_coefficient = 0.0;
  CHECK_THROWS_WITH(p.check("calcn_r"), Catch::Contains("contact 'calcn_r': friction coefficient must be > 0, got 0"));
  p = ActivationParameters();
  p.contact_radius = -0.01;
  CHECK_THROWS_WITH(p.check("calcn_l"), Catch::Contains("contact radius") && Catch::Contains("-0.01"));
  p = ActivationParameters();
  p.force_threshold = std::nan("");
  CHECK_THROWS_WITH(p.check("foot"), Catch::Contains("force threshold"));
  CHECK_NOTHROW(ActivationParameters().check("foot"));
}
