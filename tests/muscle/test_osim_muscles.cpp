// The muscle force reader (io/osim/muscles.hpp): the bundled models' muscles in every file version
// with their counts and parameters, and every error message with its line.

#include "support/data_files.hpp"

#include <stance/io/osim/muscles.hpp>

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

using namespace stance;
using stance::io::OsimMuscleForce;
using stance::testing::contains;
using stance::testing::data_path;
using stance::testing::line_of;
namespace xml = stance::io::detail::osim;

namespace {

struct ReadMuscle {
  std::string kind;
  std::string name;
  std::optional<OsimMuscleForce> force;
};

/// Every element of the model's <ForceSet><objects>, through read_muscle_model, in file order.
std::vector<ReadMuscle> read_force_set(const xml::XmlFile& file) {
  const pugi::xml_node root = file.root();
  const int version = root.attribute("Version").as_int();
  const pugi::xml_node model = xml::child(root, "Model");
  xml::TextReader text(file);
  text.use_defaults(xml::child(model, "defaults"));
  std::vector<ReadMuscle> out;
  for (const pugi::xml_node& e : xml::child_elements(xml::child(xml::child(model, "ForceSet"), "objects"))) {
    const std::string name = xml::name_of(e);
    out.push_back({e.name(), name, xml::read_muscle_model(text, e, version, "muscle " + xml::single_quoted(name))});
  }
  return out;
}

std::vector<ReadMuscle> read_force_set(const std::string& relative) {
  const xml::XmlFile file(data_path(relative));
  return read_force_set(file);
}

const muscle::Thelen2003Muscle& thelen(const ReadMuscle& m) {
  REQUIRE(m.force);
  REQUIRE(std::holds_alternative<muscle::Thelen2003Muscle>(m.force->model));
  return std::get<muscle::Thelen2003Muscle>(m.force->model);
}

const muscle::Millard2012Muscle& millard(const ReadMuscle& m) {
  REQUIRE(m.force);
  REQUIRE(std::holds_alternative<muscle::Millard2012Muscle>(m.force->model));
  return std::get<muscle::Millard2012Muscle>(m.force->model);
}

/// A one-muscle document of Version `version` whose muscle element is `kind` with the body `body`.
std::string document(const std::string& kind, const std::string& body, int version = 40000, const std::string& defaults = "") {
  return "<?xml version=\"1.0\" encoding=\"UTF-8\" ?>\n<OpenSimDocument Version=\"" + std::to_string(version) +
         "\">\n<Model name=\"m\">\n<defaults>" + defaults + "</defaults>\n<ForceSet>\n<objects>\n<" + kind +
         " name=\"soleus_r\">\n" + body + "</" + kind + ">\n</objects>\n</ForceSet>\n</Model>\n</OpenSimDocument>\n";
}

ReadMuscle read_one(const std::string& text) {
  const xml::XmlFile file("test.osim", text);
  const std::vector<ReadMuscle> all = read_force_set(file);
  REQUIRE(all.size() == 1);
  return all[0];
}

/// The FileError of reading `text`: its message, after checking that it names the muscle and the
/// line on which `at` first occurs in `text`.
std::string error_of(const std::string& text, const std::string& at) {
  try {
    read_one(text);
  } catch (const stance::io::FileError& e) {
    CHECK(e.where().file == "test.osim");
    CHECK(e.where().line == line_of(text, at));
    CHECK(contains(e.what(), "muscle 'soleus_r'"));
    return e.what();
  }
  FAIL("no FileError");
  return "";
}

const char* kThelenBody =
    "<max_isometric_force>1000</max_isometric_force>\n"
    "<optimal_fiber_length>0.05</optimal_fiber_length>\n"
    "<tendon_slack_length>0.25</tendon_slack_length>\n"
    "<pennation_angle_at_optimal>0.4</pennation_angle_at_optimal>\n";

}  // namespace

