// The .osim reader (stance/io/osim.hpp) on every OpenSim model bundled in data/ (Versions 20302,
// 30000, 30516, 40000), against facts read from the files themselves with plain pugixml queries and
// from their PROVENANCE.md; against the hand transcription include/stance/samples/reference_gait_model.hpp; and on
// small malformed files, whose errors must name the file and the line.

#include "support/data_files.hpp"

#include <catch2/catch.hpp>

#include <stance/samples/reference_gait_model.hpp>
#include <stance/io/osim.hpp>
#include <stance/stance.hpp>

#include <pugixml.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

using stance::testing::file_text;
using stance::testing::kData;
using stance::testing::line_of;

namespace {

namespace fs = std::filesystem;
using stance::io::OsimModel;
using stance::io::read_osim;

const std::string kHamner2x =
    kData + "/running_hamner2010_subject02_iaa/subject02_running_RRA_cycle02_sim02_07_v232.osim";
const std::string kPendulum = kData + "/running_hamner2010_subject02_iaa/double_pendulum.osim";
const std::string kHamnerV4Generic = kData + "/running_hamner2010_subject02_v4/FullBodyModel_Hamner2010_v2_0.osim";
const std::string kHamnerV4Subject = kData + "/running_hamner2010_subject02_v4/subject02_RRA_Adjusted.osim";
const std::string kRajagopal30516 = kData + "/running_rajagopal2016_subject01/subject01_RRA_Adjusted.osim";
const std::string kRajagopal30000 = kData + "/osim_format_samples/v30000_rajagopal/subject01_RRA_Adjusted.osim";
const std::string kGait2392 = kData + "/walking_gait2392_subject01/subject01_simbody.osim";
const std::string kGait2392Adjusted = kData + "/walking_gait2392_subject01/subject01_simbody_adjusted.osim";
const std::string kGait10dof = kData + "/walking_gait10dof18musc_subject01/subject01.osim";
const std::string kGait10dofGeneric = kData + "/walking_gait10dof18musc_subject01/gait10dof18musc.osim";

std::vector<std::string> all_osim_files() {
  std::vector<std::string> out;
  for (const auto& entry : fs::recursive_directory_iterator(kData))
    if (entry.is_regular_file() && entry.path().extension() == ".osim") out.push_back(entry.path().string());
  std::sort(out.begin(), out.end());
  return out;
}

/// What the file itself says, read with plain XPath queries, independently of the reader.
struct FileFacts {
  int version = 0;
  double mass_sum = 0.0;  // all <mass> of the bodies of the BodySet (ground included: 0 where present)
  std::vector<std::string> coordinates;
  std::vector<double> default_speeds;  // <default_speed_value> of each coordinate (0 when absent)
  int muscles = 0;  // ForceSet objects whose element name ends in "Muscle"
};

FileFacts file_facts(const std::string& path) {
  pugi::xml_document doc;
  REQUIRE(doc.load_file(path.c_str()));
  FileFacts f;
  f.version = doc.document_element().attribute("Version").as_int();
  for (const auto& n : doc.select_nodes("/OpenSimDocument/Model/BodySet/objects/Body/mass"))
    f.mass_sum += std::stod(n.node().child_value());
  for (const char* query : {"/OpenSimDocument/Model/BodySet/objects/Body/Joint/*/CoordinateSet/objects/Coordinate",
                            "/OpenSimDocument/Model/JointSet/objects/*/coordinates/Coordinate"})
    for (const auto& n : doc.select_nodes(query)) {
      f.coordinates.push_back(n.node().attribute("name").value());
      const pugi::xml_node speed = n.node().child("default_speed_value");
      f.default_speeds.push_back(speed ? std::stod(speed.child_value()) : 0.0);
    }
  for (const auto& n : doc.select_nodes("/OpenSimDocument/Model/ForceSet/objects/*")) {
    const std::string kind = n.node().name();
    f.muscles += kind.size() >= 6 && kind.compare(kind.size() - 6, 6, "Muscle") == 0;
  }
  return f;
}

int count_skipped(const OsimModel& m, const std::string& kind, const std::string& where) {
  int n = 0;
  for (const auto& s : m.report.skipped) n += s.kind == kind && s.where == where;
  return n;
}

std::map<stance::JointKind, int> joint_kinds(const stance::Model<double>& model) {
  std::map<stance::JointKind, int> out;
  for (int i = 1; i < model.num_bodies(); ++i) ++out[model.joints()[static_cast<std::size_t>(i)].kind()];
  return out;
}

const stance::CoordinateCoupler* find_coupler(const OsimModel& m, const std::string& dependent) {
  for (const auto& c : m.couplers)
    if (c.dependent == dependent) return &c;
  return nullptr;
}

// ---- small files for the bad-input tests -----------------------------------------------------------

/// A scratch directory for this test run, removed when the program ends.
const fs::path& scratch_dir() {
  static const fs::path dir = [] {
    const fs::path d = fs::temp_directory_path() / ("stance_test_io_osim_" + std::to_string(std::random_device{}()));
    fs::create_directories(d);
    return d;
  }();
  static const struct Cleanup {
    ~Cleanup() {
      std::error_code ec;
      fs::remove_all(dir, ec);
    }
  } cleanup;
  (void)cleanup;
  return dir;
}

std::string write_file(const std::string& name, const std::string& text) {
  const fs::path p = scratch_dir() / name;
  std::ofstream(p, std::ios::binary) << text;
  return p.string();
}

/// Reads `text` as a file and returns the FileError message; fails the test if nothing is thrown.
std::string error_of(const std::string& name, const std::string& text) {
  const std::string path = write_file(name, text);
  try {
    read_osim(path);
  } catch (const stance::io::FileError& e) {
    CHECK(e.where().file == path);
    return e.what();
  }
  FAIL("no FileError for " << name);
  return "";
}

/// `text` with every "{key}" replaced by `patch[key]`, or by `defaults[key]` when not patched.
std::string fill(std::string text, const std::map<std::string, std::string>& defaults,
                 const std::map<std::string, std::string>& patch) {
  for (const auto& [key, fallback] : defaults) {
    const auto it = patch.find(key);
    const std::string value = it == patch.end() ? fallback : it->second;
    const std::string token = "{" + key + "}";
    for (std::size_t pos = text.find(token); pos != std::string::npos; pos = text.find(token, pos + value.size()))
      text.replace(pos, token.size(), value);
  }
  return text;
}

/// A 2.x file: ground, a body on a pin joint and one on a CustomJoint translating along X.
std::string v2_model(const std::map<std::string, std::string>& patch = {}) {
  return fill(R"(<?xml version="1.0" encoding="UTF-8"?>
<OpenSimDocument Version="20302">
<Model name="tiny">
{defaults}
<gravity> 0 -9.81 0 </gravity>
<BodySet><objects>
<Body name="ground"><mass>0</mass><Joint/></Body>
<Body name="upper">
  <mass>{upper_mass}</mass>
  <mass_center>0 -0.2 0</mass_center>
  <inertia_xx>0.02</inertia_xx><inertia_yy>0.01</inertia_yy><inertia_zz>0.02</inertia_zz>
  <Joint><{upper_kind} name="hinge">
    <parent_body>{upper_parent}</parent_body>
    <location_in_parent>0 1 0</location_in_parent>
    <CoordinateSet><objects><Coordinate name="q1"><range>-3 3</range></Coordinate></objects></CoordinateSet>
  </{upper_kind}></Joint>
</Body>
<Body name="lower">
  <mass>1.5</mass>
  <Joint><CustomJoint name="slide">
    <parent_body>{lower_parent}</parent_body>
    <CoordinateSet><objects><Coordinate name="q2"/></objects></CoordinateSet>
    <SpatialTransform>
      <TransformAxis name="translation1"><function>
        {function}
      </function><coordinates>q2</coordinates><axis>1 0 0</axis></TransformAxis>
    </SpatialTransform>
  </CustomJoint></Joint>
</Body>
</objects></BodySet>
{constraints}
</Model>
</OpenSimDocument>
)",
              {{"upper_mass", "2.5"},
               {"upper_kind", "PinJoint"},
               {"upper_parent", "ground"},
               {"lower_parent", "upper"},
               {"function", "<LinearFunction><coefficients>1 0</coefficients></LinearFunction>"},
               {"constraints", ""},
               {"defaults", ""}},
              patch);
}

