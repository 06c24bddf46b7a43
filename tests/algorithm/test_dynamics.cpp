// RNEA, CRBA, ABA, the gravity/velocity split, energy and momentum: consistency between the
// algorithms, conservation laws checked with autodiff, and closed forms.

#include "support/random_model.hpp"
#include "support/scalars.hpp"

#include <Eigen/Cholesky>
#include <catch2/catch.hpp>

#include <algorithm>
#include <limits>

using namespace stance;
using stance::testing::relative_error;

namespace {

/// A tree whose root is free-floating, for the momentum checks.
Model<double> free_floating_tree(std::uint64_t seed, bool gravity) {
  stance::testing::Rng rng(seed);
  ModelBuilder<double> builder("free_floating");
  if (!gravity) builder.set_gravity(Eigen::Vector3d::Zero());
  builder.add_body("root", "ground", Joint<double>::free("root", {"rx", "ry", "rz", "tx", "ty", "tz"}),
                   stance::testing::random_mass(rng));
  std::vector<std::string> names{"root"};
  const auto& kinds = stance::testing::all_joint_kinds();
  for (int b = 0; b < 8; ++b) {
    const std::string name = "b" + std::to_string(b);
    const JointKind kind = kinds[static_cast<std::size_t>(b) % kinds.size()];
    // One draw per statement: the order of evaluating arguments is unspecified.
    const std::string& parent = names[static_cast<std::size_t>(rng.integer(0, static_cast<int>(names.size()) - 1))];
    const Joint<double> joint = stance::testing::random_joint(rng, kind, "j" + std::to_string(b));
    const MassProperties<double> mass = stance::testing::random_mass(rng);
    const Transform<double> X_PF = rng.transform(), X_BM = rng.transform();
    builder.add_body(name, parent, joint, mass, X_PF, X_BM);
    names.push_back(name);
  }
  return builder.build();
}

/// G(q) = −∂V/∂q with V(q) = −Σᵢ mᵢ g · p_GoBcmᵢ_G(q) the potential energy (J), each mass centre
/// placed by forward kinematics alone; the derivative by autodiff, one coordinate seeded per pass.
/// Independent of the RNEA that gravity_force runs: positions only, no accelerations or forces.
Eigen::VectorXd gravity_from_potential(const Model<double>& model, const Eigen::VectorXd& q) {
  const int n = model.nv();
  const Model<AutoDiff1> model_ad = model.cast<AutoDiff1>();
  Data<AutoDiff1> data_ad(model_ad);
  const Vector3<AutoDiff1> g = model.gravity().cast<AutoDiff1>();
  Eigen::VectorXd G(n);
  for (int j = 0; j < n; ++j) {
    forward_kinematics(model_ad, data_ad, seeded(q, Eigen::VectorXd::Unit(n, j)), seeded(Eigen::VectorXd::Zero(n), Eigen::VectorXd::Zero(n)));
    AutoDiff1 V(0.0);
    for (int i = 1; i < model.num_bodies(); ++i) {
      const Body<double>& body = model.body(i);
      const Vector3<AutoDiff1> p_GoBcm_G = data_ad.X_GB[static_cast<std::size_t>(i)].apply(body.p_BoBcm_B.cast<AutoDiff1>());
      V -= AutoDiff1(body.mass) * g.dot(p_GoBcm_G);
    }
    G(j) = -V.derivatives()(0);
  }
  return G;
}

/// max |G − G_ref| relative to the largest |G_ref| (at least 1): the entries of G are sums of terms
/// of the size of the largest ones, so an entry near 0 is only as accurate as those terms.
double gravity_error(const Eigen::VectorXd& G, const Eigen::VectorXd& G_ref) {
  if (!G.allFinite() || !G_ref.allFinite()) return std::numeric_limits<double>::infinity();
  return (G - G_ref).cwiseAbs().maxCoeff() / std::max(1.0, G_ref.cwiseAbs().maxCoeff());
}

// Tolerance of gravity_error: both sides are exact up to rounding, a few hundred double operations on
// a 40-dof, 20-body tree (N·m, N), at most 8e-16 on the trees below; 1e-12 leaves three orders of
// magnitude and is far below what the wrong forces of the companion test give (1e-9 and above).
constexpr double kGravityTolerance = 1e-12;

}  // namespace

