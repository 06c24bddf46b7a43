// The output files of trial/outputs.hpp in both formats, on a TrialResult built by hand (so that
// every number in the files is known): OpenSim's constraint-reaction columns and their two sides
// against hand-computed moment transfers, the degree conversions, the number of decimal places, and
// stance's wrench at the CoP beside them; each file read back with io::read_storage.

#include <stance/io/osim.hpp>
#include <stance/io/storage.hpp>
#include <stance/trial/outputs.hpp>

#include "support/tool_runs.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <regex>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

using namespace stance;
using stance::testing::kIaaDir;
using stance::testing::scratch_folder;

namespace outputs_test {

/// Half a unit of the last of 8 decimal places, plus rounding of the sums that produced the number
/// (|values| < 10³, so ~1e-13): a value printed at 8 decimals and read back is this close to it.
constexpr double kEightDecimals = 5e-9 + 1e-12;

/// Two frames, contributors total and gravity, two contacts: right_contact on calcn_r (loaded in
/// both frames) and left_contact on calcn_l (loaded in frame 1 only; frame 0 has a NaN CoP and zero
/// reactions, as analyze_trial leaves an unloaded contact), one output body calcn_r.
/// Frame 1's right_contact total: M = (1, 5, −2) N·m and F = (30, 700, −20) N at the CoP
/// (0.6, 0, 0.15) m, foot origin (0.5, 0.05, −0.05) m.
inline trial::TrialResult hand_result(const Model<double>& model) {
  trial::TrialResult r;
  r.contributors = {"total", "gravity"};
  for (const Coordinate<double>& c : model.coordinates()) r.coordinates.push_back(c.name);
  r.contacts = {"right_contact", "left_contact"};
  r.contact_bodies = {"calcn_r", "calcn_l"};
  r.bodies = {"calcn_r"};
  const Eigen::Index k = 2, n = model.nv();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int i = 0; i < 2; ++i) {
    trial::TrialFrame f;
    f.row = i;
    f.time = 0.1 * (i + 1);
    f.result.qdd = Eigen::MatrixXd::Zero(n, k);
    for (Eigen::Index q = 0; q < n; ++q) {
      f.result.qdd(q, 0) = 0.25 * double(q + 1) + i;
      f.result.qdd(q, 1) = -0.5 * double(q + 1);
    }
    f.result.com = Eigen::Matrix<double, 3, Eigen::Dynamic>::Zero(3, k);
    f.result.com.col(1) << 0.0, -9.80665, 0.0;
    Eigen::Matrix<double, 6, Eigen::Dynamic> A(6, k);  // [α; a_cm]
    A.col(0) << 1.0, -0.5, 2.0, 0.125, -3.0, 0.75;
    A.col(1) << -0.25, 0.0, 4.0, 0.0, -9.80665, 0.0;
    f.result.bodies = {A};
    Eigen::Matrix<double, 6, Eigen::Dynamic> right = Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, k);
    Eigen::Matrix<double, 6, Eigen::Dynamic> left = Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, k);
    right.col(0) << 1.0, 5.0, -2.0, 30.0, 700.0, -20.0;
    right.col(1) << 0.0, 0.5, 0.0, 10.0, 600.0, 5.0;
    if (i == 1) left.col(0) << 0.0, 2.0, 0.0, -15.0, 400.0, 10.0;
    f.result.reactions = {right, left};
    f.inputs.resize(2);
    f.inputs[0].cop_G = Eigen::Vector3d(0.6, 0.0, 0.15);
    f.inputs[1].cop_G = i == 1 ? Eigen::Vector3d(0.2, 0.0, -0.1) : Eigen::Vector3d::Constant(nan);
    // The measured loads: frame 1's right plate F = (25, 710, −18) N with free torque (0, 0.4, 0) N·m,
    // its left plate (−12, 390, 8) N; frame 0's right plate (20, 650, −15) N, its left one nothing.
    f.inputs[0].force_G = i == 1 ? Eigen::Vector3d(25.0, 710.0, -18.0) : Eigen::Vector3d(20.0, 650.0, -15.0);
    f.inputs[1].force_G = i == 1 ? Eigen::Vector3d(-12.0, 390.0, 8.0) : Eigen::Vector3d::Zero();
    f.measured_torque_G = {i == 1 ? Eigen::Vector3d(0.0, 0.4, 0.0) : Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
    f.foot_origin_G = {Eigen::Vector3d(0.5, 0.05, -0.05), Eigen::Vector3d(0.25, 0.06, -0.12)};
    r.frames.push_back(f);
  }
  return r;
}