/// A 4.x file whose JointSet lists the child joint first, with offset frames (one chained on another).
std::string v4_model(const std::map<std::string, std::string>& patch = {}) {
  return fill(R"(<?xml version="1.0" encoding="UTF-8" ?>
<OpenSimDocument Version="40000">
<Model name="tiny4">
<Ground name="ground"/>
{model_components}
<BodySet><objects>
<Body name="thigh"><mass>3</mass><mass_center>0 -0.2 0</mass_center><inertia>0.05 0.01 0.05 0 0 0</inertia>
{thigh_components}</Body>
<Body name="shank"><mass>2</mass><mass_center>0 -0.25 0</mass_center><inertia>0.04 0.01 0.04 0 0 0</inertia>
{shank_components}</Body>
{extra_body}
</objects></BodySet>
<JointSet><objects>
<PinJoint name="knee">
  <socket_parent_frame>{knee_parent}</socket_parent_frame>
  <socket_child_frame>{knee_child}</socket_child_frame>
  <coordinates><Coordinate name="knee_angle"><default_value>-0.5</default_value>{knee_speed}</Coordinate></coordinates>
  <frames>
    <PhysicalOffsetFrame name="thigh_mid"><socket_parent>/bodyset/thigh</socket_parent>
      <translation>0 -0.2 0</translation><orientation>0 0 0</orientation></PhysicalOffsetFrame>
    <PhysicalOffsetFrame name="thigh_knee"><socket_parent>thigh_mid</socket_parent>
      <translation>0 -0.2 0</translation><orientation>0 0 0.1</orientation></PhysicalOffsetFrame>
  </frames>
</PinJoint>
<SliderJoint name="hip">
  <socket_parent_frame>{hip_parent}</socket_parent_frame>
  <socket_child_frame>{hip_child}</socket_child_frame>
  <coordinates><Coordinate name="hip_x"/></coordinates>
</SliderJoint>
</objects></JointSet>
</Model>
</OpenSimDocument>
)",
              {{"extra_body", ""},
               {"knee_parent", "thigh_knee"},
               {"knee_child", "/bodyset/shank"},
               {"knee_speed", ""},
               {"hip_parent", "/ground"},
               {"hip_child", "/bodyset/thigh"},
               {"model_components", ""},
               {"thigh_components", ""},
               {"shank_components", ""}},
              patch);
}

}  // namespace

// ---- the real files --------------------------------------------------------------------------------

TEST_CASE("osim: every model in data/ loads, with the file's masses, coordinates and muscles", "[io][osim]") {
  const std::vector<std::string> files = all_osim_files();
  REQUIRE(files.size() == 11);  // data/README.md: seven folders, eleven .osim files
  for (const std::string& path : files) {
    INFO(path);
    const OsimModel m = read_osim(path);
    const FileFacts f = file_facts(path);
    CHECK(m.report.version == f.version);
    // Summation order is the file's (the bodies are added in it), so the sums agree to rounding.
    CHECK(m.model.total_mass() == Approx(f.mass_sum).epsilon(1e-14));
    REQUIRE(m.model.nq() == static_cast<int>(f.coordinates.size()));
    for (int i = 0; i < m.model.nq(); ++i)
      CHECK(m.model.coordinate(i).name == f.coordinates[static_cast<std::size_t>(i)]);
    REQUIRE(m.default_speed.size() == m.model.nq());
    for (int i = 0; i < m.model.nq(); ++i) CHECK(m.default_speed(i) == f.default_speeds[static_cast<std::size_t>(i)]);
    CHECK(m.report.inertia_changes.size() == (path.find("rajagopal") != std::string::npos ? 2u : 0u));
    // Muscles are read for their paths (OsimModel::muscles), so none is listed as skipped.
    int skipped_muscles = 0;
    for (const auto& s : m.report.skipped) {
      const bool muscle = s.kind.size() >= 6 && s.kind.compare(s.kind.size() - 6, 6, "Muscle") == 0;
      skipped_muscles += muscle && s.where == "ForceSet";
      CHECK(s.line > 0);
    }
    CHECK(skipped_muscles == 0);
    CHECK(static_cast<int>(m.muscles.size()) == f.muscles);
    if (fs::path(path).filename() != "double_pendulum.osim") CHECK(f.muscles > 0);  // the others all have muscles
    CHECK(m.report.summary().find("version " + std::to_string(f.version)) != std::string::npos);
  }
}

TEST_CASE("osim: masses, body and coordinate counts of the PROVENANCE files", "[io][osim]") {
  struct Expected {
    std::string path;
    double mass, half_digit;  // printed mass (kg) and half a unit of its last printed digit
    int bodies, coordinates;  // bodies including ground
    std::string muscle;
    int muscles;
  };
  const std::vector<Expected> expected{
      {kHamner2x, 66.60, 0.005, 21, 37, "Thelen2003Muscle", 92},
      {kHamnerV4Subject, 65.90, 0.005, 21, 37, "Thelen2003Muscle", 92},
      // PROVENANCE.md prints 75.17 kg, but the 20 <mass> of the file add up to 75.1646 kg: 75.16.
      {kHamnerV4Generic, 75.1646, 0.00005, 21, 37, "Thelen2003Muscle", 92},
      {kRajagopal30516, 72.84, 0.005, 23, 39, "Millard2012EquilibriumMuscle", 80},
      {kGait2392, 72.6, 0.05, 13, 23, "Thelen2003Muscle", 92},
      {kGait2392Adjusted, 72.6, 0.05, 13, 23, "Thelen2003Muscle", 92},
      {kGait10dof, 72.6, 0.05, 13, 10, "Millard2012EquilibriumMuscle", 18},
      {kGait10dofGeneric, 75.2, 0.05, 13, 10, "Millard2012EquilibriumMuscle", 18},
  };
  for (const Expected& e : expected) {
    INFO(e.path);
    const OsimModel m = read_osim(e.path);
    CHECK(std::abs(m.model.total_mass() - e.mass) <= e.half_digit);
    CHECK(m.model.num_bodies() == e.bodies);
    CHECK(m.model.nq() == e.coordinates);
    CHECK(std::count_if(m.muscles.begin(), m.muscles.end(), [&e](const auto& mu) { return mu.kind == e.muscle; }) ==
          e.muscles);
    CHECK(count_skipped(m, e.muscle, "ForceSet") == 0);  // read for their paths, not skipped
  }
  // "92(+1) muscles": the generic Hamner model also has a Thelen2003Muscle template in <defaults>.
  CHECK(count_skipped(read_osim(kHamnerV4Generic), "Thelen2003Muscle", "defaults") == 1);
  // The 2.x file: 46 markers, and every coordinate clamped (a warning, stance does not clamp).
  const OsimModel hamner = read_osim(kHamner2x);
  CHECK(count_skipped(hamner, "Marker", "MarkerSet") == 46);
  CHECK(std::any_of(hamner.report.warnings.begin(), hamner.report.warnings.end(),
                    [](const std::string& w) { return w.find("37 coordinate(s) are clamped") != std::string::npos; }));
  CHECK(hamner.report.summary().find("92 path(s) read from the ForceSet (paths only, not the force parameters):\n"
                                     "  92 Thelen2003Muscle") != std::string::npos);
  CHECK(hamner.report.summary().find("Thelen2003Muscle in ForceSet") == std::string::npos);
}

TEST_CASE("osim: joint kinds of the Rajagopal and gait10dof models are those of PROVENANCE", "[io][osim]") {
  using stance::JointKind;
  for (const std::string& path : {kRajagopal30516, kRajagopal30000}) {
    INFO(path);
    const auto kinds = joint_kinds(read_osim(path).model);
    CHECK(kinds.at(JointKind::Custom) == 10);
    CHECK(kinds.at(JointKind::Pin) == 10);
    CHECK(kinds.at(JointKind::Universal) == 2);
    CHECK(kinds.size() == 3);
  }
  const auto kinds = joint_kinds(read_osim(kGait10dof).model);  // 5 PinJoints, 4 WeldJoints, 3 CustomJoints
  CHECK(kinds.at(JointKind::Pin) == 5);
  CHECK(kinds.at(JointKind::Weld) == 4);
  CHECK(kinds.at(JointKind::Custom) == 3);
}