TEST_CASE("gravity_force is minus the gradient of the potential energy", "[rnea][gravity][autodiff]") {
  for (std::uint64_t seed = 0; seed < 10; ++seed) {
    const Model<double> model = seed < 7 ? stance::testing::random_tree(seed, 40) : free_floating_tree(seed, true);
    Data<double> data(model);
    stance::testing::Rng rng(seed + 100);
    const Eigen::VectorXd q = rng.vector(model.nv());
    const Eigen::VectorXd G = gravity_force(model, data, q);
    const Eigen::VectorXd G_ref = gravity_from_potential(model, q);
    INFO("seed " << seed << ", " << model.nv() << " dof");
    CHECK(G_ref.cwiseAbs().maxCoeff() > 1.0);  // gravity acts: the comparison is not one of zeros
    CHECK(gravity_error(G, G_ref) < kGravityTolerance);
  }
}

TEST_CASE("the gravity check fails for a wrong gravity force", "[rnea][gravity][autodiff][companion]") {
  const Model<double> model = stance::testing::random_tree(3, 40);
  Data<double> data(model);
  stance::testing::Rng rng(103);
  const int n = model.nv();
  const Eigen::VectorXd q = rng.vector(n), u = rng.vector(n, 0.1);
  const Eigen::VectorXd G_ref = gravity_from_potential(model, q);
  // The bias with velocity terms (RNEA at u ≠ 0, q̈ = 0) taken for gravity.
  const Eigen::VectorXd with_velocity = -rnea(model, data, q, u, Eigen::VectorXd::Zero(n));
  CHECK(gravity_error(with_velocity, G_ref) > kGravityTolerance);
  // Gravity at a configuration off by 1e-6 rad in one coordinate.
  const Eigen::VectorXd off = gravity_force(model, data, q + 1e-6 * Eigen::VectorXd::Unit(n, 0));
  CHECK(gravity_error(off, G_ref) > kGravityTolerance);
  // Gravity with every entry off by one part in a billion.
  const Eigen::VectorXd scaled = (1.0 + 1e-9) * gravity_force(model, data, q);
  CHECK(gravity_error(scaled, G_ref) > kGravityTolerance);
  // A non-finite entry.
  Eigen::VectorXd nan = gravity_force(model, data, q);
  nan(n / 2) = std::numeric_limits<double>::quiet_NaN();
  CHECK(gravity_error(nan, G_ref) > kGravityTolerance);
}

TEMPLATE_LIST_TEST_CASE("CRBA is symmetric positive definite and its columns are RNEA(q, 0, e_j) - RNEA(q, 0, 0)",
                        "[crba][rnea]", stance::testing::Scalars) {
  using S = TestType;
  for (std::uint64_t seed = 0; seed < 10; ++seed) {
    const Model<S> model = stance::testing::random_tree(seed, std::is_same_v<S, float> ? 20 : 40).template cast<S>();
    Data<S> data(model);
    stance::testing::Rng rng(seed);
    const int n = model.nv();
    const VectorX<S> q = rng.vector(n).cast<S>();
    const MatrixX<S> M = crba(model, data, q);
    const Eigen::MatrixXd Md = values(M);
    INFO("seed " << seed << ", " << n << " dof");
    CHECK(relative_error(Md, Md.transpose()) == 0.0);
    CHECK(Eigen::LLT<Eigen::MatrixXd>(Md).info() == Eigen::Success);
    const auto zero = VectorX<S>::Zero(n);
    const VectorX<S> gravity_only = rnea(model, data, q, zero, zero);
    for (int j = 0; j < n; ++j) {
      const VectorX<S> column = rnea(model, data, q, zero, VectorX<S>::Unit(n, j)) - gravity_only;
      CHECK(relative_error(column, Md.col(j)) < stance::testing::algebra_tolerance<S>());
    }
  }
}

TEST_CASE("Model::path_runs are the coordinates of a body's joint and of the joints above it, as maximal runs",
          "[crba][model]") {
  // The mass-matrix sweep writes column q of M at exactly these rows: a missing coordinate would
  // leave an entry of M unset, an extra one would write where M must stay zero.
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    const Model<double> model = stance::testing::random_tree(seed);
    CHECK(model.path_runs(0).size() == 0);
    for (int i = 1; i < model.num_bodies(); ++i) {
      std::vector<int> expected;
      for (int b = i; b > 0; b = model.body(b).parent) {
        const Joint<double>& joint = model.joints()[std::size_t(b)];
        for (int k = 0; k < joint.dof(); ++k) expected.push_back(joint.q_index() + k);
      }
      std::sort(expected.begin(), expected.end());
      std::vector<int> listed;
      int previous_end = -2;
      for (const CoordinateRun& run : model.path_runs(i)) {
        INFO("seed " << seed << ", body " << i << ", run at " << run.first);
        CHECK(run.count > 0);
        CHECK(run.first != previous_end);  // maximal: a run never starts where the previous one ends
        CHECK(run.first > previous_end);
        for (int c = run.first; c < run.first + run.count; ++c) listed.push_back(c);
        previous_end = run.first + run.count;
      }
      INFO("seed " << seed << ", body " << i);
      CHECK(listed == expected);
    }
  }
}

