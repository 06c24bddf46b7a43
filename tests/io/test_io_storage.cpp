// The .sto/.mot reader and writer and the coordinate/muscle-state mapping, on the real OpenSim files of
// data/ (expectations from the files themselves and their PROVENANCE.md) and on small malformed files.

#include <stance/samples/reference_gait_model.hpp>

#include <stance/io/storage.hpp>

#include "support/data_files.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <string>
#include <vector>

using namespace stance;
using namespace stance::io;
using Catch::Contains;

using stance::testing::data_path;
using stance::testing::has_warning;
using stance::testing::kData;
using stance::testing::kPi;

namespace {

namespace fs = std::filesystem;

/// A fresh scratch directory for this test program's temporary files.
const fs::path& scratch() {
  static const fs::path dir = [] {
    fs::path d = fs::temp_directory_path() / "stance_test_io_storage";
    fs::remove_all(d);
    fs::create_directories(d);
    return d;
  }();
  return dir;
}

std::string write_temp(const std::string& name, const std::string& content) {
  const fs::path p = scratch() / name;
  std::ofstream out(p, std::ios::binary);
  out << content;
  return p.string();
}

/// Runs `f`, which must throw FileError, and returns it.
template <class F> FileError file_error_of(F&& f) {
  try {
    f();
  } catch (const FileError& e) {
    return e;
  }
  FAIL("expected a FileError");
  return FileError(FileLocation{}, "");
}

FileError read_error(const std::string& name, const std::string& content, const ReadOptions& options = {}) {
  const std::string path = write_temp(name, content);
  return file_error_of([&] { read_storage(path, options); });
}

const char* const kSmallHeader = "small\nversion=1\nnRows=3\nnColumns=3\ninDegrees=no\nendheader\n";

Model<double> two_coordinate_model() {
  const auto mass = MassProperties<double>::from_moments(1.0, Eigen::Vector3d::Zero(), 0.1, 0.1, 0.1);
  ModelBuilder<double> builder("two");
  builder.add_body("slide", "ground", Joint<double>::slider("rail", "rail_x"), mass);
  builder.add_body("thigh", "slide", Joint<double>::pin("hip", "hip_flexion"), mass);
  builder.coordinate("hip_flexion").default_value = 0.25;
  return builder.build();
}

}  // namespace

TEST_CASE("every .sto and .mot bundled in data/ reads", "[io][storage]") {
  int files = 0;
  for (const fs::directory_entry& entry : fs::recursive_directory_iterator(kData)) {
    const std::string ext = entry.path().extension().string();
    if (!entry.is_regular_file() || (ext != ".sto" && ext != ".mot")) continue;
    ++files;
    const std::string path = entry.path().string();
    INFO(path);
    Table table;
    REQUIRE_NOTHROW(table = read_storage(path));
    REQUIRE(table.rows() > 0);
    CHECK(table.values.rows() == table.rows());
    CHECK(table.values.cols() == static_cast<Eigen::Index>(table.labels.size()));
    CHECK(table.data_first_line > 0);
    for (std::size_t r = 1; r < table.time.size(); ++r) CHECK(table.time[r] > table.time[r - 1]);
    // None of the bundled files has a NaN or infinite cell (checked with grep over their data rows).
    CHECK(table.values.allFinite());
    // Every header count agrees with its file except the one PROVENANCE.md calls wrong.
    if (entry.path().filename() == "subject02_running_grf.mot") {
      CHECK(table.warnings.size() == 2);
    } else {
      CHECK(table.warnings.empty());
      const auto n = table.header.count("nRows") ? table.header.at("nRows") : table.header.at("datarows");
      CHECK(std::stol(n) == table.rows());
    }
  }
  CHECK(files >= 30);  // 30 at the time of writing; a data folder that lost files should not pass
}