inline std::string whole_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// The data cells (time included) of a storage file, as written.
inline std::vector<std::string> storage_cells(const std::string& path) {
  std::istringstream in(whole_file(path));
  std::string line;
  while (std::getline(in, line) && line != "endheader") {
  }
  std::getline(in, line);  // labels
  std::vector<std::string> cells;
  while (std::getline(in, line)) {
    std::size_t start = 0;
    for (std::size_t tab; (tab = line.find('\t', start)) != std::string::npos; start = tab + 1)
      cells.push_back(line.substr(start, tab - start));
    cells.push_back(line.substr(start));
  }
  return cells;
}

inline double value_at(const io::Table& t, Eigen::Index row, const std::string& label) { return t.values(row, t.column(label)); }

inline bool contains_text(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

}  // namespace outputs_test

using namespace outputs_test;

TEST_CASE("OpenSim-format reactions: both sides per constraint, about each body's origin, OpenSim's signs", "[iaa][outputs]") {
  const io::OsimModel osim = io::read_osim(kIaaDir + "subject02_running_RRA_cycle02_sim02_07_v232.osim");
  const Model<double>& model = osim.model;
  const trial::TrialResult r = hand_result(model);
  const std::filesystem::path dir = scratch_folder("iaa_outputs_reactions");
  trial::OutputOptions o;
  o.directory = dir.string();
  o.name = "hand";
  o.constraint_reactions = true;
  o.format = trial::OutputFormat::OpenSim;
  o.foot_side_first = {false, true};  // left_contact as a PointConstraint whose body_1 is the foot
  const std::vector<std::string> written = trial::write_iaa_outputs(r, model, o);
  const std::string reactions_file = (dir / "hand_InducedAccelerations_induced_constraint_reactions.sto").string();
  const std::string cop_file = (dir / "hand_stance_contact_wrench_at_cop.sto").string();
  CHECK(std::find(written.begin(), written.end(), reactions_file) != written.end());
  CHECK(std::find(written.begin(), written.end(), cop_file) != written.end());
  const io::Table t = io::read_storage(reactions_file);

  // OpenSim's labels (docs/opensim-compatibility.md#outputs): per contributor, per constraint, its
  // constrained bodies in order, each Fx Fy Fz Mx My Mz; the measured loads' right after total's.
  std::vector<std::string> expected;
  for (const char* c : {"total", "measured", "gravity"})
    for (const auto& [contact, first, second] :
         {std::tuple<std::string, std::string, std::string>{"right_contact", "ground", "calcn_r"},
          {"left_contact", "calcn_l", "ground"}})
      for (const std::string& frame : {first, second})
        for (const char* part : {"_Fx", "_Fy", "_Fz", "_Mx", "_My", "_Mz"})
          expected.push_back(std::string(c) + "_" + contact + "_" + frame + part);
  CHECK(t.labels == expected);
  REQUIRE(t.rows() == 2);

  // Frame 1, total, right_contact: r = CoP − origin = (0.1, −0.05, 0.2) m, F = (30, 700, −20) N:
  // r × F = (ry Fz − rz Fy, rz Fx − rx Fz, rx Fy − ry Fx) = (1 − 140, 6 + 2, 70 + 1.5) = (−139, 8, 71.5);
  // foot side −(M + r × F) = −((1, 5, −2) + (−139, 8, 71.5)) = (138, −13, −69.5).
  // CoP × F with CoP = (0.6, 0, 0.15): (0 − 105, 4.5 + 12, 420 − 0) = (−105, 16.5, 420);
  // ground side M + CoP × F = (−104, 21.5, 418).
  const std::vector<std::pair<std::string, double>> right = {
      {"ground_Fx", 30.0},  {"ground_Fy", 700.0},  {"ground_Fz", -20.0},  {"ground_Mx", -104.0},
      {"ground_My", 21.5},  {"ground_Mz", 418.0},  {"calcn_r_Fx", -30.0}, {"calcn_r_Fy", -700.0},
      {"calcn_r_Fz", 20.0}, {"calcn_r_Mx", 138.0}, {"calcn_r_My", -13.0}, {"calcn_r_Mz", -69.5}};
  for (Eigen::Index row : {0, 1})
    for (const auto& [label, value] : right) {
      CAPTURE(row, label);
      CHECK(std::abs(value_at(t, row, "total_right_contact_" + label) - value) <= kEightDecimals);
    }

  // Every side against the stance wrench at the CoP: ground force = +F, foot force = −F (equal and
  // opposite), and the moment transfer r × F computed here apart, for both contributors and contacts.
  const io::Table cop = io::read_storage(cop_file);
  for (Eigen::Index row = 0; row < 2; ++row)
    for (const char* c : {"total", "gravity"})
      for (const auto& [contact, foot_body, index] :
           {std::tuple<std::string, std::string, std::size_t>{"right_contact", "calcn_r", 0}, {"left_contact", "calcn_l", 1}}) {
        CAPTURE(row, c, contact);
        const std::string p = std::string(c) + "_" + contact + "_";
        const Eigen::Vector3d F(value_at(cop, row, p + "Fx"), value_at(cop, row, p + "Fy"), value_at(cop, row, p + "Fz"));
        const Eigen::Vector3d M(value_at(cop, row, p + "Mx"), value_at(cop, row, p + "My"), value_at(cop, row, p + "Mz"));
        const trial::TrialFrame& f = r.frames[std::size_t(row)];
        const bool loaded = f.inputs[index].cop_G.allFinite();
        const Eigen::Vector3d q = loaded ? Eigen::Vector3d(f.inputs[index].cop_G) : Eigen::Vector3d::Zero();
        const Eigen::Vector3d d = loaded ? Eigen::Vector3d(q - f.foot_origin_G[index]) : Eigen::Vector3d::Zero();
        const Eigen::Vector3d ground_M(M.x() + q.y() * F.z() - q.z() * F.y(), M.y() + q.z() * F.x() - q.x() * F.z(),
                                       M.z() + q.x() * F.y() - q.y() * F.x());
        const Eigen::Vector3d foot_M(-(M.x() + d.y() * F.z() - d.z() * F.y()), -(M.y() + d.z() * F.x() - d.x() * F.z()),
                                     -(M.z() + d.x() * F.y() - d.y() * F.x()));
        const char* axes[] = {"x", "y", "z"};
        for (int a = 0; a < 3; ++a) {
          CAPTURE(a);
          const std::string g = p + "ground_", b = p + foot_body + "_";
          CHECK(std::isfinite(value_at(t, row, g + "F" + axes[a])));
          CHECK(std::abs(value_at(t, row, g + "F" + axes[a]) - F(a)) <= kEightDecimals);
          CHECK(value_at(t, row, g + "F" + axes[a]) == -value_at(t, row, b + "F" + axes[a]));
          CHECK(std::abs(value_at(t, row, g + "M" + axes[a]) - ground_M(a)) <= 4 * kEightDecimals);
          CHECK(std::abs(value_at(t, row, b + "M" + axes[a]) - foot_M(a)) <= 4 * kEightDecimals);
        }
      }
  // The unloaded left contact of frame 0 (NaN CoP): zeros, not NaN.
  CHECK(value_at(t, 0, "total_left_contact_calcn_l_My") == 0.0);
  CHECK(value_at(t, 0, "total_left_contact_ground_Mx") == 0.0);
  // Frame 1, left contact (CoP (0.2, 0, −0.1)): ground My = 2 + (−0.1)(−15) − 0.2 · 10 = 1.5.
  CHECK(std::abs(value_at(t, 1, "total_left_contact_ground_My") - 1.5) <= kEightDecimals);

  // The stance file holds the wrench on the foot at the CoP.
  CHECK(value_at(cop, 1, "total_right_contact_Fy") == 700.0);
  CHECK(value_at(cop, 1, "total_right_contact_My") == 5.0);
  // total, measured, gravity; two contacts; six components.
  CHECK(cop.labels.size() == 3 * 2 * 6);
  CHECK(cop.labels[12] == "measured_right_contact_Fx");
  CHECK(value_at(cop, 1, "measured_right_contact_Fy") == 710.0);
  CHECK(value_at(cop, 1, "measured_right_contact_My") == 0.4);
  // OpenSim's columns for the measured load: its two sides from [T; F] at the measured CoP, as the
  // reactions'. Frame 1, right plate, CoP (0.6, 0, 0.15): ground My = 0.4 + 0.15 · 25 − 0.6 · (−18)
  // = 14.95; foot side −F.
  REQUIRE(t.labels.size() == 3 * 2 * 12);
  CHECK(t.labels[24] == "measured_right_contact_ground_Fx");
  CHECK(t.labels[36] == "measured_left_contact_calcn_l_Fx");  // the foot side first, as total's
  CHECK(std::abs(value_at(t, 1, "measured_right_contact_ground_Fy") - 710.0) <= kEightDecimals);
  CHECK(std::abs(value_at(t, 1, "measured_right_contact_calcn_r_Fy") + 710.0) <= kEightDecimals);
  CHECK(std::abs(value_at(t, 1, "measured_right_contact_ground_My") - 14.95) <= 4 * kEightDecimals);
  // Frame 0, left plate: no load, so zeros (its CoP is NaN).
  CHECK(value_at(t, 0, "measured_left_contact_ground_Fy") == 0.0);
  CHECK(whole_file(reactions_file).find("ground side: +F and M + p_CoP x F about the ground origin") != std::string::npos);

  // foot_side_first must name every contact.
  o.foot_side_first = {true};
  CHECK_THROWS_WITH(trial::write_iaa_outputs(r, model, o), Catch::Contains("foot_side_first has 1 entries for 2 contacts"));
}

