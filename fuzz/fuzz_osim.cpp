// libFuzzer target: the .osim reader (stance/io/osim.hpp) on arbitrary bytes, including the building
// of the model: a file that parses but describes a bad model must be rejected with an exception,
// never crash. A model that is built is then used once (its Data, forward kinematics and the mass
// matrix at the default coordinates, and each muscle path's length and generalized force), since a
// model the reader accepts must be safe to run.
// Contract: the input is read, or rejected with stance::io::FileError or std::invalid_argument; any
// other exception, a crash, a sanitizer report, a timeout or a runaway allocation is a finding. Built
// and run by scripts/fuzz.

#include <stance/algorithm/crba.hpp>
#include <stance/algorithm/kinematics.hpp>
#include <stance/io/osim.hpp>
#include <stance/model/data.hpp>
#include <stance/muscle/path_kinematics.hpp>

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const stance::io::OsimModel osim = stance::io::read_osim_text(text, "fuzz.osim");
    (void)osim.report.summary();
    const stance::Model<double>& model = osim.model;
    stance::Data<double> work(model);
    const Eigen::VectorXd q = model.default_q();
    stance::forward_kinematics(model, work, q);
    (void)stance::crba(model, work, q);
    Eigen::VectorXd tau = Eigen::VectorXd::Zero(model.nv());
    for (const stance::io::OsimMuscle& m : osim.muscles) {
      stance::muscle::PathWorkspace<double> ws(model, m.path);
      try {  // a path may have fewer than two active points at q, or a wrap: invalid_argument
        (void)stance::muscle::compute_path(model, work, m.path, q, ws);
      } catch (const std::invalid_argument&) {
        continue;
      }
      stance::muscle::add_generalized_force(model, work, ws, 1.0, tau);
    }
  } catch (const stance::io::FileError&) {
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
