// analyze_trial's worker threads (stance/trial/analyze.hpp) on the running trial of the IAA set
// (data/running_hamner2010_subject02_iaa), with the measured loads, the CMC actuators and their
// controls, and a progress callback: the shared, read-only inputs every worker reads at once. Built
// only in folders configured with STANCE_TSAN_SUBSET=ON, for scripts/sanitize --thread, which runs it
// under ThreadSanitizer; stance_iaa_trial_tests checks 1 against 2 threads everywhere.

#include <stance/io/actuators.hpp>
#include <stance/io/controls.hpp>
#include <stance/io/osim.hpp>
#include <stance/io/storage.hpp>
#include <stance/trial/actuator_forces.hpp>
#include <stance/trial/analyze.hpp>
#include <stance/trial/ground_reactions.hpp>

#include "support/data_files.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

using namespace stance;

TEST_CASE("analyze_trial gives bitwise identical frames with 1, 2 and 4 threads", "[trial][threads]") {
  const std::string dir = testing::data_path("running_hamner2010_subject02_iaa/");
  const io::OsimModel osim = io::read_osim(dir + "subject02_running_RRA_cycle02_sim02_07_v232.osim");
  const Model<double>& model = osim.model;
  const trial::TrialKinematics kin =
      trial::kinematics_from_states(model, io::read_storage(dir + "subject02_running_CMC_states_at_IAA_times.sto"));
  const trial::GroundReactions loads = trial::GroundReactions::read(dir + "subject02_grf_HiFreq.xml", model);
  const io::ActuatorSet set = io::read_actuators(dir + "gait2392_CMC_Actuators_232.xml");
  const io::ControlSet controls = io::read_controls(dir + "subject02_running_CMC_controls.xml");
  const trial::ActuatorForces actuators(model, set.actuators, set.file, &controls);
  const contact::ActivationParameters p{15.0, 0.65, 0.01};  // the setup's threshold, μ and radius
  const std::vector<contact::Contact<double>> contacts = {
      contact::Contact<double>::at_cop<contact::Rolling>("right", "calcn_r", p),
      contact::Contact<double>::at_cop<contact::Rolling>("left", "calcn_l", p)};
  // Every frame of the stance phase the setup analyses (0.74 to 1.02 s): 36 frames, so that 4 workers
  // each take several, in an order that differs run to run.
  const std::vector<Eigen::Index> rows = trial::select_frames(kin.time, 0.74, 1.02, 1);
  REQUIRE(rows.size() == 36);

  trial::TrialOptions options;
  options.engine.contacts.policy = contact::ActivationPolicy::OpenSim;
  options.engine.bodies = {"pelvis", "calcn_l"};
  // Called under analyze_trial's lock, never by two workers at once: plain counters, no atomics.
  std::size_t calls = 0, most = 0;
  options.progress = [&](std::size_t done, std::size_t total) {
    ++calls;
    most = std::max(most, done);
    CHECK(total == rows.size());
  };
  const trial::TrialResult one = trial::analyze_trial(model, kin, rows, contacts, &loads, &actuators, options);
  REQUIRE(one.frames.size() == rows.size());
  CHECK(calls == rows.size());
  for (const int threads : {2, 4}) {
    CAPTURE(threads);
    calls = 0;
    most = 0;
    options.threads = threads;
    const trial::TrialResult many = trial::analyze_trial(model, kin, rows, contacts, &loads, &actuators, options);
    CHECK(calls == rows.size());
    CHECK(most == rows.size());
    REQUIRE(many.frames.size() == one.frames.size());
    CHECK(many.contributors == one.contributors);
    for (std::size_t i = 0; i < one.frames.size(); ++i) {
      CAPTURE(one.frames[i].time);
      const trial::TrialFrame& a = one.frames[i];
      const trial::TrialFrame& b = many.frames[i];
      // Exact: each frame is computed by the same operations in the same order, whichever worker runs it.
      CHECK(a.row == b.row);
      CHECK(a.time == b.time);
      CHECK(a.result.qdd == b.result.qdd);
      CHECK(a.result.com == b.result.com);
      REQUIRE(a.result.reactions.size() == b.result.reactions.size());
      for (std::size_t c = 0; c < a.result.reactions.size(); ++c) CHECK(a.result.reactions[c] == b.result.reactions[c]);
      REQUIRE(a.result.bodies.size() == b.result.bodies.size());
      for (std::size_t k = 0; k < a.result.bodies.size(); ++k) CHECK(a.result.bodies[k] == b.result.bodies[k]);
      CHECK(a.actuator_magnitudes == b.actuator_magnitudes);
      REQUIRE(a.cop_distance.size() == b.cop_distance.size());
      for (std::size_t c = 0; c < a.cop_distance.size(); ++c)  // NaN for an unloaded foot
        CHECK((a.cop_distance[c] == b.cop_distance[c] || (std::isnan(a.cop_distance[c]) && std::isnan(b.cop_distance[c]))));
    }
    CHECK(many.max_superposition_qdd == one.max_superposition_qdd);
    CHECK(many.max_com_two_way == one.max_com_two_way);
  }
}