TEST_CASE("CRBA leaves each subtree's composite inertia in ground axes about the ground origin", "[crba]") {
  // Against the parallel-axis theorem body by body: a subtree's mass Σ m_b, first moment Σ m_b c_b and
  // inertia about Go Σ (R_b I_b R_bᵀ + m_b (|c_b|² 1 − c_b c_bᵀ)), c_b the mass centre in ground.
  for (std::uint64_t seed = 0; seed < 10; ++seed) {
    const Model<double> model = stance::testing::random_tree(seed);
    Data<double> data(model);
    stance::testing::Rng rng(seed + 100);
    crba(model, data, rng.vector(model.nv()));
    for (int i = 1; i < model.num_bodies(); ++i) {
      double mass = 0.0;
      Eigen::Vector3d first_moment = Eigen::Vector3d::Zero();
      Eigen::Matrix3d I_Go = Eigen::Matrix3d::Zero();
      for (int b = 1; b < model.num_bodies(); ++b) {
        int a = b;
        while (a > 0 && a != i) a = model.body(a).parent;
        if (a != i) continue;  // b is not in i's subtree
        const Body<double>& body = model.body(b);
        const Eigen::Matrix3d& R = data.X_GB[b].R;
        const Eigen::Vector3d c = data.X_GB[b].apply(body.p_BoBcm_B);
        mass += body.mass;
        first_moment += body.mass * c;
        I_Go += R * body.I_Bcm_B * R.transpose() + body.mass * (c.squaredNorm() * Eigen::Matrix3d::Identity() - c * c.transpose());
      }
      INFO("seed " << seed << ", body " << i);
      // Tolerance: sums of a few tens of rounded products, O(10 ε) relative.
      CHECK(data.Ic[i].mass == Approx(mass).epsilon(1e-14));
      CHECK(relative_error(data.Ic[i].h, first_moment) < 1e-13);
      CHECK(relative_error(data.Ic[i].I_o, I_Go) < 1e-13);
    }
  }
}

TEMPLATE_LIST_TEST_CASE("RNEA(q, u, ABA(q, u, tau)) = tau and M qdd = tau + G + V", "[aba][rnea]", stance::testing::Scalars) {
  using S = TestType;
  for (std::uint64_t seed = 20; seed < 40; ++seed) {
    const Model<S> model = stance::testing::random_tree(seed, std::is_same_v<S, float> ? 15 : 40).template cast<S>();
    Data<S> data(model);
    stance::testing::Rng rng(seed);
    const int n = model.nv();
    const VectorX<S> q = rng.vector(n).cast<S>(), u = rng.vector(n).cast<S>(), tau = rng.vector(n, 10.0).cast<S>();
    const VectorX<S> qdd = aba(model, data, q, u, tau);
    INFO("seed " << seed << ", " << n << " dof");
    // float: ABA's D⁻¹ on ill-conditioned random trees loses a few more digits than plain products.
    const double tol = std::is_same_v<S, float> ? 2e-2 : 1e-10;
    CHECK(relative_error(rnea(model, data, q, u, qdd), tau) < tol);
    const MatrixX<S> M = crba(model, data, q);
    const VectorX<S> rhs = tau + gravity_force(model, data, q) + velocity_force(model, data, q, u);
    CHECK(relative_error(M * qdd, rhs) < tol);
  }
}

