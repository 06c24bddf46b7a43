#pragma once
// Random kinematic trees with every joint kind, for property tests and the Simbody cross-check.

#include <stance/stance.hpp>

#include <random>
#include <string>
#include <vector>

namespace stance::testing {

inline const std::vector<JointKind>& all_joint_kinds() {
  static const std::vector<JointKind> kinds{JointKind::Weld,      JointKind::Pin,    JointKind::Slider, JointKind::Ball,
                                            JointKind::Universal, JointKind::Planar, JointKind::Free,   JointKind::Custom};
  return kinds;
}

struct Rng {
  std::mt19937_64 engine;
  explicit Rng(std::uint64_t seed) : engine(seed) {}
  double uniform(double lo = -1.0, double hi = 1.0) { return std::uniform_real_distribution<double>(lo, hi)(engine); }
  int integer(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(engine); }
  Eigen::Vector3d vector(double scale = 1.0) { return scale * Eigen::Vector3d(uniform(), uniform(), uniform()); }
  Eigen::Vector3d unit() { return vector().normalized(); }
  Eigen::VectorXd vector(int n, double scale = 1.0) {
    Eigen::VectorXd v(n);
    for (int i = 0; i < n; ++i) v(i) = scale * uniform();
    return v;
  }
  Eigen::Matrix3d rotation() { return body_fixed_xyz_rotation<double>(vector(3.0)); }
  Transform<double> transform(double scale = 0.3) { return Transform<double>(rotation(), vector(scale)); }
};

/// A random coordinate function of every kind (non-constant unless `allow_constant`).
inline CoordinateFunction<double> random_function(Rng& rng, bool allow_constant) {
  const int kind = rng.integer(allow_constant ? 0 : 1, 5);
  switch (kind) {
    case 0: return CoordinateFunction<double>::constant(rng.uniform(-0.3, 0.3));
    case 1: return CoordinateFunction<double>::linear(rng.uniform(0.5, 1.5), rng.uniform(-0.2, 0.2));
    case 2: return CoordinateFunction<double>::polynomial({rng.uniform(-0.3, 0.3), rng.uniform(-0.5, 0.5), rng.uniform(0.5, 1.0), rng.uniform(-0.1, 0.1)});
    case 3:
    case 4: {
      const int n = rng.integer(4, 8);
      std::vector<double> x(n), y(n);
      for (int i = 0; i < n; ++i) {
        x[i] = -2.5 + 5.0 * i / (n - 1) + 0.1 * rng.uniform();
        y[i] = 0.05 * rng.uniform() + 0.03 * x[i];
      }
      return kind == 3 ? CoordinateFunction<double>::simm_spline(x, y) : CoordinateFunction<double>::natural_cubic_spline(x, y);
    }
    default: return CoordinateFunction<double>::multiplier(rng.uniform(0.5, 2.0), CoordinateFunction<double>::linear(1.0, 0.0));
  }
}

/// An OpenSim-style Custom joint with `dof` coordinates: three rotations about random independent
/// axes, three translations, each driven by a random function of one coordinate or constant.
inline Joint<double> random_custom_joint(Rng& rng, const std::string& name, int dof) {
  SpatialTransform<double> st;
  const Eigen::Matrix3d frame = rng.rotation();
  std::vector<std::string> coordinates;
  for (int k = 0; k < dof; ++k) coordinates.push_back(name + "_q" + std::to_string(k));
  // Each coordinate drives at least one axis; remaining axes get a random coordinate or none.
  std::vector<int> owner(6, -1);
  std::vector<int> slots{0, 1, 2, 3, 4, 5};
  std::shuffle(slots.begin(), slots.end(), rng.engine);
  for (int k = 0; k < dof; ++k) owner[slots[k]] = k;
  for (int i = 0; i < 6; ++i) {
    if (owner[i] < 0 && dof > 0 && rng.uniform() > 0.3) owner[i] = rng.integer(0, dof - 1);
    st.axes[i].axis = i < 3 ? Eigen::Vector3d(frame.col(i)) : rng.unit();
    st.axes[i].coordinate = owner[i];
    st.axes[i].function = random_function(rng, owner[i] < 0);
    if (owner[i] >= 0 && st.axes[i].function.is_constant()) st.axes[i].function = CoordinateFunction<double>::identity();
  }
  return Joint<double>::custom(name, st, coordinates);
}

inline Joint<double> random_joint(Rng& rng, JointKind kind, const std::string& name) {
  auto c = [&](int k) { return name + "_q" + std::to_string(k); };
  switch (kind) {
    case JointKind::Weld: return Joint<double>::weld(name);
    case JointKind::Pin: return Joint<double>::pin(name, c(0), rng.unit());
    case JointKind::Slider: return Joint<double>::slider(name, c(0), rng.unit());
    case JointKind::Ball: return Joint<double>::ball(name, {c(0), c(1), c(2)});
    case JointKind::Universal: return Joint<double>::universal(name, {c(0), c(1)});
    case JointKind::Planar: return Joint<double>::planar(name, {c(0), c(1), c(2)});
    case JointKind::Free: return Joint<double>::free(name, {c(0), c(1), c(2), c(3), c(4), c(5)});
    case JointKind::Custom: return random_custom_joint(rng, name, rng.integer(1, 6));
  }
  return Joint<double>::weld(name);
}

inline MassProperties<double> random_mass(Rng& rng) {
  // Principal moments from random box dimensions satisfy the triangle inequality.
  const double m = rng.uniform(0.5, 5.0);
  const Eigen::Vector3d d(rng.uniform(0.05, 0.5), rng.uniform(0.05, 0.5), rng.uniform(0.05, 0.5));
  const Eigen::Vector3d principal = m / 12.0 * Eigen::Vector3d(d(1) * d(1) + d(2) * d(2), d(0) * d(0) + d(2) * d(2), d(0) * d(0) + d(1) * d(1));
  const Eigen::Matrix3d R = rng.rotation();
  return MassProperties<double>(m, rng.vector(0.2), R * principal.asDiagonal() * R.transpose());
}

/// A random tree with at most `max_dof` coordinates; `kinds` are cycled so that every kind appears.
inline Model<double> random_tree(std::uint64_t seed, int max_dof = 40, int max_bodies = 20) {
  Rng rng(seed);
  ModelBuilder<double> builder("random_tree_" + std::to_string(seed));
  builder.set_gravity(Eigen::Vector3d(rng.uniform(), -9.81, rng.uniform()));
  int dof = 0;
  const auto& kinds = all_joint_kinds();
  std::vector<std::string> names{"ground"};
  for (int b = 0; b < max_bodies; ++b) {
    const JointKind kind = kinds[(seed + static_cast<std::uint64_t>(b)) % kinds.size()];
    Joint<double> joint = random_joint(rng, kind, "j" + std::to_string(b));
    if (dof + joint.dof() > max_dof) break;
    dof += joint.dof();
    const std::string name = "b" + std::to_string(b);
    const std::string& parent = names[static_cast<std::size_t>(rng.integer(0, static_cast<int>(names.size()) - 1))];
    builder.add_body(name, parent, joint, random_mass(rng), rng.transform(), rng.transform());
    names.push_back(name);
  }
  return builder.build();
}

}  // namespace stance::testing
