#pragma once
/// `Model<S>`: an immutable kinematic tree (bodies, joints, coordinates, gravity), built with
/// `ModelBuilder<S>`. Body 0 is ground; body i > 0 hangs from its parent by joint i, and parents
/// always come before their children, so a forward loop over bodies is a root-to-leaf sweep.

#include "stance/model/joint.hpp"

#include <Eigen/Eigenvalues>

#include <atomic>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace stance {

template <class S> struct Body {
  std::string name;
  int parent = -1;              ///< −1 for ground
  S mass = S(0);                ///< kg
  Vector3<S> p_BoBcm_B = Vector3<S>::Zero();       ///< mass centre in the body frame (m)
  Matrix3<S> I_Bcm_B = Matrix3<S>::Zero();         ///< inertia about the mass centre, body axes (kg·m²)
  Inertia<S> inertia;           ///< spatial inertia about the body origin
};

/// Mass properties of a body: mass (kg), mass centre in the body frame (m), inertia about the mass
/// centre in body axes (kg·m²), given as OpenSim does: Ixx Iyy Izz Ixy Ixz Iyz.
template <class S> struct MassProperties {
  S mass = S(0);
  Vector3<S> p_BoBcm_B = Vector3<S>::Zero();
  Matrix3<S> I_Bcm_B = Matrix3<S>::Zero();

  MassProperties() = default;
  MassProperties(const S& m, const Vector3<S>& com, const Matrix3<S>& I) : mass(m), p_BoBcm_B(com), I_Bcm_B(I) {}
  static MassProperties from_moments(const S& m, const Vector3<S>& com, const S& Ixx, const S& Iyy, const S& Izz,
                                     const S& Ixy = S(0), const S& Ixz = S(0), const S& Iyz = S(0)) {
    Matrix3<S> I;
    I << Ixx, Ixy, Ixz, Ixy, Iyy, Iyz, Ixz, Iyz, Izz;
    return MassProperties(m, com, I);
  }
};

template <class S> class ModelBuilder;

/// A run of consecutive coordinates, first … first + count − 1.
struct CoordinateRun {
  int first = 0;
  int count = 0;
};

/// A body's path runs (Model::path_runs): a view into the model, valid while the model lives.
class CoordinateRuns {
 public:
  CoordinateRuns(const CoordinateRun* first, const CoordinateRun* last) : first_(first), last_(last) {}
  const CoordinateRun* begin() const { return first_; }
  const CoordinateRun* end() const { return last_; }
  int size() const { return static_cast<int>(last_ - first_); }

 private:
  const CoordinateRun* first_;
  const CoordinateRun* last_;
};

namespace detail {
/// A process-wide counter of built models (Model::identity), safe to call from any thread.
inline std::uint64_t next_model_identity() {
  static std::atomic<std::uint64_t> counter{0};
  return ++counter;
}
}  // namespace detail