TEMPLATE_LIST_TEST_CASE("One sweep gives the M, G, V and kinematics of crba, gravity_force, velocity_force and FK",
                        "[crba][rnea]", stance::testing::Scalars) {
  using S = TestType;
  for (std::uint64_t seed = 60; seed < 75; ++seed) {
    const Model<S> model = stance::testing::random_tree(seed, std::is_same_v<S, float> ? 15 : 40).template cast<S>();
    Data<S> fused(model), separate(model);
    stance::testing::Rng rng(seed);
    const int n = model.nv();
    const VectorX<S> q = rng.vector(n).cast<S>(), u = rng.vector(n).cast<S>();
    INFO("seed " << seed << ", " << n << " dof");
    mass_matrix_and_bias_forces(model, fused, q, u);
    // Different summation orders (composites against the RNEA's body forces): rounding level.
    const double tol = stance::testing::algebra_tolerance<S>();
    CHECK(relative_error(fused.M, crba(model, separate, q)) == 0.0);  // the same kernel on the same composites
    CHECK(relative_error(fused.G, gravity_force(model, separate, q)) < tol);
    CHECK(relative_error(fused.V, velocity_force(model, separate, q, u)) < tol);
    forward_kinematics(model, separate, q, u);
    for (int i = 1; i < model.num_bodies(); ++i) {
      const std::size_t b = static_cast<std::size_t>(i);
      CHECK(relative_error(fused.X_GB[b].p, separate.X_GB[b].p) == 0.0);
      CHECK(relative_error(fused.v[b], separate.v[b]) == 0.0);
      CHECK(relative_error(fused.a_bias[b], separate.a_bias[b]) == 0.0);
    }
  }
  // Bad input is refused, naming the coordinate.
  const Model<S> model = stance::testing::random_tree(3, 12).template cast<S>();
  Data<S> data(model);
  const VectorX<S> q = VectorX<S>::Zero(model.nv());
  VectorX<S> u = VectorX<S>::Zero(model.nv());
  u(0) = S(std::numeric_limits<double>::quiet_NaN());
  CHECK_THROWS_WITH(mass_matrix_and_bias_forces(model, data, q, u), Catch::Contains(model.coordinate(0).name));
  CHECK_THROWS_AS(mass_matrix_and_bias_forces(model, data, VectorX<S>::Zero(model.nv() + 1), u), std::invalid_argument);
}

TEST_CASE("Data's joint cache never serves one model's joints to another", "[kinematics][cache]") {
  // Two models of the same shape (one pin, same sizes) whose joints differ: a Data filled by the first
  // and then used with the second (or with a copy of the first, which may share its storage) must give
  // each model's own kinematics, at the very same q.
  auto pendulum = [](const Eigen::Vector3d& axis) {
    ModelBuilder<double> builder("pendulum");
    builder.add_body("arm", "ground", Joint<double>::pin("hinge", "angle", axis),
                     MassProperties<double>(2.0, Eigen::Vector3d(0.0, -0.5, 0.0), 0.1 * Eigen::Matrix3d::Identity()));
    return builder.build();
  };
  const Model<double> about_z = pendulum(Eigen::Vector3d::UnitZ()), about_x = pendulum(Eigen::Vector3d::UnitX());
  CHECK(about_z.identity() != about_x.identity());
  const Model<double> copy = about_z;
  CHECK(copy.identity() == about_z.identity());
  const Eigen::VectorXd q = Eigen::VectorXd::Constant(1, 0.7), u = Eigen::VectorXd::Constant(1, 1.3);
  Data<double> shared(about_z), fresh_x(about_x);
  forward_kinematics(about_z, shared, q, u);
  forward_kinematics(about_x, shared, q, u);
  forward_kinematics(about_x, fresh_x, q, u);
  CHECK(relative_error(shared.X_GB[1].R, fresh_x.X_GB[1].R) == 0.0);
  CHECK(relative_error(shared.a_bias[1], fresh_x.a_bias[1]) == 0.0);
  CHECK(relative_error(crba(about_x, shared, q), crba(about_x, fresh_x, q)) == 0.0);
  CHECK(relative_error(gravity_force(about_x, shared, q), gravity_force(about_x, fresh_x, q)) == 0.0);
  // The same object given other content (assignment: same address, so a cache keyed on the model's
  // address would serve the old joints).
  Model<double> reused = about_z;
  Data<double> reused_data(reused);
  forward_kinematics(reused, reused_data, q, u);
  reused = about_x;
  forward_kinematics(reused, reused_data, q, u);
  CHECK(relative_error(reused_data.X_GB[1].R, fresh_x.X_GB[1].R) == 0.0);
  // A model cast to another scalar is another model too.
  CHECK(about_z.cast<double>().identity() != about_z.identity());
}