TEST_CASE("osim: the 2.x Hamner file equals its hand transcription, number for number", "[io][osim]") {
  const stance::Model<double> ref = stance::samples::make_reference_gait_model();
  const OsimModel read = read_osim(kHamner2x);
  const stance::Model<double>& m = read.model;
  CHECK(m.name() == ref.name());
  REQUIRE(m.num_bodies() == ref.num_bodies());
  REQUIRE(m.nq() == ref.nq());
  for (int i = 0; i < m.num_bodies(); ++i) {
    const auto& a = m.body(i);
    const auto& b = ref.body(i);
    INFO("body " << b.name);
    CHECK(a.name == b.name);
    CHECK(a.parent == b.parent);
    // The same decimal text parsed into the same doubles: exact.
    CHECK(a.mass == b.mass);
    CHECK(a.p_BoBcm_B == b.p_BoBcm_B);
    CHECK(a.I_Bcm_B == b.I_Bcm_B);
    const auto& ja = m.joints()[static_cast<std::size_t>(i)];
    const auto& jb = ref.joints()[static_cast<std::size_t>(i)];
    CHECK(ja.name() == jb.name());
    CHECK(ja.kind() == jb.kind());
    CHECK(ja.coordinate_names() == jb.coordinate_names());
    CHECK((ja.X_PF().R - jb.X_PF().R).cwiseAbs().maxCoeff() == 0.0);
    CHECK((ja.X_PF().p - jb.X_PF().p).cwiseAbs().maxCoeff() == 0.0);
    CHECK(ja.X_BM().is_identity() == jb.X_BM().is_identity());
    for (std::size_t k = 0; k < 6; ++k) {
      const auto& xa = ja.transform().axes[k];
      const auto& xb = jb.transform().axes[k];
      INFO("axis " << k);
      CHECK(xa.axis == xb.axis);
      CHECK(xa.coordinate == xb.coordinate);
      CHECK(xa.function.kind() == xb.function.kind());
      CHECK(xa.function.coefficients() == xb.function.coefficients());
      CHECK(xa.function.knots_x() == xb.function.knots_x());
      CHECK(xa.function.knots_y() == xb.function.knots_y());
    }
  }
  for (int i = 0; i < m.nq(); ++i) {
    const auto& a = m.coordinate(i);
    const auto& b = ref.coordinate(i);
    INFO("coordinate " << b.name);
    CHECK(a.name == b.name);
    CHECK(a.kind == b.kind);
    CHECK(a.range_min == b.range_min);
    CHECK(a.range_max == b.range_max);
    CHECK(a.default_value == b.default_value);
    CHECK(a.locked == b.locked);
    CHECK(a.joint == b.joint);
  }
  CHECK(m.gravity() == ref.gravity());
  // Dynamics at the reference pose. The two models hold the same numbers, so any difference is a
  // bug; 1e-12 (relative) leaves room only for a different order of floating-point operations.
  const Eigen::VectorXd q = stance::samples::reference_gait_pose();
  stance::Data<double> da(m), db(ref);
  const Eigen::MatrixXd Ma = stance::crba(m, da, q);
  const Eigen::MatrixXd Mb = stance::crba(ref, db, q);
  CHECK((Ma - Mb).cwiseAbs().maxCoeff() <= 1e-12 * Mb.cwiseAbs().maxCoeff());
  const Eigen::VectorXd Ga = stance::gravity_force(m, da, q);
  const Eigen::VectorXd Gb = stance::gravity_force(ref, db, q);
  CHECK((Ga - Gb).cwiseAbs().maxCoeff() <= 1e-12 * Gb.cwiseAbs().maxCoeff());
  stance::forward_kinematics(m, da, q);
  stance::forward_kinematics(ref, db, q);
  for (const char* body : {"calcn_r", "toes_l", "hand_r", "torso"}) {
    INFO(body);
    const int i = m.body_index(body);
    CHECK((da.X_GB[static_cast<std::size_t>(i)].p - db.X_GB[static_cast<std::size_t>(i)].p).norm() <= 1e-12);
    CHECK((da.X_GB[static_cast<std::size_t>(i)].R - db.X_GB[static_cast<std::size_t>(i)].R).norm() <= 1e-12);
  }
  CHECK(read.couplers.empty());
}

TEST_CASE("osim: the Rajagopal 30516 and 30000 files load with their patella couplers", "[io][osim]") {
  const OsimModel a = read_osim(kRajagopal30516);
  const OsimModel b = read_osim(kRajagopal30000);
  for (const OsimModel* m : {&a, &b}) {
    REQUIRE(m->couplers.size() == 2);
    for (const char* side : {"r", "l"}) {
      INFO("side " << side);
      const auto* c = find_coupler(*m, std::string("knee_angle_") + side + "_beta");
      REQUIRE(c != nullptr);
      CHECK(c->name == std::string("patellofemoral_knee_angle_") + side + "_con");
      CHECK(c->independent == std::string("knee_angle_") + side);
      // <LinearFunction><coefficients> 1 0</coefficients>, <scale_factor>1: beta = knee angle.
      CHECK(c->function.kind() == stance::FunctionKind::Linear);
      CHECK(c->function(0.7) == Approx(0.7).margin(1e-15));
      CHECK(c->function.evaluate(0.7).first == 1.0);
      // The coupled coordinates are coordinates of the model, the patella rides on the dependent one.
      const int dep = m->model.coordinate_index(c->dependent);
      CHECK(m->model.body(m->model.coordinate(dep).joint).name == std::string("patella_") + side);
    }
  }
  // The two files are revisions of one model (PROVENANCE): the same bones in the same places. The
  // 30000 file prints 6 significant digits where the 30516 file prints 17, so the body origins
  // agree to ~1e-6 m at a pose, not to rounding; this compares 4.x offset frames with 3.x
  // location/orientation_in_parent.
  REQUIRE(a.model.nq() == b.model.nq());
  REQUIRE(a.model.num_bodies() == b.model.num_bodies());
  for (int i = 0; i < a.model.nq(); ++i) CHECK(a.model.coordinate(i).name == b.model.coordinate(i).name);
  Eigen::VectorXd q = a.model.default_q();
  for (int i = 0; i < q.size(); ++i) q(i) += 0.1 * std::sin(1.0 + i);
  stance::Data<double> da(a.model), db(b.model);
  stance::forward_kinematics(a.model, da, q);
  stance::forward_kinematics(b.model, db, q);
  for (int i = 0; i < a.model.num_bodies(); ++i) {
    INFO(a.model.body(i).name);
    CHECK(a.model.body(i).name == b.model.body(i).name);
    CHECK((da.X_GB[static_cast<std::size_t>(i)].p - db.X_GB[static_cast<std::size_t>(i)].p).norm() < 1e-5);
    CHECK((da.X_GB[static_cast<std::size_t>(i)].R - db.X_GB[static_cast<std::size_t>(i)].R).norm() < 1e-5);
  }
  // The toes' principal moments (<inertia> of toes_r in the 30516 file, kg·m²) break the triangle
  // inequality: replaced by the nearest physical inertia, a + d, b + d, c − d, and said so.
  const double ia = 0.00012086698335503426, ib = 0.00024173396671006852, ic = 0.0012086698335503426;
  const double d = (ic - ia - ib) / 3.0;
  const int toes = a.model.body_index("toes_r");
  const Eigen::Vector3d e = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(a.model.body(toes).I_Bcm_B).eigenvalues();
  CHECK(e(0) == Approx(ia + d).epsilon(1e-12));
  CHECK(e(1) == Approx(ib + d).epsilon(1e-12));
  CHECK(e(2) == Approx(ic - d).epsilon(1e-12));
  int triangle_warnings = 0;
  for (const auto& w : a.report.warnings) triangle_warnings += w.find("triangle inequality") != std::string::npos;
  CHECK(triangle_warnings == 2);
  // Wrap cylinders are read (io/osim/wrap_objects.hpp), not skipped.
  CHECK(count_skipped(a, "WrapCylinder", "BodySet/femur_r/WrapObjectSet") == 0);
  CHECK(a.wrap_objects.size() == 40);
}

