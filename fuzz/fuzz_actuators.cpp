// libFuzzer target: the actuator reader (stance/io/actuators.hpp) on arbitrary bytes — a ForceSet, a
// 1.x ActuatorSet or a model's ForceSet — and the check of every actuator that is read against a
// small fixed model (check_against_model). Contract: the input is read, or rejected with
// stance::io::FileError or std::invalid_argument; any other exception, a crash, a sanitizer report, a
// timeout or a runaway allocation is a finding; so is an exception from finding an actuator of the
// set by its own name. Built and run by scripts/fuzz.

#include <stance/io/actuators.hpp>
#include <stance/model/model.hpp>

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>

namespace {

/// A chain of pin-jointed bodies named as in the bundled gait models, with coordinates named so, so
/// that actuators of the bundled files pass the check up to the first name this model lacks.
const stance::Model<double>& small_model() {
  static const stance::Model<double> model = [] {
    stance::ModelBuilder<double> b("fuzz_model");
    const char* bodies[][2] = {{"pelvis", "pelvis_tilt"}, {"femur_r", "hip_flexion_r"}, {"tibia_r", "knee_angle_r"},
                               {"calcn_r", "ankle_angle_r"}, {"torso", "lumbar_extension"}};
    std::string parent = "ground";
    for (const auto& [body, coordinate] : bodies) {
      b.add_body(body, parent, stance::Joint<double>::pin(std::string(body) + "_pin", coordinate),
                 stance::MassProperties<double>::from_moments(1.0, Eigen::Vector3d::Zero(), 0.1, 0.1, 0.1));
      parent = body;
    }
    return b.build();
  }();
  return model;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  stance::io::ActuatorSet set;
  try {
    set = stance::io::read_actuators_text(text, "fuzz/actuators.xml");
  } catch (const stance::io::FileError&) {
    return 0;
  } catch (const std::invalid_argument&) {
    return 0;
  }
  // Every actuator read has a name the set finds: an exception here is a finding.
  for (const stance::io::ActuatorSpec& a : set.actuators) (void)set.find(a.name);
  try {
    stance::io::check_against_model(set, small_model());
  } catch (const stance::io::FileError&) {
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