TEST_CASE("facts from the PROVENANCE files", "[io][storage]") {
  SECTION("hamner 2.x IK: SIMM header after a version=1-like block, no inDegrees") {
    const Table t = read_storage(data_path("running_hamner2010_subject02_iaa/subject02_running_arms_ik.mot"));
    CHECK(t.rows() == 600);
    CHECK(t.time.front() == 0.0);
    CHECK(t.time.back() == 9.983);
    CHECK(t.labels.size() == 160);  // 37 coordinates then 123 marker columns
    CHECK(!t.in_degrees.has_value());
    CHECK(angles_in_degrees(t));  // unversioned .mot: OpenSim's Storage reads it in degrees
    CHECK(t.name == "subject02_running_arms");
    CHECK(t.header.at("datarows") == "600");
    CHECK(t.header.at("range") == "0.000000 9.983000");
    CHECK(t.data_first_line == 13);
    const Model<double> model = samples::make_reference_gait_model();
    std::set<std::string> first37(t.labels.begin(), t.labels.begin() + 37);
    std::set<std::string> coordinates;
    for (const Coordinate<double>& c : model.coordinates()) coordinates.insert(c.name);
    CHECK(first37 == coordinates);
  }
  SECTION("hamner v4 GRF: wrong SIMM header counts are warnings, the rows win") {
    const Table t = read_storage(data_path("running_hamner2010_subject02_v4/subject02_running_grf.mot"));
    CHECK(t.rows() == 601);
    CHECK(t.time.front() == 0.0);
    CHECK(t.time.back() == 10.0);
    CHECK(t.labels.size() == 41);
    CHECK(has_warning(t.warnings, "header says datarows 901, file has 601 rows"));
    CHECK(has_warning(t.warnings, "range 0.000000 15.000000"));
    CHECK(t.name == "subject02_running.mot");
    CHECK(t.labels[0] == "pelvis_tx");  // labels padded with spaces in this file
  }
  SECTION("hamner 600 Hz GRF, peak vertical force") {
    const Table t = read_storage(data_path("running_hamner2010_subject02_iaa/subject02_grf_HiFreq.mot"));
    CHECK(t.rows() == 439);
    CHECK(t.time.front() == 0.7);
    CHECK(t.time.back() == 1.43);
    // Times are printed with 4 decimals, so each step is 1/600 s to within 1e-4 s.
    for (std::size_t r = 1; r < t.time.size(); ++r) CHECK(std::abs(t.time[r] - t.time[r - 1] - 1.0 / 600.0) < 1e-4);
    CHECK(t.in_degrees == std::optional<bool>(true));
    CHECK(t.name == "myname");
    const double peak = std::max(t.column_values("ground_force_vy").maxCoeff(), t.column_values("1_ground_force_vy").maxCoeff());
    CHECK(peak == Approx(1548.0).margin(1.0));  // PROVENANCE: ≈ 1548 N
  }
  SECTION("rajagopal 1 kHz GRF") {
    const Table t = read_storage(data_path("running_rajagopal2016_subject01/subject01_grf.mot"));
    CHECK(t.rows() == 5091);
    CHECK(t.time.front() == 0.23);
    CHECK(t.time.back() == 5.32);
    for (std::size_t r = 1; r < t.time.size(); ++r) CHECK(std::abs(t.time[r] - t.time[r - 1] - 1e-3) < 1e-9);
    const double peak = std::max(t.column_values("R_ground_force_vy").maxCoeff(), t.column_values("L_ground_force_vy").maxCoeff());
    CHECK(peak == Approx(1977.0).margin(1.0));  // PROVENANCE: ~1977 N
  }
  SECTION("hamner CMC states at the IAA times") {
    const Table t = read_storage(data_path("running_hamner2010_subject02_iaa/subject02_running_CMC_states_at_IAA_times.sto"));
    CHECK(t.rows() == 36);
    CHECK(t.time.front() == 0.74);
    CHECK(t.time.back() == 1.02);
    CHECK(t.labels.size() == 258);  // 37 q, 37 u, 92 activations and 92 fibre lengths
    CHECK(std::count(t.time.begin(), t.time.end(), 0.817859375) == 1);
    CHECK(!t.in_degrees.has_value());
    CHECK(!angles_in_degrees(t));  // an unversioned .sto is in radians
    CHECK(t.name == "subject02_running_CMC_states");
  }
  SECTION("walking gait2392 GRF and IK") {
    const Table grf = read_storage(data_path("walking_gait2392_subject01/subject01_walk1_grf.mot"));
    CHECK(grf.rows() == 1501);
    CHECK(grf.time.front() == 0.0);
    CHECK(grf.time.back() == 2.5);
    const double peak = std::max(grf.column_values("ground_force_vy").maxCoeff(), grf.column_values("1_ground_force_vy").maxCoeff());
    CHECK(peak == Approx(810.0).margin(1.0));  // PROVENANCE: ~810 N
    const Table ik = read_storage(data_path("walking_gait2392_subject01/subject01_walk1_ik.mot"));
    CHECK(ik.rows() == 211);
    CHECK(ik.time.front() == 0.5);
    CHECK(ik.time.back() == 4.0);
    CHECK(ik.labels.size() == 23);
    CHECK(ik.header.at("version") == "1");
  }
}

TEST_CASE("column lookup names the file and similar labels", "[io][storage]") {
  const std::string path = data_path("running_rajagopal2016_subject01/subject01_grf.mot");
  const Table t = read_storage(path);
  CHECK(t.has("R_ground_force_vy"));
  CHECK(!t.has("r_ground_force_vy"));  // labels are case-sensitive
  CHECK(!t.has("time"));
  CHECK(t.column("R_ground_force_vx") == 0);
  CHECK(t.column_values("R_ground_force_vy")(0) == 1194.667969);  // first row of the file
  CHECK_THROWS_WITH(t.column("ground_force_vy"), Contains(path) && Contains("no column 'ground_force_vy'") &&
                                                     Contains("'R_ground_force_vy'") && Contains("'L_ground_force_vy'"));
  CHECK_THROWS_WITH(t.column("zzzz"), Contains("none has a similar label"));
  CHECK_THROWS_WITH(t.column("time"), Contains("Table::time"));
  CHECK_THROWS_AS(t.column("x"), FileError);
}

