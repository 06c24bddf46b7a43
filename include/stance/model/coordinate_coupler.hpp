#pragma once
/// A coordinate coupler, OpenSim's CoordinateCouplerConstraint: one coordinate is a function of
/// another, q_dep = f(q_ind). stance keeps both coordinates in q; the IAA holds the coupler as a
/// holonomic row of every contributor (contact/constraint_system.hpp), and inverse dynamics ignores it, as
/// OpenSim's does. Read from `.osim` files by `io::read_osim` (`OsimModel::couplers`).

#include "stance/model/coordinate_function.hpp"

#include <string>

namespace stance {

/// dependent = function(independent), coordinates by name (rad or m).
struct CoordinateCoupler {
  std::string name;
  std::string dependent;    ///< the coordinate that follows
  std::string independent;  ///< the coordinate the function is of
  /// Of `independent`, OpenSim's <scale_factor> included (rad or m).
  CoordinateFunction<double> function;
};

}  // namespace stance
