// The .osim reader's mapping of an OpenSim 4.x model, against the same model built by hand: the
// numbers of data/walking_gait10dof18musc_subject01/gait10dof18musc.osim (OpenSimDocument Version
// 40000; a ground_pelvis CustomJoint with a constant z offset, PinJoint hips, ankles and lumbar joint,
// CustomJoint knees whose translations are SimmSplines of the knee angle, WeldJoint subtalar and mtp
// joints, every joint between two PhysicalOffsetFrames of its <frames>) typed in as literals and given
// to ModelBuilder, without the reader. Both models then go through the same algorithms (forward
// kinematics, mass matrix, gravity and velocity forces) at random states, compared coordinate by
// coordinate and body by body by name, so that a reordering shows as a mismatch of order only.
//
// The file's offset frames all have orientation 0 0 0, which would leave the reader's orientation
// convention (body-fixed X-Y-Z, docs/design.md#model-and-joints) untested: a copy of the file's text
// with nonzero orientations and a child-side offset is compared too, its rotations built here with
// Eigen's AngleAxis rather than stance's rotation helpers. Each comparison is shown to fail on a
// reference that is wrong by 1 mm (a mass centre, a spline knot) or by the orientation.

#include "support/data_files.hpp"

#include <catch2/catch.hpp>

#include <stance/io/osim.hpp>
#include <stance/stance.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <utility>
#include <vector>

