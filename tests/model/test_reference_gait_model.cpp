// The 37-dof reference gait model of include/stance/samples/reference_gait_model.hpp against the OpenSim file it
// transcribes (subject02_running_RRA_cycle02_sim02_07_v232.osim, see PROVENANCE.md in the shared data
// folder running_hamner2010_subject02_iaa/): coordinate names and order, body count, total mass,
// and the properties the dynamics relies on.

#include <catch2/catch.hpp>

#include <stance/samples/reference_gait_model.hpp>
#include <stance/stance.hpp>

#include <Eigen/Cholesky>

#include <cmath>
#include <string>
#include <vector>

namespace {

using stance::samples::make_reference_gait_model;
using stance::samples::reference_gait_pose;

// The <Coordinate> elements of the .osim file, in file order.
const std::vector<std::string> kFileCoordinates{
    "pelvis_tilt", "pelvis_list", "pelvis_rotation", "pelvis_tx", "pelvis_ty", "pelvis_tz", "hip_flexion_r",
    "hip_adduction_r", "hip_rotation_r", "knee_angle_r", "ankle_angle_r", "subtalar_angle_r", "mtp_angle_r",
    "hip_flexion_l", "hip_adduction_l", "hip_rotation_l", "knee_angle_l", "ankle_angle_l", "subtalar_angle_l",
    "mtp_angle_l", "lumbar_extension", "lumbar_bending", "lumbar_rotation", "arm_flex_r", "arm_add_r", "arm_rot_r",
    "elbow_flex_r", "pro_sup_r", "wrist_flex_r", "wrist_dev_r", "arm_flex_l", "arm_add_l", "arm_rot_l",
    "elbow_flex_l", "pro_sup_l", "wrist_flex_l", "wrist_dev_l"};

// The <Body> elements of the file other than ground, in file order.
const std::vector<std::string> kFileBodies{
    "pelvis", "femur_r", "tibia_r", "talus_r", "calcn_r", "toes_r", "femur_l", "tibia_l", "talus_l", "calcn_l",
    "toes_l", "torso", "humerus_r", "ulna_r", "radius_r", "hand_r", "humerus_l", "ulna_l", "radius_l", "hand_l"};

// Sum of the 20 <mass> entries of the file (kg), added exactly in decimal.
constexpr double kFileTotalMass = 66.59873096;

}  // namespace

TEST_CASE("reference gait model: coordinates are those of the .osim file, in order", "[reference_gait_model]") {
  const stance::Model<double> model = make_reference_gait_model();
  REQUIRE(model.nq() == 37);
  REQUIRE(model.nv() == 37);
  for (int i = 0; i < model.nq(); ++i) {
    INFO("coordinate " << i);
    CHECK(model.coordinate(i).name == kFileCoordinates[static_cast<std::size_t>(i)]);
  }
  // Translational exactly where the file says motion_type translational; locked where it says locked.
  for (const char* name : {"pelvis_tx", "pelvis_ty", "pelvis_tz"})
    CHECK(model.coordinate(model.coordinate_index(name)).kind == stance::CoordinateKind::Translational);
  int translational = 0, locked = 0;
  for (const auto& c : model.coordinates()) {
    translational += c.kind == stance::CoordinateKind::Translational;
    locked += c.locked;
  }
  CHECK(translational == 3);
  CHECK(locked == 8);
  for (const char* name : {"subtalar_angle_r", "mtp_angle_r", "subtalar_angle_l", "mtp_angle_l", "wrist_flex_r",
                           "wrist_dev_r", "wrist_flex_l", "wrist_dev_l"})
    CHECK(model.coordinate(model.coordinate_index(name)).locked);
  const auto& knee = model.coordinate(model.coordinate_index("knee_angle_r"));
  CHECK(knee.range_min == Approx(-2.0943951));
  CHECK(knee.range_max == Approx(0.17453293));
}

TEST_CASE("reference gait model: 20 moving bodies with the file's total mass", "[reference_gait_model]") {
  const stance::Model<double> model = make_reference_gait_model();
  REQUIRE(model.num_bodies() == 21);  // ground + 20
  for (int i = 1; i < model.num_bodies(); ++i)
    CHECK(model.body(i).name == kFileBodies[static_cast<std::size_t>(i - 1)]);
  CHECK(model.total_mass() == Approx(kFileTotalMass).epsilon(1e-9));
  double sum = 0.0;
  for (const auto& b : model.bodies()) sum += b.mass;
  CHECK(sum == Approx(kFileTotalMass).epsilon(1e-9));
  CHECK(model.gravity().isApprox(Eigen::Vector3d(0.0, -9.80665, 0.0)));
}