TEST_CASE("Stance-format reactions: the wrench on the foot at the CoP, and no OpenSim columns", "[iaa][outputs]") {
  const io::OsimModel osim = io::read_osim(kIaaDir + "subject02_running_RRA_cycle02_sim02_07_v232.osim");
  const trial::TrialResult r = hand_result(osim.model);
  const std::filesystem::path dir = scratch_folder("iaa_outputs_stance_reactions");
  trial::OutputOptions o;
  o.directory = dir.string();
  o.name = "hand";
  o.constraint_reactions = true;
  trial::write_iaa_outputs(r, osim.model, o);
  const io::Table t = io::read_storage((dir / "hand_InducedAccelerations_induced_constraint_reactions.sto").string());
  CHECK(t.labels.front() == "total_right_contact_Fx");
  CHECK(t.labels.size() == 3 * 2 * 6);
  CHECK(t.labels[12] == "measured_right_contact_Fx");
  CHECK(t.labels[24] == "gravity_right_contact_Fx");
  CHECK(value_at(t, 1, "measured_left_contact_Fz") == 8.0);
  CHECK(value_at(t, 0, "measured_right_contact_Fx") == 20.0);
  CHECK(value_at(t, 1, "total_right_contact_Mz") == -2.0);
  CHECK(value_at(t, 1, "gravity_right_contact_Fz") == 5.0);
  CHECK_FALSE(std::filesystem::exists(dir / "hand_stance_contact_wrench_at_cop.sto"));
}