TEST_CASE("coordinates from the 2.x IK file: metres kept, degrees converted", "[io][storage][coordinates]") {
  const Model<double> model = samples::make_reference_gait_model();
  const Table t = read_storage(data_path("running_hamner2010_subject02_iaa/subject02_running_arms_ik.mot"));
  const CoordinateColumns cols = find_coordinate_columns(model, t, StateKind::Value);
  REQUIRE(cols.column.size() == 37);
  for (Eigen::Index c : cols.column) CHECK(c >= 0);
  const Eigen::MatrixXd q = coordinates_from_table(model, t, StateKind::Value);
  REQUIRE(q.rows() == 600);
  REQUIRE(q.cols() == 37);
  // First data row of the file (line 13): pelvis_tx 0.78106048 m, hip_flexion_r -31.81285233 deg.
  CHECK(q(0, model.coordinate_index("pelvis_tx")) == 0.78106048);
  CHECK(q(0, model.coordinate_index("hip_flexion_r")) == Approx(-31.81285233 * kPi / 180.0).epsilon(1e-15));
  CHECK(q(0, model.coordinate_index("hip_flexion_r")) == Approx(-0.5552390).margin(1e-7));
  const Eigen::MatrixXd q_forced = coordinates_from_table(model, t, StateKind::Value, AngleUnits::Degrees);
  CHECK(q_forced == q);
  const Eigen::MatrixXd q_raw = coordinates_from_table(model, t, StateKind::Value, AngleUnits::Radians);
  CHECK(q_raw(0, model.coordinate_index("hip_flexion_r")) == -31.81285233);
  CHECK(q_raw(0, model.coordinate_index("pelvis_tx")) == 0.78106048);
}

TEST_CASE("coordinates and speeds from 2.x states (_u labels)", "[io][storage][coordinates]") {
  const Model<double> model = samples::make_reference_gait_model();
  const Table t = read_storage(data_path("running_hamner2010_subject02_iaa/subject02_running_CMC_states_at_IAA_times.sto"));
  const Eigen::MatrixXd q = coordinates_from_table(model, t, StateKind::Value);
  const Eigen::MatrixXd u = coordinates_from_table(model, t, StateKind::Speed);
  // First data row of the file (time 0.74), in rad, rad/s and m/s: no conversion.
  CHECK(q(0, model.coordinate_index("knee_angle_r")) == -0.763645628);
  CHECK(u(0, model.coordinate_index("pelvis_tilt")) == 0.461018574);
  CHECK(u(0, model.coordinate_index("knee_angle_r")) == -10.46797643);
  CHECK(u(0, model.coordinate_index("pelvis_tx")) == 0.050470987);
  CHECK(find_coordinate_columns(model, t, StateKind::Speed).column[0] == t.column("pelvis_tilt_u"));
  CHECK(t.values(0, find_muscle_state_column(t, "glut_med1_r", "activation")) == 0.017788008);

  SECTION("a states file missing one _u column reports it, never takes the value column") {
    Table cut = t;
    const Eigen::Index k = cut.column("knee_angle_r_u");
    cut.labels[static_cast<std::size_t>(k)] = "renamed";
    const FileError e = file_error_of([&] { coordinates_from_table(model, cut, StateKind::Speed); });
    CHECK_THAT(e.what(), Contains("no speed column for 1 of the 37") && Contains("'knee_angle_r'") && Contains("'knee_angle_r_u'"));
    std::vector<std::string> warnings;
    const Eigen::MatrixXd u_cut = coordinates_from_table(model, cut, StateKind::Speed, AngleUnits::FromHeader, true, &warnings);
    CHECK(u_cut.col(model.coordinate_index("knee_angle_r")).isZero(0.0));
    REQUIRE(warnings.size() == 1);
    CHECK_THAT(warnings[0], Contains("'knee_angle_r'") && Contains("zeros"));
  }
}