namespace osim_mapping_test {
namespace {

using Vec3 = Eigen::Vector3d;
using stance::CoordinateFunction;
using stance::Joint;
using stance::MassProperties;
using stance::Model;
using stance::ModelBuilder;
using stance::SpatialTransform;
using stance::Transform;

const std::string kFile = stance::testing::kData + "/walking_gait10dof18musc_subject01/gait10dof18musc.osim";

/// Changes to the typed model: the perturbations that show a comparison can fail, and the offsets
/// and orientations of the edited copy of the file (edited_file_text).
struct Edits {
  double toes_r_mass_centre_dx = 0.0;            ///< m, added to toes_r's mass centre x
  double knee_r_ty_first_knot_dy = 0.0;          ///< m, added to the first y knot of knee_r's translation2
  Vec3 hip_r_parent_orientation = Vec3::Zero();  ///< rad, orientation of hip_r's pelvis_offset
  Vec3 knee_r_child_translation = Vec3::Zero();  ///< m, translation of knee_r's tibia_r_offset
  Vec3 knee_r_child_orientation = Vec3::Zero();  ///< rad, orientation of knee_r's tibia_r_offset
};

/// OpenSim's frame orientation: body-fixed rotations about X, then Y, then Z (R = Rx Ry Rz), here
/// from Eigen's AngleAxis, not from stance's body_fixed_xyz_rotation that the reader uses.
Transform<double> frame(const Vec3& translation, const Vec3& orientation) {
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(orientation(0), Vec3::UnitX()) * Eigen::AngleAxisd(orientation(1), Vec3::UnitY()) *
                             Eigen::AngleAxisd(orientation(2), Vec3::UnitZ()))
                                .toRotationMatrix();
  return Transform<double>(R, translation);
}

Transform<double> offset(double x, double y, double z) { return frame(Vec3(x, y, z), Vec3::Zero()); }

CoordinateFunction<double> constant(double value) { return CoordinateFunction<double>::constant(value); }
CoordinateFunction<double> linear(double slope, double intercept) { return CoordinateFunction<double>::linear(slope, intercept); }

void set_coordinate(ModelBuilder<double>& b, const std::string& name, double range_min, double range_max, double default_value,
                    bool locked) {
  stance::Coordinate<double>& c = b.coordinate(name);
  c.range_min = range_min;
  c.range_max = range_max;
  c.default_value = default_value;
  c.locked = locked;
}

/// The knee: rotation1 about z by the knee angle, rotation2 (y) and rotation3 (x) constant 0,
/// translation1 (x) and translation2 (y) SimmSplines of the knee angle, translation3 (z) constant 0.
/// Both knees of the file have the same splines.
Joint<double> knee(const std::string& name, const std::string& coordinate, double ty_first_knot_dy) {
  std::vector<double> ty_y{-0.4226, -0.4082, -0.399, -0.3976, -0.3966, -0.395264, -0.396};
  ty_y[0] += ty_first_knot_dy;
  SpatialTransform<double> st;
  st.axes[0] = {Vec3(0, 0, 1), 0, linear(1, 0)};
  st.axes[1] = {Vec3(0, 1, 0), -1, constant(0)};
  st.axes[2] = {Vec3(1, 0, 0), -1, constant(0)};
  st.axes[3] = {
      Vec3(1, 0, 0), 0,
      CoordinateFunction<double>::simm_spline(
          {-2.0944, -1.74533, -1.39626, -1.0472, -0.698132, -0.349066, -0.174533, 0.197344, 0.337395, 0.490178, 1.52146, 2.0944},
          {-0.0032, 0.00179, 0.00411, 0.0041, 0.00212, -0.001, -0.0031, -0.005227, -0.005435, -0.005574, -0.005435, -0.00525})};
  st.axes[4] = {Vec3(0, 1, 0), 0,
                CoordinateFunction<double>::simm_spline({-2.0944, -1.22173, -0.523599, -0.349066, -0.174533, 0.159149, 2.0944},
                                                        std::move(ty_y))};
  st.axes[5] = {Vec3(0, 0, 1), -1, constant(0)};
  return Joint<double>::custom(name, st, {coordinate});
}

/// gait10dof18musc.osim typed in: bodies in the order of the file's <JointSet> (each joint's child),
/// MassProperties::from_moments(mass, mass centre, Ixx, Iyy, Izz) (the file's Ixy Ixz Iyz are 0),
/// X_PF and X_BM from each joint's parent-side and child-side <PhysicalOffsetFrame> (translation,
/// orientation); set_coordinate(range min, range max, default, locked). The file writes the numbers
/// with 17 digits (11.776999999999999); the shortest decimals typed here parse to the same doubles.
Model<double> typed_model(const Edits& e = Edits()) {
  using MP = MassProperties<double>;
  const Transform<double> none = offset(0, 0, 0);
  ModelBuilder<double> b("gait10dof18musc.osim");
  b.set_gravity(Vec3(0, -9.80665, 0));
  {
    SpatialTransform<double> st;
    st.axes[0] = {Vec3(0, 0, 1), 0, linear(1, 0)};  // pelvis_tilt
    st.axes[1] = {Vec3(1, 0, 0), -1, constant(0)};
    st.axes[2] = {Vec3(0, 1, 0), -1, constant(0)};
    st.axes[3] = {Vec3(1, 0, 0), 1, linear(1, 0)};  // pelvis_tx
    st.axes[4] = {Vec3(0, 1, 0), 2, linear(1, 0)};  // pelvis_ty
    st.axes[5] = {Vec3(0, 0, 1), -1, constant(0.02)};
    b.add_body("pelvis", "ground", Joint<double>::custom("ground_pelvis", st, {"pelvis_tilt", "pelvis_tx", "pelvis_ty"}),
               MP::from_moments(11.777, Vec3(-0.0707, 0, 0), 0.1028, 0.0871, 0.0579), none, none);
    set_coordinate(b, "pelvis_tilt", -1.57079633, 1.57079633, 0, false);
    set_coordinate(b, "pelvis_tx", -5, 5, 0, false);
    set_coordinate(b, "pelvis_ty", -1, 2, 0.95, false);
  }
  // The right leg, then the left: the left's z offsets are the right's negated, toes_l's mass centre
  // too, and ankle_angle_l's range is narrower (±1.04719755, the file's).
  for (const char side : {'r', 'l'}) {
    const std::string s(1, side);
    const double z = side == 'r' ? 1.0 : -1.0;
    const bool right = side == 'r';
    const Vec3 hip_orientation = right ? e.hip_r_parent_orientation : Vec3::Zero();
    b.add_body("femur_" + s, "pelvis", Joint<double>::pin("hip_" + s, "hip_flexion_" + s, Vec3(0, 0, 1)),
               MP::from_moments(9.3014, Vec3(0, -0.17, 0), 0.1339, 0.0351, 0.1412),
               frame(Vec3(-0.0707, -0.0661, z * 0.0835), hip_orientation), none);
    set_coordinate(b, "hip_flexion_" + s, -2.0943951, 2.0943951, 0, false);
    const Transform<double> knee_child = right ? frame(e.knee_r_child_translation, e.knee_r_child_orientation) : none;
    b.add_body("tibia_" + s, "femur_" + s, knee("knee_" + s, "knee_angle_" + s, right ? e.knee_r_ty_first_knot_dy : 0.0),
               MP::from_moments(3.7075, Vec3(0, -0.1867, 0), 0.0504, 0.0051, 0.0511), none, knee_child);
    set_coordinate(b, "knee_angle_" + s, -2.0943951, 0.17453293, 0, false);
    b.add_body("talus_" + s, "tibia_" + s, Joint<double>::pin("ankle_" + s, "ankle_angle_" + s, Vec3(0, 0, 1)),
               MP::from_moments(0.1, Vec3(0, 0, 0), 0.001, 0.001, 0.001), offset(0, -0.43, 0), none);
    if (right)
      set_coordinate(b, "ankle_angle_r", -1.57079633, 1.57079633, 0, false);
    else
      set_coordinate(b, "ankle_angle_l", -1.04719755, 1.04719755, 0, false);
    b.add_body("calcn_" + s, "talus_" + s, Joint<double>::weld("subtalar_" + s),
               MP::from_moments(1.25, Vec3(0.1, 0.03, 0), 0.0014, 0.0039, 0.0041), offset(-0.04877, -0.04195, z * 0.00792), none);
    b.add_body("toes_" + s, "calcn_" + s, Joint<double>::weld("mtp_" + s),
               MP::from_moments(0.2166, Vec3(0.0346 + (right ? e.toes_r_mass_centre_dx : 0.0), 0.006, -z * 0.0175), 0.0001,
                                0.0002, 0.0001),
               offset(0.1788, -0.002, z * 0.00108), none);
  }
  b.add_body("torso", "pelvis", Joint<double>::pin("back", "lumbar_extension", Vec3(0, 0, 1)),
             MP::from_moments(34.2366, Vec3(-0.03, 0.32, 0), 1.4745, 0.7555, 1.4314), offset(-0.1007, 0.0815, 0), none);
  set_coordinate(b, "lumbar_extension", -1.57079633, 1.57079633, 0, false);
  return b.build();
}

/// Replaces the first `from` at or after `start` in `text` with `to`; returns where it was.
std::size_t replace_after(std::string& text, std::size_t start, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from, start);
  REQUIRE(at != std::string::npos);
  text.replace(at, from.size(), to);
  return at;
}