TEST_CASE("Degrees: body α in deg/s² in OpenSim's format, translations only behind the named option", "[iaa][outputs]") {
  const io::OsimModel osim = io::read_osim(kIaaDir + "subject02_running_RRA_cycle02_sim02_07_v232.osim");
  const Model<double>& model = osim.model;
  const trial::TrialResult r = hand_result(model);
  const int tx = model.coordinate_index("pelvis_tx"), tilt = model.coordinate_index("pelvis_tilt");
  REQUIRE(model.coordinate(tx).kind == CoordinateKind::Translational);
  REQUIRE(model.coordinate(tilt).kind == CoordinateKind::Rotational);
  const double deg = 180.0 / 3.14159265358979323846;

  for (const trial::OutputFormat format : {trial::OutputFormat::OpenSim, trial::OutputFormat::Stance})
    for (const bool translations : {false, true}) {
      CAPTURE(trial::to_string(format), translations);
      const std::filesystem::path dir = scratch_folder("iaa_outputs_degrees");
      trial::OutputOptions o;
      o.directory = dir.string();
      o.name = "hand";
      o.coordinates = {"pelvis_tx", "pelvis_tilt"};
      o.format = format;
      o.opensim_degrees_for_translations = translations;
      o.output_precision = 10;
      trial::write_iaa_outputs(r, model, o);
      // The numbers' tolerance: half a unit of the 10th decimal (OpenSim) or exact (stance), plus
      // rounding of the product (|values| < 300).
      const double tol = format == trial::OutputFormat::OpenSim ? 5e-11 + 1e-13 : 1e-13;
      const bool opensim = format == trial::OutputFormat::OpenSim;

      const io::Table body = io::read_storage((dir / "hand_InducedAccelerations_calcn_r.sto").string());
      CHECK(body.labels.front() == "total_X");
      CHECK(io::angles_in_degrees(body) == opensim);
      for (Eigen::Index row = 0; row < 2; ++row) {
        const auto& A = r.frames[std::size_t(row)].result.bodies[0];
        for (Eigen::Index j = 0; j < 2; ++j) {
          const std::string c = r.contributors[std::size_t(j)];
          // α: deg/s² = 180/π × rad/s² in OpenSim's format; rad/s² in stance's. a_cm never converted.
          const double scale = opensim ? deg : 1.0;
          CHECK(std::abs(value_at(body, row, c + "_Ox") - scale * A(0, j)) <= tol);
          CHECK(std::abs(value_at(body, row, c + "_Oy") - scale * A(1, j)) <= tol);
          CHECK(std::abs(value_at(body, row, c + "_Oz") - scale * A(2, j)) <= tol);
          CHECK(std::abs(value_at(body, row, c + "_X") - A(3, j)) <= tol);
          CHECK(std::abs(value_at(body, row, c + "_Y") - A(4, j)) <= tol);
        }
      }
      // total α_x of frame 0: 1 rad/s² = 57.2957795131 deg/s² at 10 decimals.
      if (opensim) CHECK(std::abs(value_at(body, 0, "total_Ox") - 57.2957795131) <= tol);

      const io::Table txf = io::read_storage((dir / "hand_InducedAccelerations_pelvis_tx.sto").string());
      const io::Table tiltf = io::read_storage((dir / "hand_InducedAccelerations_pelvis_tilt.sto").string());
      CHECK(io::angles_in_degrees(txf) == translations);
      CHECK(io::angles_in_degrees(tiltf));
      for (Eigen::Index row = 0; row < 2; ++row) {
        const auto& qdd = r.frames[std::size_t(row)].result.qdd;
        CHECK(std::abs(value_at(txf, row, "total") - (translations ? deg : 1.0) * qdd(tx, 0)) <= tol);
        CHECK(std::abs(value_at(tiltf, row, "gravity") - deg * qdd(tilt, 1)) <= tol);
      }
    }
}

