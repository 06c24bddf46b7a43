// The contact-model comparison (trial/compare.hpp) on the bundled running trials: the joint groups
// against the model's coordinates, each run against an analysis of the whole inverse dynamics as one
// contributor (the grouping cannot change the total), the muscle split against the joint run (the
// same total), and the errors. stance-compare's tables are checked against the command's earlier
// output by the demo_findings and tool tests, and against the Python module by python_tests.
#include <stance/io/osim.hpp>
#include <stance/trial/compare.hpp>
#include <stance/trial/setup.hpp>

#include "support/data_files.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

using namespace stance;
using stance::testing::contains;
using stance::testing::data_path;

namespace {

const std::string kCompareHamner = data_path("running_hamner2010_subject02_iaa/");
const std::string kCompareRajagopal = data_path("running_rajagopal2016_subject01/");

template <class F> std::string compare_message_of(F&& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "no std::invalid_argument";
}

/// The Rajagopal trial's inputs: CMC q, u, u-dot in [0.9, 1.0] s under the measured loads.
struct CompareRajagopalTrial {
  io::OsimModel osim = io::read_osim(kCompareRajagopal + "subject01_RRA_Adjusted.osim");
  std::shared_ptr<const trial::GroundReactions> loads =
      trial::read_ground_reactions(kCompareRajagopal + "externalLoads_run.xml", osim.model);
  trial::InverseDynamicsResult id;
  trial::TrialKinematics kinematics;
  std::vector<Eigen::Index> rows;
  CompareRajagopalTrial() {
    trial::InverseDynamicsOptions options;
    options.time_begin = 0.9;
    options.time_end = 1.0;
    options.ground_reactions = loads;
    trial::InverseDynamicsFiles files;
    files.q = kCompareRajagopal + "cmc_Kinematics_q.sto";
    files.u = kCompareRajagopal + "cmc_Kinematics_u.sto";
    files.udot = kCompareRajagopal + "cmc_Kinematics_dudt.sto";
    id = trial::inverse_dynamics_of_files(osim.model, files, options);
    kinematics = trial::kinematics_of(id, files.q);
    rows = trial::every_nth_frame(id.num_frames(), 1);
  }
};

double max_com_difference(const trial::TrialResult& a, const trial::TrialResult& b, Eigen::Index column_a,
                          Eigen::Index column_b) {
  REQUIRE(a.frames.size() == b.frames.size());
  double worst = 0.0;
  for (std::size_t f = 0; f < a.frames.size(); ++f)
    worst = std::max(worst, (a.frames[f].result.com.col(column_a) - b.frames[f].result.com.col(column_b)).cwiseAbs().maxCoeff());
  return worst;
}

}  // namespace

TEST_CASE("joint_groups hold every coordinate once, the root split into residual forces and moments", "[trial][compare]") {
  const io::OsimModel osim = io::read_osim(kCompareHamner + "subject02_running_RRA_cycle02_sim02_07_v232.osim");
  const Model<double>& model = osim.model;
  const trial::CoordinateGroups g = trial::joint_groups(model);
  REQUIRE(g.names.size() == g.coordinates.size());
  std::vector<int> seen(static_cast<std::size_t>(model.nv()), 0);
  for (const std::vector<int>& c : g.coordinates)
    for (int i : c) ++seen[static_cast<std::size_t>(i)];
  CHECK(std::all_of(seen.begin(), seen.end(), [](int n) { return n == 1; }));
  REQUIRE(g.names.size() >= 2);
  CHECK(g.names[0] == "residual_forces");
  CHECK(g.names[1] == "residual_moments");
  for (int i : g.coordinates[0]) CHECK(model.coordinate(i).kind == CoordinateKind::Translational);
  CHECK(trial::group_of(model, g, "knee_angle_r") == "knee_r");
  CHECK(trial::group_of(model, g, "pelvis_ty") == "residual_forces");
  CHECK(trial::group_of(model, g, "no_such_coordinate").empty());
  CHECK(trial::side_of("calcn_l") == "l");
  CHECK(trial::side_of("pelvis").empty());
}