TEST_CASE("4.0-beta <joint>/<coord>/value and 4.x /jointset/ labels map to the same coordinates",
          "[io][storage][coordinates]") {
  const Model<double> model = samples::make_reference_gait_model();
  const Table states = read_storage(data_path("running_rajagopal2016_subject01/cmc_states.sto"));
  const Eigen::MatrixXd q = coordinates_from_table(model, states, StateKind::Value);
  const Eigen::MatrixXd u = coordinates_from_table(model, states, StateKind::Speed);
  REQUIRE(q.rows() == 456);
  // The file's knee joint is walker_knee_r, the model's knee_r: the coordinate segment decides.
  CHECK(states.labels[static_cast<std::size_t>(find_coordinate_columns(model, states, StateKind::Value)
                                                   .column[static_cast<std::size_t>(model.coordinate_index("knee_angle_r"))])] ==
        "walker_knee_r/knee_angle_r/value");
  CHECK(q(0, model.coordinate_index("pelvis_tilt")) == -0.23248183);   // first row of the file, rad
  CHECK(u(0, model.coordinate_index("pelvis_tilt")) == 0.15216921);    // rad/s
  CHECK(q(0, model.coordinate_index("pelvis_tx")) == 1.02289755);

  SECTION("the CMC Kinematics_q/u files (degrees, bare labels) agree at the common time 0.87 s") {
    const Table kq = read_storage(data_path("running_rajagopal2016_subject01/cmc_Kinematics_q.sto"));
    const Table ku = read_storage(data_path("running_rajagopal2016_subject01/cmc_Kinematics_u.sto"));
    REQUIRE(kq.time[0] == states.time[0]);
    const Eigen::MatrixXd q2 = coordinates_from_table(model, kq, StateKind::Value);
    const Eigen::MatrixXd u2 = coordinates_from_table(model, ku, StateKind::Speed);  // bare labels taken as speeds
    // Both files print 8 decimals: 5e-9 in rad (states) and 5e-9 deg = 9e-11 rad (kinematics).
    CHECK((q2.row(0) - q.row(0)).cwiseAbs().maxCoeff() < 1e-8);
    CHECK((u2.row(0) - u.row(0)).cwiseAbs().maxCoeff() < 1e-8);
  }

  SECTION("the same table relabelled in 4.x and 2.x styles gives the same matrices") {
    Table v4 = states;
    Table v2 = states;
    for (std::size_t k = 0; k < states.labels.size(); ++k) {
      const std::string& l = states.labels[k];
      const bool coordinate = l.size() > 6 && (l.compare(l.size() - 6, 6, "/value") == 0 || l.compare(l.size() - 6, 6, "/speed") == 0);
      if (!coordinate) continue;
      v4.labels[k] = "/jointset/" + l;
      const std::string path = l.substr(0, l.size() - 6);
      const std::string name = path.substr(path.rfind('/') + 1);
      v2.labels[k] = l.compare(l.size() - 6, 6, "/value") == 0 ? name : name + "_u";
    }
    v4.file = (scratch() / "cmc_states_v4.sto").string();
    write_storage(v4.file, v4);
    const Table v4_read = read_storage(v4.file);
    CHECK(v4_read.labels[0] == "/jointset/ground_pelvis/pelvis_tilt/value");
    CHECK(coordinates_from_table(model, v4_read, StateKind::Value) == q);
    CHECK(coordinates_from_table(model, v4_read, StateKind::Speed) == u);
    CHECK(coordinates_from_table(model, v2, StateKind::Value) == q);
    CHECK(coordinates_from_table(model, v2, StateKind::Speed) == u);
  }

  SECTION("muscle states in the 4.0-beta style; rigid-tendon muscles have no fibre length") {
    CHECK(states.labels[static_cast<std::size_t>(find_muscle_state_column(states, "addbrev_r", "activation"))] ==
          "addbrev_r/activation");
    CHECK_THROWS_WITH(find_muscle_state_column(states, "addbrev_r", "fiber_length"),
                      Contains("cmc_states.sto") && Contains("muscle 'addbrev_r'") && Contains("'addbrev_r/activation'"));
    CHECK_THROWS_WITH(find_muscle_state_column(states, "soleus", "activation"), Contains("'soleus_r/activation'"));
  }
}