TEST_CASE("Precision: OpenSim's format writes output_precision decimal places, stance's reads back exactly", "[iaa][outputs]") {
  const io::OsimModel osim = io::read_osim(kIaaDir + "subject02_running_RRA_cycle02_sim02_07_v232.osim");
  const Model<double>& model = osim.model;
  trial::TrialResult r = hand_result(model);
  r.frames[1].result.com(0, 0) = 1.0 / 3.0;  // a number no decimal form holds exactly
  const std::filesystem::path dir = scratch_folder("iaa_outputs_precision");
  trial::OutputOptions o;
  o.directory = dir.string();
  o.name = "hand";
  o.constraint_reactions = true;
  o.coordinates = {"pelvis_tilt"};
  o.format = trial::OutputFormat::OpenSim;
  for (const int p : {3, 8, 12}) {
    CAPTURE(p);
    o.output_precision = p;
    const std::vector<std::string> written = trial::write_iaa_outputs(r, model, o);
    REQUIRE(written.size() == 5);  // center_of_mass, pelvis_tilt, calcn_r, reactions, wrench at the CoP
    // OpenSim's "%<p+8>.<p>lf": p decimals, right-aligned in p + 8 characters (time included).
    const std::regex cell(" *-?[0-9]+\\.[0-9]{" + std::to_string(p) + "}");
    for (const std::string& file : written) {
      CAPTURE(file);
      const std::vector<std::string> cells = storage_cells(file);
      REQUIRE(cells.size() >= 6);  // two rows of at least three cells
      std::size_t bad = 0;
      for (const std::string& c : cells)
        if (!std::regex_match(c, cell) || c.size() < std::size_t(p) + 8) ++bad;
      CHECK(bad == 0);
    }
    const io::Table com = io::read_storage((dir / "hand_InducedAccelerations_center_of_mass.sto").string());
    CHECK(std::abs(value_at(com, 1, "total_X") - 1.0 / 3.0) <= 0.5 * std::pow(10.0, -p) + 1e-16);
    CHECK(std::abs(value_at(com, 1, "total_X") - 1.0 / 3.0) > 1e-17);  // rounded, not exact
  }
  // Stance's format: the shortest form that reads back exactly.
  o.format = trial::OutputFormat::Stance;
  trial::write_iaa_outputs(r, model, o);
  const io::Table com = io::read_storage((dir / "hand_InducedAccelerations_center_of_mass.sto").string());
  CHECK(value_at(com, 1, "total_X") == 1.0 / 3.0);
  CHECK(storage_cells((dir / "hand_InducedAccelerations_center_of_mass.sto").string()).at(0) == "0.1");

  // Times that would print the same are refused, naming both; a precision beyond 30 too.
  o.format = trial::OutputFormat::OpenSim;
  o.output_precision = 0;
  CHECK_THROWS_WITH(trial::write_iaa_outputs(r, model, o), Catch::Contains("at 0 decimal places the times 0.1 and 0.2 s"));
  o.output_precision = 31;
  CHECK_THROWS_WITH(trial::write_iaa_outputs(r, model, o), Catch::Contains("output_precision is 31"));
}

