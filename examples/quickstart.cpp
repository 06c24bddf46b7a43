// The README's usage example as a program: a two-link leg, its dynamics, and its autodiff twin.
#include <stance/autodiff/autodiff.hpp>
#include <stance/stance.hpp>

#include <iostream>

int main() {
  using namespace stance;

  ModelBuilder<double> builder("leg");
  builder.add_body("femur", "ground", Joint<double>::pin("hip", "hip_flexion"),
                   MassProperties<double>::from_moments(8.0, {0, -0.17, 0}, 0.11, 0.03, 0.12));
  builder.add_body("tibia", "femur", Joint<double>::pin("knee", "knee_angle"),
                   MassProperties<double>::from_moments(3.3, {0, -0.19, 0}, 0.05, 0.005, 0.05),
                   Transform<double>::translation({0, -0.40, 0}));  // knee frame in the femur
  const Model<double> model = builder.build();
  Data<double> data(model);  // every workspace, allocated once

  Eigen::VectorXd q(2), u(2), tau(2);
  q << 0.3, -0.6;
  u << 1.0, -2.0;
  tau << 5.0, 1.0;
  const Eigen::VectorXd qdd = aba(model, data, q, u, tau);  // M q̈ = τ + G + V
  const Eigen::MatrixXd M = crba(model, data, q);
  std::cout << "M (kg m^2) =\n" << M << "\nqdd = " << qdd.transpose() << " rad/s^2\n"
            << "rnea(q, u, qdd) = " << rnea(model, data, q, u, qdd).transpose() << " N m (= tau)\n";

  // The same model on an autodiff scalar: d(q̈)/dt along the motion, without finite differences.
  const Model<AutoDiff1> ad_model = model.cast<AutoDiff1>();
  Data<AutoDiff1> ad_data(ad_model);
  const VectorX<AutoDiff1> qdd_ad = aba(ad_model, ad_data, seeded(q, u), seeded(u, qdd), tau.cast<AutoDiff1>().eval());
  std::cout << "jerk d(qdd)/dt at constant tau = " << derivatives(qdd_ad).transpose() << " rad/s^3\n";
}