TEST_CASE("osim: the 4.x generic Hamner model has the 37 coordinates of the 2.x model", "[io][osim]") {
  const OsimModel v4 = read_osim(kHamnerV4Generic);
  const OsimModel v2 = read_osim(kHamner2x);
  REQUIRE(v4.model.nq() == 37);
  for (int i = 0; i < 37; ++i) CHECK(v4.model.coordinate(i).name == v2.model.coordinate(i).name);
  for (int i = 0; i < v4.model.num_bodies(); ++i) CHECK(v4.model.body(i).name == v2.model.body(i).name);
}

TEST_CASE("osim: the double pendulum: two 1 kg masses on 0.5 m links, tip by hand", "[io][osim]") {
  const OsimModel p = read_osim(kPendulum);
  const stance::Model<double>& m = p.model;
  REQUIRE(m.num_bodies() == 3);
  REQUIRE(m.nq() == 2);
  CHECK(m.body(1).mass == 1.0);
  CHECK(m.body(2).mass == 1.0);
  CHECK(m.joints()[1].kind() == stance::JointKind::Pin);
  CHECK(m.joints()[2].kind() == stance::JointKind::Pin);
  CHECK(m.default_q() == Eigen::Vector2d(-0.78539816, -1.04719755));  // <default_value> of q1, q2
  CHECK(count_skipped(p, "CoordinateActuator", "ForceSet") == 2);     // Torq1, Torq2
  stance::Data<double> data(m);
  // Each pin turns about Z at the upper end of its link (<location> 0 0.5 0 in the link); the mass is
  // at the link's origin, 0.5 m below. At q = (π/2, −π/2) the first link points along +X and the
  // second hangs straight down from its end.
  const double pi = std::acos(-1.0);
  stance::forward_kinematics(m, data, Eigen::Vector2d(pi / 2, -pi / 2));
  CHECK((data.X_GB[1].p - Eigen::Vector3d(0.5, 0.0, 0.0)).norm() < 1e-15);
  CHECK((data.X_GB[2].p - Eigen::Vector3d(0.5, -0.5, 0.0)).norm() < 1e-15);
  // And in general: tip = 0.5 (sin q1 + sin(q1 + q2), −cos q1 − cos(q1 + q2), 0).
  const double q1 = 0.3, q2 = -1.1;
  stance::forward_kinematics(m, data, Eigen::Vector2d(q1, q2));
  const Eigen::Vector3d tip(0.5 * (std::sin(q1) + std::sin(q1 + q2)), -0.5 * (std::cos(q1) + std::cos(q1 + q2)), 0.0);
  CHECK((data.X_GB[2].p - tip).norm() < 1e-15);
}

// ---- small files: formats and functions ------------------------------------------------------------

TEST_CASE("osim: a 4.x file listing a child joint first is built parent-first, through chained offset frames",
          "[io][osim]") {
  const OsimModel m = read_osim(write_file("order.osim", v4_model()));
  REQUIRE(m.model.num_bodies() == 3);
  CHECK(m.model.body(1).name == "thigh");  // the hip joint is second in the file, its parent is ground
  CHECK(m.model.body(2).name == "shank");
  CHECK(m.model.coordinate(0).name == "hip_x");
  CHECK(m.model.coordinate(1).name == "knee_angle");
  CHECK(m.model.coordinate(1).default_value == -0.5);
  CHECK(m.model.joints()[1].kind() == stance::JointKind::Slider);
  // knee frame = thigh_mid (0, −0.2, 0) then (0, −0.2, 0) rotated 0.1 rad about Z.
  const auto& knee = m.model.joints()[2];
  CHECK((knee.X_PF().p - Eigen::Vector3d(0.0, -0.4, 0.0)).norm() < 1e-15);
  CHECK((knee.X_PF().R - stance::body_fixed_xyz_rotation<double>(Eigen::Vector3d(0, 0, 0.1))).norm() < 1e-15);
  CHECK(knee.X_BM().is_identity());
  CHECK(m.model.total_mass() == 5.0);
}

TEST_CASE("osim: <default_speed_value> is kept per coordinate, in q order, and said when nonzero", "[io][osim]") {
  // 4.x: the knee's own value; the hip has none (0).
  const OsimModel m =
      read_osim(write_file("speed4.osim", v4_model({{"knee_speed", "<default_speed_value>1.25</default_speed_value>"}})));
  REQUIRE(m.default_speed.size() == 2);
  CHECK(m.default_speed(m.model.coordinate_index("knee_angle")) == 1.25);
  CHECK(m.default_speed(m.model.coordinate_index("hip_x")) == 0.0);
  CHECK(std::any_of(m.report.warnings.begin(), m.report.warnings.end(), [](const std::string& w) {
    return w.find("1 coordinate(s) have a nonzero <default_speed_value> (knee_angle 1.25)") != std::string::npos;
  }));
  // None nonzero: nothing said.
  const OsimModel still = read_osim(write_file("speed4_zero.osim", v4_model()));
  CHECK(still.default_speed == Eigen::Vector2d::Zero());
  CHECK(std::none_of(still.report.warnings.begin(), still.report.warnings.end(),
                     [](const std::string& w) { return w.find("default_speed_value") != std::string::npos; }));
  // 2.x: the same element name; from <defaults> when the coordinate leaves it out.
  const std::string defaults = "<defaults><Coordinate><default_speed_value>-0.5</default_speed_value></Coordinate></defaults>";
  std::string text = v2_model({{"defaults", defaults}});
  text.replace(text.find("<range>-3 3</range>"), 19, "<range>-3 3</range><default_speed_value>2</default_speed_value>");
  const OsimModel v2 = read_osim(write_file("speed2.osim", text));
  CHECK(v2.default_speed == Eigen::Vector2d(2.0, -0.5));
  // Not a number: refused at its line, naming the coordinate.
  const std::string bad = v4_model({{"knee_speed", "<default_speed_value>fast</default_speed_value>"}});
  const std::string msg = error_of("speed_bad.osim", bad);
  CHECK(msg.find(":" + std::to_string(line_of(bad, "<default_speed_value>fast")) + ":") != std::string::npos);
  CHECK(msg.find("coordinate 'knee_angle'") != std::string::npos);
  CHECK(msg.find("'fast'") != std::string::npos);
}

TEST_CASE("osim: locked and prescribed coordinates are read, a prescription without a function is refused", "[io][osim]") {
  // Locked: kept on the coordinate (the IAA holds it), not prescribed.
  const OsimModel locked = read_osim(write_file("locked4.osim", v4_model({{"knee_speed", "<locked>true</locked>"}})));
  CHECK(locked.model.coordinate(locked.model.coordinate_index("knee_angle")).locked);
  CHECK_FALSE(locked.model.coordinate(locked.model.coordinate_index("hip_x")).locked);
  CHECK(locked.prescribed.empty());
  // Prescribed: q(t) = 0.3 t − 0.5, a LinearFunction of time.
  const std::string function = "<prescribed_function><LinearFunction><coefficients>0.3 -0.5</coefficients></LinearFunction></prescribed_function>";
  const OsimModel prescribed =
      read_osim(write_file("prescribed4.osim", v4_model({{"knee_speed", "<prescribed>true</prescribed>" + function}})));
  REQUIRE(prescribed.prescribed.size() == 1);
  CHECK(prescribed.prescribed[0].coordinate == "knee_angle");
  CHECK(prescribed.prescribed[0].function(2.0) == Approx(0.1).epsilon(1e-15));
  // A function that <prescribed>false</prescribed> switches off prescribes nothing.
  const OsimModel off =
      read_osim(write_file("prescribed_off4.osim", v4_model({{"knee_speed", "<prescribed>false</prescribed>" + function}})));
  CHECK(off.prescribed.empty());
  // Locked and prescribed: the lock holds it, and the report says the function is unused.
  const OsimModel both = read_osim(
      write_file("both4.osim", v4_model({{"knee_speed", "<locked>true</locked><prescribed>true</prescribed>" + function}})));
  CHECK(both.prescribed.empty());
  CHECK(std::any_of(both.report.warnings.begin(), both.report.warnings.end(), [](const std::string& w) {
    return w.find("'knee_angle'") != std::string::npos && w.find("both locked and prescribed") != std::string::npos;
  }));
  // <prescribed>true</prescribed> without a function: refused at its line, naming the coordinate.
  const std::string bad = v4_model({{"knee_speed", "<prescribed>true</prescribed>"}});
  const std::string msg = error_of("prescribed_bad.osim", bad);
  CHECK(msg.find(":" + std::to_string(line_of(bad, "<prescribed>true")) + ":") != std::string::npos);
  CHECK(msg.find("coordinate 'knee_angle'") != std::string::npos);
  CHECK(msg.find("no function of time") != std::string::npos);
}

