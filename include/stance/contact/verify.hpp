#pragma once
/// Verification of a contact model's rows for users who write their own primitives (docs/design.md#primitives,
/// issue: "one call"): C must equal ∂g/∂u and b must equal −dg/dt at q̈ = 0, with g each primitive's
/// constrained velocity, both obtained here by forward-mode autodiff.

#include "stance/autodiff/autodiff.hpp"
#include "stance/contact/composition.hpp"

namespace stance::contact {

/// The largest entrywise relative error |x − y| / max(1, |x|, |y|) of the rows C and biases b of
/// `ContactModelT` (a contact model or a single primitive) at (q, u), for the point p_BoP_B of `body`.
/// @throws std::invalid_argument for bad sizes, an unknown body or non-finite input.
template <class ContactModelT>
double verify_contact_rows(const Model<double>& model, const Eigen::VectorXd& q, const Eigen::VectorXd& u, int body,
                           const Eigen::Vector3d& p_BoP_B, const RowOptions& options = RowOptions()) {
  using M = typename detail::as_contact_model<ContactModelT>::type;
  using AD = AutoDiff1;
  constexpr int rows = M::kRows;
  const int n = model.nv();
  model.check_coordinates(q, "verify_contact_rows", "q");
  model.check_coordinates(u, "verify_contact_rows", "u");

  Data<double> data(model);
  forward_kinematics(model, data, q, u);
  ContactKinematics<double> k(n);
  compute_contact_kinematics(model, data, body, p_BoP_B, k);
  Eigen::Matrix<double, rows, Eigen::Dynamic> C = Eigen::Matrix<double, rows, Eigen::Dynamic>::Zero(rows, n);
  Eigen::Matrix<double, rows, 1> b = Eigen::Matrix<double, rows, 1>::Zero();
  M::rows(k, options, C, b);

  const Model<AD> model_ad = model.cast<AD>();
  Data<AD> data_ad(model_ad);
  ContactKinematics<AD> k_ad(n);
  const Matrix3<AD> R_frozen = k.R_GB.cast<AD>();
  const Vector3<AD> p_ad = p_BoP_B.cast<AD>();
  auto velocities = [&]() {
    compute_contact_kinematics(model_ad, data_ad, body, p_ad, k_ad);
    Eigen::Matrix<AD, rows, 1> g;
    int row = 0;
    std::apply([&](auto... primitive) {
      ((g.template segment<decltype(primitive)::kRows>(row) = decltype(primitive)::velocity(k_ad, R_frozen, options),
        row += decltype(primitive)::kRows), ...);
    }, typename M::Primitives{});
    return g;
  };

  double worst = 0.0;
  auto compare = [&](double x, double y) { worst = std::max(worst, std::abs(x - y) / std::max({1.0, std::abs(x), std::abs(y)})); };
  // C = ∂g/∂u, one column per seeded speed.
  for (int j = 0; j < n; ++j) {
    forward_kinematics(model_ad, data_ad, q.cast<AD>().eval(), seeded(u, Eigen::VectorXd::Unit(n, j)));
    const Eigen::Matrix<AD, rows, 1> g = velocities();
    for (int r = 0; r < rows; ++r) compare(C(r, j), g(r).derivatives()(0));
  }
  // b = −dg/dt along q̇ = u with u̇ = 0 (the point is material: fixed in the foot).
  forward_kinematics(model_ad, data_ad, seeded(q, u), u.cast<AD>().eval());
  const Eigen::Matrix<AD, rows, 1> g = velocities();
  for (int r = 0; r < rows; ++r) compare(b(r), -g(r).derivatives()(0));
  return worst;
}

}  // namespace stance::contact
