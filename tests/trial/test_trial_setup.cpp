// The steps from OpenSim files to a trial's inputs (trial/setup.hpp), on the bundled running trials:
// each step against the lower-level calls it stands for, and its errors.
#include <stance/io/osim.hpp>
#include <stance/trial/setup.hpp>

#include "support/data_files.hpp"

#include <catch2/catch.hpp>

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

using namespace stance;
using stance::testing::contains;
using stance::testing::data_path;

namespace {

const std::string kHamner = data_path("running_hamner2010_subject02_iaa/");
const std::string kRajagopal = data_path("running_rajagopal2016_subject01/");

template <class F> std::string message_of(F&& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "no std::invalid_argument";
}

}  // namespace

TEST_CASE("every_nth_frame takes the first, every step-th and the last frame", "[trial][setup]") {
  using Rows = std::vector<Eigen::Index>;
  CHECK(trial::every_nth_frame(0, 1).empty());
  CHECK(trial::every_nth_frame(1, 5) == Rows{0});
  CHECK(trial::every_nth_frame(4, 1) == Rows{0, 1, 2, 3});
  CHECK(trial::every_nth_frame(8, 3) == Rows{0, 3, 6, 7});
  CHECK(trial::every_nth_frame(7, 3) == Rows{0, 3, 6});
  CHECK(contains(message_of([] { trial::every_nth_frame(4, 0); }), "step must be >= 1, got 0"));
}

TEST_CASE("inverse_dynamics_of_files is run_inverse_dynamics of the tables it names", "[trial][setup]") {
  const io::OsimModel osim = io::read_osim(kRajagopal + "subject01_RRA_Adjusted.osim");
  const Model<double>& model = osim.model;
  trial::InverseDynamicsOptions options;
  options.time_begin = 0.9;
  options.time_end = 0.95;
  options.ground_reactions = trial::read_ground_reactions(kRajagopal + "externalLoads_run.xml", model);

  trial::InverseDynamicsFiles tables;
  tables.q = kRajagopal + "cmc_Kinematics_q.sto";
  tables.u = kRajagopal + "cmc_Kinematics_u.sto";
  tables.udot = kRajagopal + "cmc_Kinematics_dudt.sto";
  const trial::InverseDynamicsResult id = trial::inverse_dynamics_of_files(model, tables, options);
  const trial::InverseDynamicsResult reference = trial::run_inverse_dynamics(
      model, io::read_storage(tables.q), io::read_storage(tables.u), io::read_storage(tables.udot), options);
  REQUIRE(id.num_frames() > 0);
  CHECK(id.times == reference.times);
  CHECK(id.generalized_forces == reference.generalized_forces);  // the same calls: bitwise equal
  CHECK(tables.kinematics_file() == tables.q);

  const trial::TrialKinematics k = trial::kinematics_of(id, tables.kinematics_file());
  CHECK(k.file == tables.q);
  CHECK(k.time == id.times);
  CHECK(k.q == id.q);
  CHECK(k.u == id.u);
  CHECK(k.speeds == trial::SpeedSource::StatesTable);
  CHECK(k.description == "q and u of the inverse dynamics: " + id.kinematics);
  CHECK(k.warnings == id.warnings);

  trial::InverseDynamicsFiles coordinates;
  coordinates.coordinates = kRajagopal + "subject01_run_IK.mot";
  const trial::InverseDynamicsResult from_ik = trial::inverse_dynamics_of_files(model, coordinates, options);
  const trial::InverseDynamicsResult ik_reference = trial::run_inverse_dynamics(model, io::read_storage(coordinates.coordinates), options);
  CHECK(from_ik.generalized_forces == ik_reference.generalized_forces);
  CHECK(trial::kinematics_of(from_ik, coordinates.kinematics_file()).speeds == trial::SpeedSource::SplineDerivative);
}

TEST_CASE("inverse_dynamics_of_files refuses incomplete or doubled kinematics", "[trial][setup]") {
  const io::OsimModel osim = io::read_osim(kRajagopal + "subject01_RRA_Adjusted.osim");
  trial::InverseDynamicsFiles none;
  CHECK(contains(message_of([&] { trial::inverse_dynamics_of_files(osim.model, none, {}); }), "none was given"));
  trial::InverseDynamicsFiles both;
  both.coordinates = kRajagopal + "subject01_run_IK.mot";
  both.q = kRajagopal + "cmc_Kinematics_q.sto";
  CHECK(contains(message_of([&] { trial::inverse_dynamics_of_files(osim.model, both, {}); }), "not both"));
  trial::InverseDynamicsFiles partial;
  partial.q = kRajagopal + "cmc_Kinematics_q.sto";
  partial.udot = kRajagopal + "cmc_Kinematics_dudt.sto";
  CHECK(contains(message_of([&] { trial::inverse_dynamics_of_files(osim.model, partial, {}); }), "missing: u "));
  trial::InverseDynamicsOptions late;
  late.time_begin = 50.0;
  late.time_end = 51.0;
  trial::InverseDynamicsFiles ik;
  ik.coordinates = kRajagopal + "subject01_run_IK.mot";
  CHECK(contains(message_of([&] { trial::inverse_dynamics_of_files(osim.model, ik, late); }), "subject01_run_IK.mot"));
}

