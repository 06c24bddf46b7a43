#pragma once
/// A coordinate coupler (OpenSim's CoordinateCouplerConstraint) as a row of the IAA solve: the
/// holonomic constraint g(q) = q_dep − f(q_ind) = 0, differentiated twice along the motion,
///   ġ = u_dep − f'(q_ind) u_ind,   g̈ = q̈_dep − f'(q_ind) q̈_ind − f''(q_ind) u_ind² = 0,
/// is the row C q̈ = b with C = e_dep − f'(q_ind) e_ind and b = f''(q_ind) u_ind². The row is always on,
/// in every contributor, with weight 1; its multiplier is an internal force of the model, not a
/// ground reaction, so no contact's reaction contains it. Its bias is velocity-dependent, like the
/// contacts' biases: it belongs to the "total" and "velocity" columns.

#include "stance/model/coordinate_function.hpp"

#include <string>
#include <utility>

namespace stance::contact {

/// dependent = function(independent), coordinates by name (rad or m).
struct CoordinateCoupling {
  std::string name;
  std::string dependent;
  std::string independent;
  CoordinateFunction<double> function;
};

}  // namespace stance::contact
