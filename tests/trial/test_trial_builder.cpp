// trial::Trial (trial/trial.hpp) on the bundled running setup: what it builds against the
// lower-level calls it stands for (a trial assembled by hand from the same files), the setup's
// values and the inputs that override them, and messages in both spellings.
#include <stance/io/actuators.hpp>
#include <stance/io/controls.hpp>
#include <stance/io/osim.hpp>
#include <stance/trial/trial.hpp>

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

const std::string kRunningIaaData = data_path("running_hamner2010_subject02_iaa/");

trial::TrialInputs running_setup_inputs() {
  trial::TrialInputs in;
  in.setup = kRunningIaaData + "subject02_Setup_IAA_02_232.xml";
  in.states = kRunningIaaData + "subject02_running_CMC_states_at_IAA_times.sto";
  return in;
}

template <class F> std::string trial_input_error_of(F&& f) {
  try {
    f();
  } catch (const trial::TrialInputError& e) {
    return e.what();
  }
  return "no TrialInputError";
}

}  // namespace

TEST_CASE("Trial of a setup is the trial assembled by hand from the setup's files", "[trial][builder]") {
  trial::TrialInputs in = running_setup_inputs();
  in.step_interval = 4;  // 9 of the 36 frames keep the test quick
  const trial::Trial built(in);
  const Model<double>& model = built.model();

  // The same trial by hand: the setup's model, loads, actuators with their controls, the CMC states
  // (with every muscle's states), a rolling contact per ConstraintSet entry at 15 N, OpenSim's policy.
  const io::OsimModel osim = io::read_osim(kRunningIaaData + "subject02_running_RRA_cycle02_sim02_07_v232.osim");
  const auto loads = trial::read_ground_reactions(kRunningIaaData + "subject02_grf_HiFreq.xml", osim.model);
  std::vector<io::ActuatorSpec> specs = io::read_actuators(kRunningIaaData + "subject02_running_RRA_cycle02_sim02_07_v232.osim").actuators;
  const io::ActuatorSet extra = io::read_actuators(kRunningIaaData + "gait2392_CMC_Actuators_232.xml");
  specs.insert(specs.end(), extra.actuators.begin(), extra.actuators.end());
  const io::ControlSet controls = io::read_controls(kRunningIaaData + "subject02_running_CMC_controls.xml");
  const trial::ActuatorForces actuators(osim.model, specs, "by hand", &controls);
  const io::Table states = io::read_storage(in.states);
  const trial::TrialKinematics kinematics = trial::kinematics_from_states(osim.model, states);
  trial::NativeMuscles muscles(osim);
  muscles.use_states(states);
  contact::ActivationParameters p;
  p.force_threshold = 15.0;
  std::vector<contact::Contact<double>> contacts;
  for (const auto& [name, body] : {std::pair{"right_foot_contact", "calcn_r"}, std::pair{"left_foot_contact", "calcn_l"}}) {
    contacts.push_back(contact::contact_model("rolling").make(name, body, p));
    contacts.back().options = trial::row_options_for(trial::Policy::OpenSim);
  }
  trial::TrialOptions options;
  options.engine.contacts.policy = contact::ActivationPolicy::OpenSim;
  options.engine.couplers = osim.couplers;
  options.engine.prescribed = osim.prescribed;
  options.extra = muscles.extra(kinematics);
  const std::vector<Eigen::Index> rows = trial::select_frames(kinematics.time, 0.74, 1.02, 4);

  CHECK(built.policy() == trial::Policy::OpenSim);
  CHECK(built.threshold == 15.0);
  CHECK(built.rows == rows);
  REQUIRE(built.contacts.size() == 2);
  CHECK(built.contacts[0].name == "right_foot_contact");
  CHECK(built.contacts[1].body == "calcn_l");
  CHECK(built.not_computed.empty());
  CHECK(built.missing_from_total.empty());

  const trial::TrialResult mine = built.analyze();
  const trial::TrialResult reference = trial::analyze_trial(model, kinematics, rows, contacts, loads.get(), &actuators, options);
  REQUIRE(mine.contributors == reference.contributors);
  CHECK(mine.contributors.size() == 3 + 92 + specs.size());  // total, 92 muscles, actuators, gravity, velocity
  REQUIRE(mine.frames.size() == reference.frames.size());
  for (std::size_t f = 0; f < mine.frames.size(); ++f) {
    CAPTURE(mine.frames[f].time);
    // The same inputs through the same engine: equal to the last bit.
    CHECK(mine.frames[f].result.com == reference.frames[f].result.com);
    CHECK(mine.frames[f].result.qdd == reference.frames[f].result.qdd);
  }
}