TEST_CASE("a small hand-written 4.x file maps coordinates and muscle states", "[io][storage][coordinates]") {
  const Model<double> model = two_coordinate_model();
  const std::string path = write_temp("v4_states.sto",
                                      "states\nversion=1\nnRows=2\nnColumns=6\ninDegrees=no\nendheader\n"
                                      "time\t/jointset/hip/hip_flexion/value\t/jointset/rail/rail_x/value\t"
                                      "/jointset/hip/hip_flexion/speed\t/jointset/rail/rail_x/speed\t/forceset/soleus_r/activation\n"
                                      "0\t0.5\t1.5\t-2\t3\t0.1\n"
                                      "0.01\t0.6\t1.6\t-2.5\t3.5\t0.2\n");
  const Table t = read_storage(path);
  const Eigen::MatrixXd q = coordinates_from_table(model, t, StateKind::Value);
  const Eigen::MatrixXd u = coordinates_from_table(model, t, StateKind::Speed);
  // Model order is (rail_x, hip_flexion); the file's is the other way round.
  CHECK(q(0, 0) == 1.5);
  CHECK(q(0, 1) == 0.5);
  CHECK(q(1, 1) == 0.6);
  CHECK(u(1, 0) == 3.5);
  CHECK(u(1, 1) == -2.5);
  CHECK(find_muscle_state_column(t, "soleus_r", "activation") == 4);

  SECTION("degrees convert only rotational coordinates") {
    const Eigen::MatrixXd qd = coordinates_from_table(model, t, StateKind::Value, AngleUnits::Degrees);
    CHECK(qd(0, 0) == 1.5);
    CHECK(qd(0, 1) == Approx(0.5 * kPi / 180.0).epsilon(1e-15));
  }
  SECTION("two columns for one coordinate are an error naming both") {
    Table both = t;
    both.labels[2] = "hip_flexion_u";
    both.labels[0] = "hip_flexion";
    both.labels[4] = "/jointset/hip/hip_flexion/value";
    CHECK_THROWS_WITH(coordinates_from_table(model, both, StateKind::Value),
                      Contains(path) && Contains("'hip_flexion'") && Contains("'/jointset/hip/hip_flexion/value'"));
  }
  SECTION("missing coordinates: default value (q) or zero (u) with a warning, when allowed") {
    Table one = t;
    one.labels[1] = "other_value";
    one.labels[3] = "other_speed";
    CHECK_THROWS_WITH(coordinates_from_table(model, one, StateKind::Value), Contains("'rail_x'"));
    std::vector<std::string> warnings;
    const Eigen::MatrixXd q1 = coordinates_from_table(model, one, StateKind::Value, AngleUnits::FromHeader, true, &warnings);
    CHECK(q1(0, 0) == 0.0);
    CHECK(q1(0, 1) == 0.5);
    Table none = t;
    none.labels[0] = "a";
    none.labels[1] = "b";
    const Eigen::MatrixXd q2 = coordinates_from_table(model, none, StateKind::Value, AngleUnits::FromHeader, true, &warnings);
    CHECK(q2(1, 1) == 0.25);  // the model's default value of hip_flexion
    REQUIRE(warnings.size() == 2);
    CHECK_THAT(warnings[1], Contains("'rail_x'") && Contains("'hip_flexion'") && Contains("default values"));
  }
  SECTION("a non-finite coordinate value is an error naming it and the time") {
    const std::string nan_path = write_temp("nan_state.sto",
                                            "version=1\nendheader\ntime\thip_flexion\trail_x\n0\t0.1\t1\n0.5\tnan\t2\n");
    const Table with_nan = read_storage(nan_path);
    CHECK(std::isnan(with_nan.values(1, 0)));
    CHECK_THROWS_WITH(coordinates_from_table(model, with_nan, StateKind::Value),
                      Contains(nan_path) && Contains("'hip_flexion'") && Contains("time 0.5"));
  }
}

TEST_CASE("missing coordinates are listed together; a wrong inDegrees=no is flagged", "[io][storage][coordinates]") {
  const Model<double> model = samples::make_reference_gait_model();
  // gait2392 has no arms: the 14 arm coordinates of the 37-coordinate model are missing.
  const Table kq = read_storage(data_path("walking_gait2392_subject01/subject01_walk1_Kinematics_q.sto"));
  const FileError e = file_error_of([&] { coordinates_from_table(model, kq, StateKind::Value); });
  CHECK_THAT(e.what(), Contains("subject01_walk1_Kinematics_q.sto") && Contains("14 of the 37") &&
                           Contains("'arm_flex_r'") && Contains("'wrist_dev_l'") && Contains("'pro_sup_l'"));
  // PROVENANCE: this CMC output says inDegrees=no but holds degrees.
  CHECK(kq.in_degrees == std::optional<bool>(false));
  std::vector<std::string> warnings;
  const Eigen::MatrixXd q = coordinates_from_table(model, kq, StateKind::Value, AngleUnits::FromHeader, true, &warnings);
  CHECK(has_warning(warnings, "exceed 2*pi"));
  CHECK(has_warning(warnings, "write inDegrees=yes in its header"));
  warnings.clear();
  const Eigen::MatrixXd qd = coordinates_from_table(model, kq, StateKind::Value, AngleUnits::Degrees, true, &warnings);
  CHECK(!has_warning(warnings, "exceed 2*pi"));
  const int hip = model.coordinate_index("hip_flexion_r");
  CHECK(q(0, hip) == 18.16813630);  // first row of the file
  CHECK(qd(0, hip) == Approx(18.16813630 * kPi / 180.0).epsilon(1e-15));
  CHECK(qd(0, model.coordinate_index("pelvis_tx")) == 0.58746651);
  CHECK(qd.col(model.coordinate_index("arm_flex_r")).isZero(0.0));
}

