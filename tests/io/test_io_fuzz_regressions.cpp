// Inputs with which the fuzzers of fuzz/ (scripts/fuzz) made a reader of OpenSim files misbehave,
// each fixed: every case feeds the reproducer's bytes to the reader from memory, as the fuzzer did,
// and checks the message it now gets. Also: the from-memory readers the fuzzers use give what the
// path readers give, on the real files of data/.

#include <stance/io/external_loads.hpp>
#include <stance/io/osim.hpp>
#include <stance/io/storage.hpp>

#include "support/data_files.hpp"

#include <catch2/catch.hpp>

#include <string>
#include <vector>

using namespace stance;
using namespace stance::io;
using Catch::Contains;

using stance::testing::data_path;
using stance::testing::file_text;
using stance::testing::has_warning;

namespace {

/// Runs `f`, which must throw FileError, and returns its message.
template <class F> std::string file_error_message(F&& f) {
  try {
    f();
  } catch (const FileError& e) {
    return e.what();
  }
  FAIL("expected a FileError");
  return std::string();
}

}  // namespace

TEST_CASE("the from-memory readers read the data files as the path readers do", "[io][fuzz]") {
  SECTION("storage") {
    const std::string path = data_path("walking_gait10dof18musc_subject01/subject01_walk_IK.mot");
    const Table from_file = read_storage(path);
    const Table from_text = read_storage_text(file_text(path), path);
    CHECK(from_text.file == path);
    CHECK(from_text.labels == from_file.labels);
    CHECK(from_text.time == from_file.time);
    CHECK(from_text.values == from_file.values);
    CHECK(from_text.warnings == from_file.warnings);
  }
  SECTION("ExternalLoads") {
    const std::string path = data_path("walking_gait10dof18musc_subject01/subject01_walk_grf.xml");
    const ExternalLoads from_file = read_external_loads(path);
    const ExternalLoads from_text = read_external_loads_text(file_text(path), path);
    CHECK(from_text.datafile == from_file.datafile);  // resolved from the folder of `path`, in both
    REQUIRE(from_text.forces.size() == from_file.forces.size());
    for (std::size_t i = 0; i < from_file.forces.size(); ++i) {
      CHECK(from_text.forces[i].name == from_file.forces[i].name);
      CHECK(from_text.forces[i].force_identifier == from_file.forces[i].force_identifier);
      CHECK(from_text.forces[i].line == from_file.forces[i].line);
    }
  }
  SECTION("osim") {
    const std::string path = data_path("running_hamner2010_subject02_iaa/double_pendulum.osim");
    const OsimModel from_file = read_osim(path);
    const OsimModel from_text = read_osim_text(file_text(path), path);
    CHECK(from_text.model.nq() == from_file.model.nq());
    CHECK(from_text.model.num_bodies() == from_file.model.num_bodies());
    CHECK(from_text.report.summary() == from_file.report.summary());
  }
  SECTION("a malformed text is located in the name given") {
    CHECK_THAT(file_error_message([] { read_storage_text("x\nendheader\n", "memory.sto"); }),
               Contains("memory.sto:2: no column labels after 'endheader'"));
    CHECK_THAT(file_error_message([] { read_osim_text("<OpenSimDocument Version=\"40000\">\n<Model>", "memory.osim"); }),
               Contains("memory.osim:2:") && Contains("malformed XML"));
    CHECK_THAT(file_error_message([] { read_external_loads_text("<a/>\n", "memory.xml"); }),
               Contains("memory.xml:1:1: expected an <ExternalLoads> document, found <a>"));
  }
}

// fuzz_storage, UBSan: "1e+300 is outside the range of representable values of type 'long long'" in
// the check of the header's counts.
TEST_CASE("fuzz regression: a header count too large for an integer is not a count", "[io][fuzz][storage]") {
  for (const char* header : {"nRows=1e300", "nColumns=9.3e18", "datarows 1e19"}) {
    const std::string text = std::string("x\n") + header + "\nendheader\ntime\ta\n0\t1\n";
    const Table t = read_storage_text(text, "huge_count.sto");
    CHECK(t.rows() == 1);
    CHECK(has_warning(t.warnings, "which is not a count; ignored"));
  }
}

// A 2.x/3.x model whose ground body is called 'foo' and which has another body called 'ground': the
// joint of that body re-queued ground's joints in Reader::joint_order, which then ran without end,
// allocating until memory ran out (a timeout and an RSS finding for fuzz_osim). In a 4.x file the
// same body gave a misleading "reversed joint" message.
TEST_CASE("fuzz regression: a body called 'ground' that is not the ground", "[io][fuzz][osim]") {
  const std::string body = "<mass>1</mass><mass_center>0 0 0</mass_center><inertia>0.1 0.1 0.1 0 0 0</inertia>";
  const auto pin = [](const std::string& joint, const std::string& parent, const std::string& coordinate) {
    return "<Joint><PinJoint name=\"" + joint + "\"><parent_body>" + parent +
           "</parent_body><CoordinateSet><objects><Coordinate name=\"" + coordinate +
           "\"/></objects></CoordinateSet></PinJoint></Joint>";
  };
  SECTION("3.x: joints inside the bodies") {
    const std::string text = "<OpenSimDocument Version=\"30000\"><Model name=\"m\"><BodySet><objects>\n"
                             "<Body name=\"foo\"><mass>0</mass></Body>\n"
                             "<Body name=\"ground\">" + body + pin("j1", "foo", "q1") + "</Body>\n"
                             "<Body name=\"b2\">" + body + pin("j2", "ground", "q2") + "</Body>\n"
                             "</objects></BodySet></Model></OpenSimDocument>\n";
    CHECK_THAT(file_error_message([&] { read_osim_text(text, "ground_body.osim"); }),
               Contains("ground_body.osim:3:1: body 'ground' is not the ground of this model (ground is 'foo')"));
  }
  SECTION("4.x: a JointSet") {
    const std::string text =
        "<OpenSimDocument Version=\"40000\"><Model name=\"m\"><Ground name=\"foo\"/><BodySet><objects>\n"
        "<Body name=\"b1\">" + body + "</Body>\n<Body name=\"ground\">" + body + "</Body>\n"
        "</objects></BodySet><JointSet><objects>\n"
        "<PinJoint name=\"j1\"><socket_parent_frame>/foo</socket_parent_frame><socket_child_frame>/bodyset/ground"
        "</socket_child_frame><coordinates><Coordinate name=\"q1\"/></coordinates></PinJoint>\n"
        "</objects></JointSet></Model></OpenSimDocument>\n";
    CHECK_THAT(file_error_message([&] { read_osim_text(text, "ground_body_4x.osim"); }),
               Contains("ground_body_4x.osim:3:1: body 'ground' is not the ground of this model (ground is 'foo')"));
  }
}