TEST_CASE("Hamner v232: 92 current-class Thelen muscles, FmaxTendonStrain 0.033", "[muscle][osim]") {
  const std::vector<ReadMuscle> all =
      read_force_set("running_hamner2010_subject02_iaa/subject02_running_RRA_cycle02_sim02_07_v232.osim");
  REQUIRE(all.size() == 92);
  int zero_pennation = 0;
  for (const ReadMuscle& m : all) {
    CHECK(m.kind == "Thelen2003Muscle");
    const muscle::Thelen2003Parameters& p = thelen(m).parameters();
    CHECK(p.fmax_tendon_strain == 0.033);
    CHECK(p.kshape_active == 0.5);
    CHECK(p.kshape_passive == 4.0);
    CHECK(p.af == 0.3);
    CHECK(p.flen == 1.8);
    CHECK(p.max_contraction_velocity == 10.0);
    CHECK(p.maximum_pennation_angle == muscle::kDefaultMaximumPennationAngle);  // absent → acos(0.1)
    CHECK(m.force->default_activation == 0.05);
    CHECK(m.force->default_fiber_length == 0.1);
    if (p.pennation_angle_at_optimal == 0.0) ++zero_pennation;
  }
  CHECK(zero_pennation == 24);
  // The first muscle as the file writes it (Vmax, Vmax0 and damping are in the file and ignored).
  CHECK(all[0].name == "glut_med1_r");
  const muscle::Thelen2003Parameters& p = thelen(all[0]).parameters();
  CHECK(p.max_isometric_force == 819.0);
  CHECK(p.optimal_fiber_length == 0.05381592);
  CHECK(p.tendon_slack_length == 0.07846059);
  CHECK(p.pennation_angle_at_optimal == 0.13962634);
  CHECK(p.activation_time_constant == 0.01);
  CHECK(p.deactivation_time_constant == 0.04);
}

TEST_CASE("Hamner v4 (4.0 XML): the same 92 muscles, 30 with other parameters", "[muscle][osim]") {
  const std::vector<ReadMuscle> v232 =
      read_force_set("running_hamner2010_subject02_iaa/subject02_running_RRA_cycle02_sim02_07_v232.osim");
  const std::vector<ReadMuscle> v4 = read_force_set("running_hamner2010_subject02_v4/subject02_RRA_Adjusted.osim");
  REQUIRE(v4.size() == 92);
  std::map<std::string, muscle::Thelen2003Parameters> old;
  for (const ReadMuscle& m : v232) old[m.name] = thelen(m).parameters();
  int differ = 0;
  for (const ReadMuscle& m : v4) {
    REQUIRE(old.count(m.name) == 1);
    const muscle::Thelen2003Parameters& p = thelen(m).parameters();
    const muscle::Thelen2003Parameters& q = old[m.name];
    CHECK(p.fmax_tendon_strain == 0.033);
    CHECK(p.max_contraction_velocity == 10.0);  // omitted in the 4.0 file
    // The v232 file has 8 significant digits, the v4 file 17: equal parameters agree to 5e-9.
    const auto same = [](double a, double b) { return std::abs(a - b) <= 5e-9 * std::max(1.0, std::abs(a)); };
    if (!(same(p.max_isometric_force, q.max_isometric_force) && same(p.optimal_fiber_length, q.optimal_fiber_length) &&
          same(p.tendon_slack_length, q.tendon_slack_length) && same(p.pennation_angle_at_optimal, q.pennation_angle_at_optimal)))
      ++differ;
  }
  CHECK(differ == 30);
}

TEST_CASE("gait2354 and gait2392 (4.0 XML): 54 and 92 Thelen muscles", "[muscle][osim]") {
  for (const auto& [file, count] :
       std::vector<std::pair<std::string, int>>{{"walking_gait2354_subject01/subject01_simbody_adjusted.osim", 54},
                                                {"walking_gait2392_subject01/subject01_simbody.osim", 92}}) {
    INFO(file);
    const std::vector<ReadMuscle> all = read_force_set(file);
    int muscles = 0;
    for (const ReadMuscle& m : all) {
      if (m.kind != "Thelen2003Muscle") {
        CHECK_FALSE(m.force);  // any other kind is left to the caller
        continue;
      }
      ++muscles;
      CHECK(thelen(m).parameters().fmax_tendon_strain == 0.033);
    }
    CHECK(muscles == count);
  }
}