TEST_CASE("OpenSim's fixed-point numbers: p decimal places in p + 8 characters", "[io][storage][write]") {
  Table t;
  t.labels = {"a", "b", "c"};
  t.time = {0.0, 0.0125};
  t.values.resize(2, 3);
  t.values << 1.0 / 3.0, -2.5, std::numeric_limits<double>::quiet_NaN(),  //
      123456789.5, -1e-12, std::numeric_limits<double>::infinity();
  const std::string path = (scratch() / "fixed.sto").string();
  StorageWriteOptions fixed;
  fixed.fixed_decimals = 4;
  write_storage(path, t, fixed);
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  // "%12.4lf" as OpenSim's IO::GetDoubleOutputFormat for output_precision 4; NaN as stance writes it.
  CHECK(text.str().find("time\ta\tb\tc\n      0.0000\t      0.3333\t     -2.5000\tNaN\n") != std::string::npos);
  CHECK(text.str().find("\n      0.0125\t123456789.5000\t     -0.0000\t         inf\n") != std::string::npos);
  const Table back = read_storage(path);
  CHECK(back.values(0, 0) == 0.3333);
  CHECK(back.values(1, 0) == 123456789.5);
  CHECK(std::isnan(back.values(0, 2)));
  // Times that print alike would not read back; more than 30 places are not written.
  fixed.fixed_decimals = 1;
  CHECK_THROWS_WITH(write_storage(path, t, fixed),
                    Contains("at 1 decimal places the times 0 and 0.0125 s (rows 0 and 1) print as 0.0 and 0.0"));
  fixed.fixed_decimals = 31;
  CHECK_THROWS_WITH(write_storage(path, t, fixed), Contains("at most 30 decimal places"));
}

TEST_CASE("write then read is bit-identical", "[io][storage][write]") {
  SECTION("a real table") {
    const Table t = read_storage(data_path("running_hamner2010_subject02_iaa/subject02_grf_HiFreq.mot"));
    const std::string path = (scratch() / "roundtrip_grf.mot").string();
    write_storage(path, t);
    const Table back = read_storage(path);
    CHECK(back.labels == t.labels);
    CHECK(back.time == t.time);
    CHECK(back.values == t.values);
    CHECK(back.name == "myname");
    CHECK(back.in_degrees == std::optional<bool>(true));
    CHECK(back.warnings.empty());
    CHECK(back.header.at("nRows") == "439");
    CHECK(back.header.at("nColumns") == "19");
  }
  SECTION("awkward values") {
    Table t;
    t.labels = {"a", "b", "/jointset/j/c/value"};
    t.time = {-1e-7, 0.1 + 0.2, 1.0 / 3.0, 1e9};
    t.values.resize(4, 3);
    t.values << 1.0 / 3.0, -0.0, std::numeric_limits<double>::denorm_min(),  //
        std::numeric_limits<double>::max(), std::numeric_limits<double>::lowest(), 1e-300,  //
        kPi, -2.5e17 + 1.0, std::numeric_limits<double>::min(),  //
        0.1, 123456789.12345678, -1e-5;
    const std::string path = (scratch() / "awkward.sto").string();
    write_storage(path, t);
    const Table back = read_storage(path);
    CHECK(back.labels == t.labels);
    CHECK(back.name == "awkward");  // the file's stem when the table has no name
    CHECK(back.in_degrees == std::optional<bool>(false));
    REQUIRE(back.time.size() == t.time.size());
    CHECK(std::memcmp(back.time.data(), t.time.data(), t.time.size() * sizeof(double)) == 0);
    REQUIRE(back.values.rows() == 4);
    REQUIRE(back.values.cols() == 3);
    CHECK(std::memcmp(back.values.data(), t.values.data(), 12 * sizeof(double)) == 0);  // -0.0 included
  }
  SECTION("NaN and infinity are written and read back, with a warning") {
    Table t;
    t.name = "gaps";
    t.labels = {"fy"};
    t.time = {0.0, 0.5};
    t.values.resize(2, 1);
    t.values << std::numeric_limits<double>::quiet_NaN(), -std::numeric_limits<double>::infinity();
    const std::string path = (scratch() / "gaps.mot").string();
    write_storage(path, t);
    const Table back = read_storage(path);
    CHECK(std::isnan(back.values(0, 0)));
    CHECK(back.values(1, 0) == -std::numeric_limits<double>::infinity());
    CHECK(has_warning(back.warnings, "1 cell(s) are NaN (first at line 8, column 'fy')"));
    CHECK(has_warning(back.warnings, "1 cell(s) are infinite"));
  }
  SECTION("bad tables and unwritable paths") {
    Table t;
    t.labels = {"a"};
    t.time = {0.0, 1.0};
    t.values = Eigen::MatrixXd::Zero(2, 1);
    const std::string path = (scratch() / "bad.sto").string();
    Table wrong = t;
    wrong.values = Eigen::MatrixXd::Zero(3, 1);
    CHECK_THROWS_AS(write_storage(path, wrong), std::invalid_argument);
    wrong = t;
    wrong.time = {1.0, 1.0};
    CHECK_THROWS_WITH(write_storage(path, wrong), Contains("does not increase strictly"));
    wrong = t;
    wrong.labels = {"a b"};
    CHECK_THROWS_WITH(write_storage(path, wrong), Contains("'a b'"));
    wrong = t;
    wrong.labels = {"Time"};
    CHECK_THROWS_AS(write_storage(path, wrong), std::invalid_argument);
    wrong = t;
    wrong.name = "x=y";
    CHECK_THROWS_AS(write_storage(path, wrong), std::invalid_argument);
    const std::string nowhere = (scratch() / "no_such_dir" / "x.sto").string();
    const FileError e = file_error_of([&] { write_storage(nowhere, t); });
    CHECK(e.where().file == nowhere);
    CHECK_THAT(e.what(), Contains("cannot be opened for writing"));
  }
}