/// The edits that edited_file_text makes, in the units of the file.
Edits file_edits() {
  Edits e;
  e.hip_r_parent_orientation = Vec3(0.3, -0.2, 0.5);
  e.knee_r_child_translation = Vec3(0.01, -0.02, 0.03);
  e.knee_r_child_orientation = Vec3(-0.1, 0.25, 0.15);
  return e;
}

/// The file's text with hip_r's parent-side frame turned by (0.3, -0.2, 0.5) rad and knee_r's
/// child-side frame moved by (0.01, -0.02, 0.03) m and turned by (-0.1, 0.25, 0.15) rad.
std::string edited_file_text() {
  std::string text = stance::testing::file_text(kFile);
  std::size_t at = text.find("<PinJoint name=\"hip_r\">");
  REQUIRE(at != std::string::npos);
  at = text.find("<PhysicalOffsetFrame name=\"pelvis_offset\">", at);
  REQUIRE(at != std::string::npos);
  replace_after(text, at, "<orientation>0 0 0</orientation>", "<orientation>0.3 -0.2 0.5</orientation>");
  at = text.find("<CustomJoint name=\"knee_r\">");
  REQUIRE(at != std::string::npos);
  at = text.find("<PhysicalOffsetFrame name=\"tibia_r_offset\">", at);
  REQUIRE(at != std::string::npos);
  replace_after(text, at, "<translation>0 0 0</translation>", "<translation>0.01 -0.02 0.03</translation>");
  replace_after(text, at, "<orientation>0 0 0</orientation>", "<orientation>-0.1 0.25 0.15</orientation>");
  return text;
}

