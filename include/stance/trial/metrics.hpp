#pragma once
/// The papers' measures of a contact model (docs/design.md#metrics), computed from a trial's results:
///  - the total constraint reaction against the measured ground reaction about the CoP, per
///    component, over the frames where the contact is loaded: RMS difference (Hamner et al. 2013 Tables 1–2) and
///    the RMS difference normalized by the peak of the measured component (NRMSE, Dorn et al. 2012 Fig. 6);
///  - stance normalized to 0–100 % per loaded interval, and a contributor's mean mass-centre
///    acceleration over stance (Hamner et al. 2013 Fig. 5).
/// Components are ordered [F_x F_y F_z M_x M_y M_z] (N, N·m), ground axes, moments about the CoP —
/// note the reversed order of the engine's [M; F] reaction blocks.

#include "stance/trial/ground_reactions.hpp"
#include "stance/trial/analyze.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace stance::trial {

/// Simulated and measured reactions of one contact at its loaded frames.
struct ReactionComparison {
  std::string contact;
  std::vector<std::size_t> frames;  ///< indices into TrialResult::frames
  std::vector<double> time;         ///< s
  std::vector<double> percent;      ///< % of the loaded interval the frame lies in
  Eigen::Matrix<double, Eigen::Dynamic, 6> simulated;  ///< the total contributor's reaction, rows = frames
  Eigen::Matrix<double, Eigen::Dynamic, 6> measured;   ///< force and free moment about the CoP
  Eigen::Matrix<double, Eigen::Dynamic, 3> cop_B;      ///< the CoP in the foot's frame (m)
};

/// The loaded frames of `contact` with the "total" reaction and the measured load: the force from the
/// frame's inputs, the moment about the CoP from the loads' torque (their free moment; zero when the
/// source has no torque columns).
/// @throws std::invalid_argument for a contact index out of range or loads that do not pair with it.
inline ReactionComparison compare_reactions(const TrialResult& result, std::size_t contact, const GroundReactions& loads) {
  require(contact < result.contacts.size(), "compare_reactions: contact ", contact, " out of range (", result.contacts.size(),
          " contacts)");
  require(contact < loads.size(), "compare_reactions: the ground reactions have ", loads.size(), " sources, not a source for contact '",
          result.contacts[contact], "'");
  ReactionComparison out;
  out.contact = result.contacts[contact];
  const ContactTiming timing = contact_timing(result, contact);
  for (std::size_t i = 0; i < result.frames.size(); ++i)
    if (result.frames[i].activation.contacts.at(contact).loaded) out.frames.push_back(i);
  const Eigen::Index n = static_cast<Eigen::Index>(out.frames.size());
  out.simulated.resize(n, 6);
  out.measured.resize(n, 6);
  out.cop_B.resize(n, 3);
  for (Eigen::Index r = 0; r < n; ++r) {
    const TrialFrame& f = result.frames[out.frames[static_cast<std::size_t>(r)]];
    out.time.push_back(f.time);
    double percent = 0.0;
    for (const auto& [start, end] : timing.intervals)
      if (f.time >= start && f.time <= end) percent = end > start ? 100.0 * (f.time - start) / (end - start) : 0.0;
    out.percent.push_back(percent);
    const auto& reaction = f.result.reactions.at(contact);  // [M; F]
    out.simulated.row(r).head<3>() = reaction.col(0).tail<3>().transpose();
    out.simulated.row(r).tail<3>() = reaction.col(0).head<3>().transpose();
    out.measured.row(r).head<3>() = f.inputs.at(contact).force_G.transpose();
    out.measured.row(r).tail<3>() = loads.wrench(contact, f.time).torque_G.transpose();
    out.cop_B.row(r) = f.activation.contacts.at(contact).p_BoCoP_B.transpose();
  }
  return out;
}

/// Per component [F_x F_y F_z M_x M_y M_z], pooled over the loaded frames of the given contacts.
struct ReactionErrors {
  int frames = 0;
  Eigen::Matrix<double, 6, 1> rms_difference = Eigen::Matrix<double, 6, 1>::Zero();  ///< N, N·m
  Eigen::Matrix<double, 6, 1> rms_simulated = Eigen::Matrix<double, 6, 1>::Zero();   ///< N, N·m
  Eigen::Matrix<double, 6, 1> rms_measured = Eigen::Matrix<double, 6, 1>::Zero();    ///< N, N·m
  Eigen::Matrix<double, 6, 1> peak_measured = Eigen::Matrix<double, 6, 1>::Zero();   ///< max |measured|
  /// rms_difference / peak_measured (NaN where the measured component is identically 0).
  Eigen::Matrix<double, 6, 1> nrmse = Eigen::Matrix<double, 6, 1>::Zero();
  /// |(NRMSE_Fx, NRMSE_Fy, NRMSE_Fz)|: Dorn et al. 2012 Fig. 6C's vector sum over the force components.
  double total_force_nrmse = 0.0;
};

/// RMS over every loaded frame of every comparison (frames of several feet pooled, as the papers pool
/// strides); only frames with `percent` in [from, to] count (the whole stance by default).
inline ReactionErrors reaction_errors(const std::vector<ReactionComparison>& comparisons, double from = 0.0, double to = 100.0) {
  ReactionErrors e;
  for (const ReactionComparison& c : comparisons)
    for (Eigen::Index r = 0; r < c.simulated.rows(); ++r) {
      const double p = c.percent[static_cast<std::size_t>(r)];
      if (p < from || p > to) continue;
      ++e.frames;
      e.rms_difference += (c.simulated.row(r) - c.measured.row(r)).transpose().cwiseAbs2();
      e.rms_simulated += c.simulated.row(r).transpose().cwiseAbs2();
      e.rms_measured += c.measured.row(r).transpose().cwiseAbs2();
      e.peak_measured = e.peak_measured.cwiseMax(c.measured.row(r).transpose().cwiseAbs());
    }
  if (e.frames == 0) return e;
  e.rms_difference = (e.rms_difference / e.frames).cwiseSqrt();
  e.rms_simulated = (e.rms_simulated / e.frames).cwiseSqrt();
  e.rms_measured = (e.rms_measured / e.frames).cwiseSqrt();
  for (int i = 0; i < 6; ++i)
    e.nrmse(i) = e.peak_measured(i) > 0.0 ? e.rms_difference(i) / e.peak_measured(i) : std::numeric_limits<double>::quiet_NaN();
  e.total_force_nrmse = e.nrmse.head<3>().norm();
  return e;
}

/// Mean whole-body mass-centre acceleration (m/s², ground) of contributor `name` over the frames where
/// `contact` is loaded; NaN if it never is.
/// @throws std::invalid_argument for an unknown contributor or contact.
inline Eigen::Vector3d mean_com_contribution(const TrialResult& result, std::size_t contact, const std::string& name) {
  require(contact < result.contacts.size(), "mean_com_contribution: contact ", contact, " out of range");
  const auto it = std::find(result.contributors.begin(), result.contributors.end(), name);
  require(it != result.contributors.end(), "mean_com_contribution: no contributor '", name, "'");
  const Eigen::Index j = static_cast<Eigen::Index>(it - result.contributors.begin());
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int n = 0;
  for (const TrialFrame& f : result.frames)
    if (f.activation.contacts.at(contact).loaded) {
      sum += f.result.com.col(j);
      ++n;
    }
  return n > 0 ? Eigen::Vector3d(sum / n) : Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
}

}  // namespace stance::trial
