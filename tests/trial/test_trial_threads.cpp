// analyze_trial's worker threads (stance/trial/analyze.hpp) on the running trial of the IAA set
// (data/running_hamner2010_subject02_iaa), with the measured loads, the CMC actuators and their
// controls, and a progress callback: the shared, read-only inputs every worker reads at once. Built
// only in folders configured with STANCE_TSAN_SUBSET=ON, for scripts/sanitize --thread, which runs it
// under ThreadSanitizer; stance_iaa_trial_tests checks 1 against 2 threads everywhere.

#include <stance/trial/analyze.hpp>

#include "support/running_cmc_trial.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

using namespace stance;

TEST_CASE("analyze_trial gives bitwise identical frames with 1, 2 and 4 threads", "[trial][threads]") {
  const testing::RunningCmcTrial trial_files;
  const Model<double>& model = trial_files.model;
  const trial::TrialKinematics& kin = trial_files.kinematics;
  const trial::GroundReactions& loads = trial_files.loads;
  const trial::ActuatorForces& actuators = trial_files.actuators;
  const std::vector<contact::Contact<double>>& contacts = trial_files.contacts;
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