TEST_CASE("Trial: the inputs given replace the setup's values", "[trial][builder]") {
  trial::TrialInputs in = running_setup_inputs();
  in.t0 = 0.8;
  in.t1 = 0.9;
  in.threshold = 30.0;
  in.mu = 0.4;
  in.contact = "weld";
  in.policy = trial::Policy::Paper;
  in.step_interval = 2;
  const trial::Trial built(in);
  CHECK(built.t0 == 0.8);
  CHECK(built.t1 == 0.9);
  CHECK(built.threshold == 30.0);
  CHECK(built.options.engine.contacts.policy == contact::ActivationPolicy::Paper);
  CHECK_FALSE(built.row_options().simbody_orientation_rows);
  REQUIRE(built.contacts.size() == 2);
  CHECK(built.contacts[0].name == "right_foot_contact");  // named after the setup's constraint, of the model asked for
  CHECK(built.contacts[0].activation.friction_coefficient == 0.4);
  CHECK(built.contacts[0].activation.force_threshold == 30.0);
  CHECK(built.rows == trial::select_frames(built.kinematics.time, 0.8, 0.9, 2));
  const trial::OutputOptions output = built.output_options(built.analyze());
  CHECK(output.format == trial::OutputFormat::OpenSim);  // the setup's outputs stay
  CHECK(output.name == "subject02_running_arms");
}

TEST_CASE("Trial: inputs that do not go together, in the caller's spelling", "[trial][builder][input]") {
  trial::TrialInputs in = running_setup_inputs();
  in.coordinates = kRunningIaaData + "subject02_running_arms_ik.mot";
  CHECK(trial_input_error_of([&] { trial::Trial t(in); }) == "give --states or --coordinates, not both");
  in.spelling = trial::InputSpelling::Python;
  CHECK(trial_input_error_of([&] { trial::Trial t(in); }) == "give states or coordinates, not both");

  in = trial::TrialInputs{};
  in.model = kRunningIaaData + "double_pendulum.osim";
  in.states = kRunningIaaData + "double_pendulum_states.sto";
  in.groups.push_back(trial::MuscleGroup{"soleus", {"soleus_r"}});
  const std::string none = " select muscle contributors, and there are none: give ";
  CHECK(contains(trial_input_error_of([&] { trial::Trial t(in); }), "--muscles and --group" + none + "--forces and --moment-arms-dir"));
  in.spelling = trial::InputSpelling::Python;
  CHECK(contains(trial_input_error_of([&] { trial::Trial t(in); }), "muscles and groups" + none + "forces and moment_arms_dir"));

  in = running_setup_inputs();
  in.threshold = -1.0;
  CHECK(trial_input_error_of([&] { trial::Trial t(in); }) == "flag --threshold: must be >= 0 N");
  in.threshold.reset();
  in.contact = "glue";
  CHECK(contains(trial_input_error_of([&] { trial::Trial t(in); }), "unknown contact model 'glue'"));
  in.contact.clear();
  in.step_interval = 0;
  CHECK(trial_input_error_of([&] { trial::Trial t(in); }) == "--step-interval: must be >= 1");
}

TEST_CASE("Trial under strict: a probably wrong input is an error, loose a warning", "[trial][builder][input]") {
  trial::TrialInputs in;
  in.model = kRunningIaaData + "subject02_running_RRA_cycle02_sim02_07_v232.osim";
  in.coordinates = kRunningIaaData + "subject02_running_arms_ik.mot";
  in.loads = kRunningIaaData + "subject02_grf_HiFreq.xml";
  in.actuators = {kRunningIaaData + "gait2392_CMC_Actuators_232.xml"};
  in.t0 = 0.78;
  in.t1 = 0.88;
  const trial::Trial loose(in);
  REQUIRE(loose.input_warnings.size() == 1);
  CHECK(contains(loose.input_warnings[0], "actuators and no controls file (--controls or the setup's ControlSetController)"));
  REQUIRE(loose.missing_from_total.size() == 1);
  CHECK(loose.missing_from_total[0] == "92 muscles");
  in.strict = true;
  try {
    trial::Trial t(in);
    FAIL("no error under strict");
  } catch (const std::runtime_error& e) {
    CHECK(contains(e.what(), "--strict: "));
    CHECK(contains(e.what(), "actuators and no controls file"));
  }
}
