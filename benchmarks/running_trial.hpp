#pragma once
// The running trial of data/running_hamner2010_subject02_iaa (OpenSim's own IAA regression inputs) as
// the IAA benchmarks use it: the 37-coordinate model loaded from its .osim; q, u and the joint moments
// from inverse dynamics on the IK coordinates (trial::run_inverse_dynamics with OpenSim's 15 Hz low-pass,
// 0.72–1.42 s, as scripts/demo runs it); the measured ground reactions; one Rolling contact per foot
// with the setup's parameters (threshold 15 N, μ = 0.65, r = 0.01 m) and the paper's activation policy
// (stance-iaa's default). 122 generalized-force columns per frame (the engine adds total, gravity and
// velocity: 125 contributors):
//  - 92 muscle columns g(q)·f: each muscle's own path in the model (trial/native_muscles.hpp) gives
//    its unit-tension generalized force g(q) at the frame, so the columns' geometry and sparsity are
//    the real ones; the inverse-dynamics frames have no muscle states, so the tension is seeded,
//    f(t) = f_max (0.2 + 0.8 |sin(ω t + φ)|), f_max 200–2000 N (BM_MuscleForces times the real
//    tensions from the CMC states).
//  - the 29 actuators of gait2392_CMC_Actuators_232.xml driven by the CMC controls
//    (trial::ActuatorForces: residuals, reserves, arm actuators).
//  - `inverse_dynamics_remainder`: the inverse-dynamics generalized forces minus the other columns, so
//    that "total" is the real one and the activation policy decides the rows a real analysis of this
//    frame has (its tests read the simulated total reaction; with synthetic totals they switched the
//    friction and twist rows off).
// Everything is read and precomputed once (`running_trial()`); the timed loops only run engines.
//
// Defined in running_trial.cpp, the one translation unit that reads the files. This header only
// declares plain data so that the Simbody translation unit (compiled without NDEBUG) can use it.

#include <stance/contact/constraint_system.hpp>
#include <stance/iaa/engine.hpp>
#include <stance/model/model.hpp>

#include <Eigen/Core>

#include <string>
#include <vector>

namespace stance::bench {

/// One analysed frame: a row of the states file with its measured loads and contributor columns.
struct RunningFrame {
  Eigen::Index row = 0;
  double time = 0.0;  ///< s
  Eigen::VectorXd q, u;
  std::vector<contact::ContactInput> inputs;  ///< right foot, left foot
  Eigen::VectorXd tau;  ///< n, the inverse-dynamics generalized forces (N·m, N)
  Eigen::MatrixXd F;    ///< n × 122: the 92 muscle columns, the 29 actuators, the remainder
  /// F's columns by their entries (iaa::Engine::analyze with SparseColumns): each muscle's rows are
  /// those of its moment arms, each actuator's its coordinate, the remainder whole; F's nonzeros.
  SparseColumns<double> entries;
  int active_rows = 0;  ///< rows the engine enforces at this frame
};

struct RunningTrial {
  Model<double> model;
  std::vector<contact::Contact<double>> contacts;  ///< Rolling on calcn_r, calcn_l
  iaa::EngineOptions options;                      ///< paper policy; compute_qdd false
  std::vector<std::string> columns;                ///< 92 muscle names, the 29 actuator names, the remainder
  std::vector<std::string> muscles;                ///< the model's muscles, in file order
  Eigen::VectorXd max_force, phase;                ///< per muscle: N, rad (the seeded tensions)
  std::vector<RunningFrame> all;                   ///< every inverse-dynamics frame, 0.72–1.42 s
  std::vector<RunningFrame> stance;                ///< the frames with the left foot alone loaded
  std::size_t frame = 0;                           ///< the index in `stance` of the frame nearest 0.85 s
  std::string coordinates_file, grf_file, actuator_file, controls_file, model_file;

  const RunningFrame& benchmark_frame() const { return stance[frame]; }
  /// Synthetic muscle generalized forces R·f(t) into the first 92 columns of F (n × ≥ 92).
  double tension(Eigen::Index muscle, double t) const;
};

/// The trial, read on first use (throws io::FileError if a data file is missing).
const RunningTrial& running_trial();

}  // namespace stance::bench
