// Readers of OpenSim XML sets: ExternalLoads, ControlSet, actuator ForceSets, AnalyzeTool/IAA setups.
// Expectations come from the bundled files themselves (text scans, values copied from the XML) and
// from their PROVENANCE.md, not from the readers' output.

#include "support/data_files.hpp"

#include <catch2/catch.hpp>

#include "stance/io/osim.hpp"

#include "stance/io/actuators.hpp"
#include "stance/io/analyze_setup.hpp"
#include "stance/io/controls.hpp"
#include "stance/io/external_loads.hpp"
#include "stance/io/storage.hpp"
#include "stance/model/model.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <optional>
#include <random>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace stance;
using namespace stance::io;

using stance::testing::contains;
using stance::testing::file_text;
using stance::testing::kData;
using stance::testing::line_of;

namespace {

const std::string kRun = kData + "/running_hamner2010_subject02_iaa/";

std::size_t count_of(const std::string& text, const std::string& needle) {
  std::size_t n = 0;
  for (std::size_t p = text.find(needle); p != std::string::npos; p = text.find(needle, p + needle.size())) ++n;
  return n;
}

/// Every `name="…"` of elements `<kind name="…">` in file order, by a regular-expression scan.
std::vector<std::string> names_of(const std::string& text, const std::string& kind) {
  std::vector<std::string> out;
  const std::regex re("<" + kind + R"re(\s+name="([^"]*)")re");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), re); it != std::sregex_iterator(); ++it)
    out.push_back((*it)[1]);
  return out;
}

/// Runs `f`, which must throw a FileError, and returns it.
std::optional<FileError> file_error_if_any(const std::function<void()>& f) {
  try {
    f();
  } catch (const FileError& e) {
    return e;
  }
  return std::nullopt;
}

/// A scratch folder for malformed files, removed at the end of the test.
struct TempDir {
  fs::path path;
  TempDir() {
    std::random_device rd;
    path = fs::temp_directory_path() / ("stance_xml_sets_" + std::to_string(rd()) + std::to_string(rd()));
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  std::string write(const std::string& name, const std::string& text) const {
    const std::string p = (path / name).string();
    std::ofstream(p, std::ios::binary) << text;
    return p;
  }
};

/// A small model with named bodies (each on a pin joint from ground) for the model checks.
Model<double> tiny_model(const std::vector<std::string>& bodies, const std::vector<std::string>& coordinates) {
  ModelBuilder<double> b("tiny");
  for (std::size_t i = 0; i < bodies.size(); ++i)
    b.add_body(bodies[i], "ground", Joint<double>::pin(bodies[i] + "_pin", coordinates.at(i)),
               MassProperties<double>::from_moments(1.0, Eigen::Vector3d::Zero(), 0.1, 0.1, 0.1));
  return b.build();
}

}  // namespace

// ---------------------------------------------------------------------------------------------------
// ExternalLoads
// ---------------------------------------------------------------------------------------------------

TEST_CASE("every ExternalLoads file in data/ parses and resolves against its data file", "[io][xml][external_loads]") {
  // Which files are ExternalLoads documents, found by a text scan of every .xml in data/.
  std::set<std::string> found;
  for (const auto& entry : fs::recursive_directory_iterator(kData)) {
    if (entry.path().extension() != ".xml") continue;
    if (contains(file_text(entry.path().string()), "<ExternalLoads")) found.insert(entry.path().filename().string());
  }
  // The five variants the data's PROVENANCE files list (4.x, 3.x, 2.x).
  const std::set<std::string> expected = {"subject02_grf_HiFreq.xml", "External_Loads.xml", "externalLoads_run.xml",
                                          "subject01_walk1_grf.xml", "subject01_walk_grf.xml"};
  CHECK(found == expected);

  for (const auto& entry : fs::recursive_directory_iterator(kData)) {
    if (entry.path().extension() != ".xml" || found.count(entry.path().filename().string()) == 0) continue;
    const std::string path = entry.path().string();
    const std::string text = file_text(path);
    INFO(path);
    const ExternalLoads loads = read_external_loads(path);
    // Two feet in every file: one ExternalForce element each.
    REQUIRE(loads.forces.size() == count_of(text, "<ExternalForce "));
    REQUIRE(loads.forces.size() == 2);
    CHECK(loads.forces[0].applied_to_body == "calcn_r");
    CHECK(loads.forces[1].applied_to_body == "calcn_l");
    REQUIRE(fs::exists(loads.datafile));
    CHECK(fs::path(loads.datafile).parent_path() == entry.path().parent_path());
    const Table table = read_storage(loads.datafile);
    for (const ExternalForceSpec& f : loads.forces) {
      INFO(f.name);
      CHECK(f.force_in_ground);
      CHECK(f.point_in_ground);
      CHECK(f.applies_force);
      CHECK(f.line == line_of(text, "<ExternalForce name=\"" + f.name + "\""));
      const ExternalForceColumns c = resolve_columns(f, table);
      std::set<Eigen::Index> distinct;
      const char* axes = "xyz";
      for (int k = 0; k < 3; ++k) {
        CHECK(table.labels[static_cast<std::size_t>(c.force[k])] == f.force_identifier + axes[k]);
        CHECK(table.labels[static_cast<std::size_t>(c.point[k])] == f.point_identifier + axes[k]);
        CHECK(table.labels[static_cast<std::size_t>(c.torque[k])] == f.torque_identifier + axes[k]);
        distinct.insert({c.force[k], c.point[k], c.torque[k]});
      }
      CHECK(distinct.size() == 9);
    }
  }
}

TEST_CASE("the Hamner HiFreq ExternalLoads: calcn_r and calcn_l, 600 Hz data", "[io][xml][external_loads]") {
  const ExternalLoads loads = read_external_loads(kRun + "subject02_grf_HiFreq.xml");
  CHECK(loads.version == 40000);
  CHECK(loads.name == "RunningGRFs");
  REQUIRE(loads.forces.size() == 2);
  const ExternalForceSpec& r = loads.forces[0];
  const ExternalForceSpec& l = loads.forces[1];
  CHECK(r.name == "ExternalForce_1");
  CHECK(r.applied_to_body == "calcn_r");
  CHECK(r.force_identifier == "ground_force_v");
  CHECK(r.point_identifier == "ground_force_p");
  CHECK(r.torque_identifier == "ground_torque_");
  CHECK(r.force_expressed_in_body == "ground");
  CHECK(r.point_expressed_in_body == "ground");
  CHECK(r.data_source_name == "Unassigned");
  CHECK(l.applied_to_body == "calcn_l");
  CHECK(l.force_identifier == "1_ground_force_v");
  CHECK(l.point_identifier == "1_ground_force_p");
  CHECK(l.torque_identifier == "1_ground_torque_");
  CHECK(r.line == 5);  // the file's fifth line opens ExternalForce_1
  CHECK(fs::path(loads.datafile).filename() == "subject02_grf_HiFreq.mot");
  CHECK_FALSE(loads.lowpass_cutoff_frequency_for_load_kinematics.has_value());

  // PROVENANCE: 0.70–1.43 s at 600 Hz.
  const Table t = read_storage(loads.datafile);
  CHECK(t.time.front() == Approx(0.70));
  CHECK(t.time.back() == Approx(1.43));
  const ExternalForceColumns cr = resolve_columns(r, t);
  const ExternalForceColumns cl = resolve_columns(l, t);
  CHECK(cr.has_force());
  CHECK(cr.has_point());
  CHECK(cr.has_torque());
  CHECK(t.labels[static_cast<std::size_t>(cr.force[1])] == "ground_force_vy");
  CHECK(t.labels[static_cast<std::size_t>(cl.torque[1])] == "1_ground_torque_y");
  // PROVENANCE: peak vertical force ≈ 1548 N, over both feet.
  const double peak = std::max(t.values.col(cr.force[1]).maxCoeff(), t.values.col(cl.force[1]).maxCoeff());
  CHECK(peak == Approx(1548).epsilon(0.01));
}

TEST_CASE("the 2.x walking ExternalLoads: padded values, defaults after the objects", "[io][xml][external_loads]") {
  const std::string path = kData + "/walking_gait2392_subject01/subject01_walk1_grf.xml";
  const ExternalLoads loads = read_external_loads(path);
  CHECK(loads.version == 20302);
  REQUIRE(loads.forces.size() == 2);
  CHECK(loads.forces[0].applied_to_body == "calcn_r");  // written "<applied_to_body> calcn_r </applied_to_body>"
  CHECK(loads.forces[1].force_identifier == "1_ground_force_v");
  CHECK(loads.forces[1].torque_identifier == "1_ground_torque_");
  CHECK(loads.forces[0].applies_force);  // <isDisabled> false </isDisabled>
  const Table t = read_storage(loads.datafile);
  CHECK(t.rows() == 1501);  // PROVENANCE: 600 Hz, 0–2.5 s, 1501 rows
  for (const ExternalForceSpec& f : loads.forces) {
    const ExternalForceColumns c = resolve_columns(f, t);
    CHECK(c.has_torque());
  }

  // The Rajagopal 3.x file gives a load-kinematics cut-off of 15 Hz and an empty kinematics file.
  const ExternalLoads run = read_external_loads(kData + "/running_rajagopal2016_subject01/externalLoads_run.xml");
  REQUIRE(run.lowpass_cutoff_frequency_for_load_kinematics.has_value());
  CHECK(*run.lowpass_cutoff_frequency_for_load_kinematics == 15.0);
  CHECK(run.model_kinematics_file.empty());
  CHECK(run.forces[0].force_identifier == "R_ground_force_v");
  CHECK(run.forces[1].torque_identifier == "L_ground_torque_");
}

TEST_CASE("ExternalLoads: identifier resolution follows OpenSim's prefix rule", "[io][xml][external_loads]") {
  TempDir dir;
  const std::string xml = dir.write("loads.xml", R"(<?xml version="1.0" encoding="UTF-8" ?>
<OpenSimDocument Version="40000">
  <ExternalLoads name="t">
    <objects>
      <ExternalForce name="no_torque">
        <applied_to_body>/bodyset/foot</applied_to_body>
        <force_expressed_in_body>ground</force_expressed_in_body>
        <point_expressed_in_body>shank</point_expressed_in_body>
        <force_identifier>F</force_identifier>
        <point_identifier>P</point_identifier>
      </ExternalForce>
      <ExternalForce name="numbered">
        <applied_to_body>foot</applied_to_body>
        <force_identifier>G</force_identifier>
      </ExternalForce>
    </objects>
    <datafile>data.sto</datafile>
  </ExternalLoads>
</OpenSimDocument>
)");
  // Columns out of x/y/z order, and a force whose components are numbered rather than x/y/z.
  dir.write("data.sto", "data\nversion=1\nnRows=2\nnColumns=10\ninDegrees=no\nendheader\n"
                        "time\tFz\tFx\tFy\tPx\tPy\tPz\tG1\tG2\tG3\n"
                        "0\t3\t1\t2\t4\t5\t6\t7\t8\t9\n"
                        "1\t3\t1\t2\t4\t5\t6\t7\t8\t9\n");
  const ExternalLoads loads = read_external_loads(xml);
  REQUIRE(loads.forces.size() == 2);
  const ExternalForceSpec& f = loads.forces[0];
  CHECK(f.applied_to_body == "foot");  // the 4.x path is reduced to the body name
  CHECK(f.force_in_ground);
  CHECK_FALSE(f.point_in_ground);  // flagged: stance's engine rejects a point expressed in a body
  CHECK_FALSE(f.has_torque());
  CHECK(loads.datafile == (dir.path / "data.sto").lexically_normal().string());
  const Table t = read_storage(loads.datafile);
  const ExternalForceColumns c = resolve_columns(f, t);
  CHECK(t.labels[static_cast<std::size_t>(c.force[0])] == "Fx");
  CHECK(t.labels[static_cast<std::size_t>(c.force[1])] == "Fy");
  CHECK(t.labels[static_cast<std::size_t>(c.force[2])] == "Fz");
  CHECK(c.torque[0] == -1);
  CHECK(c.torque[2] == -1);
  CHECK_FALSE(c.has_torque());
  // Without x/y/z suffixes OpenSim takes the three columns in file order.
  const ExternalForceColumns g = resolve_columns(loads.forces[1], t);
  CHECK(t.labels[static_cast<std::size_t>(g.force[0])] == "G1");
  CHECK(t.labels[static_cast<std::size_t>(g.force[2])] == "G3");
  CHECK_FALSE(g.has_point());

  // The body-expressed point names a body the model must have.
  const auto e = file_error_if_any([&] { check_bodies(loads, tiny_model({"foot"}, {"q"})); });
  REQUIRE(e);
  CHECK(contains(e->what(), "loads.xml:5:"));
  CHECK(contains(e->what(), "'shank'"));
  CHECK_NOTHROW(check_bodies(loads, tiny_model({"foot", "shank"}, {"q1", "q2"})));
}

// ---------------------------------------------------------------------------------------------------
// Controls
// ---------------------------------------------------------------------------------------------------

TEST_CASE("pendulum controls: Torq1 = 0.75 and Torq2 = 0.5 at any time", "[io][xml][controls]") {
  const ControlSet set = read_controls(kRun + "pendulum_controls.xml");
  REQUIRE(set.controls.size() == 2);
  const ControlLinear& t1 = set.find("Torq1");
  const ControlLinear& t2 = set.find("Torq2");
  CHECK(t1.actuator == "Torq1");
  CHECK(t2.t.size() == 3);
  for (const double time : {-1.0, 0.0, 0.0008, 0.0015969, 0.5, 1.0, 2.0, 3.0}) {
    INFO(time);
    CHECK(t1.value(time) == Approx(0.75).margin(1e-15));
    CHECK(t2.value(time) == Approx(0.5).margin(1e-15));
  }
  CHECK(set.try_find("Torq3") == nullptr);
  const auto e = file_error_if_any([&] { set.find("Torq3"); });
  REQUIRE(e);
  CHECK(contains(e->what(), "pendulum_controls.xml"));
  CHECK(contains(e->what(), "Torq3"));
}

TEST_CASE("CMC controls: one control per muscle and CMC actuator, node values", "[io][xml][controls]") {
  const std::string path = kRun + "subject02_running_CMC_controls.xml";
  const ControlSet set = read_controls(path);

  // Independent count: the model's muscles and the CMC actuator file's actuators, by text scans.
  const std::string model = file_text(kRun + "subject02_running_RRA_cycle02_sim02_07_v232.osim");
  const std::string actuators = file_text(kRun + "gait2392_CMC_Actuators_232.xml");
  std::vector<std::string> names = names_of(model, "Thelen2003Muscle");
  REQUIRE(names.size() == 92);
  for (const char* kind : {"PointActuator", "TorqueActuator", "CoordinateActuator"})
    for (const std::string& n : names_of(actuators, kind)) names.push_back(n);
  REQUIRE(names.size() == 92 + 29);
  CHECK(set.controls.size() == names.size());
  CHECK(set.controls.size() == count_of(file_text(path), "<ControlLinear "));
  for (const std::string& n : names) {
    INFO(n);
    const ControlLinear* c = set.try_find(n);
    REQUIRE(c != nullptr);
    CHECK(c->name == n + ".excitation");
    CHECK(c->actuator == n);
  }

  // Values copied from the file: glut_med1_r (use_steps true, extrapolate false).
  const ControlLinear& glut = set.find("glut_med1_r");
  CHECK(glut.use_steps);
  CHECK_FALSE(glut.extrapolate);
  CHECK(glut.value(0.73) == 0.02);
  CHECK(glut.value(0.74) == 0.01);
  CHECK(glut.value(0.83) == 0.34699660288441553);
  CHECK(glut.value(0.825) == 0.34699660288441553);  // steps: the later node's value on (t_i, t_i+1]
  CHECK(glut.value(0.735) == 0.01);
  CHECK(glut.value(0.5) == 0.02);  // before the first node: its value
  // FX (use_steps false): linear between nodes.
  const ControlLinear& fx = set.find("FX");
  CHECK_FALSE(fx.use_steps);
  CHECK(fx.value(0.735) == Approx((0.01279940505666521400 + 0.01862604100359754900) / 2).epsilon(1e-13));
  CHECK(fx.value(0.5) == 0.01279940505666521400);  // extrapolate false: the first value holds

  // At every node time, every control gives the node's value.
  for (const ControlLinear& c : set.controls)
    for (std::size_t i = 0; i < c.t.size(); ++i) {
      INFO(c.name << " node " << i);
      REQUIRE(c.value(c.t[i]) == c.x[i]);
    }
}

TEST_CASE("ControlLinear semantics: steps hold the later node, extrapolation", "[io][xml][controls]") {
  TempDir dir;
  const auto control = [](const char* name, const char* steps, const char* extrapolate) {
    return std::string("<ControlLinear name=\"") + name + "\"><use_steps>" + steps + "</use_steps><extrapolate>" +
           extrapolate +
           "</extrapolate><x_nodes>"
           "<ControlLinearNode><t>0</t><value>1</value></ControlLinearNode>"
           "<ControlLinearNode><t>1</t><value>2</value></ControlLinearNode>"
           "<ControlLinearNode><t>2</t><value>4</value></ControlLinearNode>"
           "</x_nodes></ControlLinear>\n";
  };
  const std::string path = dir.write(
      "c.xml", "<ControlSet name=\"s\"><objects>\n" + control("steps", "true", "true") +
                   control("linear", "false", "true") + control("held", "false", "false") +
                   "<ControlLinear name=\"one.excitation\"><x_nodes><ControlLinearNode><t>5</t><value>7</value>"
                   "</ControlLinearNode></x_nodes></ControlLinear>\n</objects></ControlSet>\n");
  const ControlSet set = read_controls(path);
  REQUIRE(set.controls.size() == 4);

  const ControlLinear& s = set.find("steps");
  CHECK(s.value(-1.0) == 1.0);  // steps never extrapolate
  CHECK(s.value(0.0) == 1.0);
  CHECK(s.value(1e-9) == 2.0);  // (t0, t1] holds x1
  CHECK(s.value(0.5) == 2.0);
  CHECK(s.value(1.0) == 2.0);
  CHECK(s.value(1.0 + 1e-9) == 4.0);
  CHECK(s.value(2.0) == 4.0);
  CHECK(s.value(3.0) == 4.0);

  const ControlLinear& l = set.find("linear");
  CHECK(l.value(0.5) == Approx(1.5));
  CHECK(l.value(1.5) == Approx(3.0));
  CHECK(l.value(-1.0) == Approx(0.0));  // the line through the first two nodes
  CHECK(l.value(3.0) == Approx(6.0));   // the line through the last two nodes

  const ControlLinear& h = set.find("held");
  CHECK(h.value(-1.0) == 1.0);
  CHECK(h.value(3.0) == 4.0);
  CHECK(h.value(0.25) == Approx(1.25));

  // Defaults: extrapolate true, steps false; a single node holds everywhere; ".excitation" matched.
  const ControlLinear& one = set.find("one");
  CHECK(one.extrapolate);
  CHECK_FALSE(one.use_steps);
  CHECK(one.value(-10.0) == 7.0);
  CHECK(one.value(10.0) == 7.0);
  CHECK_THROWS_AS(one.value(std::nan("")), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------------
// Actuators
// ---------------------------------------------------------------------------------------------------

TEST_CASE("CMC actuator files: counts, names, order, optimal forces", "[io][xml][actuators]") {
  const std::string path = kRun + "gait2392_CMC_Actuators_232.xml";
  const std::string text = file_text(path);
  const ActuatorSet set = read_actuators(path);
  CHECK(set.name == "gait2392_CMC");
  REQUIRE(set.actuators.size() == count_of(text, "<PointActuator name=") + count_of(text, "<TorqueActuator name=") +
                                      count_of(text, "<CoordinateActuator name="));
  REQUIRE(set.actuators.size() == 29);
  CHECK(set.skipped.empty());
  // PROVENANCE: the residuals FX FY FZ MX MY MZ come first.
  const std::vector<std::string> first = {"FX", "FY", "FZ", "MX", "MY", "MZ"};
  for (std::size_t i = 0; i < first.size(); ++i) CHECK(set.actuators[i].name == first[i]);
  CHECK(set.actuators[0].kind == ActuatorKind::Point);
  CHECK(set.actuators[3].kind == ActuatorKind::Torque);
  CHECK(set.actuators[6].kind == ActuatorKind::Coordinate);
  CHECK(set.actuators.back().name == "pro_sup_l");

  // By hand from the file.
  const ActuatorSpec& fx = set.find("FX");
  CHECK(fx.optimal_force == 100.0);
  CHECK(fx.body == "pelvis");
  CHECK(fx.point.isApprox(Eigen::Vector3d(-0.06998123, 0, 0)));
  CHECK(fx.direction == Eigen::Vector3d(1, 0, 0));
  CHECK(fx.force_is_global);
  CHECK_FALSE(fx.point_is_global);
  CHECK(std::isinf(fx.min_control));
  CHECK(fx.min_control < 0);
  CHECK(set.find("FY").optimal_force == 200.0);
  const ActuatorSpec& my = set.find("MY");
  CHECK(my.optimal_force == 80.0);
  CHECK(my.body_a == "pelvis");
  CHECK(my.body_b == "ground");
  CHECK(my.axis == Eigen::Vector3d(0, 1, 0));
  CHECK(my.torque_is_global);
  const ActuatorSpec& hip = set.find("hip_flexion_r_reserve");
  CHECK(hip.coordinate == "hip_flexion_r");
  CHECK(hip.optimal_force == 1.0);
  CHECK(set.find("arm_flex_r").optimal_force == 200.0);
  CHECK(set.find("arm_flex_r").coordinate == "arm_flex_r");
  CHECK(set.find("lumbar_rotation_reserve").coordinate == "lumbar_rotation");
}

TEST_CASE("the 1.x ActuatorSet is converted as OpenSim converts it", "[io][xml][actuators]") {
  // The v4 pipeline's Actuators_CMC.xml is the same actuator set as the 2.x file, in 1.x form
  // (Force/Torque/GeneralizedForce with body_A/body_B/direction_A, no OpenSimDocument).
  const ActuatorSet legacy = read_actuators(kData + "/running_hamner2010_subject02_v4/Actuators_CMC.xml");
  const ActuatorSet current = read_actuators(kRun + "gait2392_CMC_Actuators_232.xml");
  REQUIRE(legacy.actuators.size() == current.actuators.size());
  for (std::size_t i = 0; i < legacy.actuators.size(); ++i) {
    const ActuatorSpec& a = legacy.actuators[i];
    const ActuatorSpec& b = current.actuators[i];
    INFO(a.name);
    CHECK(a.name == b.name);
    CHECK(a.kind == b.kind);
    CHECK(a.optimal_force == b.optimal_force);
    CHECK(a.coordinate == b.coordinate);
    CHECK(a.body == b.body);
    CHECK(a.point.isApprox(b.point, 1e-7));
    CHECK((a.direction - b.direction).norm() == 0.0);
    CHECK(a.force_is_global == b.force_is_global);
    CHECK(a.body_a == b.body_a);
    CHECK(a.body_b == b.body_b);
    CHECK((a.axis - b.axis).norm() == 0.0);
    CHECK(a.torque_is_global == b.torque_is_global);
  }
  CHECK(legacy.actuators[0].element == "Force");
  CHECK(legacy.actuators[6].element == "GeneralizedForce");
  // The ground-side body_A/point_A of the 1.x Force, which OpenSim ignores, are reported.
  REQUIRE(legacy.warnings.size() == 3);
  CHECK(contains(legacy.warnings[0], "body_A"));
  CHECK(contains(legacy.warnings[0], "Actuators_CMC.xml:38:"));
}

TEST_CASE("other actuator files and model ForceSets", "[io][xml][actuators]") {
  const ActuatorSet walk10 = read_actuators(kData + "/walking_gait10dof18musc_subject01/gait10dof_Reserve_Actuators.xml");
  REQUIRE(walk10.actuators.size() == 10);
  CHECK(walk10.actuators[0].name == "FX");
  CHECK(walk10.actuators[2].name == "MZ");
  CHECK(walk10.find("FY").optimal_force == 2.0);

  const ActuatorSet walk = read_actuators(kData + "/walking_gait2392_subject01/gait2392_CMC_Actuators.xml");
  CHECK(walk.actuators.size() == 23);
  CHECK(walk.find("mtp_angle_r_reserve").optimal_force == 100.0);

  // Rajagopal: the CoordinateActuator "default" in <defaults> is not an actuator; the PointActuators
  // omit force_is_global, which then has PointActuator's default (false: pelvis frame).
  const std::string raj = kData + "/running_rajagopal2016_subject01/Actuators_CMC.xml";
  const ActuatorSet r = read_actuators(raj);
  CHECK(r.actuators.size() == count_of(file_text(raj), "Actuator name=") - 1);
  CHECK(r.actuators.size() == 16);
  CHECK_FALSE(r.find("FX").force_is_global);
  CHECK(r.find("FX").optimal_force == 10.0);
  CHECK(r.find("hip_flexion_r_reserve").optimal_force == 2.5);
  CHECK(r.find("MX").torque_is_global);  // omitted: TorqueActuator's default

  // The double pendulum's two torques, from its .osim ForceSet.
  const ActuatorSet pend = read_actuators(kRun + "double_pendulum.osim");
  REQUIRE(pend.actuators.size() == 2);
  CHECK(pend.actuators[0].name == "Torq1");
  CHECK(pend.actuators[0].coordinate == "q1");
  CHECK(pend.actuators[1].coordinate == "q2");
  CHECK(pend.actuators[1].optimal_force == 1.0);
  CHECK_NOTHROW(check_against_model(pend, tiny_model({"link1", "link2"}, {"q1", "q2"})));

  // A model's muscles are listed as skipped, with their kind.
  const std::string model = kRun + "subject02_running_RRA_cycle02_sim02_07_v232.osim";
  const ActuatorSet m = read_actuators(model);
  CHECK(m.actuators.empty());
  REQUIRE(m.skipped.size() == names_of(file_text(model), "Thelen2003Muscle").size());
  CHECK(m.skipped.front().kind == "Thelen2003Muscle");
  CHECK(m.skipped.front().name == "glut_med1_r");
}

TEST_CASE("check_against_model names the actuator's line and the unknown coordinate or body", "[io][xml][actuators]") {
  const ActuatorSet set = read_actuators(kRun + "gait2392_CMC_Actuators_232.xml");
  const auto e = file_error_if_any([&] { check_against_model(set, tiny_model({"femur"}, {"hip_flexion_r"})); });
  REQUIRE(e);
  CHECK(contains(e->what(), "gait2392_CMC_Actuators_232.xml:6:"));  // FX, the first actuator
  CHECK(contains(e->what(), "'pelvis'"));
  const auto c = file_error_if_any([&] { check_against_model(set, tiny_model({"pelvis", "torso"}, {"a", "b"})); });
  REQUIRE(c);
  CHECK(contains(c->what(), ":93:"));  // hip_flexion_r_reserve
  CHECK(contains(c->what(), "'hip_flexion_r'"));
}

TEST_CASE("the bundled ExternalLoads and actuator sets agree with their models", "[io][xml][actuators][osim]") {
  // Each trial's model (read_osim), its ExternalLoads and its CMC actuators: every body, frame and
  // coordinate named exists. The model's own ForceSet actuators too.
  struct Trial {
    std::string model, actuators, loads;
  };
  const std::vector<Trial> trials = {
      {kRun + "subject02_running_RRA_cycle02_sim02_07_v232.osim", kRun + "gait2392_CMC_Actuators_232.xml",
       kRun + "subject02_grf_HiFreq.xml"},
      {kData + "/running_hamner2010_subject02_v4/subject02_RRA_Adjusted.osim",
       kData + "/running_hamner2010_subject02_v4/Actuators_CMC.xml",
       kData + "/running_hamner2010_subject02_v4/External_Loads.xml"},
      {kData + "/running_rajagopal2016_subject01/subject01_RRA_Adjusted.osim",
       kData + "/running_rajagopal2016_subject01/Actuators_CMC.xml",
       kData + "/running_rajagopal2016_subject01/externalLoads_run.xml"},
      {kData + "/walking_gait2392_subject01/subject01_simbody_adjusted.osim",
       kData + "/walking_gait2392_subject01/gait2392_CMC_Actuators.xml",
       kData + "/walking_gait2392_subject01/subject01_walk1_grf.xml"},
      {kData + "/walking_gait10dof18musc_subject01/subject01.osim",
       kData + "/walking_gait10dof18musc_subject01/gait10dof_Reserve_Actuators.xml",
       kData + "/walking_gait10dof18musc_subject01/subject01_walk_grf.xml"}};
  for (const Trial& t : trials) {
    INFO(t.model);
    const OsimModel m = read_osim(t.model);
    CHECK_NOTHROW(check_bodies(read_external_loads(t.loads), m.model));
    CHECK_NOTHROW(check_against_model(read_actuators(t.actuators), m.model));
    CHECK_NOTHROW(check_against_model(read_actuators(t.model), m.model));
  }
  const OsimModel pendulum = read_osim(kRun + "double_pendulum.osim");
  CHECK_NOTHROW(check_against_model(read_actuators(kRun + "double_pendulum.osim"), pendulum.model));
  // The running model has no feet for the pendulum's torques to act on, and the reverse.
  CHECK_THROWS_AS(check_against_model(read_actuators(kRun + "double_pendulum.osim"), read_osim(trials[0].model).model),
                  FileError);
}

// ---------------------------------------------------------------------------------------------------
// AnalyzeTool / InducedAccelerations setups
// ---------------------------------------------------------------------------------------------------

TEST_CASE("the running IAA setup", "[io][xml][setup]") {
  const AnalyzeSetup s = read_analyze_setup(kRun + "subject02_Setup_IAA_02_232.xml");
  CHECK(s.name == "subject02_running_arms");
  CHECK(s.version == 20302);
  // PROVENANCE: every 40th state row between 0.74 and 1.02 s.
  CHECK(s.initial_time == 0.74);
  CHECK(s.final_time == 1.02);
  CHECK_FALSE(s.replace_force_set);
  CHECK(fs::exists(s.model_file));
  CHECK(fs::path(s.model_file).filename() == "subject02_running_RRA_cycle02_sim02_07_v232.osim");
  REQUIRE(s.force_set_files.size() == 1);
  CHECK(fs::exists(s.force_set_files[0]));
  CHECK(fs::path(s.external_loads_file).filename() == "subject02_grf_HiFreq.xml");
  CHECK(read_external_loads(s.external_loads_file).forces.size() == 2);
  CHECK(fs::exists(s.controls_file));
  CHECK(fs::path(s.controls_file).filename() == "subject02_running_CMC_controls.xml");
  // The full states file is not bundled (PROVENANCE); the name is resolved all the same.
  CHECK(fs::path(s.states_file).filename() == "subject02_running_CMC_states.sto");
  CHECK(fs::path(s.states_file).parent_path() == fs::path(s.model_file).parent_path());
  CHECK(s.coordinates_file.empty());
  CHECK_FALSE(s.lowpass_cutoff_frequency_for_coordinates.has_value());  // −1: no filter
  CHECK(fs::path(s.results_directory).filename() == "ResultsInducedAccelerations");
  REQUIRE(s.controllers.size() == 1);
  CHECK(s.controllers[0].kind == "ControlSetController");

  REQUIRE(s.induced_accelerations.has_value());
  const InducedAccelerationsSettings& a = *s.induced_accelerations;
  CHECK(a.on);
  CHECK(a.step_interval == 40);
  CHECK(a.in_degrees);
  CHECK(std::isinf(a.start_time));
  CHECK(a.start_time < 0);
  CHECK(a.coordinate_names.empty());
  CHECK(a.body_names == std::vector<std::string>{"center_of_mass"});
  CHECK(a.force_threshold == 15.0);
  CHECK_FALSE(a.compute_potentials_only);
  CHECK(a.report_constraint_reactions);
  REQUIRE(a.constraints.size() == 2);
  const std::vector<std::string> feet = {"calcn_r", "calcn_l"};
  const std::vector<std::string> names = {"right_foot_contact", "left_foot_contact"};
  for (std::size_t i = 0; i < 2; ++i) {
    const IaaConstraintSpec& c = a.constraints[i];
    INFO(c.name);
    CHECK(c.kind == IaaConstraintKind::RollingOnSurface);
    CHECK(c.name == names[i]);
    CHECK(c.rolling_body == feet[i]);
    CHECK(c.surface_body == "ground");
    CHECK(c.surface_normal == Eigen::Vector3d(0, 1, 0));
    CHECK(c.surface_height == 0.0);
    CHECK(c.friction_coefficient == 0.65);
    CHECK(c.contact_radius == 0.01);
    CHECK(c.is_disabled);
  }
  CHECK(s.ignored.empty());
}

TEST_CASE("the double-pendulum IAA setup", "[io][xml][setup]") {
  const AnalyzeSetup s = read_analyze_setup(kRun + "double_pendulum_Setup_IAA.xml");
  CHECK(s.name == "double_pendulum");
  CHECK(s.initial_time == 0.0);
  CHECK(s.final_time == 2.0);
  CHECK(s.force_set_files.empty());
  CHECK(s.external_loads_file.empty());
  CHECK(fs::exists(s.states_file));
  CHECK(fs::path(s.controls_file).filename() == "pendulum_controls.xml");
  REQUIRE(s.induced_accelerations.has_value());
  const InducedAccelerationsSettings& a = *s.induced_accelerations;
  CHECK(a.step_interval == 1);
  CHECK_FALSE(a.in_degrees);
  CHECK(a.coordinate_names == std::vector<std::string>{"q1", "q2"});
  CHECK(a.body_names.empty());  // written empty: no bodies (the default would be center_of_mass)
  CHECK(a.constraints.empty());
  CHECK(a.force_threshold == 0.0);
  CHECK_FALSE(a.report_constraint_reactions);
}

TEST_CASE("setup defaults are OpenSim's; 4.x constraint spellings", "[io][xml][setup]") {
  TempDir dir;
  const std::string path = dir.write("setup.xml", R"(<?xml version="1.0" encoding="UTF-8" ?>
<OpenSimDocument Version="40000">
  <AnalyzeTool name="t">
    <model_file>sub/model.osim</model_file>
    <maximum_number_of_integrator_steps>20000</maximum_number_of_integrator_steps>
    <AnalysisSet name="Analyses">
      <objects>
        <Kinematics name="Kinematics" />
        <InducedAccelerations name="ia">
          <ConstraintSet>
            <objects>
              <RollingOnSurfaceConstraint name="roll">
                <isEnforced>false</isEnforced>
                <socket_rolling_body>/bodyset/calcn_r</socket_rolling_body>
                <socket_surface_body>/ground</socket_surface_body>
              </RollingOnSurfaceConstraint>
              <PointConstraint name="point">
                <socket_body_1>/bodyset/calcn_l</socket_body_1>
                <socket_body_2>/ground</socket_body_2>
                <location_body_1>0.1 0 0</location_body_1>
              </PointConstraint>
              <WeldConstraint name="weld">
                <frames>
                  <PhysicalOffsetFrame name="foot_offset">
                    <socket_parent>/bodyset/calcn_l</socket_parent>
                    <translation>0.2 0.01 0</translation>
                    <orientation>0 0.5 0</orientation>
                  </PhysicalOffsetFrame>
                </frames>
                <socket_frame1>foot_offset</socket_frame1>
                <socket_frame2>/ground</socket_frame2>
              </WeldConstraint>
              <CoordinateCouplerConstraint name="other" />
            </objects>
          </ConstraintSet>
        </InducedAccelerations>
      </objects>
    </AnalysisSet>
  </AnalyzeTool>
</OpenSimDocument>
)");
  const AnalyzeSetup s = read_analyze_setup(path);
  CHECK(s.model_file == (dir.path / "sub/model.osim").lexically_normal().string());
  CHECK_FALSE(s.replace_force_set);
  CHECK(s.initial_time == 0.0);
  CHECK(s.final_time == 1.0);
  CHECK(s.output_precision == 8);
  CHECK(s.controls_file.empty());
  CHECK(s.states_file.empty());
  CHECK(s.ignored == std::vector<std::string>{"maximum_number_of_integrator_steps"});
  REQUIRE(s.other_analyses.size() == 1);
  CHECK(s.other_analyses[0].kind == "Kinematics");
  REQUIRE(s.induced_accelerations.has_value());
  const InducedAccelerationsSettings& a = *s.induced_accelerations;
  // docs/opensim-compatibility.md#setup-defaults: force_threshold 6 N, μ 0.5, r 0.01 m.
  CHECK(a.force_threshold == 6.0);
  CHECK(a.step_interval == 1);
  CHECK(a.in_degrees);
  CHECK(a.on);
  CHECK(a.body_names == std::vector<std::string>{"center_of_mass"});
  CHECK_FALSE(a.report_constraint_reactions);
  REQUIRE(a.constraints.size() == 4);
  const IaaConstraintSpec& roll = a.constraints[0];
  CHECK(roll.rolling_body == "calcn_r");
  CHECK(roll.surface_body == "ground");
  CHECK(roll.is_disabled);
  CHECK(roll.friction_coefficient == 0.5);
  CHECK(roll.contact_radius == 0.01);
  CHECK(roll.surface_normal == Eigen::Vector3d(0, 1, 0));
  const IaaConstraintSpec& point = a.constraints[1];
  CHECK(point.kind == IaaConstraintKind::Point);
  CHECK(point.body_1 == "calcn_l");
  CHECK(point.body_2 == "ground");
  CHECK(point.location_body_1 == Eigen::Vector3d(0.1, 0, 0));
  const IaaConstraintSpec& weld = a.constraints[2];
  CHECK(weld.kind == IaaConstraintKind::Weld);
  CHECK(weld.body_1 == "calcn_l");
  CHECK(weld.location_body_1 == Eigen::Vector3d(0.2, 0.01, 0));
  CHECK(weld.orientation_body_1 == Eigen::Vector3d(0, 0.5, 0));
  CHECK(weld.body_2 == "ground");
  CHECK(a.constraints[3].kind == IaaConstraintKind::Other);
  CHECK(a.constraints[3].element == "CoordinateCouplerConstraint");
}

// ---------------------------------------------------------------------------------------------------
// From memory: the _text readers, through which the path readers read
// ---------------------------------------------------------------------------------------------------

TEST_CASE("read_controls_text reads a bundled file as read_controls does", "[io][xml][controls][text]") {
  const std::string path = kRun + "pendulum_controls.xml";
  const ControlSet from_file = read_controls(path);
  const ControlSet from_text = read_controls_text(file_text(path), path);
  CHECK(from_text.file == path);
  CHECK(from_text.name == from_file.name);
  REQUIRE(from_text.controls.size() == from_file.controls.size());
  for (std::size_t i = 0; i < from_file.controls.size(); ++i) {
    const ControlLinear& a = from_file.controls[i];
    const ControlLinear& b = from_text.controls[i];
    INFO(a.name);
    CHECK(b.name == a.name);
    CHECK(b.actuator == a.actuator);
    CHECK(b.use_steps == a.use_steps);
    CHECK(b.extrapolate == a.extrapolate);
    CHECK(b.t == a.t);
    CHECK(b.x == a.x);
    CHECK(b.line == a.line);
    CHECK(b.column == a.column);
  }
}

TEST_CASE("read_actuators_text reads a bundled file as read_actuators does", "[io][xml][actuators][text]") {
  const std::string path = kRun + "gait2392_CMC_Actuators_232.xml";
  const ActuatorSet from_file = read_actuators(path);
  const ActuatorSet from_text = read_actuators_text(file_text(path), path);
  CHECK(from_text.file == path);
  CHECK(from_text.name == from_file.name);
  CHECK(from_text.warnings == from_file.warnings);
  CHECK(from_text.skipped.size() == from_file.skipped.size());
  REQUIRE(from_text.actuators.size() == from_file.actuators.size());
  for (std::size_t i = 0; i < from_file.actuators.size(); ++i) {
    const ActuatorSpec& a = from_file.actuators[i];
    const ActuatorSpec& b = from_text.actuators[i];
    INFO(a.name);
    CHECK(b.kind == a.kind);
    CHECK(b.name == a.name);
    CHECK(b.optimal_force == a.optimal_force);
    CHECK(b.min_control == a.min_control);
    CHECK(b.max_control == a.max_control);
    CHECK(b.coordinate == a.coordinate);
    CHECK(b.body == a.body);
    CHECK(b.point == a.point);
    CHECK(b.direction == a.direction);
    CHECK(b.line == a.line);
  }
  // check_against_model locates its errors in the name the text was given.
  const ActuatorSet named = read_actuators_text(file_text(path), "memory/actuators.xml");
  const auto e = file_error_if_any([&] { check_against_model(named, tiny_model({"femur"}, {"hip_flexion_r"})); });
  REQUIRE(e);
  CHECK(contains(e->what(), "memory/actuators.xml:6:"));  // FX, the first actuator
}

TEST_CASE("read_analyze_setup_text resolves file names against the folder of its path", "[io][xml][setup][text]") {
  const std::string path = kRun + "subject02_Setup_IAA_02_232.xml";
  const AnalyzeSetup from_file = read_analyze_setup(path);
  const AnalyzeSetup from_text = read_analyze_setup_text(file_text(path), path);
  CHECK(from_text.file == path);
  CHECK(from_text.name == from_file.name);
  CHECK(from_text.version == from_file.version);
  CHECK(from_text.model_file == from_file.model_file);
  CHECK(from_text.force_set_files == from_file.force_set_files);
  CHECK(from_text.results_directory == from_file.results_directory);
  CHECK(from_text.states_file == from_file.states_file);
  CHECK(from_text.external_loads_file == from_file.external_loads_file);
  CHECK(from_text.controls_file == from_file.controls_file);
  CHECK(from_text.initial_time == from_file.initial_time);
  CHECK(from_text.final_time == from_file.final_time);
  REQUIRE(from_text.induced_accelerations.has_value());
  CHECK(from_text.induced_accelerations->constraints.size() == from_file.induced_accelerations->constraints.size());
  CHECK(from_text.induced_accelerations->line == from_file.induced_accelerations->line);
  // Another folder in the path: the same names, resolved there.
  const AnalyzeSetup elsewhere = read_analyze_setup_text(file_text(path), "/elsewhere/setup.xml");
  CHECK(elsewhere.model_file == "/elsewhere/subject02_running_RRA_cycle02_sim02_07_v232.osim");
  CHECK(fs::path(elsewhere.controls_file).parent_path() == fs::path("/elsewhere"));
}

TEST_CASE("the _text readers name the given path in their errors", "[io][xml][errors][text]") {
  const auto c = file_error_if_any([] { read_controls_text("<ForceSet/>\n", "memory/controls.xml"); });
  REQUIRE(c);
  CHECK(contains(c->what(), "memory/controls.xml:1:1: expected a <ControlSet> document"));
  const auto a = file_error_if_any(
      [] { read_actuators_text("<ForceSet>\n<objects>\n<PointActuator name=\"p\"/>\n", "memory/actuators.xml"); });
  REQUIRE(a);
  CHECK(contains(a->what(), "memory/actuators.xml:"));
  CHECK(contains(a->what(), "malformed XML"));
  const auto s = file_error_if_any([] {
    read_analyze_setup_text("<AnalyzeTool name=\"t\">\n  <initial_time>2</initial_time><final_time>1</final_time>\n</AnalyzeTool>\n",
                            "memory/setup.xml");
  });
  REQUIRE(s);
  CHECK(contains(s->what(), "memory/setup.xml:1:1:"));
  CHECK(contains(s->what(), "initial_time 2 s is after final_time 1 s"));
}

// ---------------------------------------------------------------------------------------------------
// Bad input
// ---------------------------------------------------------------------------------------------------

TEST_CASE("malformed XML is reported at its line and column", "[io][xml][errors]") {
  TempDir dir;
  const std::string path = dir.write("broken.xml",
                                     "<?xml version=\"1.0\"?>\n<ExternalLoads name=\"x\">\n  <objects>\n"
                                     "    <ExternalForce name=\"a\">\n  </objects>\n</ExternalLoads>\n");
  const auto e = file_error_if_any([&] { read_external_loads(path); });
  REQUIRE(e);
  CHECK(contains(e->what(), "broken.xml:5:"));  // the mismatched </objects>
  CHECK(contains(e->what(), "malformed XML"));
  CHECK(e->where().line == 5);
  CHECK(e->where().column > 0);

  const auto missing = file_error_if_any([&] { read_controls((dir.path / "absent.xml").string()); });
  REQUIRE(missing);
  CHECK(contains(missing->what(), "absent.xml"));

  const std::string wrong = dir.write("wrong.xml", "<OpenSimDocument Version=\"40000\">\n  <ForceSet/>\n</OpenSimDocument>\n");
  const auto w = file_error_if_any([&] { read_external_loads(wrong); });
  REQUIRE(w);
  CHECK(contains(w->what(), "wrong.xml:2:3:"));
  CHECK(contains(w->what(), "ForceSet"));
}

TEST_CASE("an ExternalForce naming a column prefix missing from the table", "[io][xml][errors]") {
  TempDir dir;
  const std::string mot = kRun + "subject02_grf_HiFreq.mot";
  const std::string path = dir.write("loads.xml",
                                     "<OpenSimDocument Version=\"40000\">\n<ExternalLoads name=\"x\">\n<objects>\n"
                                     "<ExternalForce name=\"right\">\n<applied_to_body>calcn_r</applied_to_body>\n"
                                     "<force_identifier>ground_force_v</force_identifier>\n"
                                     "<point_identifier>ground_force_p</point_identifier>\n"
                                     "<torque_identifier>ground_moment_</torque_identifier>\n"
                                     "</ExternalForce>\n</objects>\n<datafile>" + mot +
                                         "</datafile>\n</ExternalLoads>\n</OpenSimDocument>\n");
  const ExternalLoads loads = read_external_loads(path);
  CHECK(loads.datafile == fs::path(mot).lexically_normal().string());
  const Table t = read_storage(loads.datafile);
  const auto e = file_error_if_any([&] { resolve_columns(loads.forces[0], t); });
  REQUIRE(e);
  CHECK(contains(e->what(), "loads.xml:4:"));
  CHECK(e->where().line == 4);
  CHECK(contains(e->what(), "ground_moment_"));
  CHECK(contains(e->what(), "ground_moment_x"));
  CHECK(contains(e->what(), "subject02_grf_HiFreq.mot"));

  // A prefix shared by more than three columns is ambiguous (OpenSim requires exactly three).
  ExternalForceSpec wide = loads.forces[0];
  wide.torque_identifier = "ground_";
  const auto w = file_error_if_any([&] { resolve_columns(wide, t); });
  REQUIRE(w);
  CHECK(contains(w->what(), "exactly 3"));
}

TEST_CASE("an ExternalLoads body missing from the model", "[io][xml][errors]") {
  const ExternalLoads loads = read_external_loads(kRun + "subject02_grf_HiFreq.xml");
  const auto e = file_error_if_any([&] { check_bodies(loads, tiny_model({"calcn_l"}, {"q"})); });
  REQUIRE(e);
  CHECK(contains(e->what(), "subject02_grf_HiFreq.xml:5:"));
  CHECK(contains(e->what(), "'calcn_r'"));
  const auto l = file_error_if_any([&] { check_bodies(loads, tiny_model({"calcn_r"}, {"q"})); });
  REQUIRE(l);
  CHECK(contains(l->what(), "subject02_grf_HiFreq.xml:23:"));
  CHECK(contains(l->what(), "'calcn_l'"));
  CHECK_NOTHROW(check_bodies(loads, tiny_model({"calcn_r", "calcn_l"}, {"q1", "q2"})));
}

TEST_CASE("bad ExternalForce definitions", "[io][xml][errors]") {
  TempDir dir;
  const auto loads_with = [&](const std::string& force) {
    return dir.write("f.xml", "<ExternalLoads name=\"x\">\n<objects>\n" + force +
                                  "</objects>\n<datafile>d.mot</datafile>\n</ExternalLoads>\n");
  };
  const auto point_only = file_error_if_any([&] {
    read_external_loads(loads_with("<ExternalForce name=\"p\"><applied_to_body>a</applied_to_body>"
                                   "<point_identifier>P</point_identifier></ExternalForce>\n"));
  });
  REQUIRE(point_only);
  CHECK(contains(point_only->what(), "f.xml:3:"));
  const auto no_body = file_error_if_any(
      [&] { read_external_loads(loads_with("<ExternalForce name=\"p\"><force_identifier>F</force_identifier></ExternalForce>\n")); });
  REQUIRE(no_body);
  CHECK(contains(no_body->what(), "applied_to_body"));
  const auto other = file_error_if_any([&] { read_external_loads(loads_with("<PrescribedForce name=\"q\"/>\n")); });
  REQUIRE(other);
  CHECK(contains(other->what(), "PrescribedForce"));
}

TEST_CASE("controls with a non-numeric node value or unsorted node times", "[io][xml][errors]") {
  TempDir dir;
  const std::string bad_value = dir.write("v.xml",
                                          "<ControlSet name=\"s\">\n<objects>\n<ControlLinear name=\"a\">\n<x_nodes>\n"
                                          "<ControlLinearNode><t>0</t><value>0.5</value></ControlLinearNode>\n"
                                          "<ControlLinearNode><t>1</t>\n<value>abc</value></ControlLinearNode>\n"
                                          "</x_nodes>\n</ControlLinear>\n</objects>\n</ControlSet>\n");
  const auto v = file_error_if_any([&] { read_controls(bad_value); });
  REQUIRE(v);
  CHECK(contains(v->what(), "v.xml:7:1:"));
  CHECK(contains(v->what(), "'abc'"));
  CHECK(contains(v->what(), "<value>"));

  const std::string unsorted = dir.write("t.xml",
                                         "<ControlSet name=\"s\">\n<objects>\n<ControlLinear name=\"a\">\n<x_nodes>\n"
                                         "<ControlLinearNode><t>0.5</t><value>0.5</value></ControlLinearNode>\n"
                                         "<ControlLinearNode><t>1.0</t><value>0.5</value></ControlLinearNode>\n"
                                         "<ControlLinearNode>\n  <t>0.75</t><value>0.5</value></ControlLinearNode>\n"
                                         "</x_nodes>\n</ControlLinear>\n</objects>\n</ControlSet>\n");
  const auto t = file_error_if_any([&] { read_controls(unsorted); });
  REQUIRE(t);
  CHECK(contains(t->what(), "t.xml:8:3:"));
  CHECK(contains(t->what(), "0.75"));

  const std::string empty = dir.write("e.xml", "<ControlSet>\n<objects>\n<ControlLinear name=\"a\"/>\n</objects>\n</ControlSet>\n");
  const auto n = file_error_if_any([&] { read_controls(empty); });
  REQUIRE(n);
  CHECK(contains(n->what(), "e.xml:3:1:"));

  const std::string twice = dir.write("d.xml",
                                      "<ControlSet>\n<objects>\n<ControlLinear name=\"a\"><use_steps>true</use_steps>\n"
                                      "<use_steps>false</use_steps><x_nodes/></ControlLinear>\n</objects>\n</ControlSet>\n");
  const auto d = file_error_if_any([&] { read_controls(twice); });
  REQUIRE(d);
  CHECK(contains(d->what(), "d.xml:4:1:"));
  CHECK(contains(d->what(), "appears twice"));
}

TEST_CASE("bad actuator and setup values", "[io][xml][errors]") {
  TempDir dir;
  const std::string act = dir.write("a.xml",
                                    "<OpenSimDocument Version=\"30000\">\n<ForceSet name=\"f\">\n<objects>\n"
                                    "<CoordinateActuator name=\"c\">\n<coordinate>q</coordinate>\n"
                                    "<optimal_force>lots</optimal_force>\n</CoordinateActuator>\n"
                                    "</objects>\n</ForceSet>\n</OpenSimDocument>\n");
  const auto a = file_error_if_any([&] { read_actuators(act); });
  REQUIRE(a);
  CHECK(contains(a->what(), "a.xml:6:1:"));
  CHECK(contains(a->what(), "'lots'"));

  const std::string vec = dir.write("p.xml",
                                    "<ForceSet name=\"f\"><objects>\n<PointActuator name=\"p\"><body>b</body>\n"
                                    "<direction>1 0</direction></PointActuator>\n</objects></ForceSet>\n");
  const auto p = file_error_if_any([&] { read_actuators(vec); });
  REQUIRE(p);
  CHECK(contains(p->what(), "p.xml:3:1:"));
  CHECK(contains(p->what(), "three finite numbers"));

  const std::string setup = dir.write("s.xml",
                                      "<AnalyzeTool name=\"t\">\n<AnalysisSet><objects>\n<InducedAccelerations name=\"i\">\n"
                                      "<step_interval>0</step_interval>\n</InducedAccelerations>\n</objects></AnalysisSet>\n"
                                      "</AnalyzeTool>\n");
  const auto s = file_error_if_any([&] { read_analyze_setup(setup); });
  REQUIRE(s);
  CHECK(contains(s->what(), "s.xml:4:1:"));
  CHECK(contains(s->what(), "step_interval"));

  const std::string times = dir.write("u.xml", "<AnalyzeTool name=\"t\">\n<initial_time>2</initial_time>\n"
                                               "<final_time>1</final_time>\n</AnalyzeTool>\n");
  const auto u = file_error_if_any([&] { read_analyze_setup(times); });
  REQUIRE(u);
  CHECK(contains(u->what(), "u.xml:1:1:"));
}

TEST_CASE("OpenSim number spellings", "[io][xml]") {
  using stance::io::detail::xml::to_double;
  CHECK(to_double("-infinity") == -std::numeric_limits<double>::infinity());
  CHECK(to_double("Inf") == std::numeric_limits<double>::infinity());
  CHECK(to_double("-Inf") == -std::numeric_limits<double>::infinity());
  CHECK(to_double("+1.5") == 1.5);
  CHECK(to_double("0.72999999999999998000") == 0.73);
  CHECK(to_double("-0.00000000") == 0.0);
  CHECK_FALSE(to_double("NaN").has_value());
  CHECK_FALSE(to_double("1,5").has_value());
  CHECK_FALSE(to_double("1e999").has_value());
  CHECK_FALSE(to_double("").has_value());
  CHECK_FALSE(to_double("++1").has_value());
  CHECK_FALSE(to_double("0.5abc").has_value());
}