TEST_CASE("gait10dof18musc (4.0 XML): 18 elastic Millard muscles, fiber_damping absent → 0.1", "[muscle][osim]") {
  const std::vector<ReadMuscle> all = read_force_set("walking_gait10dof18musc_subject01/gait10dof18musc.osim");
  int muscles = 0;
  for (const ReadMuscle& m : all) {
    if (m.kind != "Millard2012EquilibriumMuscle") continue;
    ++muscles;
    const muscle::Millard2012Muscle& mm = millard(m);
    CHECK_FALSE(mm.rigid_tendon());
    CHECK(mm.fiber_damping() == 0.1);
    CHECK(mm.parameters().active_force_length.minimum_value == 0.0);
    CHECK(m.force->default_activation == 0.05);
    CHECK(m.force->default_fiber_length == 0.1);
    CHECK(muscle::needs_fiber_length(m.force->model));
  }
  CHECK(muscles == 18);
  CHECK(all[0].name == "hamstrings_r");
  const muscle::Millard2012Parameters& p = millard(all[0]).parameters();
  CHECK(p.max_isometric_force == 2700.0);
  CHECK(p.optimal_fiber_length == 0.109);
  CHECK(p.tendon_slack_length == 0.32600000000000001);
  CHECK(p.force_velocity.eccentric_slope_near_vmax == 0.14999999999999999);
  // Curves with every default: the default tendon curve's f_SE(1.02) (docs/muscles.md).
  CHECK(std::abs(millard(all[0]).tendon_force_length_curve().value(1.02) - 0.2609360) <= 5e-8);
}

TEST_CASE("Rajagopal (30516 and 30000): 46 elastic and 34 rigid Millard muscles, β = 0.01", "[muscle][osim]") {
  for (const char* file : {"running_rajagopal2016_subject01/subject01_RRA_Adjusted.osim",
                           "osim_format_samples/v30000_rajagopal/subject01_RRA_Adjusted.osim"}) {
    INFO(file);
    const std::vector<ReadMuscle> all = read_force_set(file);
    int muscles = 0, rigid = 0;
    std::vector<std::string> rigid_names;
    for (const ReadMuscle& m : all) {
      if (m.kind != "Millard2012EquilibriumMuscle") continue;
      ++muscles;
      const muscle::Millard2012Muscle& mm = millard(m);
      CHECK(mm.fiber_damping() == 0.01);
      CHECK(mm.minimum_activation() == 0.01);
      CHECK(m.force->default_activation == 0.01);
      CHECK(m.force->default_fiber_length == 0.1);  // no <default_fiber_length>: 0.1 m, not l_o
      if (mm.rigid_tendon()) {
        ++rigid;
        rigid_names.push_back(m.name);
        CHECK(muscle::needs_activation(m.force->model));
      }
      // Rajagopal's active curve: f_L(0.75) with 0.25 / 0.77 / 1.9 / 0.75 / 0 (the fact sheet's value).
      CHECK(std::abs(mm.active_force_length_curve().value(0.75) - 0.8482897) <= 5e-8);
    }
    CHECK(muscles == 80);
    CHECK(rigid == 34);
    for (const char* name :
         {"addbrev_r", "addmagDist_l", "bfsh_r", "glmax3_l", "glmed1_r", "glmin2_l", "grac_r", "iliacus_l", "psoas_r", "sart_l"})
      CHECK(std::find(rigid_names.begin(), rigid_names.end(), name) != rigid_names.end());
  }
}

