#pragma once
/// A 37-coordinate, 20-body running model built in code: the topology, mass properties, joint frames,
/// axes, functions and coordinate metadata of the OpenSim model
/// `subject02_running_RRA_cycle02_sim02_07_v232.osim` (OpenSim 2.x XML, Version 20302; model name
/// "subject02_RRA_adjusted"), transcribed number for number. Source: opensim-core commit
/// 0435b081dc383498e217f92ca63bb97616145c14, Applications/Analyze/tests/resources/ (local copy and
/// provenance: data/running_hamner2010_subject02_iaa/, PROVENANCE.md). The numbers are
/// data of that repository, Apache License 2.0; the model (gait2392 family with arms, Delp, Loan, Hoy, Zajac,
/// Topp, Rosen, Thelen, Anderson, Seth, Hamner; Hamner, Seth & Delp 2010, J Biomech 43:2709) is
/// distributed under CC BY 3.0.
///
/// Mapping (OpenSim → stance): every <Body> nests a <CustomJoint>; location_in_parent and
/// orientation_in_parent (body-fixed X-Y-Z, rad) give X_PF, location and orientation (in the child) give
/// X_BM; TransformAxis rotation1..3 / translation1..3 become SpatialTransform axes[0..5] with the index of
/// their coordinate within the joint (−1 when <coordinates> is empty); LinearFunction (slope intercept)
/// → linear, Constant → constant, NaturalCubicSpline → simm_spline (OpenSim 2.x's NaturalCubicSpline is
/// the algorithm OpenSim 3.x renamed SimmSpline). Bodies are added in the file's order, so the
/// coordinates come out in the file's order. Muscles, markers and display geometry are not transcribed.
///
/// Total mass 66.59873096 kg: the sum of the 20 <mass> entries of the file (PROVENANCE.md: 66.60 kg).

#include <stance/model/model.hpp>

#include <string>
#include <utility>
#include <vector>