TEST_CASE("osim: joints connect to offset frames among the <components> of bodies and of the model", "[io][osim]") {
  using stance::body_fixed_xyz_rotation;
  // The knee's parent: a frame of the thigh's components (parent ".." = the thigh); its child: a frame
  // chained on a frame of the shank's components; the hip's parent: a model-level frame chained on
  // another model-level frame on ground.
  const std::string thigh =
      "<components><PhysicalOffsetFrame name=\"knee_site\"><socket_parent>..</socket_parent>"
      "<translation>0 -0.4 0</translation><orientation>0 0 0.1</orientation></PhysicalOffsetFrame>"
      "<PhysicalOffsetFrame name=\"unused\"><socket_parent>..</socket_parent></PhysicalOffsetFrame>"
      "<Marker name=\"knee_marker\"/></components>";
  const std::string shank =
      "<components><PhysicalOffsetFrame name=\"top\"><socket_parent>..</socket_parent>"
      "<translation>0 0.25 0</translation>"
      "<components><PhysicalOffsetFrame name=\"turned\"><socket_parent>..</socket_parent>"
      "<orientation>0 0 0.3</orientation></PhysicalOffsetFrame></components>"
      "</PhysicalOffsetFrame></components>";
  const std::string model =
      "<components><PhysicalOffsetFrame name=\"hip_base\"><socket_parent>/ground</socket_parent>"
      "<translation>0 1 0</translation></PhysicalOffsetFrame>"
      "<PhysicalOffsetFrame name=\"hip_site\"><socket_parent>/hip_base</socket_parent>"
      "<translation>0.1 0 0</translation><orientation>0 0.2 0</orientation></PhysicalOffsetFrame></components>";
  const OsimModel m = read_osim(write_file("components.osim", v4_model({{"thigh_components", thigh},
                                                                         {"shank_components", shank},
                                                                         {"model_components", model},
                                                                         {"knee_parent", "/bodyset/thigh/knee_site"},
                                                                         {"knee_child", "/bodyset/shank/top/turned"},
                                                                         {"hip_parent", "/hip_site"}})));
  const auto& hip = m.model.joints()[1];
  const auto& knee = m.model.joints()[2];
  CHECK((hip.X_PF().p - Eigen::Vector3d(0.1, 1.0, 0.0)).norm() < 1e-15);
  CHECK((hip.X_PF().R - body_fixed_xyz_rotation<double>(Eigen::Vector3d(0, 0.2, 0))).norm() < 1e-15);
  CHECK(hip.X_BM().is_identity());
  CHECK((knee.X_PF().p - Eigen::Vector3d(0.0, -0.4, 0.0)).norm() < 1e-15);
  CHECK((knee.X_PF().R - body_fixed_xyz_rotation<double>(Eigen::Vector3d(0, 0, 0.1))).norm() < 1e-15);
  CHECK((knee.X_BM().p - Eigen::Vector3d(0.0, 0.25, 0.0)).norm() < 1e-15);
  CHECK((knee.X_BM().R - body_fixed_xyz_rotation<double>(Eigen::Vector3d(0, 0, 0.3))).norm() < 1e-15);
  // The frame no joint uses and the marker are listed, not dropped.
  CHECK(count_skipped(m, "PhysicalOffsetFrame", "BodySet/thigh/components") == 1);
  CHECK(count_skipped(m, "Marker", "BodySet/thigh/components") == 1);
  CHECK(count_skipped(m, "PhysicalOffsetFrame", "components") == 0);  // both model-level frames are used
}

TEST_CASE("osim: a socket path that names no frame is refused, never guessed at by its last name",
          "[io][osim][errors]") {
  const std::string thigh =
      "<components><PhysicalOffsetFrame name=\"knee_site\"><socket_parent>..</socket_parent></PhysicalOffsetFrame>"
      "<Marker name=\"knee_marker\"/></components>";
  SECTION("a path whose last name is a body") {
    // The last name is the body 'shank', but the path is a component of the thigh that is not there.
    const std::string text = v4_model({{"thigh_components", thigh}, {"knee_parent", "/bodyset/thigh/shank"}});
    const std::string msg = error_of("last_name.osim", text);
    CHECK(msg.find(":" + std::to_string(line_of(text, "<socket_parent_frame>/bodyset/thigh/shank")) + ":") !=
          std::string::npos);
    CHECK(msg.find("joint 'knee'") != std::string::npos);
    CHECK(msg.find("'/bodyset/thigh/shank'") != std::string::npos);
  }
  SECTION("a frame that does not exist") {
    const std::string text = v4_model({{"thigh_components", thigh}, {"knee_parent", "/bodyset/thigh/knee_frame"}});
    const std::string msg = error_of("no_frame.osim", text);
    CHECK(msg.find(":" + std::to_string(line_of(text, "<socket_parent_frame>/bodyset/thigh/knee_frame")) + ":") !=
          std::string::npos);
    CHECK(msg.find("'/bodyset/thigh/knee_frame'") != std::string::npos);
  }
  SECTION("a component that is not a frame") {
    const std::string text = v4_model({{"thigh_components", thigh}, {"knee_parent", "/bodyset/thigh/knee_marker"}});
    const std::string msg = error_of("marker_frame.osim", text);
    CHECK(msg.find(":" + std::to_string(line_of(text, "<socket_parent_frame>/bodyset/thigh/knee_marker")) + ":") !=
          std::string::npos);
    CHECK(msg.find("is a <Marker>") != std::string::npos);
  }
  SECTION("a component frame whose parent is missing") {
    const std::string bad =
        "<components><PhysicalOffsetFrame name=\"knee_site\"><socket_parent>/bodyset/femur</socket_parent>"
        "</PhysicalOffsetFrame></components>";
    const std::string text = v4_model({{"thigh_components", bad}, {"knee_parent", "/bodyset/thigh/knee_site"}});
    const std::string msg = error_of("frame_parent.osim", text);
    CHECK(msg.find(":" + std::to_string(line_of(text, "<socket_parent>/bodyset/femur")) + ":") != std::string::npos);
    CHECK(msg.find("frame '/bodyset/thigh/knee_site'") != std::string::npos);
    CHECK(msg.find("'/bodyset/femur'") != std::string::npos);
  }
  SECTION("component frames in a cycle") {
    const std::string loop =
        "<components><PhysicalOffsetFrame name=\"a\"><socket_parent>/b</socket_parent></PhysicalOffsetFrame>\n"
        "<PhysicalOffsetFrame name=\"b\"><socket_parent>/a</socket_parent></PhysicalOffsetFrame></components>";
    const std::string text = v4_model({{"model_components", loop}, {"hip_parent", "/a"}});
    const std::string msg = error_of("frame_cycle.osim", text);
    CHECK(msg.find("returns to itself") != std::string::npos);
    CHECK(msg.find("frame '/a'") != std::string::npos);
    CHECK(msg.find(":" + std::to_string(line_of(text, "<socket_parent>/b")) + ":") != std::string::npos);
  }
  SECTION("two frames at one path") {
    const std::string twice =
        "<components><PhysicalOffsetFrame name=\"a\"><socket_parent>/ground</socket_parent></PhysicalOffsetFrame>\n"
        "<PhysicalOffsetFrame name=\"a\"><socket_parent>/ground</socket_parent></PhysicalOffsetFrame></components>";
    const std::string text = v4_model({{"model_components", twice}});
    const std::string msg = error_of("frame_twice.osim", text);
    CHECK(msg.find("a second frame at the path '/a'") != std::string::npos);
    CHECK(msg.find(":" + std::to_string(line_of(text, "\n<PhysicalOffsetFrame name=\"a\">") + 1) + ":") !=
          std::string::npos);
  }
  SECTION("a body among the model's components") {
    const std::string body = "<components><Body name=\"extra\"><mass>1</mass></Body></components>";
    const std::string text = v4_model({{"model_components", body}});
    const std::string msg = error_of("component_body.osim", text);
    CHECK(msg.find(":" + std::to_string(line_of(text, "<Body name=\"extra\">")) + ":") != std::string::npos);
    CHECK(msg.find("'extra'") != std::string::npos);
  }
}

