// Builds a pendulum through stance's public headers and checks one closed form.
#include <stance/stance.hpp>

#include <cmath>
#include <cstdio>

int main() {
  stance::ModelBuilder<double> builder("pendulum");
  builder.add_body("bob", "ground", stance::Joint<double>::pin("pin", "theta"),
                   stance::MassProperties<double>(1.0, Eigen::Vector3d(0, -1, 0), Eigen::Matrix3d::Zero()));
  const stance::Model<double> model = builder.build();
  stance::Data<double> data(model);
  const Eigen::VectorXd q = Eigen::VectorXd::Constant(1, 0.5), zero = Eigen::VectorXd::Zero(1);
  const double qdd = stance::aba(model, data, q, zero, zero)(0);
  const double expected = -9.80665 * std::sin(0.5);
  std::printf("pendulum qdd = %.12f (expected %.12f)\n", qdd, expected);
  return std::abs(qdd - expected) < 1e-12 ? 0 : 1;
}