/// Worst differences between two models over the sampled states: M, G and V each as max |a − b| over
/// max |b| (the scale of the quantity), body poses as max |ΔR| (entries) and max |Δp| over 1 m (the
/// bodies lie within 6 m of ground's origin: pelvis_tx ≤ 5 m).
struct Differences {
  double M = 0, G = 0, V = 0, R = 0, p = 0;
  double worst() const { return std::max({M, G, V, R, p}); }
};

/// Runs `read` and `typed` through forward kinematics, M, G and V (mass_matrix_and_bias_forces) at
/// the default state and at `samples` random states (q uniform in each coordinate's range, u uniform
/// in [−2, 2] rad/s or m/s), coordinates matched by name and bodies by name.
Differences compare(const Model<double>& read, const Model<double>& typed, int samples) {
  const int n = typed.nq();
  REQUIRE(read.nq() == n);
  REQUIRE(read.num_bodies() == typed.num_bodies());
  std::vector<int> to_read(static_cast<std::size_t>(n));  // typed coordinate i is read's to_read[i]
  for (int i = 0; i < n; ++i) to_read[static_cast<std::size_t>(i)] = read.coordinate_index(typed.coordinate(i).name);
  std::vector<int> body_read(static_cast<std::size_t>(typed.num_bodies()));
  for (int i = 0; i < typed.num_bodies(); ++i) body_read[static_cast<std::size_t>(i)] = read.body_index(typed.body(i).name);

  std::mt19937 rng(20261223);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  stance::Data<double> dr(read), dt(typed);
  Differences d;
  for (int s = 0; s <= samples; ++s) {
    Eigen::VectorXd q = typed.default_q(), u = Eigen::VectorXd::Zero(n);
    if (s > 0) {
      for (int i = 0; i < n; ++i) {
        const auto& c = typed.coordinate(i);
        q(i) = c.range_min + (c.range_max - c.range_min) * unit(rng);
        u(i) = -2.0 + 4.0 * unit(rng);
      }
    }
    Eigen::VectorXd q_read(n), u_read(n);
    for (int i = 0; i < n; ++i) {
      q_read(to_read[static_cast<std::size_t>(i)]) = q(i);
      u_read(to_read[static_cast<std::size_t>(i)]) = u(i);
    }
    stance::mass_matrix_and_bias_forces(read, dr, q_read, u_read);
    stance::mass_matrix_and_bias_forces(typed, dt, q, u);
    double dM = 0, dG = 0, dV = 0;
    for (int i = 0; i < n; ++i) {
      const int ri = to_read[static_cast<std::size_t>(i)];
      dG = std::max(dG, std::abs(dr.G(ri) - dt.G(i)));
      dV = std::max(dV, std::abs(dr.V(ri) - dt.V(i)));
      for (int j = 0; j < n; ++j) dM = std::max(dM, std::abs(dr.M(ri, to_read[static_cast<std::size_t>(j)]) - dt.M(i, j)));
    }
    d.M = std::max(d.M, dM / dt.M.cwiseAbs().maxCoeff());
    d.G = std::max(d.G, dG / dt.G.cwiseAbs().maxCoeff());
    if (s > 0) d.V = std::max(d.V, dV / dt.V.cwiseAbs().maxCoeff());  // V = 0 at the default state (u = 0)
    for (int i = 1; i < typed.num_bodies(); ++i) {
      const Transform<double>& a = dr.X_GB[static_cast<std::size_t>(body_read[static_cast<std::size_t>(i)])];
      const Transform<double>& b = dt.X_GB[static_cast<std::size_t>(i)];
      d.R = std::max(d.R, (a.R - b.R).cwiseAbs().maxCoeff());
      d.p = std::max(d.p, (a.p - b.p).cwiseAbs().maxCoeff());
    }
  }
  return d;
}