TEST_CASE("contacts_for_loads puts one contact of the model on each loaded body, in the loads' order", "[trial][setup]") {
  const io::OsimModel osim = io::read_osim(kHamner + "subject02_running_RRA_cycle02_sim02_07_v232.osim");
  const auto loads = trial::read_ground_reactions(kHamner + "subject02_grf_HiFreq.xml", osim.model);
  REQUIRE(loads->size() == 2);
  contact::ActivationParameters p;
  p.force_threshold = 15.0;
  const auto by_body = trial::contacts_for_loads(*loads, contact::contact_model("weld"), p);
  const auto by_load = trial::contacts_for_loads(*loads, contact::contact_model("weld"), p, trial::ContactNames::LoadName);
  contact::RowOptions simbody_rows;
  simbody_rows.simbody_orientation_rows = true;
  const auto simbody = trial::contacts_for_loads(*loads, contact::contact_model("singlepoint"), p,
                                                 trial::ContactNames::BodyName, simbody_rows);
  REQUIRE(by_body.size() == 2);
  REQUIRE(by_load.size() == 2);
  REQUIRE(simbody.size() == 2);
  for (std::size_t i = 0; i < 2; ++i) {
    const trial::GroundReactionSource& s = loads->sources()[i];
    CHECK(by_body[i].body == s.body_name);
    CHECK(by_body[i].name == s.body_name);
    CHECK(by_load[i].body == s.body_name);
    CHECK(by_load[i].name == s.name);
    CHECK(by_body[i].contact_model.rows == 6);
    CHECK(by_body[i].activation.force_threshold == 15.0);
    // The row options reach every contact, time-dependent ones included; the default is the papers'.
    CHECK(!by_body[i].options.simbody_orientation_rows);
    CHECK(by_body[i].options.opensim_twist_bias);
    CHECK(simbody[i].options.simbody_orientation_rows);
    CHECK(simbody[i].options.opensim_twist_bias);
    CHECK(simbody[i].time_dependent_model<contact::SinglePoint>() != nullptr);
  }
  CHECK(by_body[0].body != by_body[1].body);
}

TEST_CASE("Printed times: a table is read within the rounding of its times, and not beyond", "[trial][setup][input]") {
  // 1e-3 of the mean step, at least 1e-6 s (io::time_tolerance).
  CHECK(io::time_tolerance({0.0, 0.01, 0.02}) == Approx(1e-5).epsilon(1e-12));
  CHECK(io::time_tolerance({0.0, 1e-4, 2e-4}) == 1e-6);
  CHECK(io::time_tolerance({0.5}) == 1e-6);
  const io::OsimModel osim = io::read_osim(kHamner + "subject02_running_RRA_cycle02_sim02_07_v232.osim");
  const trial::GroundReactions loads = trial::GroundReactions::read(kHamner + "subject02_grf_HiFreq.xml", osim.model);
  const double last = loads.last_time();
  // A frame time printed as 1.6 for data ending at 1.59999928: within the rounding, read at the end.
  CHECK(loads.covers(last + 7.2e-7));
  CHECK_NOTHROW(loads.at(last + 7.2e-7));
  // A millisecond beyond is outside, and the message tells the times apart.
  CHECK_FALSE(loads.covers(last + 1e-3));
  CHECK_THROWS_WITH(loads.at(last + 1e-3 + 1e-7), Catch::Contains("time 1.4310001 s is outside") && Catch::Contains("1.43]"));
}

TEST_CASE("Inverse dynamics with a low-pass and no time range: the table's rows, not the filter's padding", "[trial][setup][input]") {
  const io::OsimModel osim = io::read_osim(kHamner + "subject02_running_RRA_cycle02_sim02_07_v232.osim");
  // The IK rows inside the ground reaction data (0.70–1.43 s).
  const io::Table ik = io::read_storage(kHamner + "subject02_running_arms_ik.mot");
  io::Table rows = ik;
  rows.time.clear();
  std::vector<Eigen::Index> kept;
  for (Eigen::Index r = 0; r < ik.rows(); ++r)
    if (ik.time[static_cast<std::size_t>(r)] >= 0.72 && ik.time[static_cast<std::size_t>(r)] <= 1.42) kept.push_back(r);
  rows.values.resize(static_cast<Eigen::Index>(kept.size()), ik.values.cols());
  for (std::size_t k = 0; k < kept.size(); ++k) {
    rows.time.push_back(ik.time[static_cast<std::size_t>(kept[k])]);
    rows.values.row(static_cast<Eigen::Index>(k)) = ik.values.row(kept[k]);
  }
  trial::InverseDynamicsOptions options;
  options.lowpass_cutoff_hz = 15.0;
  options.ground_reactions = std::make_shared<const trial::GroundReactions>(
      trial::GroundReactions::read(kHamner + "subject02_grf_HiFreq.xml", osim.model));
  // Unbounded: the frames are those of the range [first row, last row] (the padding's 5 s before
  // 0.72 s have no GRF). As OpenSim's tool does, the first frame is the filtered grid's frame at or
  // before the range's start: at most one step (1/60 s) into the padding, which the result counts.
  const trial::InverseDynamicsResult id = trial::run_inverse_dynamics(osim.model, rows, options);
  REQUIRE(!id.times.empty());
  const double step = 1.0 / 60.0;
  CHECK(id.times.front() >= rows.time.front() - step);
  CHECK(id.times.back() <= rows.time.back() + 1e-9);
  CHECK(id.frames_outside_coordinates <= 1);
}