TEST_CASE("compare_contact_models: every run is the trial analysis, its total independent of the grouping", "[trial][compare]") {
  const CompareRajagopalTrial t;
  const Model<double>& model = t.osim.model;
  trial::ComparisonOptions options;
  options.models = {"rolling", "singlepoint"};
  options.muscles.forces_file = kCompareRajagopal + "cmc_Actuation_force.sto";
  options.muscles.selection.groups.push_back(trial::MuscleGroup{"vasti", {"vasint_r", "vaslat_r", "vasmed_r"}});
  const trial::ContactModelComparison c =
      trial::compare_contact_models(t.osim, t.kinematics, t.rows, t.loads, t.id.generalized_forces, options);
  REQUIRE(c.runs.size() == 2);
  CHECK(c.muscle_source == trial::ComparisonMuscleSource::ModelPaths);
  CHECK(c.muscle_count == t.osim.muscles.size());
  CHECK(std::find(c.muscle_columns.begin(), c.muscle_columns.end(), "vasti") != c.muscle_columns.end());
  CHECK(std::find(c.muscle_columns.begin(), c.muscle_columns.end(), "other_muscles") == c.muscle_columns.end());
  REQUIRE(c.shown_contributors.size() == 2);
  CHECK(c.shown_contributors[0] == std::vector<std::string>{"ankle_r", "walker_knee_r", "gravity"});

  for (const trial::ContactModelRun& run : c.runs) {
    INFO(run.contact_model);
    // Reference: the same contacts with the whole inverse dynamics as one column.
    trial::TrialOptions o;
    o.engine.compute_qdd = false;
    o.engine.couplers = t.osim.couplers;
    o.engine.contacts.policy = contact::ActivationPolicy::Paper;
    o.extra.names = {"joint_moments"};
    const Eigen::MatrixXd* tau = &t.id.generalized_forces;
    o.extra.forces = [tau](double, Eigen::Index row, Eigen::Ref<Eigen::MatrixXd> F) { F.col(0) = tau->row(row).transpose(); };
    const trial::TrialResult reference = trial::analyze_trial(
        model, t.kinematics, t.rows,
        trial::contacts_for_loads(*t.loads, contact::contact_model(run.contact_model), {}, trial::ContactNames::BodyName), t.loads.get(),
        nullptr, o);
    // The totals solve the same system with the same forces (summed in another order): rounding,
    // measured 2e-14 m/s^2 on |total| <= 18 m/s^2; 1e-10 m/s^2 leaves four orders of margin.
    CHECK(max_com_difference(run.joints, reference, 0, 0) <= 1e-10);
    const Eigen::Index k = static_cast<Eigen::Index>(run.joints.contributors.size());
    CHECK(run.joints.contributors[static_cast<std::size_t>(k - 2)] == "gravity");
    CHECK(max_com_difference(run.joints, reference, k - 2, 2) <= 1e-10);  // gravity: the same column of the same solve
    REQUIRE(run.muscles);
    // The muscle split has the joint run's total (the same forces, the same rows).
    CHECK(max_com_difference(*run.muscles, run.joints, 0, 0) <= 1e-10);
    CHECK(std::find(run.muscles->contributors.begin(), run.muscles->contributors.end(), "joint_moments_minus_muscles") !=
          run.muscles->contributors.end());
    REQUIRE(run.comparisons.size() == 2);
    const trial::ReactionComparison direct = trial::compare_reactions(run.joints, 0, *t.loads);
    CHECK(run.comparisons[0].simulated == direct.simulated);
    CHECK(run.whole.rms_difference == trial::reaction_errors(run.comparisons).rms_difference);
    CHECK(run.late.rms_difference == trial::reaction_errors(run.comparisons, 80.0, 100.0).rms_difference);
  }
}

TEST_CASE("compare_contact_models: bad options are errors before any analysis", "[trial][compare]") {
  const CompareRajagopalTrial t;
  const auto run = [&t](const trial::ComparisonOptions& o, const Eigen::MatrixXd& tau) {
    (void)trial::compare_contact_models(t.osim, t.kinematics, t.rows, t.loads, tau, o);
  };
  const Eigen::MatrixXd& tau = t.id.generalized_forces;
  trial::ComparisonOptions o;
  o.models = {"rolling", "glue"};
  CHECK(contains(compare_message_of([&] { run(o, tau); }), "unknown contact model 'glue'"));
  o.models = {"rolling"};
  CHECK(contains(compare_message_of([&] { run(o, tau.leftCols(3)); }), "tau is"));
  trial::ComparisonOptions groups_only = o;
  groups_only.muscles.selection.groups.push_back(trial::MuscleGroup{"vasti", {"vasint_r"}});
  CHECK(contains(compare_message_of([&] { run(groups_only, tau); }), "need a muscle forces file"));
  trial::ComparisonOptions all_rows = o;
  all_rows.policy = contact::ActivationPolicy::AllRowsOn;
  CHECK(contains(compare_message_of([&] { run(all_rows, tau); }), "policy must be Paper or OpenSim"));
  trial::ComparisonOptions negative = o;
  negative.force_threshold = -1.0;
  CHECK(contains(compare_message_of([&] { run(negative, tau); }), "force threshold must be >= 0 N"));
}