TEST_CASE("accepted variations: CRLF, spaces, blank lines, NaN spellings, DataTable header", "[io][storage]") {
  SECTION("Windows line endings, trailing blanks, space separation, blank lines at the end, 'Time'") {
    const std::string path = write_temp("crlf.mot", "name line \r\nversion=1\r\nnRows=2\r\ninDegrees = yes \t\r\nendheader\r\n\r\n"
                                                    "Time   a \t b \t\r\n"
                                                    "  0   1  +2 \r\n"
                                                    "0.5\t3\t4.5e-1\t\r\n\r\n\r\n");
    const Table t = read_storage(path);
    CHECK(t.name == "name line");
    CHECK(t.in_degrees == std::optional<bool>(true));
    CHECK(t.labels == std::vector<std::string>{"a", "b"});
    CHECK(t.rows() == 2);
    CHECK(t.values(0, 1) == 2.0);
    CHECK(t.values(1, 1) == 0.45);
    CHECK(t.data_first_line == 8);
    CHECK(t.warnings.empty());
  }
  SECTION("NaN spellings, MSVC specials and infinities are read and counted") {
    const std::string path = write_temp("specials.sto", std::string(kSmallHeader) + "time\ta\tb\n"
                                                        "0\tnan\tNaN\n0.1\t-1.#IND\t1.#QNAN\n0.2\tinf\t-1.#INF00\n");
    const Table t = read_storage(path);
    CHECK(std::isnan(t.values(0, 0)));
    CHECK(std::isnan(t.values(1, 0)));
    CHECK(std::isnan(t.values(1, 1)));
    CHECK(t.values(2, 0) == std::numeric_limits<double>::infinity());
    CHECK(t.values(2, 1) == -std::numeric_limits<double>::infinity());
    CHECK(has_warning(t.warnings, "4 cell(s) are NaN (first at line 8, column 'a')"));
    CHECK(has_warning(t.warnings, "2 cell(s) are infinite (first at line 10, column 'a')"));
  }
  SECTION("DataTable (version=3) header, no name line") {
    const std::string path = write_temp("datatable.sto", "DataType=double\nversion=3\nOpenSimVersion=4.1\nendheader\n"
                                                         "time\t/forceset/m/activation\n0\t0.5\n1\t0.25\n");
    const Table t = read_storage(path);
    CHECK(t.name.empty());
    CHECK(t.header.at("OpenSimVersion") == "4.1");
    CHECK(t.header.at("version") == "3");
    CHECK(!angles_in_degrees(t));
    CHECK(find_muscle_state_column(t, "m", "activation") == 0);
  }
  SECTION("a repeated identical row is merged with a warning") {
    const std::string path = write_temp("repeat.sto", std::string(kSmallHeader) + "time\ta\tb\n0\t1\t2\n0.9\t3\t4\n0.9\t3\t4\n1\t5\t6\n");
    const Table t = read_storage(path);
    CHECK(t.rows() == 3);
    CHECK(t.time == std::vector<double>{0.0, 0.9, 1.0});
    CHECK(t.values(2, 1) == 6.0);
    CHECK(has_warning(t.warnings, "merged 1 repeated row(s)"));
    CHECK(has_warning(t.warnings, "time 0.9 at line 10 (same as line 9)"));
    CHECK(has_warning(t.warnings, "header says nRows=3, file has 4 rows"));
  }
}