template <class S> class Model {
 public:
  using Scalar = S;

  /// Number of bodies including ground.
  int num_bodies() const { return static_cast<int>(bodies_.size()); }
  /// Number of generalized coordinates (= number of generalized speeds, u = q̇).
  int nq() const { return static_cast<int>(coordinates_.size()); }
  int nv() const { return nq(); }

  const std::vector<Body<S>>& bodies() const { return bodies_; }
  const Body<S>& body(int i) const { return bodies_.at(static_cast<std::size_t>(i)); }
  /// joints()[i] connects body i to its parent; joints()[0] is an unused weld for ground.
  const std::vector<Joint<S>>& joints() const { return joints_; }
  const std::vector<Coordinate<S>>& coordinates() const { return coordinates_; }
  const Coordinate<S>& coordinate(int i) const { return coordinates_.at(static_cast<std::size_t>(i)); }
  /// The coordinates of body i's joint and of every joint above it, in increasing order, as maximal
  /// runs of consecutive coordinates (joint i's own, when it has any, end the last run). These are the
  /// rows where column q of M can be nonzero on or above the diagonal, for q a coordinate of joint i; a
  /// gait model's paths have at most three runs (limb, trunk, pelvis): the mass-matrix sweep walks
  /// them as contiguous segments instead of joint by joint.
  CoordinateRuns path_runs(int i) const {
    const std::size_t b = static_cast<std::size_t>(i);
    return {path_runs_.data() + path_start_[b], path_runs_.data() + path_start_[b + 1]};
  }
  /// Gravitational acceleration in ground (m/s²), default (0, −9.80665, 0).
  const Vector3<S>& gravity() const { return gravity_; }
  const S& total_mass() const { return total_mass_; }
  const std::string& name() const { return name_; }

  /// @throws std::invalid_argument naming the body when there is no body of that name.
  int body_index(const std::string& name) const { return lookup(body_by_name_, name, "body"); }
  /// @throws std::invalid_argument naming the coordinate when there is none of that name.
  int coordinate_index(const std::string& name) const { return lookup(coordinate_by_name_, name, "coordinate"); }
  bool has_coordinate(const std::string& name) const { return coordinate_by_name_.count(name) > 0; }
  int joint_index(const std::string& name) const { return lookup(joint_by_name_, name, "joint"); }
  /// @throws std::invalid_argument if `i` is not a body index.
  void check_body(int i, const char* where) const {
    require(i >= 0 && i < num_bodies(), where, ": body index ", i, " out of range [0, ", num_bodies(), ")");
  }

  /// Default coordinate values.
  VectorX<S> default_q() const {
    VectorX<S> q(nq());
    for (int i = 0; i < nq(); ++i) q(i) = coordinates_[static_cast<std::size_t>(i)].default_value;
    return q;
  }

  /// Checks that a per-coordinate vector has nq entries, all finite; the message names the function,
  /// the argument and the coordinate.
  template <class D> void check_coordinates(const Eigen::MatrixBase<D>& x, const char* where, const char* what) const {
    require(x.size() == nq(), where, ": ", what, " has size ", x.size(), ", but the model '", name_, "' has ", nq(),
            " coordinates");
    for (Eigen::Index i = 0; i < x.size(); ++i)
      require(is_finite(x(i)), where, ": ", what, " of coordinate '", coordinates_[static_cast<std::size_t>(i)].name,
              "' is not finite (", scalar_value(x(i)), ")");
  }

  /// An identity of the built content: every `ModelBuilder::build` and `cast` makes a new one, copies
  /// keep it (a model is immutable, so equal ids mean equal content). `Data`'s joint cache keys on it,
  /// so that a Data used with another model never serves that model's joints from the first's.
  std::uint64_t identity() const { return identity_; }

  /// The same model in another scalar type (e.g. an autodiff scalar). Derivatives are not carried
  /// over: the parameters become constants of the new scalar.
  template <class S2> Model<S2> cast() const {
    Model<S2> out;
    out.identity_ = detail::next_model_identity();
    out.name_ = name_;
    for (const Body<S>& b : bodies_) {
      Body<S2> c;
      c.name = b.name;
      c.parent = b.parent;
      c.mass = scalar_cast<S2>(b.mass);
      for (int i = 0; i < 3; ++i) {
        c.p_BoBcm_B(i) = scalar_cast<S2>(b.p_BoBcm_B(i));
        for (int j = 0; j < 3; ++j) c.I_Bcm_B(i, j) = scalar_cast<S2>(b.I_Bcm_B(i, j));
      }
      c.inertia = b.inertia.template cast<S2>();
      out.bodies_.push_back(c);
    }
    for (const Joint<S>& j : joints_) out.joints_.push_back(j.template cast<S2>());
    for (const Coordinate<S>& c : coordinates_) {
      Coordinate<S2> d;
      d.name = c.name;
      d.kind = c.kind;
      d.range_min = scalar_cast<S2>(c.range_min);
      d.range_max = scalar_cast<S2>(c.range_max);
      d.default_value = scalar_cast<S2>(c.default_value);
      d.locked = c.locked;
      d.joint = c.joint;
      out.coordinates_.push_back(d);
    }
    for (int i = 0; i < 3; ++i) out.gravity_(i) = scalar_cast<S2>(gravity_(i));
    out.total_mass_ = scalar_cast<S2>(total_mass_);
    out.path_runs_ = path_runs_;
    out.path_start_ = path_start_;
    out.body_by_name_ = body_by_name_;
    out.coordinate_by_name_ = coordinate_by_name_;
    out.joint_by_name_ = joint_by_name_;
    return out;
  }

 private:
  template <class> friend class Model;
  friend class ModelBuilder<S>;

  static int lookup(const std::map<std::string, int>& table, const std::string& name, const char* what) {
    const auto it = table.find(name);
    require(it != table.end(), "unknown ", what, " '", name, "'");
    return it->second;
  }

  std::uint64_t identity_ = 0;  ///< 0 until built
  std::string name_;
  std::vector<Body<S>> bodies_;
  std::vector<Joint<S>> joints_;
  std::vector<Coordinate<S>> coordinates_;
  Vector3<S> gravity_ = Vector3<S>(S(0), S(-9.80665), S(0));
  S total_mass_ = S(0);
  std::vector<CoordinateRun> path_runs_;  ///< body i's are path_runs_[path_start_[i], path_start_[i + 1])
  std::vector<int> path_start_{0, 0};     ///< ground's path is empty
  std::map<std::string, int> body_by_name_, coordinate_by_name_, joint_by_name_;
};

