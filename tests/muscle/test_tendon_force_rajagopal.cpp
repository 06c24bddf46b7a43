// Millard 2012 tendon forces from the states of OpenSim's CMC run on the Rajagopal model against
// OpenSim's MuscleAnalysis TendonForce (data/running_rajagopal2016_subject01), for the 38 muscles
// that do not wrap: their path is the chain of fixed points, whose length (and, for the rigid-tendon
// muscles, lengthening speed) this test computes from stance's forward kinematics, the speed by
// autodiff along u. The wrapping muscles need the path headers and are not compared here.

#include "muscle/fixed_path_muscles.hpp"

#include <stance/algorithm/kinematics.hpp>
#include <stance/autodiff/autodiff.hpp>
#include <stance/io/osim.hpp>
#include <stance/io/storage.hpp>

#include <catch2/catch.hpp>

#include <cmath>
#include <string>
#include <vector>

using namespace stance;
using stance::testing::data_path;
using stance::testing::FixedPathMuscle;

namespace {

/// The column whose label ends with `suffix` (the 4.0-beta labels put the joint first).
Eigen::Index column_ending(const io::Table& table, const std::string& suffix) {
  for (std::size_t k = 0; k < table.labels.size(); ++k) {
    const std::string& l = table.labels[k];
    if (l.size() >= suffix.size() && l.compare(l.size() - suffix.size(), suffix.size(), suffix) == 0 &&
        (l.size() == suffix.size() || l[l.size() - suffix.size() - 1] == '/'))
      return static_cast<Eigen::Index>(k);
  }
  FAIL("no column ending in " << suffix);
  return -1;
}

}  // namespace

