#pragma once
/// The physical sanity checks that end every trial run (`evaluate_checks`): the superposition and
/// two-way mass-centre residuals, the gravity contribution in flight against the model's gravity,
/// the simulated reaction of each contact against its measured force, and the measured CoP against
/// the foot's position.

#include "stance/trial/result.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

namespace stance::trial {

struct TrialCheckOptions {
  /// The residual checks (superposition, two-way mass centre, gravity in flight) pass when the
  /// residual is at most `rounding_factor` × ε × scale, ε = 2.2e-16 the double's epsilon and scale the
  /// size of what is added up or compared. These identities hold exactly in exact arithmetic, so only
  /// rounding is allowed: ε × scale is one unit in the last place of the largest term, and the factor
  /// (default 1e6, i.e. a relative 2.2e-10) covers the condition of M and of the contact rows
  /// (≈ 1e4–1e6 for gait models with light bodies) times the number of terms summed. A wrong
  /// contribution, a missing column or a dropped force is of the size of a term, 1e9 times more.
  double rounding_factor = 1e6;
  /// Frames solved by weighted least squares (SinglePoint, MultiPoint) satisfy the equations of
  /// motion only in the least-squares sense, so their mass centre computed two ways agrees to the
  /// solve's equation residual, not to rounding: `com_two_way_weighted` allows this relative error
  /// (× the same scale as `com_two_way`). The bundled running trial with the default weights
  /// 1000:100:1 shows ≈ 1e-6 (SinglePoint 3e-6 m/s², MultiPoint 2e-5 m/s² on a scale of ≈ 20 m/s²).
  double weighted_relative_tolerance = 1e-4;
  /// m. A loaded contact whose measured CoP is horizontally (perpendicular to gravity) farther than
  /// this from the origin of every body of its foot (the contact's body and the bodies below it, e.g.
  /// calcn and toes) fails `cop_on_foot`: the load is on the wrong foot, or the plates and the motion
  /// capture are not in one frame. A foot is ≈ 0.25 m long and its bodies' origins sit at the heel and
  /// the toe joint, so a CoP on the sole is within ≈ 0.15 m of one of them. Just above the force
  /// threshold (heel strike, toe-off) a plate's CoP wanders: 0.275 m at 15 N at the toe-off of the
  /// bundled Rajagopal running trial, the largest on the demo's three trials.
  double cop_distance_limit = 0.3;
  /// The simulated reaction need not match the measured one (a kinematic constraint is not a force
  /// model), so `reaction_vs_measured` only fails for a gross mismatch: the simulated vertical force
  /// (along −gravity) of the "total" contributor has not the sign of the measured one in more than
  /// this fraction of the contact's loaded frames (e.g. a foot that pulls the body down in stance).
  double wrong_sign_fraction = 0.5;
  /// m/s². `com_vs_measured` fails when the RMS over the loaded frames of |a_com(total) − a_measured|
  /// exceeds this, a_measured = (Σ measured ground reactions)/m + g (docs/design.md#physical-checks).
  /// Real data never meet it exactly: the kinematics and the plates disagree by the data's dynamic
  /// inconsistency (the residual forces RRA and CMC reduce), and a contact model reproduces the
  /// measured load only as well as its rows fit the foot's motion. A `total` that lacks a force of
  /// the motion misses it by that force / m: the 92 muscles of the bundled running setup put its
  /// mass centre near free fall. Measured on the bundled trials (docs/design.md#physical-checks):
  /// complete totals (inverse-dynamics joint moments, residuals included, under every contact model)
  /// miss by 0.4–2.8 m/s² with rolling, point, universal, singlepoint and multipoint, and by up to
  /// 5.2 m/s² with weld, whose rows fight the foot's rolling; the setups with every muscle computed
  /// from its states by 0.14 (walking) and 2.65 m/s² (running), and the same setups without their
  /// muscles by 8.8 and 14.3 m/s². 6.5 m/s², two thirds of g, lies between: a run fails when on
  /// average more than two thirds of the body weight is unaccounted for.
  double com_measured_tolerance = 6.5;
  /// Body weights. `reaction_vs_measured` fails when the RMS over the contact's loaded frames of
  /// |F_simulated − F_measured| (the force of 'total') exceeds this many body weights. A kinematic
  /// contact is not a force model, so only a gross mismatch fails: on the bundled trials complete
  /// totals miss by 0.03–0.29 BW with rolling, point, universal and singlepoint and by up to 0.52 BW
  /// with weld (the Rajagopal trial's CMC kinematics lack the impact peak, 0.25 BW for every model),
  /// totals without their muscles by 0.89 BW (walking) and 1.47 BW (running).
  double reaction_rms_tolerance = 0.7;
};


namespace detail {

/// Mean sampling rate (Hz) of strictly increasing times: (rows − 1) / span; NaN for fewer than 2.
inline double mean_rate(const std::vector<double>& time) {
  if (time.size() < 2 || !(time.back() > time.front())) return std::numeric_limits<double>::quiet_NaN();
  return static_cast<double>(time.size() - 1) / (time.back() - time.front());
}

/// The unit vector opposite to the model's gravity (ground Y without gravity).
inline Eigen::Vector3d up_direction(const Model<double>& model) {
  const double g = model.gravity().norm();
  return g > 0.0 ? Eigen::Vector3d(-model.gravity() / g) : Eigen::Vector3d::UnitY();
}

/// The foot of a contact: its body and every body below it in the tree (e.g. calcn and toes).
inline std::vector<int> foot_bodies(const Model<double>& model, int foot) {
  std::vector<int> out{foot};
  for (int b = foot + 1; b < model.num_bodies(); ++b)
    for (int a = model.body(b).parent; a > 0; a = model.body(a).parent)
      if (a == foot) {
        out.push_back(b);
        break;
      }
  return out;
}

/// Largest Σ_j |X(i, j)| over the rows i of X: the size of what a superposition residual adds up.
template <class M> double row_magnitude(const M& X) {
  double worst = 0.0;
  for (Eigen::Index i = 0; i < X.rows(); ++i) worst = std::max(worst, X.row(i).cwiseAbs().sum());
  return worst;
}

inline bool any_contact_loaded(const contact::FrameActivation& activation) {
  for (const contact::ContactReport& c : activation.contacts)
    if (c.loaded) return true;
  return false;
}

/// What the measured loads of a frame imply for the whole-body mass centre (m/s², ground):
/// (Σ measured ground reaction forces)/mass + g. Every applied ExternalForce of a trial is a contact's
/// measured load (`analyze_trial` pairs them one to one), so no other external load enters.
inline Eigen::Vector3d measured_com_acceleration(const Model<double>& model, double mass, const TrialFrame& frame) {
  Eigen::Vector3d force = Eigen::Vector3d::Zero();
  for (const contact::ContactInput& input : frame.inputs) force += input.force_G;
  return force / mass + model.gravity();
}

inline bool any_contact_row_on(const contact::FrameActivation& activation) {
  for (const contact::ContactReport& c : activation.contacts)
    for (contact::RowReason r : c.reasons)
      if (contact::is_on(r)) return true;
  return false;
}

}  // namespace detail


/// The sanity checks of a run, from its frames (`TrialResult::checks`), in this order:
///  - `superposition_qdd`, `superposition_com`, `superposition_reactions`: max |total − Σ others|
///    (the engine's per-frame residuals) against `rounding_factor` ε × scale, scale = the largest
///    row sum of the terms added up (at least |g|, or the body weight for reactions); q̈ only when it
///    was computed, reactions only with contacts;
///  - `com_two_way`: the mass-centre acceleration J q̈ + J̇u against the external forces / mass, scale =
///    max(|g|, the largest component of any contributor's mass-centre acceleration); only for models
///    whose root translates freely (`Engine::has_two_way_check`); frames solved by weighted least
///    squares are checked apart, as `com_two_way_weighted` (only when there are such frames), against
///    `weighted_relative_tolerance` × scale;
///  - `gravity_in_flight`: in the frames where no contact row is on, |a_com(gravity) − g|, scale |g|
///    (exact: gravity is the only external force of that contributor, and internal constraints such as
///    couplers do not move the mass centre); same models as the two-way check, and only with such frames;
///  - `com_vs_measured` (the physical check): over the frames with a loaded contact, the RMS of
///    |a_com(total) − a_measured|, a_measured = (Σ measured ground reaction forces)/m + g, against
///    `com_measured_tolerance` (its worst frame: the largest component error, named in the details
///    with the RMS of each axis); only for models whose root translates freely and with contacts;
///  - per contact `reaction_vs_measured(<contact>)`: over the frames where the contact is loaded, the
///    RMS of |F_simulated − F_measured| (the force of 'total') in body weights, against
///    `reaction_rms_tolerance` (its worst frame: the largest difference, in N and BW in the details);
///  - per contact `reaction_sign(<contact>)`: the fraction of its loaded frames whose simulated
///    vertical force has not the measured one's sign, against `wrong_sign_fraction` (its worst frame:
///    the wrong one with the largest measured vertical load);
///  - per contact `cop_on_foot(<contact>)`: the largest `TrialFrame::cop_distance` of its loaded frames
///    against `cop_distance_limit`, with the count of frames beyond it.
inline TrialChecks evaluate_checks(const Model<double>& model, const TrialResult& result, const TrialCheckOptions& options = {}) {
  constexpr double kEps = std::numeric_limits<double>::epsilon();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double g = model.gravity().norm();
  const double weight = model.total_mass() * g;
  const double accel_scale = g > 0.0 ? g : 1.0;  // m/s²
  const Eigen::Vector3d up = detail::up_direction(model);
  TrialChecks out;
  auto make = [](std::string name, std::string what, std::string unit) {
    TrialCheck c;
    c.name = std::move(name);
    c.what = std::move(what);
    c.unit = std::move(unit);
    return c;
  };
  auto not_applicable = [](TrialCheck& c, std::string reason) {
    c.applicable = false;
    c.reason = std::move(reason);
    c.passed = true;
  };
  auto finish = [](TrialCheck& c) { c.passed = !std::isnan(c.value) && c.value <= c.tolerance; };
  if (result.frames.empty()) {
    TrialCheck c = make("frames", "the run analysed frames", "frames");
    not_applicable(c, "no frames");
    out.checks.push_back(c);
    return out;
  }

  // Superposition residuals: the engine's per-frame maxima, scaled by the terms' magnitude.
  struct Residual {
    const char* name;
    const char* what;
    const char* unit;
    std::function<double(const iaa::FrameResult<double>&)> value, scale;
  };
  const std::vector<Residual> residuals = {
      {"superposition_qdd", "q̈ of 'total' minus the sum of the other contributors", "rad/s^2 or m/s^2",
       [](const iaa::FrameResult<double>& r) { return r.superposition_qdd; },
       [](const iaa::FrameResult<double>& r) { return detail::row_magnitude(r.qdd); }},
      {"superposition_com", "mass-centre acceleration of 'total' minus the sum of the other contributors", "m/s^2",
       [](const iaa::FrameResult<double>& r) { return r.superposition_com; },
       [](const iaa::FrameResult<double>& r) { return detail::row_magnitude(r.com); }},
      {"superposition_reactions", "contact reactions of 'total' minus the sum of the other contributors", "N or N m",
       [](const iaa::FrameResult<double>& r) { return r.superposition_reaction; },
       [](const iaa::FrameResult<double>& r) {
         double m = 0.0;
         for (const auto& R : r.reactions) m = std::max(m, detail::row_magnitude(R));
         return m;
       }},
  };
  for (const Residual& res : residuals) {
    TrialCheck c = make(res.name, res.what, res.unit);
    const std::string name = res.name;
    if (name == "superposition_qdd" && !result.qdd_computed) {
      not_applicable(c, "q̈ not computed: EngineOptions::compute_qdd is off");
    } else if (name == "superposition_reactions" && result.contacts.empty()) {
      not_applicable(c, "no contacts");
    } else {
      double scale = name == "superposition_reactions" ? std::max(weight, 1.0) : accel_scale;
      c.value = 0.0;
      for (const TrialFrame& f : result.frames) {
        scale = std::max(scale, res.scale(f.result));
        const double v = res.value(f.result);
        if (!(v <= c.value)) {
          c.value = v;
          c.worst_time = f.time;
        }
      }
      c.tolerance = options.rounding_factor * kEps * scale;
      finish(c);
    }
    out.checks.push_back(c);
  }

  // The mass centre two ways: frames of the hard solve to rounding, weighted least squares to its residual.
  {
    TrialCheck c = make("com_two_way", "mass-centre acceleration J q̈ + J̇u minus (external forces)/mass, every contributor", "m/s^2");
    TrialCheck w = make("com_two_way_weighted", "as com_two_way, in the frames solved by weighted least squares", "m/s^2");
    int hard = 0, weighted = 0;
    if (!result.two_way_applicable) {
      not_applicable(c, "the model's root does not translate freely");
    } else {
      double scale = accel_scale;
      c.value = w.value = 0.0;
      for (const TrialFrame& f : result.frames) {
        scale = std::max(scale, f.result.com.cwiseAbs().maxCoeff());
        TrialCheck& target = f.activation.weighted ? w : c;
        ++(f.activation.weighted ? weighted : hard);
        if (!(f.result.com_two_way <= target.value)) {
          target.value = f.result.com_two_way;
          target.worst_time = f.time;
        }
      }
      if (hard == 0) {
        c.value = nan;
        not_applicable(c, "every frame is solved by weighted least squares");
      } else {
        c.tolerance = options.rounding_factor * kEps * scale;
        finish(c);
      }
      w.tolerance = options.weighted_relative_tolerance * scale;
      w.detail = stance::detail::concat(weighted, " of ", result.frames.size(), " frames solved by weighted least squares");
      finish(w);
    }
    out.checks.push_back(c);
    if (weighted > 0) out.checks.push_back(w);
  }

  // Gravity alone in flight: the mass centre falls at g.
  {
    TrialCheck c = make("gravity_in_flight", "|mass-centre acceleration of 'gravity' - g| in frames without an active contact row", "m/s^2");
    const auto gravity = std::find(result.contributors.begin(), result.contributors.end(), "gravity");
    if (!result.two_way_applicable) {
      not_applicable(c, "the model's root does not translate freely");
    } else if (gravity == result.contributors.end()) {
      not_applicable(c, "no gravity contributor");
    } else {
      const Eigen::Index j = static_cast<Eigen::Index>(gravity - result.contributors.begin());
      int flight = 0;
      c.value = 0.0;
      for (const TrialFrame& f : result.frames) {
        if (detail::any_contact_row_on(f.activation)) continue;
        ++flight;
        const double v = (f.result.com.col(j) - model.gravity()).norm();
        if (!(v <= c.value)) {
          c.value = v;
          c.worst_time = f.time;
        }
      }
      if (flight == 0) {
        c.value = nan;
        c.worst_time = nan;
        not_applicable(c, "every frame has an active contact row");
      } else {
        c.tolerance = options.rounding_factor * kEps * accel_scale;
        c.detail = stance::detail::concat(flight, " of ", result.frames.size(), " frames without an active contact row");
        finish(c);
      }
    }
    out.checks.push_back(c);
  }

  // The physical check: the total's mass centre against what the measured loads imply.
  {
    TrialCheck c = make("com_vs_measured",
                        "RMS over loaded frames of |mass-centre acceleration of 'total' - a_measured|, a_measured = (sum of "
                        "measured ground reactions)/mass + g",
                        "m/s^2");
    const auto total = std::find(result.contributors.begin(), result.contributors.end(), "total");
    if (!result.two_way_applicable) {
      not_applicable(c, "the model's root does not translate freely: its joint to ground carries a force no file measures");
    } else if (result.contacts.empty()) {
      not_applicable(c, "no measured ground reactions");
    } else if (total == result.contributors.end()) {
      not_applicable(c, "no 'total' contributor");
    } else {
      const Eigen::Index j = static_cast<Eigen::Index>(total - result.contributors.begin());
      const double mass = model.total_mass();
      int loaded = 0;
      Eigen::Vector3d sum_sq = Eigen::Vector3d::Zero();
      double worst = -1.0;
      int worst_axis = 0;
      double worst_signed = nan;
      for (const TrialFrame& f : result.frames) {
        if (!detail::any_contact_loaded(f.activation)) continue;
        ++loaded;
        const Eigen::Vector3d error = f.result.com.col(j) - detail::measured_com_acceleration(model, mass, f);
        sum_sq += error.cwiseAbs2();
        for (int a = 0; a < 3; ++a)
          if (!(std::abs(error(a)) <= worst)) {
            worst = std::abs(error(a));
            worst_axis = a;
            worst_signed = error(a);
            c.worst_time = f.time;
          }
      }
      if (loaded == 0) {
        not_applicable(c, "no frame has a loaded contact");
      } else {
        const Eigen::Vector3d rms = (sum_sq / loaded).cwiseSqrt();
        c.value = std::sqrt(sum_sq.sum() / loaded);
        c.tolerance = options.com_measured_tolerance;
        std::ostringstream d;
        d << std::setprecision(3) << "RMS X " << rms.x() << ", Y " << rms.y() << ", Z " << rms.z() << " m/s^2 over " << loaded
          << " of " << result.frames.size() << " frames with a loaded contact; worst " << "XYZ"[worst_axis] << " "
          << worst_signed << " m/s^2 (total - measured) at t = " << std::setprecision(6) << c.worst_time << " s";
        c.detail = d.str();
        finish(c);
      }
    }
    out.checks.push_back(c);
  }

  // Per contact: the simulated reaction against the measured force, and the CoP against the foot.
  const double body_weight = weight > 0.0 ? weight : 1.0;
  for (std::size_t k = 0; k < result.contacts.size(); ++k) {
    const std::string contact = "(" + result.contacts[k] + ")";
    TrialCheck reaction = make("reaction_vs_measured" + contact,
                               "RMS over loaded frames of |F_simulated - F_measured|, the contact force of 'total', in body weights",
                               "BW");
    TrialCheck sign = make("reaction_sign" + contact,
                           "fraction of loaded frames whose simulated vertical force of 'total' has not the measured sign",
                           "of loaded frames");
    TrialCheck cop = make("cop_on_foot" + contact, "horizontal distance from the measured CoP to the nearest body origin of the foot", "m");
    int loaded = 0, wrong = 0, far = 0;
    double sum_sq = 0.0, worst_difference = -1.0, worst_wrong_load = 0.0;
    cop.value = 0.0;
    for (const TrialFrame& f : result.frames) {
      if (!f.activation.contacts.at(k).loaded) continue;
      ++loaded;
      const Eigen::Vector3d simulated = f.result.reactions.at(k).block<3, 1>(3, 0);
      const Eigen::Vector3d& measured = f.inputs.at(k).force_G;
      const double s = simulated.dot(up), m = measured.dot(up);
      if (!((s > 0.0 && m > 0.0) || (s < 0.0 && m < 0.0))) {
        // The worst wrong frame: where the measured vertical load is largest.
        if (wrong++ == 0 || std::abs(m) > worst_wrong_load) {
          worst_wrong_load = std::abs(m);
          sign.worst_time = f.time;
        }
      }
      const double d = (simulated - measured).norm();
      sum_sq += d * d;
      if (!(d <= worst_difference)) {
        worst_difference = d;
        reaction.worst_time = f.time;
      }
      const double distance = k < f.cop_distance.size() ? f.cop_distance[k] : nan;
      if (!(distance <= options.cop_distance_limit)) ++far;
      if (!(distance <= cop.value)) {
        cop.value = distance;
        cop.worst_time = f.time;
      }
    }
    if (loaded == 0) {
      for (TrialCheck* c : {&reaction, &sign, &cop}) {
        not_applicable(*c, "the contact is never loaded");
        c->value = nan;
      }
    } else {
      const double rms = std::sqrt(sum_sq / loaded);
      reaction.value = rms / body_weight;
      reaction.tolerance = options.reaction_rms_tolerance;
      std::ostringstream d;
      d << std::setprecision(4) << "|F_simulated - F_measured| RMS " << rms << " N, max " << worst_difference << " N ("
        << worst_difference / body_weight << " BW) over " << loaded << " loaded frames";
      reaction.detail = d.str();
      finish(reaction);
      sign.value = static_cast<double>(wrong) / loaded;
      sign.tolerance = options.wrong_sign_fraction;
      sign.detail = stance::detail::concat(wrong, " of ", loaded, " loaded frames with the wrong vertical sign",
                                           wrong > 0 ? " (the time shown: the largest measured vertical load among them)" : "");
      finish(sign);
      cop.tolerance = options.cop_distance_limit;
      cop.detail = stance::detail::concat(far, " of ", loaded, " loaded frames beyond ", options.cop_distance_limit, " m");
      finish(cop);
    }
    out.checks.push_back(reaction);
    out.checks.push_back(sign);
    out.checks.push_back(cop);
  }
  return out;
}

}  // namespace stance::trial