TEST_CASE("The mass-centre file: a measured column beside total when the measured loads are every external force", "[iaa][outputs]") {
  const io::OsimModel osim = io::read_osim(kIaaDir + "subject02_running_RRA_cycle02_sim02_07_v232.osim");
  const Model<double>& model = osim.model;
  trial::TrialResult r = hand_result(model);
  const std::filesystem::path dir = scratch_folder("iaa_outputs_measured");
  trial::OutputOptions o;
  o.directory = dir.string();
  o.name = "hand";
  const std::string file = (dir / "hand_InducedAccelerations_center_of_mass.sto").string();
  // A root that does not translate freely (two_way_applicable false): no measured column, and why.
  trial::write_iaa_outputs(r, model, o);
  io::Table com = io::read_storage(file);
  CHECK(com.labels == std::vector<std::string>{"total_X", "total_Y", "total_Z", "gravity_X", "gravity_Y", "gravity_Z"});
  CHECK(contains_text(whole_file(file), "no measured column: the model's root does not translate freely"));
  // A free root: (Σ measured F)/m + g, both plates summed (frame 1: (13, 1100, −10) N over 66.6 kg).
  r.two_way_applicable = true;
  trial::write_iaa_outputs(r, model, o);
  com = io::read_storage(file);
  REQUIRE(com.labels.size() == 9);
  CHECK(com.labels[3] == "measured_X");
  CHECK(com.labels[6] == "gravity_X");
  const double m = model.total_mass();
  CHECK(m == Approx(66.6).margin(0.05));  // PROVENANCE: 66.60 kg
  CHECK(value_at(com, 1, "measured_X") == 13.0 / m);
  CHECK(value_at(com, 1, "measured_Y") == 1100.0 / m - 9.80665);
  CHECK(value_at(com, 1, "measured_Z") == -10.0 / m);
  CHECK(value_at(com, 0, "measured_Y") == 650.0 / m - 9.80665);
  CHECK(contains_text(whole_file(file), "measured_X Y Z: what the measured ground reactions imply"));
}