/// The bounds on compare()'s differences between models that should be the same (1e-12, see the
/// first test case) and that differ by 1 mm or a turn of 0.1 rad or more. The smallest such
/// difference is the 1 mm mass centre shift of the 0.22 kg toes, 2.9e-6 of G (0.2166 kg × 9.8 m/s² ×
/// 1 mm against the 737 N of pelvis_ty) and 1e-4 of V: 1e-6 is below the one and the other.
constexpr double kSame = 1e-12;
constexpr double kDifferent = 1e-6;
constexpr int kSamples = 20;

void print(const char* what, const Differences& d) {
  std::printf("osim mapping, %s: M %.1e, G %.1e, V %.1e, R %.1e, p %.1e (relative, %d random states + default)\n", what, d.M, d.G,
              d.V, d.R, d.p, kSamples);
}

}  // namespace

// The test cases are in the namespace too: the file shares a unity source with the other readers'
// tests (tests/CMakeLists.txt), whose helpers must not be found instead of these.
TEST_CASE("osim mapping: gait10dof18musc.osim read equals the model typed in from its numbers", "[io][osim][mapping]") {
  const stance::io::OsimModel file = stance::io::read_osim(kFile);
  const Model<double>& read = file.model;
  const Model<double> typed = typed_model();
  CHECK(file.report.inertia_changes.empty());
  CHECK(file.couplers.empty());
  CHECK(file.prescribed.empty());
  CHECK(read.name() == typed.name());

  // What the reader copies from the file's text: the same decimal text, or the same typed decimal,
  // parsed (std::from_chars, the compiler: both correctly rounded) into the same doubles, so exact.
  CHECK(read.gravity() == typed.gravity());
  CHECK(read.total_mass() == typed.total_mass());
  CHECK(std::abs(read.total_mass() - 75.1646) <= 1e-13 * 75.1646);  // the 12 <mass> of the file, added by hand
  REQUIRE(read.nq() == typed.nq());
  REQUIRE(read.num_bodies() == typed.num_bodies());
  for (int i = 0; i < typed.nq(); ++i) {
    const auto& t = typed.coordinate(i);
    INFO("coordinate " << i << " " << t.name);
    const auto& r = read.coordinate(i);
    CHECK(r.name == t.name);  // the file's order
    CHECK(r.kind == t.kind);
    CHECK(r.range_min == t.range_min);
    CHECK(r.range_max == t.range_max);
    CHECK(r.default_value == t.default_value);
    CHECK(r.locked == t.locked);
    CHECK(read.body(r.joint).name == typed.body(t.joint).name);
  }
  for (int i = 1; i < typed.num_bodies(); ++i) {
    const auto& t = typed.body(i);
    INFO("body " << t.name);
    const int ri = read.body_index(t.name);
    const auto& r = read.body(ri);
    CHECK(ri == i);  // the file's order
    CHECK(read.body(r.parent).name == typed.body(t.parent).name);
    CHECK(r.mass == t.mass);
    CHECK(r.p_BoBcm_B == t.p_BoBcm_B);
    CHECK(r.I_Bcm_B == t.I_Bcm_B);
    const auto& jr = read.joints()[static_cast<std::size_t>(ri)];
    const auto& jt = typed.joints()[static_cast<std::size_t>(i)];
    CHECK(jr.name() == jt.name());
    CHECK(jr.kind() == jt.kind());
    CHECK(jr.coordinate_names() == jt.coordinate_names());
  }

  // The dynamics. Both models hold the same doubles and go through the same algorithms; the one
  // difference allowed is rounding from a different order of operations (e.g. the reader composes an
  // offset frame with its body's identity frame): a few ulps of quantities of size 1 to 10³, which
  // 1e-12 relative bounds with three orders of magnitude to spare. Anything wrong in the mapping (an
  // axis, an offset, a knot, a mass property) is a difference of 1e-6 or more (see below).
  const Differences same = compare(read, typed, kSamples);
  print("read vs typed", same);
  CHECK(same.M <= kSame);
  CHECK(same.G <= kSame);
  CHECK(same.V <= kSame);
  CHECK(same.R <= kSame);
  CHECK(same.p <= kSame);

  // The comparison can fail: the typed model with toes_r's mass centre 1 mm off in x, or the first
  // y knot of knee_r's translation2 spline 1 mm off.
  Edits com;
  com.toes_r_mass_centre_dx = 1e-3;
  const Differences com_off = compare(read, typed_model(com), kSamples);
  print("typed with toes_r mass centre +1 mm", com_off);
  CHECK(com_off.worst() > kDifferent);
  Edits knot;
  knot.knee_r_ty_first_knot_dy = 1e-3;
  const Differences knot_off = compare(read, typed_model(knot), kSamples);
  print("typed with a knee_r spline knot +1 mm", knot_off);
  CHECK(knot_off.worst() > kDifferent);
  CHECK(knot_off.p > kDifferent);  // the knot moves the tibia and everything below it
}