/// Builds a `Model<S>` body by body. Every check on user input happens here, with messages that name
/// the body, joint or coordinate, so that a built model is valid by construction.
template <class S> class ModelBuilder {
 public:
  explicit ModelBuilder(std::string model_name = "model") {
    model_.name_ = std::move(model_name);
    Body<S> ground;
    ground.name = "ground";
    model_.bodies_.push_back(ground);
    model_.joints_.push_back(Joint<S>::weld("ground"));
    model_.body_by_name_["ground"] = 0;
  }

  ModelBuilder& set_gravity(const Vector3<S>& g_G) {
    for (int i = 0; i < 3; ++i) require(is_finite(g_G(i)), "model '", model_.name_, "': gravity is not finite");
    model_.gravity_ = g_G;
    return *this;
  }

  /// Adds body `name` hanging from `parent` by `joint`. `X_PF` is the pose of the joint's parent-side
  /// frame in the parent body, `X_BM` the pose of its child-side frame in the new body (OpenSim's
  /// location/orientation in parent and in child). Returns the body's index.
  /// @throws std::invalid_argument for an unknown parent, a repeated body/joint/coordinate name, a
  ///         negative or non-finite mass, an inertia that is not symmetric positive semi-definite or
  ///         breaks the triangle inequality, or non-finite frames.
  int add_body(const std::string& name, const std::string& parent, Joint<S> joint, const MassProperties<S>& mass,
               const Transform<S>& X_PF = Transform<S>(), const Transform<S>& X_BM = Transform<S>()) {
    require(!name.empty(), "model '", model_.name_, "': a body needs a name");
    require(model_.body_by_name_.count(name) == 0, "model '", model_.name_, "': body '", name, "' already exists");
    const auto parent_it = model_.body_by_name_.find(parent);
    require(parent_it != model_.body_by_name_.end(), "body '", name, "': unknown parent body '", parent, "'");
    require(model_.joint_by_name_.count(joint.name()) == 0, "body '", name, "': joint '", joint.name(),
            "' already exists");
    check_mass(name, mass);
    check_transform(name, "X_PF", X_PF);
    check_transform(name, "X_BM", X_BM);

    const int index = model_.num_bodies();
    Body<S> body;
    body.name = name;
    body.parent = parent_it->second;
    body.mass = mass.mass;
    body.p_BoBcm_B = mass.p_BoBcm_B;
    body.I_Bcm_B = S(0.5) * (mass.I_Bcm_B + mass.I_Bcm_B.transpose());
    body.inertia = Inertia<S>::from_mass_centre(body.mass, body.p_BoBcm_B, body.I_Bcm_B);

    joint.q_index_ = model_.nq();
    joint.X_PF_ = X_PF;
    joint.X_BM_ = X_BM;
    joint.X_MB_ = X_BM.inverse();
    joint.child_frame_is_body_frame_ = X_BM.is_identity();
    joint.parent_frame_is_unrotated_ = X_PF.R == Matrix3<S>::Identity();
    for (int k = 0; k < joint.dof(); ++k) {
      const std::string& cname = joint.coordinate_names()[static_cast<std::size_t>(k)];
      require(!cname.empty(), "joint '", joint.name(), "': coordinate ", k, " has no name");
      require(model_.coordinate_by_name_.count(cname) == 0, "joint '", joint.name(), "': coordinate '", cname,
              "' already exists");
      Coordinate<S> c;
      c.name = cname;
      c.kind = joint.drives_rotation(k) ? CoordinateKind::Rotational : CoordinateKind::Translational;
      c.joint = index;
      model_.coordinate_by_name_[cname] = model_.nq();
      model_.coordinates_.push_back(c);
    }
    model_.body_by_name_[name] = index;
    model_.joint_by_name_[joint.name()] = index;
    append_path_runs(body.parent, joint.q_index(), joint.dof());
    model_.bodies_.push_back(body);
    model_.joints_.push_back(std::move(joint));
    model_.total_mass_ += body.mass;
    return index;
  }

  /// Coordinate metadata (range, default, locked, kind) may be set after its joint is added.
  Coordinate<S>& coordinate(const std::string& name) {
    return model_.coordinates_[static_cast<std::size_t>(model_.coordinate_index(name))];
  }

  /// @throws std::invalid_argument if the model has no moving body.
  Model<S> build() const {
    require(model_.num_bodies() > 1, "model '", model_.name_, "': no bodies besides ground");
    for (const Coordinate<S>& c : model_.coordinates_) {
      require(is_finite(c.default_value), "coordinate '", c.name, "': default value is not finite");
      require(!(scalar_value(c.range_min) > scalar_value(c.range_max)), "coordinate '", c.name, "': range [",
              scalar_value(c.range_min), ", ", scalar_value(c.range_max), "] is empty");
    }
    Model<S> out = model_;
    out.identity_ = detail::next_model_identity();
    return out;
  }

 private:
  /// The new body's path runs: its parent's, then its joint's coordinates, merged into the last run
  /// when they follow it.
  void append_path_runs(int parent, int first, int count) {
    std::vector<CoordinateRun>& runs = model_.path_runs_;
    const std::size_t p = static_cast<std::size_t>(parent);
    for (int r = model_.path_start_[p]; r < model_.path_start_[p + 1]; ++r) {
      const CoordinateRun run = runs[std::size_t(r)];  // a copy: push_back may reallocate
      runs.push_back(run);
    }
    if (count > 0) {
      const bool follows = static_cast<int>(runs.size()) > model_.path_start_.back() &&
                           runs.back().first + runs.back().count == first;
      if (follows) {
        runs.back().count += count;
      } else {
        runs.push_back({first, count});
      }
    }
    model_.path_start_.push_back(static_cast<int>(runs.size()));
  }

  static void check_transform(const std::string& body, const char* what, const Transform<S>& X) {
    bool finite = true;
    for (int i = 0; i < 3; ++i) {
      finite = finite && is_finite(X.p(i));
      for (int j = 0; j < 3; ++j) finite = finite && is_finite(X.R(i, j));
    }
    require(finite, "body '", body, "': ", what, " is not finite");
    const double orthogonality = scalar_value((X.R.transpose() * X.R - Matrix3<S>::Identity()).norm());
    require(orthogonality < 1e-9 && scalar_value(X.R.determinant()) > 0.0, "body '", body, "': ", what,
            " rotation is not a proper rotation (|RᵀR − I| = ", orthogonality, ")");
  }

  static void check_mass(const std::string& body, const MassProperties<S>& m) {
    require(is_finite(m.mass), "body '", body, "': mass is not finite");
    require(scalar_value(m.mass) >= 0.0, "body '", body, "': negative mass ", scalar_value(m.mass), " kg");
    Eigen::Matrix3d I;
    for (int i = 0; i < 3; ++i) {
      require(is_finite(m.p_BoBcm_B(i)), "body '", body, "': mass centre is not finite");
      for (int j = 0; j < 3; ++j) {
        require(is_finite(m.I_Bcm_B(i, j)), "body '", body, "': inertia is not finite");
        I(i, j) = scalar_value(m.I_Bcm_B(i, j));
      }
    }
    const double scale = std::max(1.0, I.cwiseAbs().maxCoeff());
    require((I - I.transpose()).cwiseAbs().maxCoeff() <= 1e-12 * scale, "body '", body, "': inertia is not symmetric");
    // Zero (point masses) is allowed, as OpenSim models use it; negative principal moments, or moments
    // that break the triangle inequality (no rigid body has them), are not.
    const Eigen::Vector3d e = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(I).eigenvalues();
    const double tol = 1e-12 * scale;
    require(e.minCoeff() >= -tol, "body '", body, "': inertia is not positive semi-definite (principal moments ", e(0),
            ", ", e(1), ", ", e(2), " kg·m²)");
    require(e(0) + e(1) >= e(2) - tol, "body '", body, "': principal moments ", e(0), ", ", e(1), ", ", e(2),
            " kg·m² break the triangle inequality");
  }

  Model<S> model_;
};

}  // namespace stance