TEST_CASE("dE/dt = u·tau for a gravity-free tree (autodiff along the motion)", "[aba][energy][autodiff]") {
  for (std::uint64_t seed = 40; seed < 50; ++seed) {
    const Model<double> model = free_floating_tree(seed, false);
    Data<double> data(model);
    stance::testing::Rng rng(seed);
    const int n = model.nv();
    const Eigen::VectorXd q = rng.vector(n), u = rng.vector(n), tau = rng.vector(n, 5.0);
    const Eigen::VectorXd qdd = aba(model, data, q, u, tau);
    // Differentiate T(q(t), u(t)) at t = 0 with q̇ = u and u̇ = q̈.
    const Model<AutoDiff1> model_ad = model.cast<AutoDiff1>();
    Data<AutoDiff1> data_ad(model_ad);
    forward_kinematics(model_ad, data_ad, seeded(q, u), seeded(u, qdd));
    const double dT_dt = kinetic_energy(model_ad, data_ad).derivatives()(0);
    // Tolerance: relative to the power's scale Σ|u_i τ_i|.
    CHECK(std::abs(dT_dt - u.dot(tau)) < 1e-10 * u.cwiseProduct(tau).cwiseAbs().sum());
  }
}

TEST_CASE("with gravity, total energy changes at the rate of the joint power", "[aba][energy][autodiff]") {
  const Model<double> model = stance::testing::random_tree(51, 30);
  Data<double> data(model);
  stance::testing::Rng rng(51);
  const int n = model.nv();
  const Eigen::VectorXd q = rng.vector(n), u = rng.vector(n), tau = rng.vector(n, 5.0);
  const Eigen::VectorXd qdd = aba(model, data, q, u, tau);
  const Model<AutoDiff1> model_ad = model.cast<AutoDiff1>();
  Data<AutoDiff1> data_ad(model_ad);
  forward_kinematics(model_ad, data_ad, seeded(q, u), seeded(u, qdd));
  const double dE_dt = (kinetic_energy(model_ad, data_ad) + potential_energy(model_ad, data_ad)).derivatives()(0);
  CHECK(std::abs(dE_dt - u.dot(tau)) < 1e-10 * std::max(1.0, u.cwiseProduct(tau).cwiseAbs().sum()));
}

TEST_CASE("momentum of a free-floating tree without gravity is conserved under ABA", "[aba][momentum]") {
  for (std::uint64_t seed = 60; seed < 66; ++seed) {
    const Model<double> model = free_floating_tree(seed, false);
    Data<double> data(model);
    stance::testing::Rng rng(seed);
    const int n = model.nv();
    const Eigen::VectorXd q0 = rng.vector(n, 0.5), u0 = rng.vector(n, 0.5);
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(n);
    std::vector<int> all;
    for (int i = 1; i < model.num_bodies(); ++i) all.push_back(i);
    auto total_momentum = [&](const Eigen::VectorXd& q, const Eigen::VectorXd& u) {
      forward_kinematics(model, data, q, u);
      const Momentum<double> h = momentum(model, data, all, Eigen::Vector3d::Zero());
      Eigen::Matrix<double, 6, 1> out;
      out << h.angular, h.linear;
      return out;
    };

    // Exact: d/dt of the momentum about the (fixed) ground origin vanishes along the ABA motion.
    const Eigen::VectorXd qdd = aba(model, data, q0, u0, zero);
    const Model<AutoDiff1> model_ad = model.cast<AutoDiff1>();
    Data<AutoDiff1> data_ad(model_ad);
    forward_kinematics(model_ad, data_ad, seeded(q0, u0), seeded(u0, qdd));
    std::vector<int> all_ad = all;
    const Momentum<AutoDiff1> h_ad = momentum(model_ad, data_ad, all_ad, Vector3<AutoDiff1>::Zero());
    const Eigen::Matrix<double, 6, 1> h0 = total_momentum(q0, u0);
    // Tolerance: relative to the momentum's size.
    CHECK(derivatives(h_ad.angular).norm() < 1e-10 * std::max(1.0, h0.norm()));
    CHECK(derivatives(h_ad.linear).norm() < 1e-10 * std::max(1.0, h0.norm()));

    // Finite steps: 200 RK4 steps of 1 ms; RK4's local error O(h⁵) keeps the drift below 1e-9.
    Eigen::VectorXd q = q0, u = u0;
    const double h = 1e-3;
    auto f = [&](const Eigen::VectorXd& qq, const Eigen::VectorXd& uu) { return Eigen::VectorXd(aba(model, data, qq, uu, zero)); };
    for (int step = 0; step < 200; ++step) {
      const Eigen::VectorXd k1q = u, k1u = f(q, u);
      const Eigen::VectorXd k2q = u + 0.5 * h * k1u, k2u = f(q + 0.5 * h * k1q, k2q);
      const Eigen::VectorXd k3q = u + 0.5 * h * k2u, k3u = f(q + 0.5 * h * k2q, k3q);
      const Eigen::VectorXd k4q = u + h * k3u, k4u = f(q + h * k3q, k4q);
      q += h / 6 * (k1q + 2 * k2q + 2 * k3q + k4q);
      u += h / 6 * (k1u + 2 * k2u + 2 * k3u + k4u);
    }
    CHECK((total_momentum(q, u) - h0).norm() < 1e-9 * std::max(1.0, h0.norm()));
    // The centroidal momentum's linear part equals m v_com.
    forward_kinematics(model, data, q, u);
    CHECK(relative_error(centroidal_momentum(model, data).linear, model.total_mass() * center_of_mass_velocity(model, data)) < 1e-12);
  }
}