TEST_CASE("osim: a 4.x body no joint connects hangs from ground by a FreeJoint, as OpenSim 4 does", "[io][osim]") {
  const std::string foot =
      "<Body name=\"foot\"><mass>1</mass><mass_center>0 0.1 0</mass_center><inertia>0.01 0.01 0.01 0 0 0</inertia></Body>\n";
  const std::string text = v4_model({{"extra_body", foot}});
  const OsimModel m = read_osim(write_file("free_body.osim", text));
  REQUIRE(m.model.num_bodies() == 4);
  const int b = m.model.body_index("foot");
  CHECK(b == 3);  // after the file's joints
  CHECK(m.model.body(b).parent == 0);
  const auto& joint = m.model.joints()[static_cast<std::size_t>(b)];
  CHECK(joint.name() == "free_foot");
  CHECK(joint.kind() == stance::JointKind::Free);
  CHECK(joint.X_PF().is_identity());
  CHECK(joint.X_BM().is_identity());
  REQUIRE(m.model.nq() == 8);
  for (int k = 0; k < 6; ++k) CHECK(m.model.coordinate(2 + k).name == "free_foot_coord_" + std::to_string(k));
  CHECK(m.model.total_mass() == 6.0);
  CHECK(m.default_speed.size() == 8);
  const std::string line = std::to_string(line_of(text, "<Body name=\"foot\">"));
  CHECK(std::any_of(m.report.warnings.begin(), m.report.warnings.end(), [&line](const std::string& w) {
    return w.find("body 'foot' (line " + line + ") is the child of no joint") != std::string::npos &&
           w.find("FreeJoint 'free_foot'") != std::string::npos;
  }));
  // tz translates the foot along ground Z; rz turns it about ground Z.
  Eigen::VectorXd q = Eigen::VectorXd::Zero(8);
  q(m.model.coordinate_index("free_foot_coord_5")) = 0.7;
  q(m.model.coordinate_index("free_foot_coord_2")) = 0.4;
  stance::Data<double> data(m.model);
  stance::forward_kinematics(m.model, data, q);
  CHECK((data.X_GB[3].p - Eigen::Vector3d(0, 0, 0.7)).norm() < 1e-15);
  CHECK((data.X_GB[3].R - stance::body_fixed_xyz_rotation<double>(Eigen::Vector3d(0, 0, 0.4))).norm() < 1e-15);

  // A jointless body that is the parent of another joint is the base of its subtree (Simbody's graph
  // maker prefers such a parent-only body as a new base body): the FreeJoint goes to it, the file's
  // joint stays as it is, after it in the tree.
  const std::string toe = "<Body name=\"toe\"><mass>0.5</mass><inertia>0.001 0.001 0.001 0 0 0</inertia></Body>\n";
  std::string tree = v4_model({{"extra_body", foot + toe}});
  tree.replace(tree.find("</objects></JointSet>"), 0,
               "<PinJoint name=\"mtp\"><socket_parent_frame>/bodyset/foot</socket_parent_frame>"
               "<socket_child_frame>/bodyset/toe</socket_child_frame>"
               "<coordinates><Coordinate name=\"mtp_angle\"/></coordinates></PinJoint>\n");
  const OsimModel t = read_osim(write_file("free_subtree.osim", tree));
  REQUIRE(t.model.num_bodies() == 5);
  CHECK(t.model.body(3).name == "foot");
  CHECK(t.model.joints()[3].name() == "free_foot");
  CHECK(t.model.body(4).name == "toe");
  CHECK(t.model.body(4).parent == 3);
  CHECK(t.model.joints()[4].name() == "mtp");
  CHECK(t.model.nq() == 9);
  CHECK(t.model.coordinate(8).name == "mtp_angle");
}

TEST_CASE("osim: Free, Ball, Gimbal, Planar, Universal and Weld joints as OpenSim defines them", "[io][osim]") {
  std::string bodies, joints;
  const std::vector<std::pair<std::string, std::vector<std::string>>> chain{
      {"FreeJoint", {"rx", "ry", "rz", "tx", "ty", "tz"}},
      {"BallJoint", {"b1", "b2", "b3"}},
      {"GimbalJoint", {"g1", "g2", "g3"}},
      {"PlanarJoint", {"p_rz", "p_tx", "p_ty"}},
      {"UniversalJoint", {"u1", "u2"}},
      {"WeldJoint", {}}};
  std::string parent = "/ground";
  for (std::size_t i = 0; i < chain.size(); ++i) {
    const std::string body = "b" + std::to_string(i);
    bodies += "<Body name=\"" + body + "\"><mass>1</mass><inertia>0.1 0.1 0.1 0 0 0</inertia></Body>\n";
    std::string coords;
    for (const std::string& c : chain[i].second) coords += "<Coordinate name=\"" + c + "\"/>";
    joints += "<" + chain[i].first + " name=\"j" + std::to_string(i) + "\"><socket_parent_frame>" + parent +
              "</socket_parent_frame><socket_child_frame>/bodyset/" + body + "</socket_child_frame><coordinates>" +
              coords + "</coordinates></" + chain[i].first + ">\n";
    parent = "/bodyset/" + body;
  }
  const std::string text =
      "<OpenSimDocument Version=\"40000\"><Model name=\"kinds\"><Ground name=\"ground\"/>\n"
      "<BodySet><objects>\n" +
      bodies + "</objects></BodySet>\n<JointSet><objects>\n" + joints +
      "</objects></JointSet></Model></OpenSimDocument>\n";
  const OsimModel m = read_osim(write_file("kinds.osim", text));
  using stance::JointKind;
  const std::vector<JointKind> expected{JointKind::Free,   JointKind::Ball,      JointKind::Ball,
                                        JointKind::Planar, JointKind::Universal, JointKind::Weld};
  REQUIRE(m.model.num_bodies() == 7);
  for (std::size_t i = 0; i < expected.size(); ++i) CHECK(m.model.joints()[i + 1].kind() == expected[i]);
  REQUIRE(m.model.nq() == 17);
  CHECK(m.model.coordinate(4).name == "ty");
  // Ball and Free have other speeds in OpenSim (angular velocity): said, once each.
  CHECK(m.report.warnings.size() == 2);
  // FreeJoint: ty translates along ground Y. PlanarJoint (rz, tx, ty), as Simbody's planar mobilizer:
  // X_FM = (Rz(rz), (tx, ty, 0)), the translation in the parent-side frame whatever rz is.
  Eigen::VectorXd q = Eigen::VectorXd::Zero(17);
  q(m.model.coordinate_index("ty")) = 1.0;
  q(m.model.coordinate_index("p_rz")) = std::acos(-1.0) / 2;
  q(m.model.coordinate_index("p_tx")) = 0.25;
  stance::Data<double> data(m.model);
  stance::forward_kinematics(m.model, data, q);
  CHECK((data.X_GB[1].p - Eigen::Vector3d(0, 1, 0)).norm() < 1e-15);
  CHECK((data.X_GB[4].p - Eigen::Vector3d(0.25, 1, 0)).norm() < 1e-15);
  CHECK((data.X_GB[4].R -
         stance::body_fixed_xyz_rotation<double>(Eigen::Vector3d(0, 0, q(m.model.coordinate_index("p_rz")))))
            .norm() < 1e-15);
}

