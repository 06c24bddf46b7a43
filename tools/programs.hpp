#pragma once
/// The command-line programs as functions, so that the tests run them in-process (with their output
/// captured) and the executables are two-line mains. Built once into the `stance_tool_programs`
/// library (tools/CMakeLists.txt) that both the executables and the tests link.
///
/// Each takes the arguments after the program name and returns the exit code: 0 success; 1 a file or
/// the analysis failed (the message names the file, line and column where one exists); 2 a bad
/// command line.

#include <ostream>
#include <string>
#include <vector>

namespace stance::tool {

/// stance-iaa: induced acceleration analysis of a trial from OpenSim files (tools/stance_iaa.cpp).
int stance_iaa(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);

/// stance-compare: the papers' contact-model comparison on one trial (tools/stance_compare.cpp).
int stance_compare(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);

}  // namespace stance::tool