TEST_CASE("Rajagopal: Millard tendon forces from CMC states equal OpenSim's MuscleAnalysis", "[muscle][data]") {
  const std::string folder = "running_rajagopal2016_subject01/";
  const std::string model_path = data_path(folder + "subject01_RRA_Adjusted.osim");
  const Model<double> model = io::read_osim(model_path).model;
  const Model<AutoDiff1> ad_model = model.cast<AutoDiff1>();
  Data<AutoDiff1> data(ad_model);

  const testing::FixedPathMuscles fixed =
      testing::read_fixed_path_muscles(model, model_path, 30516, "socket_parent_frame_connectee_name");
  const std::vector<FixedPathMuscle>& muscles = fixed.muscles;
  const int wrapping = fixed.wrapping;
  CHECK(fixed.other_points == 0);
  CHECK(wrapping == 42);
  REQUIRE(muscles.size() == 38);

  const io::Table states = io::read_storage(data_path(folder + "cmc_states.sto"));
  const io::Table forces = io::read_storage(data_path(folder + "cmc_MuscleAnalysis_TendonForce.sto"));
  REQUIRE(states.rows() == forces.rows());
  std::vector<Eigen::Index> q_columns, u_columns;
  for (int i = 0; i < model.nq(); ++i) {
    q_columns.push_back(column_ending(states, model.coordinate(i).name + "/value"));
    u_columns.push_back(column_ending(states, model.coordinate(i).name + "/speed"));
  }

  // L of a muscle's path in the current `data`, with its derivative along the seeded direction.
  const auto path_length = [&](const FixedPathMuscle& m) { return testing::chord_length(data, m); };
  double worst[2] = {0.0, 0.0};  // elastic, rigid: the largest difference over its rounding bound
  std::string worst_where[2];
  int compared[2] = {0, 0};
  double worst_relative[2] = {0.0, 0.0};
  for (Eigen::Index r = 0; r < states.rows(); ++r) {
    REQUIRE(std::abs(states.time[static_cast<std::size_t>(r)] - forces.time[static_cast<std::size_t>(r)]) <= 1e-9);
    Eigen::VectorXd q(model.nq()), u(model.nq());
    for (int i = 0; i < model.nq(); ++i) {
      q(i) = states.values(r, q_columns[static_cast<std::size_t>(i)]);
      u(i) = states.values(r, u_columns[static_cast<std::size_t>(i)]);
    }
    // Σ|∂L/∂q_i| of each path, by autodiff along each coordinate: how far the rounding of q (and of
    // u, for L̇ = Σ ∂L/∂q_i u_i) can move L (and L̇); and Σ|∂L̇/∂q_i|, by central differences
    // (h = 1e-6 rad: only its size matters), how far the rounding of q moves L̇.
    std::vector<double> arm_sum(muscles.size(), 0.0), rate_sum(muscles.size(), 0.0);
    for (int i = 0; i < model.nq(); ++i) {
      const Eigen::VectorXd e = Eigen::VectorXd::Unit(model.nq(), i);
      forward_kinematics(ad_model, data, seeded(q, e));
      for (std::size_t j = 0; j < muscles.size(); ++j) arm_sum[j] += std::abs(path_length(muscles[j]).derivatives()(0));
      const double h = 1e-6;
      std::vector<double> plus(muscles.size());
      forward_kinematics(ad_model, data, seeded(q + h * e, u));
      for (std::size_t j = 0; j < muscles.size(); ++j) plus[j] = path_length(muscles[j]).derivatives()(0);
      forward_kinematics(ad_model, data, seeded(q - h * e, u));
      for (std::size_t j = 0; j < muscles.size(); ++j)
        rate_sum[j] += std::abs(plus[j] - path_length(muscles[j]).derivatives()(0)) / (2 * h);
    }
    forward_kinematics(ad_model, data, seeded(q, u));  // derivatives: d/dt along u
    for (std::size_t j = 0; j < muscles.size(); ++j) {
      const FixedPathMuscle& m = muscles[j];
      const AutoDiff1 length = path_length(m);
      const bool rigid = muscle::needs_activation(m.model);
      const double activation = states.values(r, states.column(m.name + "/activation"));
      const double fiber_length = rigid ? 0.0 : states.values(r, states.column(m.name + "/fiber_length"));
      const double mine = muscle::tendon_force(m.model, length.value(), length.derivatives()(0), activation, fiber_length);
      const double opensim = forces.values(r, forces.column(m.name));
      // The files print with 8 decimals: the fiber length, the activation and the force are off by up
      // to 5e-9 (m, 1, N), L by up to 5e-9 Σ|∂L/∂q_i| m, L̇ by up to 5e-9 (Σ|∂L/∂q_i| + Σ|∂L̇/∂q_i|) m/s.
      // Their effect on F_T, by autodiff:
      double slope_l = 0.0, slope_a = 0.0, slope_L = 0.0, slope_v = 0.0;
      for (int which = 0; which < 4; ++which) {
        const AutoDiff1 f = muscle::tendon_force(
            m.model, seeded(length.value(), which == 0 ? 1.0 : 0.0), seeded(length.derivatives()(0), which == 1 ? 1.0 : 0.0),
            seeded(activation, which == 2 ? 1.0 : 0.0), seeded(fiber_length, which == 3 ? 1.0 : 0.0));
        const double d = std::abs(f.derivatives()(0));
        (which == 0 ? slope_L : which == 1 ? slope_v : which == 2 ? slope_a : slope_l) = d;
      }
      const double bound = 5e-9 * (slope_l + slope_a + arm_sum[j] * (slope_L + slope_v) + rate_sum[j] * slope_v + 1.0);
      const double error = std::abs(mine - opensim) / bound;
      const int c = rigid ? 1 : 0;
      ++compared[c];
      if (error > worst[c]) {
        worst[c] = error;
        worst_where[c] = m.name + " at t = " + std::to_string(states.time[static_cast<std::size_t>(r)]) + " s (stance " +
                         std::to_string(mine) + " N, OpenSim " + std::to_string(opensim) + " N, bound " + std::to_string(bound) +
                         ")";
      }
      worst_relative[c] = std::max(worst_relative[c], std::abs(mine - opensim) / std::max(1.0, std::abs(opensim)));
    }
  }
  INFO("elastic: " << compared[0] << " forces, worst relative " << worst_relative[0] << ", worst / bound " << worst[0] << ": "
                   << worst_where[0]);
  INFO("rigid: " << compared[1] << " forces, worst relative " << worst_relative[1] << ", worst / bound " << worst[1] << ": "
                 << worst_where[1]);
  // Every difference within what the files' printing explains (a first-order worst case, so <= 1).
  CHECK(compared[0] == 26 * 456);
  CHECK(compared[1] == 12 * 456);
  CHECK(worst[0] <= 1.0);
  CHECK(worst[1] <= 1.0);
}
