// Thelen 2003 tendon forces from the states of OpenSim's CMC run on gait2354 against OpenSim's own
// Actuation_force (data/walking_gait2354_subject01, see its PROVENANCE), for the muscles whose paths
// have only fixed points: their length is the sum of the chords between the points in ground, which
// this test computes from stance's forward kinematics (the path headers are not needed for it).

#include "muscle/fixed_path_muscles.hpp"

#include <stance/algorithm/kinematics.hpp>
#include <stance/io/osim.hpp>
#include <stance/io/storage.hpp>

#include <catch2/catch.hpp>

#include <cmath>
#include <string>
#include <vector>

using namespace stance;
using stance::testing::data_path;
using stance::testing::FixedPathMuscle;

TEST_CASE("gait2354: Thelen tendon forces from CMC states equal OpenSim's at the 54 shared times", "[muscle][data]") {
  const std::string folder = "walking_gait2354_subject01/";
  const std::string model_path = data_path(folder + "subject01_simbody_adjusted.osim");
  const Model<double> model = io::read_osim(model_path).model;
  Data<double> data(model);

  // The muscles whose <PathPointSet> holds plain PathPoints only.
  const testing::FixedPathMuscles fixed = testing::read_fixed_path_muscles(model, model_path, 40000, "socket_parent_frame");
  const std::vector<FixedPathMuscle>& muscles = fixed.muscles;
  const int thelen = fixed.with_force_model;
  CHECK(thelen == 54);
  REQUIRE(muscles.size() == 42);  // PROVENANCE: 42 of the 54 have only fixed points

  const io::Table states = io::read_storage(data_path(folder + "subject01_walk1_states.sto"));
  const io::Table forces = io::read_storage(data_path(folder + "subject01_walk1_Actuation_force.sto"));
  REQUIRE_FALSE(io::angles_in_degrees(states));
  std::vector<Eigen::Index> q_columns;
  for (int i = 0; i < model.nq(); ++i) q_columns.push_back(states.column(model.coordinate(i).name));

  double worst = 0.0;
  std::string worst_where;
  int compared = 0, rows = 0;
  for (Eigen::Index r = 0; r < forces.rows(); ++r) {
    // Every Actuation_force time is a states row (PROVENANCE); the files print them to 1e-8 s or better.
    Eigen::Index row = -1;
    for (Eigen::Index s = 0; s < states.rows(); ++s)
      if (std::abs(states.time[static_cast<std::size_t>(s)] - forces.time[static_cast<std::size_t>(r)]) <= 1e-8) row = s;
    REQUIRE(row >= 0);
    ++rows;
    Eigen::VectorXd q(model.nq());
    for (int i = 0; i < model.nq(); ++i) q(i) = states.values(row, q_columns[static_cast<std::size_t>(i)]);
    forward_kinematics(model, data, q);
    for (const FixedPathMuscle& m : muscles) {
      const double length = testing::chord_length(data, m);
      const double fiber_length = states.values(row, states.column(m.name + ".fiber_length"));
      const double activation = states.values(row, states.column(m.name + ".activation"));
      const double mine = muscle::tendon_force(m.model, length, 0.0, activation, fiber_length);
      const double opensim = forces.values(r, forces.column(m.name));
      const double error = std::abs(mine - opensim) / std::max(1.0, std::abs(opensim));
      ++compared;
      if (error > worst) {
        worst = error;
        worst_where = m.name + " at t = " + std::to_string(forces.time[static_cast<std::size_t>(r)]) + " s (stance " +
                      std::to_string(mine) + " N, OpenSim " + std::to_string(opensim) + " N)";
      }
    }
  }
  CHECK(rows == 54);
  CHECK(compared == 54 * 42);
  INFO("worst relative difference " << worst << ": " << worst_where);
  // The data's own consistency (PROVENANCE): OpenSim's forces behave as if computed from path lengths
  // about 1.4e-7 m off the ones the printed q give, which the tendon's toe stiffness (up to F_o k_lin/l_s,
  // ~1e6 N/m) turns into up to 4.2e-4 of max(1 N, |F|).
  CHECK(worst <= 4.2e-4);
}
