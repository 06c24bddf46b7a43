// libFuzzer target: the ExternalLoads XML reader (stance/io/external_loads.hpp) on arbitrary bytes,
// and the matching of every force's identifiers to the columns of a ground reaction table.
// Contract: the input is read, or rejected with stance::io::FileError or std::invalid_argument; any
// other exception, a crash, a sanitizer report, a timeout or a runaway allocation is a finding. Built
// and run by scripts/fuzz.

#include <stance/io/external_loads.hpp>

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string_view>

namespace {

/// The columns of a typical two-plate GRF file (OpenSim's naming), for resolve_columns.
const stance::io::Table& grf_table() {
  static const stance::io::Table table = [] {
    stance::io::Table t;
    t.file = "fuzz_grf.mot";
    for (const char* side : {"", "1_"})
      for (const char* quantity : {"ground_force_v", "ground_force_p", "ground_torque_"})
        for (const char* axis : {"x", "y", "z"}) t.labels.push_back(std::string(side) + quantity + axis);
    t.time = {0.0};
    t.values = Eigen::MatrixXd::Zero(1, static_cast<Eigen::Index>(t.labels.size()));
    return t;
  }();
  return table;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const stance::io::ExternalLoads loads = stance::io::read_external_loads_text(text, "fuzz/external_loads.xml");
    for (const stance::io::ExternalForceSpec& force : loads.forces) {
      try {
        (void)stance::io::resolve_columns(force, grf_table());
      } catch (const stance::io::FileError&) {
      }
    }
  } catch (const stance::io::FileError&) {
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