TEST_CASE("osim mapping: offset-frame orientations are body-fixed X-Y-Z rotations, child offsets X_BM", "[io][osim][mapping]") {
  const std::string text = edited_file_text();
  const stance::io::OsimModel file = stance::io::read_osim_text(text, "gait10dof18musc_turned.osim");
  const Differences same = compare(file.model, typed_model(file_edits()), kSamples);
  print("turned frames, read vs typed", same);
  CHECK(same.M <= kSame);
  CHECK(same.G <= kSame);
  CHECK(same.V <= kSame);
  CHECK(same.R <= kSame);
  CHECK(same.p <= kSame);

  // The edits matter: the typed model without them, or with the rotations in the other order
  // (Z then Y then X, the reversed convention), differs.
  const Differences unturned = compare(file.model, typed_model(), kSamples);
  print("turned frames, read vs typed unturned", unturned);
  CHECK(unturned.R > kDifferent);
  CHECK(unturned.p > kDifferent);
  Edits reversed = file_edits();
  // Rz(c) Ry(b) Rx(a) written as body-fixed X-Y-Z angles: the same rotation as X-Y-Z only if the
  // convention did not matter; here it is a different rotation.
  for (Vec3* angles : {&reversed.hip_r_parent_orientation, &reversed.knee_r_child_orientation}) {
    const Eigen::Matrix3d R = (Eigen::AngleAxisd((*angles)(2), Vec3::UnitZ()) * Eigen::AngleAxisd((*angles)(1), Vec3::UnitY()) *
                               Eigen::AngleAxisd((*angles)(0), Vec3::UnitX()))
                                  .toRotationMatrix();
    *angles = R.eulerAngles(0, 1, 2);  // Eigen: R = Rx(a) Ry(b) Rz(c)
  }
  const Differences other_order = compare(file.model, typed_model(reversed), kSamples);
  print("turned frames, read vs typed Z-Y-X", other_order);
  CHECK(other_order.R > kDifferent);
}

}  // namespace osim_mapping_test
