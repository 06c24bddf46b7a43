#pragma once
// Analytic floating-point operation count of one IAA frame (iaa::Engine::analyze, hard solve, no
// output bodies), from the sizes of its algorithms: n coordinates, m active rows, k contributor
// columns with z nonzero entries in all (the multipliers and outputs multiply those only; q̈, when
// asked, adds M⁻¹ times them),
// c contacts, the tree's joints, and M's factor: along the coordinate tree when the solver chooses it
// (2 Σ dᵢ(dᵢ + 1)/2 flops, and 2P + n per triangular solve of a vector, P = Σ (dᵢ − 1) the nonzeros
// of L below its diagonal), dense otherwise (n³/3, and n² per solve). An add and a multiply count as
// two flops (an FMA as two).
// Dense algebra is counted to leading order exactly; the recursive algorithms per body from the
// operation counts of their spatial algebra (documented in BENCHMARKS.md). It counts the work the
// algorithm needs once: a second forward-kinematics pass or a second factorization the current code
// may do is not counted, so the fraction of the flop limit is, if anything, understated.

#include <stance/model/model.hpp>
#include <stance/solver/constrained_solver.hpp>
#include <stance/solver/tree_cholesky.hpp>

namespace stance::bench {

struct FlopCount {
  double kinematics = 0.0;  ///< FK with velocities, CRBA, G and V (two RNEA passes), mass-centre Jacobian
  double factor = 0.0;      ///< Cholesky of M, M⁻¹Cᵀ, S = C M⁻¹ Cᵀ and its Cholesky
  double solve = 0.0;       ///< λ of every column (and q̈ when asked)
  double outputs = 0.0;     ///< mass centre, reactions, total column, superposition check
  double total() const { return kinematics + factor + solve + outputs; }
};

/// `nonzeros`: the entries of the n × k contributor columns that are not zero (n k when dense).
inline FlopCount iaa_frame_flop_parts(const Model<double>& model, int m, int k, int contacts, bool qdd, double nonzeros) {
  const double n = model.nv(), M = m, K = k;
  const CoordinateTree tree(model);
  const bool tree_factor = ConstrainedSolver<double>(tree, 0).tree_factor();  // the solver's own choice
  double below_diagonal = 0.0;
  for (int i = 0; i < tree.size(); ++i) below_diagonal += tree.depth(i) - 1;
  const double triangular_solve = tree_factor ? 2.0 * below_diagonal + n : n * n;  // one vector
  const double Z = nonzeros;  // the hard solve's product, with q̈ or without (Engine::analyze)
  FlopCount f;
  // Per body: FK 200 (joint transform ~60, pose composition 63, velocity and bias 80); RNEA 330 per
  // pass (inertia times motion 72, force transforms 66, cross products 30, ...); CRBA in ground axes:
  // body inertia to ground 120, S to ground 33 per dof, Ic·S 66 per dof, then per ancestor joint j
  // S_jᵀF (12·d_j per dof); mass-centre Jacobian 2·3·depth-dof per body.
  for (int i = 1; i < model.num_bodies(); ++i) {
    const double di = model.joints()[static_cast<std::size_t>(i)].dof();
    f.kinematics += 200.0 + 2.0 * 330.0 + 120.0 + (33.0 + 66.0) * di + 2.0 * di * di;
    for (int j = model.body(i).parent; j > 0; j = model.body(j).parent) {
      const double dj = model.joints()[static_cast<std::size_t>(j)].dof();
      f.kinematics += 12.0 * di * dj + 6.0 * dj;
    }
  }
  f.factor = (tree_factor ? 2.0 * tree.factor_cost() : n * n * n / 3.0) + 2.0 * M * triangular_solve + 2.0 * M * M * n +
             M * M * M / 3.0;
  // λ = −W F + β in the product, W = S⁺ C M⁻¹ by substitution on its n columns, β = S⁺ b (session
  // 14; S⁺ acted on the k columns before, 2 M² K).
  f.solve = 2.0 * M * Z + 2.0 * M * M * n + 2.0 * M * M;
  // J M⁻¹ (two solves of 3 rows), A_λ = J M⁻¹ Cᵀ, A = J M⁻¹ − A_λ W, A F, A_λ β.
  f.outputs += 6.0 * triangular_solve + 12.0 * n * M + 6.0 * Z + 6.0 * M;
  // q̈ = M⁻¹F + Yλ. With sparse columns (z < n k) that outnumber the coordinates (k ≥ n) the engine
  // forms M⁻¹ (counted as two triangular solves of each of n columns) and multiplies it by the
  // nonzeros (Engine::form_accelerations); otherwise each column gets two solves.
  const bool by_inverse = Z < n * K && K >= n;
  if (qdd) f.solve += (by_inverse ? 2.0 * triangular_solve * n + 2.0 * n * Z : 2.0 * triangular_solve * K) + 2.0 * n * M * K;
  // The total column, the reactions, the superposition sums (λ's too).
  f.outputs += n * (K - 2.0) + 12.0 * M * K + (3.0 + 6.0 * contacts + M) * K + (qdd ? n * K : 0.0);
  return f;
}

inline double iaa_frame_flops(const Model<double>& model, int m, int k, bool qdd, double nonzeros, int contacts = 2) {
  return iaa_frame_flop_parts(model, m, k, contacts, qdd, nonzeros).total();
}

}  // namespace stance::bench