TEST_CASE("osim: PolynomialFunction is highest power first, MultiplierFunction scales, couplers scale", "[io][osim]") {
  // translation1 = 2 q² + 0 q + 0.1 (OpenSim's order: highest power first), times 1.5.
  const std::string poly =
      "        <MultiplierFunction><function><PolynomialFunction><coefficients>2 0 0.1</coefficients>"
      "</PolynomialFunction></function><scale>1.5</scale></MultiplierFunction>\n";
  const std::string coupler =
      "<ConstraintSet><objects>\n"
      "<CoordinateCouplerConstraint name=\"c\"><isDisabled>false</isDisabled>\n"
      "  <coupled_coordinates_function><LinearFunction><coefficients>0.5 0.25</coefficients></LinearFunction>"
      "</coupled_coordinates_function>\n"
      "  <independent_coordinate_names>q1</independent_coordinate_names>\n"
      "  <dependent_coordinate_name>q2</dependent_coordinate_name><scale_factor>2</scale_factor>\n"
      "</CoordinateCouplerConstraint>\n"
      "<WeldConstraint name=\"w\"/>\n"
      "</objects></ConstraintSet>\n";
  const OsimModel m = read_osim(write_file("poly.osim", v2_model({{"function", poly}, {"constraints", coupler}})));
  stance::Data<double> data(m.model);
  stance::forward_kinematics(m.model, data, Eigen::Vector2d(0.0, 0.3));
  CHECK(data.X_PB[2].p.x() == Approx(1.5 * (2 * 0.09 + 0.1)).epsilon(1e-14));
  CHECK(m.model.gravity() == Eigen::Vector3d(0, -9.81, 0));
  CHECK(m.model.coordinate(0).range_min == -3.0);
  REQUIRE(m.couplers.size() == 1);
  CHECK(m.couplers[0].function(0.4) == Approx(2.0 * (0.5 * 0.4 + 0.25)).epsilon(1e-15));
  CHECK(count_skipped(m, "WeldConstraint", "ConstraintSet") == 1);  // listed, and warned about
  CHECK(std::any_of(m.report.warnings.begin(), m.report.warnings.end(),
                    [](const std::string& w) { return w.find("'w' (WeldConstraint") != std::string::npos; }));
}

TEST_CASE("osim: a property an object leaves out comes from <defaults>, as in OpenSim", "[io][osim]") {
  const std::string defaults =
      "<defaults><Coordinate><range>-1 1</range><clamped>true</clamped></Coordinate>"
      "<CustomJoint><location_in_parent>0 0.5 0</location_in_parent></CustomJoint>"
      "<Thelen2003Muscle name=\"default\"/></defaults>";
  const OsimModel m = read_osim(write_file("defaults.osim", v2_model({{"defaults", defaults}})));
  const auto& q1 = m.model.coordinate(m.model.coordinate_index("q1"));
  const auto& q2 = m.model.coordinate(m.model.coordinate_index("q2"));
  CHECK(q1.range_min == -3.0);  // its own
  CHECK(q2.range_min == -1.0);  // the default Coordinate's
  CHECK(q2.range_max == 1.0);
  CHECK(m.model.joints()[2].X_PF().p == Eigen::Vector3d(0, 0.5, 0));  // the default CustomJoint's
  CHECK(m.model.joints()[1].X_PF().p == Eigen::Vector3d(0, 1, 0));    // a PinJoint: its own
  CHECK(std::any_of(m.report.warnings.begin(), m.report.warnings.end(),
                    [](const std::string& w) { return w.find("2 coordinate(s) are clamped") != std::string::npos; }));
  CHECK(count_skipped(m, "Thelen2003Muscle", "defaults") == 1);
}

// ---- bad input ------------------------------------------------------------------------------------

TEST_CASE("osim: malformed XML is reported at its line", "[io][osim][errors]") {
  std::string broken = v2_model();
  broken.replace(broken.find("</Body>\n<Body name=\"lower\">"), 7, "</Bodie>");
  const std::string msg = error_of("malformed.osim", broken);
  CHECK(msg.find("malformed.osim:" + std::to_string(line_of(broken, "</Bodie>")) + ":") != std::string::npos);
  CHECK(msg.find("malformed XML") != std::string::npos);
  // Line numbers stay right in a file with Windows line ends.
  std::string crlf;
  for (char c : broken) crlf += c == '\n' ? std::string("\r\n") : std::string(1, c);
  const std::string msg2 = error_of("malformed_crlf.osim", crlf);
  CHECK(msg2.find("malformed_crlf.osim:" + std::to_string(line_of(broken, "</Bodie>")) + ":") != std::string::npos);
}

TEST_CASE("osim: a missing parent body names the joint and the line", "[io][osim][errors]") {
  const std::string text = v2_model({{"lower_parent", "femur"}});
  const std::string msg = error_of("no_parent.osim", text);
  CHECK(msg.find("no_parent.osim:" + std::to_string(line_of(text, "<parent_body>femur")) + ":") != std::string::npos);
  CHECK(msg.find("joint 'slide'") != std::string::npos);
  CHECK(msg.find("'femur'") != std::string::npos);
  // 4.x: a parent frame that is no body, no ground and no frame of the joint.
  const std::string v4 = v4_model({{"knee_parent", "/bodyset/femur"}});
  const std::string msg4 = error_of("no_parent4.osim", v4);
  CHECK(msg4.find(":" + std::to_string(line_of(v4, "<socket_parent_frame>/bodyset/femur")) + ":") != std::string::npos);
  CHECK(msg4.find("joint 'knee'") != std::string::npos);
}

TEST_CASE("osim: a spline whose x and y differ in length is refused at its line", "[io][osim][errors]") {
  const std::string spline = "        <SimmSpline><x>0 1 2</x><y>0 1</y></SimmSpline>\n";
  const std::string text = v2_model({{"function", spline}});
  const std::string msg = error_of("spline.osim", text);
  CHECK(msg.find("spline.osim:" + std::to_string(line_of(text, "<SimmSpline>")) + ":") != std::string::npos);
  CHECK(msg.find("3 x values but 2 y values") != std::string::npos);
  CHECK(msg.find("joint 'slide', axis translation1") != std::string::npos);
}

TEST_CASE("osim: an unknown function kind is named, with the joint and the axis", "[io][osim][errors]") {
  const std::string step = "        <StepFunction><start_time>0</start_time></StepFunction>\n";
  const std::string text = v2_model({{"function", step}});
  const std::string msg = error_of("step.osim", text);
  CHECK(msg.find("step.osim:" + std::to_string(line_of(text, "<StepFunction>")) + ":") != std::string::npos);
  CHECK(msg.find("'StepFunction'") != std::string::npos);
  CHECK(msg.find("joint 'slide', axis translation1") != std::string::npos);
}

TEST_CASE("osim: a mass that is not a number is refused at its line", "[io][osim][errors]") {
  const std::string text = v2_model({{"upper_mass", "2.5kg"}});
  const std::string msg = error_of("mass.osim", text);
  CHECK(msg.find("mass.osim:" + std::to_string(line_of(text, "<mass>2.5kg")) + ":") != std::string::npos);
  CHECK(msg.find("body 'upper'") != std::string::npos);
  CHECK(msg.find("'2.5kg'") != std::string::npos);
}

