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
  // Every draw is its own statement: the order in which a function's arguments are evaluated is
  // unspecified (GCC and clang differ), and the problems must not depend on the compiler.
  Eigen::Vector3d vector(double scale = 1.0) {
    const double x = uniform();
    const double y = uniform();
    const double z = uniform();
    return scale * Eigen::Vector3d(x, y, z);
  }
  Eigen::Vector3d unit() { return vector().normalized(); }
  Eigen::VectorXd vector(int n, double scale = 1.0) {
    Eigen::VectorXd v(n);
    for (int i = 0; i < n; ++i) v(i) = scale * uniform();
    return v;
  }
  Eigen::Matrix3d rotation() { return body_fixed_xyz_rotation<double>(vector(3.0)); }
  Transform<double> transform(double scale = 0.3) {
    const Eigen::Matrix3d R = rotation();
    const Eigen::Vector3d p = vector(scale);
    return Transform<double>(R, p);
  }
};

/// A random coordinate function of every kind. `strictly_monotone` ones have |f'| ≥ 0.05 on
/// [−2.5, 2.5] (the range tests sample q from), so that the coordinate they carry keeps a
/// well-conditioned mass matrix; the others may be constant or flat somewhere.
inline CoordinateFunction<double> random_function(Rng& rng, bool strictly_monotone) {
  const int kind = rng.integer(strictly_monotone ? 1 : 0, 5);
  const double flat = strictly_monotone ? 0.0 : 1.0;
  switch (kind) {
    case 0: return CoordinateFunction<double>::constant(rng.uniform(-0.3, 0.3));
    case 1: {
      const double slope = rng.uniform(0.5, 1.5);
      return CoordinateFunction<double>::linear(slope, rng.uniform(-0.2, 0.2));
    }
    case 2: {  // f' = 3a x² + 2b x + c ≥ 0.7 − 0.375 − 0.25 > 0.05 on |x| ≤ 2.5 when monotone
      const double small = rng.uniform(-0.02, 0.02);
      const double cubic = small + flat * rng.uniform(-0.2, 0.2);
      return CoordinateFunction<double>::polynomial({cubic, rng.uniform(-0.05, 0.05), rng.uniform(0.7, 1.0), rng.uniform(-0.1, 0.1)});
    }
    case 3:
    case 4: {  // knots 0.6–0.8 apart with noise ≤ 0.01 on a slope ≥ 0.3: monotone and gently curved
      const int n = rng.integer(8, 10);
      std::vector<double> x(static_cast<std::size_t>(n)), y(static_cast<std::size_t>(n));
      const double slope = rng.uniform(0.3, 1.0);
      for (int i = 0; i < n; ++i) {
        x[static_cast<std::size_t>(i)] = -3.0 + 6.0 * i / (n - 1) + 0.05 * rng.uniform();
        y[static_cast<std::size_t>(i)] = slope * x[static_cast<std::size_t>(i)] + (0.01 + 0.2 * flat) * rng.uniform();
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
  // Orthonormal rotation and translation axes, so that no two coordinates move along parallel axes.
  const Eigen::Matrix3d frame = rng.rotation(), translation_frame = rng.rotation();
  std::vector<std::string> coordinates;
  for (int k = 0; k < dof; ++k) coordinates.push_back(name + "_q" + std::to_string(k));
  // Each coordinate drives at least one axis with a strictly monotone function; the remaining axes
  // get a random coordinate or none, with any function.
  std::vector<int> owner(6, -1);
  std::vector<int> slots{0, 1, 2, 3, 4, 5};
  std::shuffle(slots.begin(), slots.end(), rng.engine);
  for (int k = 0; k < dof; ++k) owner[slots[k]] = k;
  for (int i = 0; i < 6; ++i) {
    if (owner[i] < 0 && dof > 0 && rng.uniform() > 0.3) owner[i] = rng.integer(0, dof - 1);
    st.axes[i].axis = i < 3 ? Eigen::Vector3d(frame.col(i)) : Eigen::Vector3d(translation_frame.col(i - 3));
    st.axes[i].coordinate = owner[i];
    const bool owns = std::find(slots.begin(), slots.begin() + dof, i) != slots.begin() + dof;
    st.axes[i].function = random_function(rng, owns);
    if (owner[i] >= 0 && st.axes[i].function.is_constant()) st.axes[i].function = CoordinateFunction<double>::identity();
  }
  return Joint<double>::custom(name, st, coordinates);
}

inline Joint<double> random_joint(Rng& rng, JointKind kind, const std::string& name) {
  auto c = [&](int k) { return name + "_q" + std::to_string(k); };
  switch (kind) {
    case JointKind::Weld: return Joint<double>::weld(name);
    case JointKind::Pin: {
      // About half the pins turn about ±x, ±y or ±z, as a revolute robot's do (the elementary
      // rotations of Joint::elementary_axis), the others about any axis. The snap reuses the one draw,
      // so that every later draw, and with it the rest of each tree, stays as it was.
      Eigen::Vector3d axis = rng.unit();
      Eigen::Index k = 0;
      if (axis.cwiseAbs().maxCoeff(&k) > 0.8) axis = (axis(k) > 0 ? 1.0 : -1.0) * Eigen::Vector3d::Unit(k);
      return Joint<double>::pin(name, c(0), axis);
    }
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
  Eigen::Vector3d d;
  for (int i = 0; i < 3; ++i) d(i) = rng.uniform(0.05, 0.5);
  const Eigen::Vector3d principal = m / 12.0 * Eigen::Vector3d(d(1) * d(1) + d(2) * d(2), d(0) * d(0) + d(2) * d(2), d(0) * d(0) + d(1) * d(1));
  const Eigen::Matrix3d R = rng.rotation();
  return MassProperties<double>(m, rng.vector(0.2), R * principal.asDiagonal() * R.transpose());
}

/// A random tree with at most `max_dof` coordinates; `kinds` are cycled so that every kind appears.
inline Model<double> random_tree(std::uint64_t seed, int max_dof = 40, int max_bodies = 20) {
  Rng rng(seed);
  ModelBuilder<double> builder("random_tree_" + std::to_string(seed));
  const double gx = rng.uniform();
  builder.set_gravity(Eigen::Vector3d(gx, -9.81, rng.uniform()));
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
    const MassProperties<double> mass = random_mass(rng);
    const Transform<double> X_PF = rng.transform(), X_BM = rng.transform();
    builder.add_body(name, parent, joint, mass, X_PF, X_BM);
    names.push_back(name);
  }
  return builder.build();
}

}  // namespace stance::testing