TEST_CASE("Muscle reader: versions, defaults, optional curve properties and unsupported kinds", "[muscle][osim]") {
  // Files before Version 20302 spell the pennation angle `pennation_angle`; later ones do not.
  const std::string old_body = "<optimal_fiber_length>0.05</optimal_fiber_length>\n<pennation_angle>0.2</pennation_angle>\n";
  CHECK(thelen(read_one(document("Thelen2003Muscle", old_body, 20301))).parameters().pennation_angle_at_optimal == 0.2);
  CHECK(thelen(read_one(document("Thelen2003Muscle", old_body, 20302))).parameters().pennation_angle_at_optimal == 0.0);
  // Absent properties: OpenSim's defaults, or the model's <defaults> object of the kind.
  const muscle::Thelen2003Parameters d = thelen(read_one(document("Thelen2003Muscle", ""))).parameters();
  CHECK(d.max_isometric_force == 1000.0);
  CHECK(d.optimal_fiber_length == 0.1);
  CHECK(d.tendon_slack_length == 0.2);
  CHECK(d.fmax_tendon_strain == 0.04);
  CHECK(d.kshape_active == 0.45);
  CHECK(d.minimum_activation == 0.01);
  const std::string defaults = "<Thelen2003Muscle name=\"default\"><FmaxTendonStrain>0.05</FmaxTendonStrain></Thelen2003Muscle>";
  CHECK(thelen(read_one(document("Thelen2003Muscle", kThelenBody, 30000, defaults))).parameters().fmax_tendon_strain == 0.05);
  // The states' defaults.
  const ReadMuscle own = read_one(document(
      "Thelen2003Muscle", "<default_activation>0.2</default_activation><default_fiber_length>0.07</default_fiber_length>"));
  CHECK(own.force->default_activation == 0.2);
  CHECK(own.force->default_fiber_length == 0.07);
  // Millard: the curve objects' properties, optional ones all given.
  const ReadMuscle m =
      read_one(document("Millard2012EquilibriumMuscle",
                        "<ignore_tendon_compliance>true</ignore_tendon_compliance>\n"
                        "<fiber_damping>0.0005</fiber_damping>\n"
                        "<ActiveForceLengthCurve><min_norm_active_fiber_length>0.5</min_norm_active_fiber_length>"
                        "<minimum_value>0.3</minimum_value></ActiveForceLengthCurve>\n"
                        "<ForceVelocityCurve><concentric_curviness>0.3</concentric_curviness>"
                        "<isometric_slope>4</isometric_slope></ForceVelocityCurve>\n"
                        "<FiberForceLengthCurve><stiffness_at_low_force>0.3</stiffness_at_low_force>"
                        "<stiffness_at_one_norm_force>4</stiffness_at_one_norm_force><curviness>0.6</curviness>"
                        "</FiberForceLengthCurve>\n"
                        "<TendonForceLengthCurve><strain_at_one_norm_force>0.04</strain_at_one_norm_force>"
                        "<stiffness_at_one_norm_force>40</stiffness_at_one_norm_force>"
                        "<norm_force_at_toe_end>0.6</norm_force_at_toe_end><curviness>0.4</curviness>"
                        "</TendonForceLengthCurve>\n"));
  const muscle::Millard2012Parameters& p = millard(m).parameters();
  CHECK(millard(m).rigid_tendon());
  CHECK(millard(m).fiber_damping() == 0.0);
  CHECK(p.active_force_length.min_norm_active_fiber_length == 0.5);
  CHECK(p.active_force_length.minimum_value == 0.3);
  CHECK(std::abs(millard(m).active_force_length_curve().value(0.3)) <= 1e-15);  // rigid: minimum forced to 0
  CHECK(p.force_velocity.concentric_curviness == 0.3);
  CHECK(p.force_velocity.isometric_slope == 4.0);
  CHECK(p.fiber_force_length.stiffness_at_low_force == 0.3);
  CHECK(p.fiber_force_length.curviness == 0.6);
  CHECK(p.tendon_force_length.strain_at_one_norm_force == 0.04);
  CHECK(p.tendon_force_length.norm_force_at_toe_end == 0.6);
  CHECK(std::abs(millard(m).tendon_force_length_curve().value(1.04) - 1.0) <= 1e-13);
  CHECK(std::abs(millard(m).fiber_force_length_curve().value(1.7) - 1.0) <= 1e-14);
  // Empty optional elements count as absent.
  const ReadMuscle empty = read_one(
      document("Millard2012EquilibriumMuscle",
               "<TendonForceLengthCurve><stiffness_at_one_norm_force/><curviness> </curviness></TendonForceLengthCurve>\n"));
  CHECK_FALSE(millard(empty).parameters().tendon_force_length.stiffness_at_one_norm_force.has_value());
  // Kinds stance does not model are left to the caller.
  CHECK_FALSE(read_one(document("Thelen2003Muscle_Deprecated", kThelenBody)).force);
  CHECK_FALSE(read_one(document("CoordinateActuator", "<optimal_force>1</optimal_force>")).force);
}

