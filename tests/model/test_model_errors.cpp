// Bad input raises std::invalid_argument whose message names the problem.

#include "support/random_model.hpp"

#include <catch2/catch.hpp>

#include <limits>

using namespace stance;
using Catch::Contains;

namespace {
MassProperties<double> unit_mass() { return MassProperties<double>::from_moments(1.0, Eigen::Vector3d::Zero(), 0.1, 0.1, 0.1); }

Model<double> two_link_model() {
  ModelBuilder<double> builder("two_link");
  builder.add_body("thigh", "ground", Joint<double>::pin("hip", "hip_flexion"), unit_mass());
  builder.add_body("shank", "thigh", Joint<double>::pin("knee", "knee_angle"), unit_mass());
  return builder.build();
}
}  // namespace

TEST_CASE("wrong sizes and non-finite states are rejected, naming the coordinate", "[errors]") {
  const Model<double> model = two_link_model();
  Data<double> data(model);
  const Eigen::VectorXd ok = Eigen::VectorXd::Zero(2);
  CHECK_THROWS_WITH(rnea(model, data, Eigen::VectorXd::Zero(3), ok, ok), Contains("q has size 3") && Contains("2 coordinates"));
  CHECK_THROWS_WITH(aba(model, data, ok, ok, Eigen::VectorXd::Zero(1)), Contains("aba: tau has size 1"));
  CHECK_THROWS_WITH(crba(model, data, Eigen::VectorXd::Zero(0)), Contains("q has size 0"));
  Eigen::VectorXd bad = ok;
  bad(1) = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(rnea(model, data, bad, ok, ok), Contains("q of coordinate 'knee_angle' is not finite"));
  CHECK_THROWS_WITH(aba(model, data, ok, bad, ok), Contains("u of coordinate 'knee_angle'"));
  bad(1) = std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH(aba(model, data, ok, ok, bad), Contains("tau of coordinate 'knee_angle' is not finite"));
  CHECK_THROWS_WITH(forward_kinematics(model, data, bad), Contains("knee_angle"));
  Eigen::MatrixXd J(3, 2);
  forward_kinematics(model, data, ok, ok);
  CHECK_THROWS_WITH(point_jacobian(model, data, 5, Eigen::Vector3d::Zero(), J), Contains("body index 5"));
  Eigen::MatrixXd J_wrong(3, 3);
  CHECK_THROWS_WITH(point_jacobian(model, data, 1, Eigen::Vector3d::Zero(), J_wrong), Contains("expected 3 x 2"));
}

TEST_CASE("unknown names are rejected, naming them", "[errors]") {
  const Model<double> model = two_link_model();
  CHECK_THROWS_WITH(model.body_index("femur_r"), Contains("unknown body 'femur_r'"));
  CHECK_THROWS_WITH(model.coordinate_index("ankle_angle_r"), Contains("unknown coordinate 'ankle_angle_r'"));
  CHECK(model.body_index("shank") == 2);
  CHECK(model.coordinate_index("knee_angle") == 1);
  ModelBuilder<double> builder;
  CHECK_THROWS_WITH(builder.add_body("foot", "tibia", Joint<double>::pin("ankle", "a"), unit_mass()), Contains("unknown parent body 'tibia'"));
  CHECK_THROWS_WITH(builder.coordinate("nope"), Contains("unknown coordinate 'nope'"));
  builder.add_body("a", "ground", Joint<double>::pin("j1", "x"), unit_mass());
  CHECK_THROWS_WITH(builder.add_body("a", "ground", Joint<double>::pin("j2", "y"), unit_mass()), Contains("body 'a' already exists"));
  CHECK_THROWS_WITH(builder.add_body("b", "ground", Joint<double>::pin("j3", "x"), unit_mass()), Contains("coordinate 'x' already exists"));
  CHECK_THROWS_WITH(builder.add_body("c", "ground", Joint<double>::pin("j1", "z"), unit_mass()), Contains("joint 'j1' already exists"));
}

TEST_CASE("non-physical mass properties are rejected, naming the body", "[errors]") {
  ModelBuilder<double> builder;
  const auto pin = Joint<double>::pin("j", "q");
  CHECK_THROWS_WITH(builder.add_body("b", "ground", pin, MassProperties<double>::from_moments(-1.0, Eigen::Vector3d::Zero(), 1, 1, 1)),
                    Contains("body 'b': negative mass"));
  CHECK_THROWS_WITH(builder.add_body("b", "ground", pin, MassProperties<double>::from_moments(1.0, Eigen::Vector3d::Zero(), 1, -1, 1)),
                    Contains("body 'b': inertia is not positive semi-definite"));
  CHECK_THROWS_WITH(builder.add_body("b", "ground", pin, MassProperties<double>::from_moments(1.0, Eigen::Vector3d::Zero(), 1, 1, 3)),
                    Contains("triangle inequality"));
  CHECK_THROWS_WITH(builder.add_body("b", "ground", pin, MassProperties<double>::from_moments(std::nan(""), Eigen::Vector3d::Zero(), 1, 1, 1)),
                    Contains("mass is not finite"));
  Eigen::Matrix3d asymmetric = Eigen::Matrix3d::Identity();
  asymmetric(0, 1) = 0.1;
  CHECK_THROWS_WITH(builder.add_body("b", "ground", pin, MassProperties<double>(1.0, Eigen::Vector3d::Zero(), asymmetric)),
                    Contains("not symmetric"));
  Transform<double> skewed;
  skewed.R(0, 0) = 2.0;
  CHECK_THROWS_WITH(builder.add_body("b", "ground", pin, unit_mass(), skewed), Contains("X_PF rotation is not a proper rotation"));
  // A point mass (zero inertia) is valid, as in OpenSim's pendulum models.
  CHECK_NOTHROW(builder.add_body("b", "ground", pin, MassProperties<double>(1.0, Eigen::Vector3d(0, -1, 0), Eigen::Matrix3d::Zero())));
}

TEST_CASE("joint definitions are checked", "[errors]") {
  SpatialTransform<double> st;
  st.axes[0].coordinate = 2;
  st.axes[0].function = CoordinateFunction<double>::identity();
  CHECK_THROWS_WITH(Joint<double>::custom("knee", st, {"a"}), Contains("joint 'knee': axis 0 refers to coordinate 2"));
  CHECK_THROWS_WITH(Joint<double>::pin("p", "q", Eigen::Vector3d::Zero()), Contains("joint 'p': axis 0 is zero"));
  ModelBuilder<double> empty;
  CHECK_THROWS_WITH(empty.build(), Contains("no bodies"));
}
