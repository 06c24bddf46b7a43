#pragma once
/// The model's own holonomic constraints, held in every IAA solve beside the contacts' rows: coordinate
/// couplers, locked coordinates and prescribed coordinates (OpenSim's CoordinateCouplerConstraint and
/// a Coordinate's <locked> and <prescribed_function>). Each is one row C q̈ = b, always on, of every
/// contributor, and never part of a contact's reaction (docs/design.md#model-constraints):
///  - coupler q_dep = f(q_ind):  q̈_dep − f'(q_ind) q̈_ind = f''(q_ind) u_ind²;
///  - locked coordinate q_i:     q̈_i = 0 (the joint does not move);
///  - prescribed q_i = p(t):     q̈_i = p̈(t).
/// Inverse dynamics ignores all three, as OpenSim's does (trial/inverse_dynamics.hpp).

#include "stance/model/coordinate_coupler.hpp"
#include "stance/model/model.hpp"

#include <initializer_list>
#include <string>
#include <utility>
#include <vector>

namespace stance {

/// A coordinate that follows a function of time: q(t) = function(t), t in s (rad or m).
struct PrescribedCoordinate {
  std::string coordinate;
  CoordinateFunction<double> function;
};

struct ModelConstraints {
  std::vector<CoordinateCoupler> couplers;
  std::vector<std::string> locked;  ///< coordinates held at rest, by name
  std::vector<PrescribedCoordinate> prescribed;

  ModelConstraints() = default;
  /// Couplers only (the common case of a model without locks), from a list or braces.
  ModelConstraints(std::initializer_list<CoordinateCoupler> coupler_list) : couplers(coupler_list) {}
  ModelConstraints(std::vector<CoordinateCoupler> coupler_list)  // NOLINT(google-explicit-constructor)
      : couplers(std::move(coupler_list)) {}
  ModelConstraints(std::vector<CoordinateCoupler> coupler_list, std::vector<std::string> locked_list,
                   std::vector<PrescribedCoordinate> prescribed_list = {})
      : couplers(std::move(coupler_list)), locked(std::move(locked_list)), prescribed(std::move(prescribed_list)) {}

  int rows() const { return static_cast<int>(couplers.size() + locked.size() + prescribed.size()); }
};

/// The names of the model's locked coordinates (`Coordinate::locked`), in coordinate order.
template <class S> std::vector<std::string> locked_coordinates(const Model<S>& model) {
  std::vector<std::string> out;
  for (int i = 0; i < model.nv(); ++i)
    if (model.coordinate(i).locked) out.push_back(model.coordinate(i).name);
  return out;
}

}  // namespace stance
