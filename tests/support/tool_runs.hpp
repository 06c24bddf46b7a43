#pragma once
// What the tests of whole trials share (test_iaa_trial, test_trial_checks, test_iaa_muscles): the
// bundled IAA set's folder, scratch folders for the files a run writes, and stance-iaa and
// stance-compare run in-process with their output captured (tools/programs.hpp). The three files are
// compiled as one unity source (tests/CMakeLists.txt), so what they share is defined once, here.

#include "programs.hpp"
#include "support/data_files.hpp"

#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

namespace stance::testing {

/// Standard gravity (m/s²): the bundled models' <gravity>, OpenSim's default.
constexpr double kGravity = 9.80665;

/// data/running_hamner2010_subject02_iaa/ (its PROVENANCE): OpenSim's IAA set-up of a running trial
/// and of a double pendulum.
inline const std::string kIaaDir = data_path("running_hamner2010_subject02_iaa/");

/// An empty folder <temp>/stance_<name>, emptied first if an earlier run left it.
inline std::filesystem::path scratch_folder(const std::string& name) {
  const std::filesystem::path p = std::filesystem::temp_directory_path() / ("stance_" + name);
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p;
}

/// A program's exit code and what it wrote to its two streams.
struct ToolRun {
  int code = 0;
  std::string out, err;
};

/// `program` (a function of tools/programs.hpp) run on the arguments after the program name.
template <class Program> ToolRun run_program(Program program, const std::vector<std::string>& args) {
  std::ostringstream out, err;
  ToolRun r;
  r.code = program(args, out, err);
  r.out = out.str();
  r.err = err.str();
  return r;
}

inline ToolRun run_stance_iaa(const std::vector<std::string>& args) { return run_program(tool::stance_iaa, args); }
inline ToolRun run_stance_compare(const std::vector<std::string>& args) {
  return run_program(tool::stance_compare, args);
}

}  // namespace stance::testing
