#pragma once
// Constrained-solve problems shared by the hard and the weighted solver tests: random SPD matrices,
// and realistic frames (the mass matrix of a random tree with point-Jacobian rows).

#include "support/random_model.hpp"

#include <stance/algorithm/crba.hpp>
#include <stance/algorithm/jacobian.hpp>

#include <Eigen/LU>
#include <catch2/catch.hpp>

namespace stance::testing {

inline Eigen::MatrixXd random_matrix(Rng& rng, Eigen::Index rows, Eigen::Index cols, double scale = 1.0) {
  Eigen::MatrixXd X(rows, cols);
  for (Eigen::Index j = 0; j < cols; ++j)
    for (Eigen::Index i = 0; i < rows; ++i) X(i, j) = scale * rng.uniform();
  return X;
}

/// A Aᵀ + n I: symmetric positive definite with eigenvalues in [n, n + ‖A‖²], condition number ≲ 5.
inline Eigen::MatrixXd random_spd(Rng& rng, Eigen::Index n) {
  const Eigen::MatrixXd A = random_matrix(rng, n, n);
  return A * A.transpose() + double(n) * Eigen::MatrixXd::Identity(n, n);
}

struct Problem {
  Eigen::MatrixXd M, C, F, B;
  Eigen::Index n() const { return M.rows(); }
  Eigen::Index m() const { return C.rows(); }
  Eigen::Index k() const { return F.cols(); }
};

inline Problem random_problem(std::uint64_t seed, Eigen::Index n, Eigen::Index m, Eigen::Index k) {
  Rng rng(seed);
  return {random_spd(rng, n), random_matrix(rng, m, n), random_matrix(rng, n, k, 10.0), random_matrix(rng, m, k)};
}

/// A realistic frame: the CRBA mass matrix of a random tree (≤ 30 dof, every joint kind) at a random q,
/// and the 3 rows of `points` body points' Jacobians (1–4 points), chosen so that C has full row rank.
inline Problem tree_problem(std::uint64_t seed, int points, Eigen::Index k) {
  const Model<double> model = stance::testing::random_tree(seed, 30);
  Data<double> data(model);
  Rng rng(seed + 1000);
  const int n = model.nv();
  Problem P;
  P.M = crba(model, data, rng.vector(n, 1.5));
  P.C.resize(0, n);
  Eigen::MatrixXd J(3, n);
  for (int attempt = 0; attempt < 500 && P.C.rows() < 3 * points; ++attempt) {
    const int body = rng.integer(1, model.num_bodies() - 1);  // two statements: argument order is unspecified
    point_jacobian(model, data, body, rng.vector(0.2), J);
    Eigen::MatrixXd candidate(P.C.rows() + 3, n);
    candidate << P.C, J;
    if (Eigen::FullPivLU<Eigen::MatrixXd>(candidate).rank() == candidate.rows()) P.C = candidate;
  }
  REQUIRE(P.C.rows() == 3 * points);
  // Generalized forces of tens of N·m, biases of a few m/s²: the scales of a gait frame.
  P.F = random_matrix(rng, n, k, 30.0);
  P.B = random_matrix(rng, P.m(), k, 3.0);
  return P;
}

}  // namespace stance::testing
