#pragma once
// The bundled running trial as OpenSim's IAA setup analyses it (data/running_hamner2010_subject02_iaa):
// the model, the CMC states' kinematics, the measured ground reactions, the 29 CMC actuators under
// their controls, and both feet Rolling with the setup's threshold, μ and radius. Read once per test;
// not copyable, since the actuator forces keep a pointer to the controls.

#include <stance/contact/constraint_system.hpp>
#include <stance/contact/models.hpp>
#include <stance/io/actuators.hpp>
#include <stance/io/controls.hpp>
#include <stance/io/osim.hpp>
#include <stance/io/storage.hpp>
#include <stance/trial/actuator_forces.hpp>
#include <stance/trial/ground_reactions.hpp>
#include <stance/trial/kinematics.hpp>

#include "support/data_files.hpp"

#include <string>
#include <vector>

namespace stance::testing {

struct RunningCmcTrial {
  static std::string file(const std::string& name) { return data_path("running_hamner2010_subject02_iaa/" + name); }

  io::OsimModel osim = io::read_osim(file("subject02_running_RRA_cycle02_sim02_07_v232.osim"));
  const Model<double>& model = osim.model;
  trial::TrialKinematics kinematics =
      trial::kinematics_from_states(model, io::read_storage(file("subject02_running_CMC_states_at_IAA_times.sto")));
  trial::GroundReactions loads = trial::GroundReactions::read(file("subject02_grf_HiFreq.xml"), model);
  io::ActuatorSet actuator_set = io::read_actuators(file("gait2392_CMC_Actuators_232.xml"));
  io::ControlSet controls = io::read_controls(file("subject02_running_CMC_controls.xml"));
  trial::ActuatorForces actuators{model, actuator_set.actuators, actuator_set.file, &controls};
  /// The setup's force threshold (N), friction coefficient and contact radius (m).
  contact::ActivationParameters activation{15.0, 0.65, 0.01};
  std::vector<contact::Contact<double>> contacts = {contact::Contact<double>::at_cop<contact::Rolling>("right", "calcn_r", activation),
                                                    contact::Contact<double>::at_cop<contact::Rolling>("left", "calcn_l", activation)};

  RunningCmcTrial() = default;
  RunningCmcTrial(const RunningCmcTrial&) = delete;
  RunningCmcTrial& operator=(const RunningCmcTrial&) = delete;
};

}  // namespace stance::testing