TEST_CASE("Muscle reader: every error names the muscle and the line", "[muscle][osim]") {
  SECTION("non-positive lengths and forces") {
    for (const char* property : {"max_isometric_force", "optimal_fiber_length", "tendon_slack_length"}) {
      for (const char* value : {"0", "-0.1"}) {
        for (const char* kind : {"Thelen2003Muscle", "Millard2012EquilibriumMuscle"}) {
          const std::string at = std::string("<") + property + ">";
          const std::string text = document(
              kind, "<pennation_angle_at_optimal>0.1</pennation_angle_at_optimal>\n" + at + value + "</" + property + ">\n");
          CHECK(contains(error_of(text, at), at + " must be positive"));
        }
      }
    }
  }
  SECTION("a property that is not a number") {
    const std::string text =
        document("Thelen2003Muscle", std::string(kThelenBody) + "<FmaxTendonStrain>abc</FmaxTendonStrain>\n");
    CHECK(contains(error_of(text, "<FmaxTendonStrain>"), "'abc', which is not a number"));
    const std::string m = document("Millard2012EquilibriumMuscle",
                                   "<ActiveForceLengthCurve>\n<minimum_value>x1</minimum_value>\n</ActiveForceLengthCurve>\n");
    CHECK(contains(error_of(m, "<minimum_value>"), "not a number"));
  }
  SECTION("optional curve properties given in part") {
    const std::string t = document("Millard2012EquilibriumMuscle",
                                   "<TendonForceLengthCurve>\n<curviness>0.4</curviness>\n</TendonForceLengthCurve>\n");
    CHECK(contains(error_of(t, "<TendonForceLengthCurve>"), "some but not all of stiffness_at_one_norm_force"));
    const std::string f = document("Millard2012EquilibriumMuscle",
                                   "<FiberForceLengthCurve>\n<stiffness_at_low_force>0.3</stiffness_at_low_force>\n"
                                   "<curviness>0.4</curviness>\n</FiberForceLengthCurve>\n");
    CHECK(contains(error_of(f, "<FiberForceLengthCurve>"), "some but not all of stiffness_at_low_force"));
  }
  SECTION("a curve that is not C-shaped, at the curve's element") {
    const std::string text = document("Millard2012EquilibriumMuscle",
                                      "<max_isometric_force>100</max_isometric_force>\n<ForceVelocityCurve>\n"
                                      "<isometric_slope>0.1</isometric_slope>\n</ForceVelocityCurve>\n");
    const std::string message = error_of(text, "<ForceVelocityCurve>");
    CHECK(contains(message, "ForceVelocityCurve"));
    CHECK(contains(message, "not C-shaped"));
  }
  SECTION("parameters the model refuses, at the muscle's element") {
    const std::string text = document("Thelen2003Muscle", "<pennation_angle_at_optimal>1.7</pennation_angle_at_optimal>\n");
    CHECK(contains(error_of(text, "<Thelen2003Muscle"), "pennation_angle_at_optimal must be in [0, pi/2)"));
  }
  SECTION("Thelen2003Muscle with a rigid tendon or no activation dynamics") {
    const std::string text =
        document("Thelen2003Muscle", std::string(kThelenBody) + "<ignore_tendon_compliance>true</ignore_tendon_compliance>\n");
    CHECK(contains(error_of(text, "<ignore_tendon_compliance>"), "does not implement"));
  }
  SECTION("a bad boolean") {
    const std::string text =
        document("Millard2012EquilibriumMuscle", "<ignore_tendon_compliance>maybe</ignore_tendon_compliance>\n");
    CHECK(contains(error_of(text, "<ignore_tendon_compliance>"), "expected true or false"));
  }
}