TEST_CASE("malformed files are rejected with file:line:column", "[io][storage][errors]") {
  SECTION("missing file and directory: file, no line") {
    const std::string missing = (scratch() / "does_not_exist.sto").string();
    const FileError e = file_error_of([&] { read_storage(missing); });
    CHECK(e.where().file == missing);
    CHECK(e.where().line == 0);
    CHECK_THAT(e.what(), Contains(missing) && Contains("no such file"));
    const FileError d = file_error_of([&] { read_storage(scratch().string()); });
    CHECK_THAT(d.what(), Contains("directory"));
    const FileError empty = read_error("empty.sto", "");
    CHECK_THAT(empty.what(), Contains("empty.sto") && Contains("empty"));
  }
  SECTION("no endheader: at the last line") {
    const FileError e = read_error("no_end.sto", "name\nversion=1\ntime\ta\n0\t1\n");
    CHECK_THAT(e.what(), Contains("no_end.sto:4:") && Contains("endheader"));
    CHECK(e.where().line == 4);
  }
  SECTION("no label line") {
    const FileError e = read_error("no_labels.sto", "name\nversion=1\nendheader\n\n\n");
    CHECK_THAT(e.what(), Contains("no_labels.sto:5") && Contains("no column labels"));
  }
  SECTION("first label not time") {
    const FileError e = read_error("no_time.sto", "x\nendheader\n  frame\ta\n0\t1\n");
    CHECK_THAT(e.what(), Contains("no_time.sto:3:3:") && Contains("'frame'") && Contains("'time'"));
  }
  SECTION("duplicate labels: both columns named") {
    const FileError e = read_error("dup.sto", "x\nendheader\ntime\ta\tb\ta\n0\t1\t2\t3\n");
    CHECK_THAT(e.what(), Contains("dup.sto:3:10:") && Contains("duplicate column label 'a'") && Contains("columns 2") &&
                             Contains("and 4"));
    const FileError t = read_error("dup_time.sto", "x\nendheader\ntime\ta\ttime\n0\t1\t2\n");
    CHECK_THAT(t.what(), Contains("dup_time.sto:3:8:") && Contains("'time'"));
  }
  SECTION("too few and too many cells") {
    const FileError few = read_error("few.sto", std::string(kSmallHeader) + "time\ta\tb\n0\t1\t2\n0.1\t1\n");
    CHECK_THAT(few.what(), Contains("few.sto:9:6:") && Contains("2 cells") && Contains("3 column labels") && Contains("'b'"));
    const FileError many = read_error("many.sto", std::string(kSmallHeader) + "time\ta\tb\n0\t1\t2\t3\n");
    CHECK_THAT(many.what(), Contains("many.sto:8:7:") && Contains("4 cells") && Contains("extra cell '3'"));
  }
  SECTION("non-numeric cell: line and character column") {
    const FileError e = read_error("text.sto", std::string(kSmallHeader) + "time\ta\tb\n0\t1\t2\n0.1  1.5   abc\n");
    CHECK_THAT(e.what(), Contains("text.sto:9:12:") && Contains("'abc'") && Contains("column 'b'") && Contains("not a number"));
    CHECK(e.where().column == 12);
    const FileError comma = read_error("comma.sto", std::string(kSmallHeader) + "time\ta\tb\n0\t1,5\t2\n");
    CHECK_THAT(comma.what(), Contains("comma.sto:8:3:") && Contains("'1,5'"));
    const FileError huge = read_error("huge.sto", std::string(kSmallHeader) + "time\ta\tb\n0\t1e999\t2\n");
    CHECK_THAT(huge.what(), Contains("huge.sto:8:3:") && Contains("out of the range"));
    const FileError nan_time = read_error("nan_time.sto", std::string(kSmallHeader) + "time\ta\tb\nnan\t1\t2\n");
    CHECK_THAT(nan_time.what(), Contains("nan_time.sto:8:1:") && Contains("not finite"));
  }
  SECTION("time going back: both lines and times") {
    const FileError e = read_error("back.sto", std::string(kSmallHeader) + "time\ta\tb\n0\t1\t2\n0.5\t1\t2\n0.25\t1\t2\n");
    CHECK_THAT(e.what(), Contains("back.sto:10:1:") && Contains("time 0.25") && Contains("time 0.5 of line 9"));
  }
  SECTION("repeated time with different values, or identical when merging is off") {
    const FileError e = read_error("rep.sto", std::string(kSmallHeader) + "time\ta\tb\n0\t1\t2\n0.5\t1\t2\n0.5\t1\t2.5\n");
    CHECK_THAT(e.what(), Contains("rep.sto:10:7:") && Contains("repeats the time of line 9") && Contains("different values") &&
                             Contains("column 'b'"));
    ReadOptions strict;
    strict.merge_repeated_rows = false;
    const FileError s = read_error("rep_strict.sto", std::string(kSmallHeader) + "time\ta\tb\n0\t1\t2\n0\t1\t2\n", strict);
    CHECK_THAT(s.what(), Contains("rep_strict.sto:9:1:") && Contains("line 8") && Contains("merge_repeated_rows"));
  }
  SECTION("no data rows") {
    const FileError e = read_error("no_rows.sto", std::string(kSmallHeader) + "time\ta\tb\n\n");
    CHECK_THAT(e.what(), Contains("no_rows.sto:7") && Contains("no data rows"));
  }
  SECTION("bad header values") {
    const FileError deg = read_error("deg.sto", "x\nversion=1\ninDegrees=maybe\nendheader\ntime\ta\n0\t1\n");
    CHECK_THAT(deg.what(), Contains("deg.sto:3") && Contains("inDegrees=maybe"));
    const FileError type = read_error("vec3.sto", "DataType=Vec3\nversion=3\nendheader\ntime\tm1\n0\t1,2,3\n");
    CHECK_THAT(type.what(), Contains("vec3.sto:1") && Contains("DataType=Vec3"));
  }
}