TEST_CASE("reference gait model: the reference pose is inside the coordinate ranges", "[reference_gait_model]") {
  const stance::Model<double> model = make_reference_gait_model();
  const Eigen::VectorXd q = reference_gait_pose();
  REQUIRE(q.size() == model.nq());
  for (int i = 0; i < model.nq(); ++i) {
    const auto& c = model.coordinate(i);
    INFO(c.name << " = " << q(i));
    CHECK(q(i) >= c.range_min);
    CHECK(q(i) <= c.range_max);
    if (c.locked) CHECK(q(i) == c.default_value);
  }
  // Stance on the right foot: the right heel is about on the ground plane, the left foot in the air.
  stance::Data<double> data(model);
  stance::forward_kinematics(model, data, q);
  CHECK(std::abs(data.X_GB[model.body_index("calcn_r")].p.y()) < 0.02);
  CHECK(data.X_GB[model.body_index("calcn_l")].p.y() > 0.1);
}

TEST_CASE("reference gait model: mass matrix at the reference pose is symmetric positive definite",
          "[reference_gait_model]") {
  const stance::Model<double> model = make_reference_gait_model();
  stance::Data<double> data(model);
  const Eigen::MatrixXd M = stance::crba(model, data, reference_gait_pose());
  REQUIRE(M.rows() == 37);
  REQUIRE(M.cols() == 37);
  CHECK((M - M.transpose()).cwiseAbs().maxCoeff() <= 1e-12 * M.cwiseAbs().maxCoeff());
  const Eigen::LLT<Eigen::MatrixXd> llt(M);
  CHECK(llt.info() == Eigen::Success);
  const Eigen::VectorXd eigenvalues = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(M).eigenvalues();
  CHECK(eigenvalues.minCoeff() > 0.0);
  // The pelvis translations are along ground axes, so their block is the total mass times identity.
  const int tx = model.coordinate_index("pelvis_tx");
  CHECK((M.block(tx, tx, 3, 3) - kFileTotalMass * Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-9);
}

TEST_CASE("reference gait model: knee translations follow the knee angle through their splines",
          "[reference_gait_model]") {
  const stance::Model<double> model = make_reference_gait_model();
  stance::Data<double> data(model);
  const Eigen::VectorXd q0 = reference_gait_pose();
  for (const char* side : {"r", "l"}) {
    const int tibia = model.body_index(std::string("tibia_") + side);
    const int k = model.coordinate_index(std::string("knee_angle_") + side);
    REQUIRE(model.joints()[static_cast<std::size_t>(tibia)].dof() == 1);
    REQUIRE(model.joints()[static_cast<std::size_t>(tibia)].q_index() == k);
    stance::forward_kinematics(model, data, q0);
    const stance::Motion<double> s = data.S_J[static_cast<std::size_t>(tibia)].col(0);
    const Eigen::Matrix3d R = data.X_PB[static_cast<std::size_t>(tibia)].R;
    INFO("knee_" << side << ": S = " << s.transpose());
    // The tibia origin moves in the femur as the knee bends: a linear part of several mm per rad.
    CHECK(s.tail<3>().norm() > 5e-3);
    CHECK(std::abs(s.head<3>().norm() - 1.0) < 1e-12);  // unit rotation about the knee axis
    // And it is the derivative of the tibia origin's position in the femur, in tibia axes.
    const double h = 1e-6;
    Eigen::VectorXd q = q0;
    q(k) += h;
    stance::forward_kinematics(model, data, q);
    const Eigen::Vector3d p_plus = data.X_PB[static_cast<std::size_t>(tibia)].p;
    q(k) = q0(k) - h;
    stance::forward_kinematics(model, data, q);
    const Eigen::Vector3d p_minus = data.X_PB[static_cast<std::size_t>(tibia)].p;
    const Eigen::Vector3d v_B = R.transpose() * (p_plus - p_minus) / (2.0 * h);
    CHECK((s.tail<3>() - v_B).norm() < 1e-7);
  }
}