TEST_CASE("osim: other refusals name the file, the line and the culprit", "[io][osim][errors]") {
  SECTION("a file that does not exist") {
    const std::string path = (scratch_dir() / "missing.osim").string();
    CHECK_THROWS_WITH(read_osim(path), Catch::Contains(path) && Catch::Contains("cannot open"));
  }
  SECTION("a cycle of joints") {
    // upper hangs from lower and lower from upper: neither reaches ground.
    const std::string text = v2_model({{"upper_parent", "lower"}});
    const std::string msg = error_of("cycle.osim", text);
    CHECK(msg.find(":" + std::to_string(line_of(text, "<PinJoint name=\"hinge\">")) + ":") != std::string::npos);
    CHECK(msg.find("cycle") != std::string::npos);
  }
  SECTION("an unsupported joint kind") {
    const std::string text = v2_model({{"upper_kind", "EllipsoidJoint"}});
    const std::string msg = error_of("ellipsoid.osim", text);
    CHECK(msg.find(":" + std::to_string(line_of(text, "<EllipsoidJoint")) + ":") != std::string::npos);
    CHECK(msg.find("'EllipsoidJoint'") != std::string::npos);
  }
  SECTION("a joint with the wrong number of coordinates") {
    const std::string text = v2_model({{"upper_kind", "UniversalJoint"}});
    const std::string msg = error_of("universal.osim", text);
    CHECK(msg.find("joint 'hinge'") != std::string::npos);
    CHECK(msg.find("2 coordinate(s), the file gives 1") != std::string::npos);
  }
  SECTION("a duplicate body") {
    std::string text = v2_model();
    text.replace(text.find("<Body name=\"lower\">"), 19, "<Body name=\"upper\">");
    const std::string msg = error_of("duplicate.osim", text);
    CHECK(msg.find(":" + std::to_string(line_of(text, "<Body name=\"upper\">\n  <mass>1.5")) + ":") !=
          std::string::npos);
    CHECK(msg.find("duplicate body name 'upper'") != std::string::npos);
  }
  SECTION("no Version") {
    std::string text = v2_model();
    text.replace(text.find(" Version=\"20302\""), 16, "");
    CHECK(error_of("noversion.osim", text).find("Version") != std::string::npos);
  }
  SECTION("a reversed 2.x joint") {
    std::string text = v2_model();
    text.replace(text.find("<location_in_parent>"), 0, "<reverse>true</reverse>");
    const std::string msg = error_of("reverse.osim", text);
    CHECK(msg.find(":" + std::to_string(line_of(text, "<reverse>")) + ":") != std::string::npos);
  }
  SECTION("a massless 4.x body without a joint") {
    const std::string text = v4_model({{"extra_body", "<Body name=\"foot\"><mass>0</mass></Body>\n"}});
    const std::string msg = error_of("orphan.osim", text);
    CHECK(msg.find(":" + std::to_string(line_of(text, "<Body name=\"foot\">")) + ":") != std::string::npos);
    CHECK(msg.find("body 'foot' has no joint") != std::string::npos);
    CHECK(msg.find("no mass") != std::string::npos);
  }
  SECTION("a 4.x body without a joint whose FreeJoint's name is taken") {
    std::string text = v4_model({{"extra_body", "<Body name=\"foot\"><mass>1</mass></Body>\n"}});
    text.replace(text.find("<SliderJoint name=\"hip\">"), 25, "<SliderJoint name=\"free_foot\">");
    const std::string msg = error_of("orphan_name.osim", text);
    CHECK(msg.find(":" + std::to_string(line_of(text, "<Body name=\"foot\">")) + ":") != std::string::npos);
    CHECK(msg.find("FreeJoint 'free_foot'") != std::string::npos);
  }
  SECTION("a 4.x joint whose child is ground") {
    const std::string text = v4_model({{"hip_child", "/ground"}});
    const std::string msg = error_of("child_ground.osim", text);
    CHECK(msg.find("joint 'hip'") != std::string::npos);
    CHECK(msg.find(":" + std::to_string(line_of(text, "<socket_child_frame>/ground")) + ":") != std::string::npos);
  }
  SECTION("a range that is not two numbers") {
    std::string text = v2_model();
    text.replace(text.find("<range>-3 3</range>"), 19, "<range>-3</range>");
    const std::string msg = error_of("range.osim", text);
    CHECK(msg.find(":" + std::to_string(line_of(text, "<range>-3</range>")) + ":") != std::string::npos);
    CHECK(msg.find("coordinate 'q1'") != std::string::npos);
  }
}

// ---- the Rajagopal toes: an inertia that breaks the triangle inequality ----------------------------

namespace {

/// The six <inertia> numbers of a body of a 4.x file, read with pugixml.
std::array<double, 6> file_inertia(const std::string& path, const std::string& body) {
  pugi::xml_document doc;
  REQUIRE(doc.load_file(path.c_str()));
  const std::string query = "/OpenSimDocument/Model/BodySet/objects/Body[@name='" + body + "']/inertia";
  const pugi::xpath_node n = doc.select_node(query.c_str());
  REQUIRE(n);
  std::istringstream in(n.node().child_value());
  std::array<double, 6> v{};
  for (double& x : v) REQUIRE(in >> x);
  return v;
}

Eigen::Matrix3d matrix_of(const std::array<double, 6>& v) {
  Eigen::Matrix3d I;
  I << v[0], v[3], v[4], v[3], v[1], v[5], v[4], v[5], v[2];
  return I;
}

}  // namespace

TEST_CASE("osim: the Rajagopal toes' inertia: each policy, reported with the file's and the used values",
          "[io][osim]") {
  using stance::io::NonphysicalInertia;
  using stance::io::OsimOptions;
  const std::string text = file_text(kRajagopal30516);
  const std::array<double, 6> toes = file_inertia(kRajagopal30516, "toes_r");
  // The file's toes: a diagonal inertia whose moments break a + b ≥ c (PROVENANCE, osim.hpp).
  REQUIRE(toes[0] + toes[1] < toes[2]);
  REQUIRE(toes[3] == 0.0);

  SECTION("nearest (the default): a + d, b + d, c − d, d = (c − a − b)/3; the rest of the model as read") {
    const OsimModel m = read_osim(kRajagopal30516);
    REQUIRE(m.report.inertia_changes.size() == 2);
    const auto& c = m.report.inertia_changes[0];
    CHECK(c.body == "toes_r");
    CHECK(c.line == line_of(text, "<Body name=\"toes_r\">"));
    CHECK(c.policy == NonphysicalInertia::Nearest);
    CHECK(c.file == toes);
    const double d = (toes[2] - toes[0] - toes[1]) / 3.0;
    CHECK(c.used[0] == Approx(toes[0] + d).epsilon(1e-12));
    CHECK(c.used[1] == Approx(toes[1] + d).epsilon(1e-12));
    CHECK(c.used[2] == Approx(toes[2] - d).epsilon(1e-12));
    CHECK(std::abs(c.used[3]) + std::abs(c.used[4]) + std::abs(c.used[5]) < 1e-18);
    CHECK((m.model.body(m.model.body_index("toes_r")).I_Bcm_B - matrix_of(c.used)).norm() == 0.0);
    CHECK(m.report.inertia_changes[1].body == "toes_l");
    // The report line names the body, its line, the file's values (all digits) and the values used.
    const std::string line = "body 'toes_r' (line " + std::to_string(c.line) + ")";
    CHECK(std::any_of(m.report.warnings.begin(), m.report.warnings.end(), [&](const std::string& w) {
      return w.find(line) != std::string::npos && w.find("0.00012086698335503426") != std::string::npos &&
             w.find("policy nearest") != std::string::npos &&
             w.find(stance::io::detail::osim::six_text(c.used)) != std::string::npos;
    }));
    CHECK(m.report.summary().find(line) != std::string::npos);
    // Only the toes change: the other bodies' inertias are the file's numbers.
    const int calcn = m.model.body_index("calcn_r");
    CHECK(m.model.body(calcn).I_Bcm_B == matrix_of(file_inertia(kRajagopal30516, "calcn_r")));
  }

  SECTION("sphere: OpenSim's fallback when Simbody refuses an inertia") {
    OsimOptions options;
    options.nonphysical_inertia = NonphysicalInertia::Sphere;
    for (const std::string& path : {kRajagopal30516, kRajagopal30000}) {
      INFO(path);
      const OsimModel m = read_osim(path, options);
      REQUIRE(m.report.inertia_changes.size() == 2);
      const auto& c = m.report.inertia_changes[0];
      CHECK(c.policy == NonphysicalInertia::Sphere);
      const double moment = std::sqrt(c.file[0] * c.file[0] + c.file[1] * c.file[1] + c.file[2] * c.file[2]) /
                            std::sqrt(3.0);
      CHECK(c.used == std::array<double, 6>{moment, moment, moment, 0.0, 0.0, 0.0});
      CHECK(m.model.body(m.model.body_index("toes_r")).I_Bcm_B == moment * Eigen::Matrix3d::Identity());
      CHECK(std::any_of(m.report.warnings.begin(), m.report.warnings.end(),
                        [](const std::string& w) { return w.find("policy sphere") != std::string::npos; }));
    }
  }

  SECTION("reject: a FileError at the body, with the file's values") {
    OsimOptions options;
    options.nonphysical_inertia = NonphysicalInertia::Reject;
    try {
      read_osim(kRajagopal30516, options);
      FAIL("no FileError");
    } catch (const stance::io::FileError& e) {
      const std::string msg = e.what();
      CHECK(msg.find(kRajagopal30516 + ":" + std::to_string(line_of(text, "<Body name=\"toes_r\">")) + ":") !=
            std::string::npos);
      CHECK(msg.find("body 'toes_r'") != std::string::npos);
      CHECK(msg.find("0.00012086698335503426 0.00024173396671006852 0.0012086698335503426") != std::string::npos);
      CHECK(msg.find("triangle inequality") != std::string::npos);
    }
    // A physical model is not affected by the policy.
    CHECK(read_osim(kGait10dof, options).report.inertia_changes.empty());
  }
}