namespace stance::samples {

namespace reference_gait_detail {

inline Eigen::Vector3d v(double x, double y, double z) { return Eigen::Vector3d(x, y, z); }
inline CoordinateFunction<double> constant(double value) { return CoordinateFunction<double>::constant(value); }
inline CoordinateFunction<double> linear(double slope, double intercept) {
  return CoordinateFunction<double>::linear(slope, intercept);
}
inline CoordinateFunction<double> simm_spline(std::vector<double> x, std::vector<double> y) {
  return CoordinateFunction<double>::simm_spline(std::move(x), std::move(y));
}
/// A joint frame from OpenSim's location (m) and orientation (body-fixed X-Y-Z, rad).
inline Transform<double> joint_frame(const Eigen::Vector3d& location, const Eigen::Vector3d& orientation) {
  return Transform<double>(body_fixed_xyz_rotation<double>(orientation), location);
}
inline void set_coordinate(ModelBuilder<double>& builder, const std::string& name, double range_min, double range_max,
                           double default_value, bool locked) {
  Coordinate<double>& c = builder.coordinate(name);
  c.range_min = range_min;
  c.range_max = range_max;
  c.default_value = default_value;
  c.locked = locked;
}

}  // namespace reference_gait_detail

/// The model. Arguments of from_moments: mass (kg), mass centre (m, body frame), Ixx Iyy Izz Ixy Ixz
/// Iyz (kg·m², about the mass centre); set_coordinate: range min, range max, default value, locked.
inline Model<double> make_reference_gait_model() {
  using namespace reference_gait_detail;
  ModelBuilder<double> builder("subject02_RRA_adjusted");
  builder.set_gravity(v(0.0, -9.80665, 0.0));  // <gravity> of the file
  {  // pelvis (file line 14264), CustomJoint ground_pelvis, parent ground
    SpatialTransform<double> st;
    st.axes[0] = {v(0.0, 0.0, 1.0), 0, linear(1.0, 0.0)};  // rotation1, pelvis_tilt
    st.axes[1] = {v(1.0, 0.0, 0.0), 1, linear(1.0, 0.0)};  // rotation2, pelvis_list
    st.axes[2] = {v(0.0, 1.0, 0.0), 2, linear(1.0, 0.0)};  // rotation3, pelvis_rotation
    st.axes[3] = {v(1.0, 0.0, 0.0), 3, linear(1.0, 0.0)};  // translation1, pelvis_tx
    st.axes[4] = {v(0.0, 1.0, 0.0), 4, linear(1.0, 0.0)};  // translation2, pelvis_ty
    st.axes[5] = {v(0.0, 0.0, 1.0), 5, linear(1.0, 0.0)};  // translation3, pelvis_tz
    const Joint<double> joint = Joint<double>::custom(
        "ground_pelvis", st, {"pelvis_tilt", "pelvis_list", "pelvis_rotation", "pelvis_tx", "pelvis_ty", "pelvis_tz"});
    const auto mass = MassProperties<double>::from_moments(10.43487566, v(-0.06998123, 0.0, 0.0),
                                                           0.08924215, 0.07561276, 0.05026382, 0.0, 0.0, 0.0);
    const Transform<double> X_PF = joint_frame(v(0.0, 0.0, 0.0), v(0.0, 0.0, 0.0));
    const Transform<double> X_BM = joint_frame(v(0.0, 0.0, 0.0), v(0.0, 0.0, 0.0));
    builder.add_body("pelvis", "ground", joint, mass, X_PF, X_BM);
    set_coordinate(builder, "pelvis_tilt", -1.57079633, 1.57079633, 0.0, false);
    set_coordinate(builder, "pelvis_list", -1.57079633, 1.57079633, 0.0, false);
    set_coordinate(builder, "pelvis_rotation", -1.57079633, 1.57079633, 0.0, false);
    set_coordinate(builder, "pelvis_tx", -5.0, 5.0, 0.0, false);
    set_coordinate(builder, "pelvis_ty", -1.0, 2.0, 0.0, false);
    set_coordinate(builder, "pelvis_tz", -3.0, 3.0, 0.0, false);
  }
  {  // femur_r (file line 14495), CustomJoint hip_r, parent pelvis
    SpatialTransform<double> st;
    st.axes[0] = {v(0.0, 0.0, 1.0), 0, linear(1.0, 0.0)};  // rotation1, hip_flexion_r
    st.axes[1] = {v(1.0, 0.0, 0.0), 1, linear(1.0, 0.0)};  // rotation2, hip_adduction_r
    st.axes[2] = {v(0.0, 1.0, 0.0), 2, linear(1.0, 0.0)};  // rotation3, hip_rotation_r
    st.axes[3] = {v(1.0, 0.0, 0.0), -1, constant(0.0)};  // translation1
    st.axes[4] = {v(0.0, 1.0, 0.0), -1, constant(0.0)};  // translation2
    st.axes[5] = {v(0.0, 0.0, 1.0), -1, constant(0.0)};  // translation3
    const Joint<double> joint = Joint<double>::custom(
        "hip_r", st, {"hip_flexion_r", "hip_adduction_r", "hip_rotation_r"});
    const auto mass = MassProperties<double>::from_moments(8.24139869, v(0.0, -0.17976821, 0.0),
                                                           0.13266645, 0.03477664, 0.13989919, 0.0, 0.0, 0.0);
    const Transform<double> X_PF = joint_frame(v(-0.06998123, -0.065428, 0.0826511), v(0.0, 0.0, 0.0));
    const Transform<double> X_BM = joint_frame(v(0.0, 0.0, 0.0), v(0.0, 0.0, 0.0));
    builder.add_body("femur_r", "pelvis", joint, mass, X_PF, X_BM);
    set_coordinate(builder, "hip_flexion_r", -2.0943951, 2.0943951, 0.0, false);
    set_coordinate(builder, "hip_adduction_r", -2.0943951, 2.0943951, 0.0, false);
    set_coordinate(builder, "hip_rotation_r", -2.0943951, 2.0943951, 0.0, false);
  }
  {  // tibia_r (file line 14656), CustomJoint knee_r, parent femur_r
    SpatialTransform<double> st;
    st.axes[0] = {v(0.0, 0.0, 1.0), 0, linear(1.0, 0.0)};  // rotation1, knee_angle_r
    st.axes[1] = {v(0.0, 1.0, 0.0), -1, constant(0.0)};  // rotation2
    st.axes[2] = {v(1.0, 0.0, 0.0), -1, constant(0.0)};  // rotation3
    st.axes[3] = {v(1.0, 0.0, 0.0), 0,  // translation1, knee_angle_r, NaturalCubicSpline
                  simm_spline({-2.0943951, -1.74532925, -1.3962634, -1.04719755, -0.6981317, -0.34906585,
                               -0.17453293, 0.19734422, 0.33739496, 0.49017757, 1.52146027, 2.0943951},
                              {-0.00338387, 0.00189285, 0.00434616, 0.00433559, 0.00224182, -0.00105746, -0.00327813,
                               -0.00552734, -0.0057473, -0.00589428, -0.0057473, -0.00555167})};
    st.axes[4] = {v(0.0, 1.0, 0.0), 0,  // translation2, knee_angle_r, NaturalCubicSpline
                  simm_spline({-2.0943951, -1.22173048, -0.52359878, -0.34906585, -0.17453293, 0.15914856, 2.0943951},
                              {-0.44688261, -0.43165519, -0.42192656, -0.42044611, -0.41938865, -0.41797588,
                               -0.41875418})};
    st.axes[5] = {v(0.0, 0.0, 1.0), -1, constant(0.0)};  // translation3
    const Joint<double> joint = Joint<double>::custom("knee_r", st, {"knee_angle_r"});
    const auto mass = MassProperties<double>::from_moments(3.28498782, v(0.0, -0.20716962, 0.0),
                                                           0.0549853, 0.00556399, 0.05574899, 0.0, 0.0, 0.0);
    const Transform<double> X_PF = joint_frame(v(0.0, 0.0, 0.0), v(0.0, 0.0, 0.0));
    const Transform<double> X_BM = joint_frame(v(0.0, 0.0, 0.0), v(0.0, 0.0, 0.0));
    builder.add_body("tibia_r", "femur_r", joint, mass, X_PF, X_BM);
    set_coordinate(builder, "knee_angle_r", -2.0943951, 0.17453293, 0.0, false);
  }
  {  // talus_r (file line 14812), CustomJoint ankle_r, parent tibia_r
    SpatialTransform<double> st;
    st.axes[0] = {v(-0.10501355, -0.17402245, 0.97912632), 0, linear(1.0, 0.0)};  // rotation1, ankle_angle_r
    st.axes[1] = {v(0.0, 1.0, 0.0), -1, constant(0.0)};  // rotation2
    st.axes[2] = {v(0.97912632, 0.0, 0.10501355), -1, constant(0.0)};  // rotation3
    st.axes[3] = {v(1.0, 0.0, 0.0), -1, constant(0.0)};  // translation1
    st.axes[4] = {v(0.0, 1.0, 0.0), -1, constant(0.0)};  // translation2
    st.axes[5] = {v(0.0, 0.0, 1.0), -1, constant(0.0)};  // translation3
    const Joint<double> joint = Joint<double>::custom("ankle_r", st, {"ankle_angle_r"});
    const auto mass = MassProperties<double>::from_moments(0.08860385, v(0.0, 0.0, 0.0),
                                                           0.00109098, 0.00109098, 0.00109098, 0.0, 0.0, 0.0);
    const Transform<double> X_PF = joint_frame(v(0.0, -0.47714482, 0.0), v(0.0, 0.0, 0.0));
    const Transform<double> X_BM = joint_frame(v(0.0, 0.0, 0.0), v(0.0, 0.0, 0.0));
    builder.add_body("talus_r", "tibia_r", joint, mass, X_PF, X_BM);
    set_coordinate(builder, "ankle_angle_r", -1.57079633, 1.57079633, 0.0, false);
  }
  {  // calcn_r (file line 14949), CustomJoint subtalar_r, parent talus_r
    SpatialTransform<double> st;
    st.axes[0] = {v(0.78717961, 0.60474746, -0.12094949), 0, linear(1.0, 0.0)};  // rotation1, subtalar_angle_r
    st.axes[1] = {v(0.0, 1.0, 0.0), -1, constant(0.0)};  // rotation2
    st.axes[2] = {v(-0.12094949, 0.0, -0.78717961), -1, constant(0.0)};  // rotation3
    st.axes[3] = {v(1.0, 0.0, 0.0), -1, constant(0.0)};  // translation1
    st.axes[4] = {v(0.0, 1.0, 0.0), -1, constant(0.0)};  // translation2
    st.axes[5] = {v(0.0, 0.0, 1.0), -1, constant(0.0)};  // translation3
    const Joint<double> joint = Joint<double>::custom("subtalar_r", st, {"subtalar_angle_r"});
    const auto mass = MassProperties<double>::from_moments(1.10754815, v(0.10045991, 0.03013797, 0.0),
                                                           0.00125189, 0.00348741, 0.00366625, 0.0, 0.0, 0.0);
    const Transform<double> X_PF = joint_frame(v(-0.0541171, -0.04654936, 0.00878834), v(0.0, 0.0, 0.0));
    const Transform<double> X_BM = joint_frame(v(0.0, 0.0, 0.0), v(0.0, 0.0, 0.0));
    builder.add_body("calcn_r", "talus_r", joint, mass, X_PF, X_BM);
    set_coordinate(builder, "subtalar_angle_r", -1.57079633, 1.57079633, 0.0, true);
  }
  {  // toes_r (file line 15086), CustomJoint mtp_r, parent calcn_r
    SpatialTransform<double> st;
    st.axes[0] = {v(-0.5809544, 0.0, 0.81393611), 0, linear(1.0, 0.0)};  // rotation1, mtp_angle_r
    st.axes[1] = {v(0.0, 1.0, 0.0), -1, constant(0.0)};  // rotation2
    st.axes[2] = {v(0.81393611, 0.0, 0.5809544), -1, constant(0.0)};  // rotation3
    st.axes[3] = {v(1.0, 0.0, 0.0), -1, constant(0.0)};  // translation1
    st.axes[4] = {v(0.0, 1.0, 0.0), -1, constant(0.0)};  // translation2
    st.axes[5] = {v(0.0, 0.0, 1.0), -1, constant(0.0)};  // translation3
    const Joint<double> joint = Joint<double>::custom("mtp_r", st, {"mtp_angle_r"});
    const auto mass = MassProperties<double>::from_moments(0.19191594, v(0.03475913, 0.00602759, -0.01758048),
                                                           0.00079421, 0.00089421, 0.00049421, 0.0, 0.0, 0.0);
    const Transform<double> X_PF = joint_frame(v(0.17962232, -0.0020092, 0.00108497), v(0.0, 0.0, 0.0));
    const Transform<double> X_BM = joint_frame(v(0.0, 0.0, 0.0), v(0.0, 0.0, 0.0));
    builder.add_body("toes_r", "calcn_r", joint, mass, X_PF, X_BM);
    set_coordinate(builder, "mtp_angle_r", -1.57079633, 1.57079633, 0.0, true);
  }
  {  // femur_l (file line 15223), CustomJoint hip_l, parent pelvis
    SpatialTransform<double> st;
    st.axes[0] = {v(0.0, 0.0, 1.0), 0, linear(1.0, 0.0)};  // rotation1, hip_flexion_l
    st.axes[1] = {v(-1.0, 0.0, 0.0), 1, linear(1.0, 0.0)};  // rotation2, hip_adduction_l
    st.axes[2] = {v(0.0, -1.0, 0.0), 2, linear(1.0, 0.0)};  // rotation3, hip_rotation_l
    st.axes[3] = {v(1.0, 0.0, 0.0), -1, constant(0.0)};  // translation1
    st.axes[4] = {v(0.0, 1.0, 0.0), -1, constant(0.0)};  // translation2
    st.axes[5] = {v(0.0, 0.0, 1.0), -1, constant(0.0)};  // translation3
    const Joint<double> joint = Joint<double>::custom(
        "hip_l", st, {"hip_flexion_l", "hip_adduction_l", "hip_rotation_l"});
    const auto mass = MassProperties<double>::from_moments(8.24139869, v(0.0, -0.17976821, 0.0),
                                                           0.13266645, 0.03477664, 0.13989919, 0.0, 0.0, 0.0);
    const Transform<double> X_PF = joint_frame(v(-0.06998123, -0.065428, -0.0826511), v(0.0, 0.0, 0.0));
    const Transform<double> X_BM = joint_frame(v(0.0, 0.0, 0.0), v(0.0, 0.0, 0.0));
    builder.add_body("femur_l", "pelvis", joint, mass, X_PF, X_BM);
    set_coordinate(builder, "hip_flexion_l", -2.0943951, 2.0943951, 0.0, false);
    set_coordinate(builder, "hip_adduction_l", -2.0943951, 2.0943951, 0.0, false);
    set_coordinate(builder, "hip_rotation_l", -2.0943951, 2.0943951, 0.0, false);
  }
  {  // tibia_l (file line 15384), CustomJoint knee_l, parent femur_l
    SpatialTransform<double> st;
    st.axes[0] = {v(0.0, 0.0, 1.0), 0, linear(1.0, 0.0)};  // rotation1, knee_angle_l
    st.axes[1] = {v(0.0, 1.0, 0.0), -1, constant(0.0)};  // rotation2
    st.axes[2] = {v(1.0, 0.0, 0.0), -1, constant(0.0)};  // rotation3
    st.axes[3] = {v(1.0, 0.0, 0.0), 0,  // translation1, knee_angle_l, NaturalCubicSpline
                  simm_spline({-2.0943951, -1.74532925, -1.3962634, -1.04719755, -0.6981317, -0.34906585,
                               -0.17453293, 0.19734422, 0.33739496, 0.49017757, 1.52146027, 2.0943951},
                              {-0.00338387, 0.00189285, 0.00434616, 0.00433559, 0.00224182, -0.00105746, -0.00327813,
                               -0.00552734, -0.0057473, -0.00589428, -0.0057473, -0.00555167})};
    st.axes[4] = {v(0.0, 1.0, 0.0), 0,  // translation2, knee_angle_l, NaturalCubicSpline
                  simm_spline({-2.0943951, -1.22173048, -0.52359878, -0.34906585, -0.17453293, 0.15914856, 2.0943951},
                              {-0.44688261, -0.43165519, -0.42192656, -0.42044611, -0.41938865, -0.41797588,
                               -0.41875418})};
    st.axes[5] = {v(0.0, 0.0, 1.0), -1, constant(0.0)};  // translation3
    const Joint<double> joint = Joint<double>::custom("knee_l", st, {"knee_angle_l"});
    const auto mass = MassProperties<double>::from_moments(3.28498782, v(0.0, -0.20716962, 0.0),
                                                           0.0549853, 0.00556399, 0.05574899, 0.0, 0.0, 0.0);
    const Transform<double> X_PF = joint_frame(v(0.0, 0.0, 0.0), v(0.0, 0.0, 0.0));
    const Transform<double> X_BM = joint_frame(v(0.0, 0.0, 0.0), v(0.0, 0.0, 0.0));
    builder.add_body("tibia_l", "femur_l", joint, mass, X_PF, X_BM);
    set_coordinate(builder, "knee_angle_l", -2.0943951, 0.17453293, 0.0, false);
  }
  {  // talus_l (file line 15540), CustomJoint ankle_l, parent tibia_l
    SpatialTransform<double> st;
    st.axes[0] = {v(0.10501355, 0.17402245, 0.97912632), 0, linear(1.0, 0.0)};  // rotation1, ankle_angle_l
    st.axes[1] = {v(0.0, 1.0, 0.0), -1, constant(0.0)};  // rotation2
    st.axes[2] = {v(0.97912632, 0.0, -0.10501355), -1, constant(0.0)};  // rotation3
    st.axes[3] = {v(1.0, 0.0, 0.0), -1, constant(0.0)};  // translation1
    st.axes[4] = {v(0.0, 1.0, 0.0), -1, constant(0.0)};  // translation2
    st.axes[5] = {v(0.0, 0.0, 1.0), -1, constant(0.0)};  // translation3
    const Joint<double> joint = Joint<double>::custom("ankle_l", st, {"ankle_angle_l"});
    const auto mass = MassProperties<double>::from_moments(0.08860385, v(0.0, 0.0, 0.0),
                                                           0.00109098, 0.00109098, 0.00109098, 0.0, 0.0, 0.0);
    const Transform<double> X_PF = joint_frame(v(0.0, -0.47714482, 0.0), v(0.0, 0.0, 0.0));
    const Transform<double> X_BM = joint_frame(v(0.0, 0.0, 0.0), v(0.0, 0.0, 0.0));
    builder.add_body("talus_l", "tibia_l", joint, mass, X_PF, X_BM);
    set_coordinate(builder, "ankle_angle_l", -1.04719755, 1.04719755, 0.0, false);
  }
  {  // calcn_l (file line 15677), CustomJoint subtalar_l, parent talus_l
    SpatialTransform<double> st;
    st.axes[0] = {v(-0.78717961, -0.60474746, -0.12094949), 0, linear(1.0, 0.0)};  // rotation1, subtalar_angle_l
    st.axes[1] = {v(0.0, 1.0, 0.0), -1, constant(0.0)};  // rotation2
    st.axes[2] = {v(-0.12094949, 0.0, 0.78717961), -1, constant(0.0)};  // rotation3
    st.axes[3] = {v(1.0, 0.0, 0.0), -1, constant(0.0)};  // translation1
    st.axes[4] = {v(0.0, 1.0, 0.0), -1, constant(0.0)};  // translation2
    st.axes[5] = {v(0.0, 0.0, 1.0), -1, constant(0.0)};  // translation3
    const Joint<double> joint = Joint<double>::custom("subtalar_l", st, {"subtalar_angle_l"});
    const auto mass = MassProperties<double>::from_moments(1.10754815, v(0.10045991, 0.03013797, 0.0),
                                                           0.00125189, 0.00348741, 0.00366625, 0.0, 0.0, 0.0);
    const Transform<double> X_PF = joint_frame(v(-0.0541171, -0.04654936, -0.00878834), v(0.0, 0.0, 0.0));
    const Transform<double> X_BM = joint_frame(v(0.0, 0.0, 0.0), v(0.0, 0.0, 0.0));
    builder.add_body("calcn_l", "talus_l", joint, mass, X_PF, X_BM);
    set_coordinate(builder, "subtalar_angle_l", -1.57079633, 1.57079633, 0.0, true);
  }
  {  // toes_l (file line 15814), CustomJoint mtp_l, parent calcn_l
    SpatialTransform<double> st;
    st.axes[0] = {v(0.5809544, 0.0, 0.81393611), 0, linear(1.0, 0.0)};  // rotation1, mtp_angle_l
    st.axes[1] = {v(0.0, 1.0, 0.0), -1, constant(0.0)};  // rotation2
    st.axes[2] = {v(0.81393611, 0.0, -0.5809544), -1, constant(0.0)};  // rotation3
    st.axes[3] = {v(1.0, 0.0, 0.0), -1, constant(0.0)};  // translation1
    st.axes[4] = {v(0.0, 1.0, 0.0), -1, constant(0.0)};  // translation2
    st.axes[5] = {v(0.0, 0.0, 1.0), -1, constant(0.0)};  // translation3
    const Joint<double> joint = Joint<double>::custom("mtp_l", st, {"mtp_angle_l"});
    const auto mass = MassProperties<double>::from_moments(0.19191594, v(0.03475913, 0.00602759, 0.01758048),
                                                           0.00079421, 0.00089421, 0.00049421, 0.0, 0.0, 0.0);
    const Transform<double> X_PF = joint_frame(v(0.17962232, -0.0020092, -0.00108497), v(0.0, 0.0, 0.0));
    const Transform<double> X_BM = joint_frame(v(0.0, 0.0, 0.0), v(0.0, 0.0, 0.0));
    builder.add_body("toes_l", "calcn_l", joint, mass, X_PF, X_BM);
    set_coordinate(builder, "mtp_angle_l", -1.04719755, 1.04719755, 0.0, true);
  }
  {  // torso (file line 15951), CustomJoint back, parent pelvis
    SpatialTransform<double> st;
    st.axes[0] = {v(0.0, 0.0, 1.0), 0, linear(1.0, 0.0)};  // rotation1, lumbar_extension
    st.axes[1] = {v(1.0, 0.0, 0.0), 1, linear(1.0, 0.0)};  // rotation2, lumbar_bending
    st.axes[2] = {v(0.0, 1.0, 0.0), 2, linear(1.0, 0.0)};  // rotation3, lumbar_rotation
    st.axes[3] = {v(1.0, 0.0, 0.0), -1, constant(0.0)};  // translation1
    st.axes[4] = {v(0.0, 1.0, 0.0), -1, constant(0.0)};  // translation2
    st.axes[5] = {v(0.0, 0.0, 1.0), -1, constant(0.0)};  // translation3
    const Joint<double> joint = Joint<double>::custom(
        "back", st, {"lumbar_extension", "lumbar_bending", "lumbar_rotation"});
    const auto mass = MassProperties<double>::from_moments(23.76940098, v(0.02892898, 0.33826216, -0.00079922),
                                                           1.45983659, 0.74798681, 1.41716521, 0.0, 0.0, 0.0);
    const Transform<double> X_PF = joint_frame(v(-0.09967624, 0.08067143, 0.0), v(0.0, 0.0, 0.0));
    const Transform<double> X_BM = joint_frame(v(0.0, 0.0, 0.0), v(0.0, 0.0, 0.0));
    builder.add_body("torso", "pelvis", joint, mass, X_PF, X_BM);
    set_coordinate(builder, "lumbar_extension", -1.57079633, 1.57079633, 0.0, false);
    set_coordinate(builder, "lumbar_bending", -1.57079633, 1.57079633, 0.0, false);
    set_coordinate(builder, "lumbar_rotation", -1.57079633, 1.57079633, 0.0, false);
  }
  {  // humerus_r (file line 16163), CustomJoint acromial_r, parent torso
    SpatialTransform<double> st;
    st.axes[0] = {v(0.0, 0.0, 1.0), 0, linear(1.0, 0.0)};  // rotation1, arm_flex_r
    st.axes[1] = {v(1.0, 0.0, 0.0), 1, linear(1.0, 0.0)};  // rotation2, arm_add_r
    st.axes[2] = {v(0.0, 1.0, 0.0), 2, linear(1.0, 0.0)};  // rotation3, arm_rot_r
    st.axes[3] = {v(1.0, 0.0, 0.0), -1, constant(0.0)};  // translation1
    st.axes[4] = {v(0.0, 1.0, 0.0), -1, constant(0.0)};  // translation2
    st.axes[5] = {v(0.0, 0.0, 1.0), -1, constant(0.0)};  // translation3
    const Joint<double> joint = Joint<double>::custom("acromial_r", st, {"arm_flex_r", "arm_add_r", "arm_rot_r"});
    const auto mass = MassProperties<double>::from_moments(1.80087329, v(0.0, -0.1562769, 0.0),
                                                           0.00955261, 0.00329536, 0.01072251, 0.0, 0.0, 0.0);
    const Transform<double> X_PF = joint_frame(v(0.00333505, 0.39270122, 0.17970177), v(0.0, 0.0, 0.0));
    const Transform<double> X_BM = joint_frame(v(0.0, 0.0, 0.0), v(0.0, 0.0, 0.0));
    builder.add_body("humerus_r", "torso", joint, mass, X_PF, X_BM);
    set_coordinate(builder, "arm_flex_r", -1.57079633, 1.57079633, 0.0, false);
    set_coordinate(builder, "arm_add_r", -2.0943951, 1.57079633, 0.0, false);
    set_coordinate(builder, "arm_rot_r", -1.57079633, 1.57079633, 0.0, false);
  }
  {  // ulna_r (file line 16324), CustomJoint elbow_r, parent humerus_r
    SpatialTransform<double> st;
    st.axes[0] = {v(0.22604696, 0.022269, 0.97386183), 0, linear(1.0, 0.0)};  // rotation1, elbow_flex_r
    st.axes[1] = {v(0.0, 1.0, 0.0), -1, constant(0.0)};  // rotation2
    st.axes[2] = {v(0.97386183, 0.0, -0.22604696), -1, constant(0.0)};  // rotation3
    st.axes[3] = {v(1.0, 0.0, 0.0), -1, constant(0.0)};  // translation1
    st.axes[4] = {v(0.0, 1.0, 0.0), -1, constant(0.0)};  // translation2
    st.axes[5] = {v(0.0, 0.0, 1.0), -1, constant(0.0)};  // translation3
    const Joint<double> joint = Joint<double>::custom("elbow_r", st, {"elbow_flex_r"});
    const auto mass = MassProperties<double>::from_moments(0.5382684, v(0.0, -0.12986376, 0.0),
                                                           0.00304691, 0.00063572, 0.00330511, 0.0, 0.0, 0.0);
    const Transform<double> X_PF = joint_frame(v(0.0124868, -0.27195935, -0.00911525), v(0.0, 0.0, 0.0));
    const Transform<double> X_BM = joint_frame(v(0.0, 0.0, 0.0), v(0.0, 0.0, 0.0));
    builder.add_body("ulna_r", "humerus_r", joint, mass, X_PF, X_BM);
    set_coordinate(builder, "elbow_flex_r", 0.0, 2.618, 0.0, false);
  }
  {  // radius_r (file line 16461), CustomJoint radioulnar_r, parent ulna_r
    SpatialTransform<double> st;
    st.axes[0] = {v(0.05639803, 0.99840646, 0.001952), 0, linear(1.0, 0.0)};  // rotation1, pro_sup_r
    st.axes[1] = {v(0.0, 1.0, 0.0), -1, constant(0.0)};  // rotation2
    st.axes[2] = {v(0.001952, 0.0, -0.05639803), -1, constant(0.0)};  // rotation3
    st.axes[3] = {v(1.0, 0.0, 0.0), -1, constant(0.0)};  // translation1
    st.axes[4] = {v(0.0, 1.0, 0.0), -1, constant(0.0)};  // translation2
    st.axes[5] = {v(0.0, 0.0, 1.0), -1, constant(0.0)};  // translation3
    const Joint<double> joint = Joint<double>::custom("radioulnar_r", st, {"pro_sup_r"});
    const auto mass = MassProperties<double>::from_moments(0.5382684, v(0.0, -0.12986376, 0.0),
                                                           0.00304691, 0.00063572, 0.00330511, 0.0, 0.0, 0.0);
    const Transform<double> X_PF = joint_frame(v(-0.00724823, -0.01401483, 0.02810401), v(0.0, 0.0, 0.0));
    const Transform<double> X_BM = joint_frame(v(0.0, 0.0, 0.0), v(0.0, 0.0, 0.0));
    builder.add_body("radius_r", "ulna_r", joint, mass, X_PF, X_BM);
    set_coordinate(builder, "pro_sup_r", 0.0, 2.1, 0.0, false);
  }
  {  // hand_r (file line 16598), CustomJoint radius_hand_r, parent radius_r
    SpatialTransform<double> st;
    st.axes[0] = {v(0.0, 0.0, 1.0), 0, linear(1.0, 0.0)};  // rotation1, wrist_flex_r
    st.axes[1] = {v(1.0, 0.0, 0.0), 1, linear(1.0, 0.0)};  // rotation2, wrist_dev_r
    st.axes[2] = {v(0.0, 1.0, 0.0), -1, constant(0.0)};  // rotation3
    st.axes[3] = {v(1.0, 0.0, 0.0), -1, constant(0.0)};  // translation1
    st.axes[4] = {v(0.0, 1.0, 0.0), -1, constant(0.0)};  // translation2
    st.axes[5] = {v(0.0, 0.0, 1.0), -1, constant(0.0)};  // translation3
    const Joint<double> joint = Joint<double>::custom("radius_hand_r", st, {"wrist_flex_r", "wrist_dev_r"});
    const auto mass = MassProperties<double>::from_moments(0.40536262, v(0.0, -0.068095, 0.0),
                                                           0.00079034, 0.00048467, 0.00118729, 0.0, 0.0, 0.0);
    const Transform<double> X_PF = joint_frame(v(-0.00947863, -0.2541149, 0.01466456), v(0.0, 0.0, 0.0));
    const Transform<double> X_BM = joint_frame(v(0.0, 0.0, 0.0), v(0.0, 0.0, 0.0));
    builder.add_body("hand_r", "radius_r", joint, mass, X_PF, X_BM);
    set_coordinate(builder, "wrist_flex_r", -1.22173048, 1.22173048, 0.0, true);
    set_coordinate(builder, "wrist_dev_r", -0.43633231, 0.61086524, 0.0, true);
  }
  {  // humerus_l (file line 17189), CustomJoint acromial_l, parent torso
    SpatialTransform<double> st;
    st.axes[0] = {v(0.0, 0.0, 1.0), 0, linear(1.0, 0.0)};  // rotation1, arm_flex_l
    st.axes[1] = {v(-1.0, 0.0, 0.0), 1, linear(1.0, 0.0)};  // rotation2, arm_add_l
    st.axes[2] = {v(0.0, -1.0, 0.0), 2, linear(1.0, 0.0)};  // rotation3, arm_rot_l
    st.axes[3] = {v(1.0, 0.0, 0.0), -1, constant(0.0)};  // translation1
    st.axes[4] = {v(0.0, 1.0, 0.0), -1, constant(0.0)};  // translation2
    st.axes[5] = {v(0.0, 0.0, 1.0), -1, constant(0.0)};  // translation3
    const Joint<double> joint = Joint<double>::custom("acromial_l", st, {"arm_flex_l", "arm_add_l", "arm_rot_l"});
    const auto mass = MassProperties<double>::from_moments(1.80087329, v(0.0, -0.1562769, 0.0),
                                                           0.00955261, 0.00329536, 0.01072251, 0.0, 0.0, 0.0);
    const Transform<double> X_PF = joint_frame(v(0.00333505, 0.39270122, -0.17970177), v(0.0, 0.0, 0.0));
    const Transform<double> X_BM = joint_frame(v(0.0, 0.0, 0.0), v(0.0, 0.0, 0.0));
    builder.add_body("humerus_l", "torso", joint, mass, X_PF, X_BM);
    set_coordinate(builder, "arm_flex_l", -1.57079633, 1.57079633, 0.0, false);
    set_coordinate(builder, "arm_add_l", -2.0943951, 1.57079633, 0.0, false);
    set_coordinate(builder, "arm_rot_l", -1.57079633, 1.57079633, 0.0, false);
  }
  {  // ulna_l (file line 17350), CustomJoint elbow_l, parent humerus_l
    SpatialTransform<double> st;
    st.axes[0] = {v(-0.22604696, -0.022269, 0.97386183), 0, linear(1.0, 0.0)};  // rotation1, elbow_flex_l
    st.axes[1] = {v(0.0, 1.0, 0.0), -1, constant(0.0)};  // rotation2
    st.axes[2] = {v(0.97386183, 0.0, 0.22604696), -1, constant(0.0)};  // rotation3
    st.axes[3] = {v(1.0, 0.0, 0.0), -1, constant(0.0)};  // translation1
    st.axes[4] = {v(0.0, 1.0, 0.0), -1, constant(0.0)};  // translation2
    st.axes[5] = {v(0.0, 0.0, 1.0), -1, constant(0.0)};  // translation3
    const Joint<double> joint = Joint<double>::custom("elbow_l", st, {"elbow_flex_l"});
    const auto mass = MassProperties<double>::from_moments(0.5382684, v(0.0, -0.12986376, 0.0),
                                                           0.00304691, 0.00063572, 0.00330511, 0.0, 0.0, 0.0);
    const Transform<double> X_PF = joint_frame(v(0.0124868, -0.27195935, 0.00911525), v(0.0, 0.0, 0.0));
    const Transform<double> X_BM = joint_frame(v(0.0, 0.0, 0.0), v(0.0, 0.0, 0.0));
    builder.add_body("ulna_l", "humerus_l", joint, mass, X_PF, X_BM);
    set_coordinate(builder, "elbow_flex_l", 0.0, 2.618, 0.0, false);
  }
  {  // radius_l (file line 17487), CustomJoint radioulnar_l, parent ulna_l
    SpatialTransform<double> st;
    st.axes[0] = {v(-0.05639803, -0.99840646, 0.001952), 0, linear(1.0, 0.0)};  // rotation1, pro_sup_l
    st.axes[1] = {v(0.0, 1.0, 0.0), -1, constant(0.0)};  // rotation2
    st.axes[2] = {v(0.001952, 0.0, 0.05639803), -1, constant(0.0)};  // rotation3
    st.axes[3] = {v(1.0, 0.0, 0.0), -1, constant(0.0)};  // translation1
    st.axes[4] = {v(0.0, 1.0, 0.0), -1, constant(0.0)};  // translation2
    st.axes[5] = {v(0.0, 0.0, 1.0), -1, constant(0.0)};  // translation3
    const Joint<double> joint = Joint<double>::custom("radioulnar_l", st, {"pro_sup_l"});
    const auto mass = MassProperties<double>::from_moments(0.5382684, v(0.0, -0.12986376, 0.0),
                                                           0.00304691, 0.00063572, 0.00330511, 0.0, 0.0, 0.0);
    const Transform<double> X_PF = joint_frame(v(-0.00724823, -0.01401483, -0.02810401), v(0.0, 0.0, 0.0));
    const Transform<double> X_BM = joint_frame(v(0.0, 0.0, 0.0), v(0.0, 0.0, 0.0));
    builder.add_body("radius_l", "ulna_l", joint, mass, X_PF, X_BM);
    set_coordinate(builder, "pro_sup_l", 0.0, 2.1, 0.0, false);
  }
  {  // hand_l (file line 17624), CustomJoint radius_hand_l, parent radius_l
    SpatialTransform<double> st;
    st.axes[0] = {v(0.0, 0.0, 1.0), 0, linear(1.0, 0.0)};  // rotation1, wrist_flex_l
    st.axes[1] = {v(-1.0, 0.0, 0.0), 1, linear(1.0, 0.0)};  // rotation2, wrist_dev_l
    st.axes[2] = {v(0.0, -1.0, 0.0), -1, constant(0.0)};  // rotation3
    st.axes[3] = {v(1.0, 0.0, 0.0), -1, constant(0.0)};  // translation1
    st.axes[4] = {v(0.0, 1.0, 0.0), -1, constant(0.0)};  // translation2
    st.axes[5] = {v(0.0, 0.0, 1.0), -1, constant(0.0)};  // translation3
    const Joint<double> joint = Joint<double>::custom("radius_hand_l", st, {"wrist_flex_l", "wrist_dev_l"});
    const auto mass = MassProperties<double>::from_moments(0.40536262, v(0.0, -0.068095, 0.0),
                                                           0.00079034, 0.00048467, 0.00118729, 0.0, 0.0, 0.0);
    const Transform<double> X_PF = joint_frame(v(-0.00947863, -0.2541149, -0.01466456), v(0.0, 0.0, 0.0));
    const Transform<double> X_BM = joint_frame(v(0.0, 0.0, 0.0), v(0.0, 0.0, 0.0));
    builder.add_body("hand_l", "radius_l", joint, mass, X_PF, X_BM);
    set_coordinate(builder, "wrist_flex_l", -1.22173048, 1.22173048, 0.0, true);
    set_coordinate(builder, "wrist_dev_l", -0.43633231, 0.61086524, 0.0, true);
  }
  return builder.build();
}

/// A plausible running pose early in right-foot stance (rad, m): right hip flexed 0.3 rad with the
/// knee flexed 0.4 rad (knee_angle is negative in flexion), left leg swinging behind, trunk counter-
/// rotated, elbows bent; locked coordinates (subtalar, mtp, wrists) at their defaults. The pelvis
/// translations are in the treadmill frame of the subject02 data; pelvis_ty puts the right heel
/// about on the ground (y = 0).
inline Eigen::VectorXd reference_gait_pose() {
  const Model<double> model = make_reference_gait_model();
  Eigen::VectorXd q = model.default_q();
  auto set = [&](const char* name, double value) { q(model.coordinate_index(name)) = value; };
  set("pelvis_tilt", 0.08);
  set("pelvis_list", 0.02);
  set("pelvis_rotation", -0.03);
  set("pelvis_tx", 0.85);
  set("pelvis_ty", 0.99);
  set("pelvis_tz", -0.19);
  set("hip_flexion_r", 0.3);
  set("hip_adduction_r", 0.05);
  set("hip_rotation_r", -0.05);
  set("knee_angle_r", -0.4);
  set("ankle_angle_r", 0.1);
  set("hip_flexion_l", -0.35);
  set("hip_adduction_l", 0.05);
  set("hip_rotation_l", 0.02);
  set("knee_angle_l", -0.9);
  set("ankle_angle_l", -0.25);
  set("lumbar_extension", -0.15);
  set("lumbar_bending", 0.01);
  set("lumbar_rotation", -0.2);
  set("arm_flex_r", -0.6);
  set("arm_add_r", -0.5);
  set("arm_rot_r", 0.2);
  set("elbow_flex_r", 1.0);
  set("pro_sup_r", 1.8);
  set("arm_flex_l", -0.1);
  set("arm_add_l", -0.45);
  set("arm_rot_l", 0.03);
  set("elbow_flex_l", 1.8);
  set("pro_sup_l", 1.95);
  return q;
}

}  // namespace stance::samples
