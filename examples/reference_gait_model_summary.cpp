// Prints the 37-dof reference gait model (the topology of the running model in
// data/running_hamner2010_subject02_iaa) and its dynamics at a running pose.
#include <stance/samples/reference_gait_model.hpp>

#include <stance/stance.hpp>

#include <iomanip>
#include <iostream>

int main() {
  using namespace stance;
  const Model<double> model = samples::make_reference_gait_model();
  Data<double> data(model);
  const Eigen::VectorXd q = samples::reference_gait_pose();
  const Eigen::VectorXd u = Eigen::VectorXd::Zero(model.nv());
  std::cout << "model '" << model.name() << "': " << model.num_bodies() - 1 << " bodies, " << model.nq()
            << " coordinates, " << model.total_mass() << " kg\n";
  forward_kinematics(model, data, q, u);
  std::cout << "mass centre at the running pose: " << center_of_mass(model, data).transpose() << " m\n";
  const Eigen::VectorXd G = gravity_force(model, data, q);
  const Eigen::VectorXd qdd = aba(model, data, q, u, Eigen::VectorXd::Zero(model.nv()));
  std::cout << std::left << std::setw(22) << "coordinate" << std::setw(14) << "G (N·m or N)" << "free fall q̈\n";
  for (int i = 0; i < model.nq(); ++i)
    std::cout << std::setw(22) << model.coordinate(i).name << std::setw(14) << G(i) << qdd(i) << "\n";
}