TEMPLATE_LIST_TEST_CASE("simple pendulum: qdd = -(g/L) sin q", "[aba][closed-form]", stance::testing::Scalars) {
  using S = TestType;
  const double L = 0.8, m = 2.0, g = 9.80665;
  ModelBuilder<S> builder("pendulum");
  builder.add_body("bob", "ground", Joint<S>::pin("pin", "theta"),
                   MassProperties<S>(S(m), Vector3<S>(S(0), S(-L), S(0)), Matrix3<S>::Zero()));
  const Model<S> model = builder.build();
  Data<S> data(model);
  for (double theta : {-2.0, -0.3, 0.0, 0.4, 1.9}) {
    VectorX<S> q(1), u(1), tau = VectorX<S>::Zero(1);
    q << S(theta);
    u << S(1.7);
    const double expected = -g / L * std::sin(theta);
    CHECK(scalar_value(aba(model, data, q, u, tau)(0)) == Approx(expected).epsilon(stance::testing::algebra_tolerance<S>()).margin(1e-12));
    CHECK(scalar_value(crba(model, data, q)(0, 0)) == Approx(m * L * L).epsilon(stance::testing::algebra_tolerance<S>()));
  }
}

TEMPLATE_LIST_TEST_CASE("double pendulum of point masses matches the closed form", "[aba][closed-form]", stance::testing::Scalars) {
  using S = TestType;
  const double L1 = 0.5, L2 = 0.7, m1 = 1.0, m2 = 1.5, g = 9.80665;
  ModelBuilder<S> builder("double_pendulum");
  builder.add_body("link1", "ground", Joint<S>::pin("pin1", "q1"), MassProperties<S>(S(m1), Vector3<S>(S(0), S(-L1), S(0)), Matrix3<S>::Zero()));
  builder.add_body("link2", "link1", Joint<S>::pin("pin2", "q2"), MassProperties<S>(S(m2), Vector3<S>(S(0), S(-L2), S(0)), Matrix3<S>::Zero()),
                   Transform<S>::translation(Vector3<S>(S(0), S(-L1), S(0))));
  const Model<S> model = builder.build();
  Data<S> data(model);
  stance::testing::Rng rng(5);
  for (int trial = 0; trial < 10; ++trial) {
    // Absolute angles from the downward vertical: θ1 = q1, θ2 = q1 + q2 (Lagrange's equations for
    // two point masses on massless rods).
    const double t1 = rng.uniform(-3, 3), t2 = rng.uniform(-3, 3), w1 = rng.uniform(-3, 3), w2 = rng.uniform(-3, 3);
    const double d = t1 - t2, den = 2 * m1 + m2 - m2 * std::cos(2 * d);
    const double a1 = (-g * (2 * m1 + m2) * std::sin(t1) - m2 * g * std::sin(t1 - 2 * t2) -
                       2 * std::sin(d) * m2 * (w2 * w2 * L2 + w1 * w1 * L1 * std::cos(d))) / (L1 * den);
    const double a2 = 2 * std::sin(d) * (w1 * w1 * L1 * (m1 + m2) + g * (m1 + m2) * std::cos(t1) + w2 * w2 * L2 * m2 * std::cos(d)) / (L2 * den);
    VectorX<S> q(2), u(2);
    q << S(t1), S(t2 - t1);
    u << S(w1), S(w2 - w1);
    const VectorX<S> qdd = aba(model, data, q, u, VectorX<S>::Zero(2).eval());
    const double tol = std::is_same_v<S, float> ? 1e-3 : 1e-11;
    CHECK(scalar_value(qdd(0)) == Approx(a1).epsilon(tol).margin(tol));
    CHECK(scalar_value(qdd(1)) == Approx(a2 - a1).epsilon(tol).margin(tol));
  }
}
