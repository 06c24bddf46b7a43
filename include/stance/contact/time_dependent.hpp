#pragma once
/// The time-dependent contact models of Dorn et al. 2012 (Fig. 1, docs/design.md#weighted-rows): their
/// parameters and the weights they give each row as functions of the centre of pressure. Both are
/// functions of the CoP expressed in the foot frame, so they change continuously as the CoP moves along
/// the sole.
///  - SinglePoint: one point at the CoP in foot axes. Hinge ([1 1 1 | 1 1 0]) from heel strike, FootWeld
///    ([1 1 1 | 1 1 1]) at mid-stance, Ball ([1 1 1 | 0 0 0]) towards toe-off, switched by the CoP's
///    progression along the foot's X axis, each switch a C¹ ramp.
///  - MultiPoint: a Ball at the CoP (weight 1) and, at five points of the sole (in the plane through the
///    CoP), the foot-normal row only, whose weight falls from 1 to 0 with the point's distance from the
///    CoP (C¹ raised cosine), read as the fraction of the row's demand the solve meets. Tangential rows
///    at one point only: a turning rigid foot cannot hold several points at zero acceleration
///    (docs/contact-models.md#multipoint).

#include "stance/common.hpp"

#include <cmath>
#include <string>
#include <vector>

namespace stance::contact {

/// A C¹ step from 0 (x ≤ a) to 1 (x ≥ b): the raised cosine ½(1 − cos(π (x − a)/(b − a))), whose
/// slope vanishes at both ends. For a = b it is the unit step at a (1 for x ≥ a).
inline double raised_cosine_step(double x, double a, double b) {
  if (x <= a) return x >= b ? 1.0 : 0.0;
  if (x >= b) return 1.0;
  const double pi = 3.14159265358979323846;
  return 0.5 * (1.0 - std::cos(pi * (x - a) / (b - a)));
}

/// SinglePoint switches, as positions of the CoP along the foot's X axis (foot frame, m). Defaults are
/// for the calcaneus frame of gait2392-family models (origin at the heel, X forward, the toe joint
/// about 0.18 m ahead): foot-flat once the CoP has left the heel pad, heel-off once it reaches the
/// metatarsal heads. Dorn et al. 2012 gives the sequence, not the numbers; these are stance's choice.
struct SinglePointParameters {
  double hinge_to_weld = 0.06;  ///< CoP X (m) at the centre of the hinge → weld ramp
  double weld_to_ball = 0.15;   ///< CoP X (m) at the centre of the weld → ball ramp
  double ramp_width = 0.02;     ///< width of each ramp (m)

  /// @throws std::invalid_argument naming `contact` unless the values are finite, the width ≥ 0 and
  ///         the two ramps do not overlap.
  void check(const std::string& contact) const {
    require(std::isfinite(hinge_to_weld) && std::isfinite(weld_to_ball) && std::isfinite(ramp_width), "contact '",
            contact, "': SinglePoint parameters must be finite");
    require(ramp_width >= 0.0, "contact '", contact, "': SinglePoint ramp width must be >= 0 m, got ", ramp_width);
    require(hinge_to_weld + 0.5 * ramp_width <= weld_to_ball - 0.5 * ramp_width, "contact '", contact,
            "': SinglePoint ramps overlap (hinge_to_weld ", hinge_to_weld, " m, weld_to_ball ", weld_to_ball,
            " m, width ", ramp_width, " m)");
  }

  /// Weights of FootRotX, FootRotY, FootRotZ for the CoP at `x` (m) along the foot's X axis; the
  /// linear rows always have weight 1.
  Eigen::Vector3d rotation_weights(double x) const {
    const double h = 0.5 * ramp_width;
    const double to_weld = raised_cosine_step(x, hinge_to_weld - h, hinge_to_weld + h);
    const double to_ball = raised_cosine_step(x, weld_to_ball - h, weld_to_ball + h);
    const double sagittal = 1.0 - to_ball;  // X and Y: held by hinge and weld
    return Eigen::Vector3d(sagittal, sagittal, to_weld * (1.0 - to_ball));
  }
};

/// The weight w of a soft row that leaves the fraction 1 − f of its demand unmet, for a row alone in
/// the weighted least squares with weights w_C (rows) and w_R (regularization), w_E ≫ w_C
/// (weighted_solver.hpp, LeastSquaresWeights): the unmet fraction is w_R² / (w_R² + w_C² w⁴), so
///   w = (w_R / w_C)^{1/2} (f / (1 − f))^{1/4},  capped at 1 (f → 1) and 0 for f ≤ 0.
/// With the defaults 100 : 1, f = 0.5 gives w = 0.1 and w = 1 is reached at f = 1 − 1e-4.
inline double row_weight_for_met_fraction(double f, double w_C, double w_R) {
  if (!(f > 0.0)) return 0.0;
  if (f >= 1.0) return 1.0;
  const double w = std::sqrt(w_R / w_C) * std::pow(f / (1.0 - f), 0.25);
  return w < 1.0 ? w : 1.0;
}

/// How MultiPoint's points carry rows (docs/contact-models.md#multipoint).
enum class MultiPointRows {
  /// A Ball (FootLinX, FootLinY, FootLinZ, weight 1) at the CoP, and at each sole point only the
  /// foot-normal row FootLinY, weighted by the point's distance from the CoP. Tangential rows exist at
  /// one point only, so the rows of a turning foot never ask two points for contradictory tangential
  /// accelerations; the normal rows at the points hold the foot against the floor where it touches it.
  NormalAtPointsBallAtCoP,
  /// A Ball at each point, all three rows weighted by the point's distance from the CoP (the literal
  /// reading of Dorn et al. 2012, Table 1). On a turning foot the points' centripetal accelerations
  /// differ, so their tangential rows contradict each other (docs/contact-models.md#why-multipoint-failed).
  BallAtEachPoint,
};

/// MultiPoint: points of the foot (foot frame, m) and the falloff of their weights with the distance d
/// from the CoP in the sole plane (the foot's X–Z plane): 1 for d ≤ full_weight_radius, 0 for
/// d ≥ zero_weight_radius, a raised cosine between (C¹ in the CoP).
struct MultiPointParameters {
  std::vector<Eigen::Vector3d> points_B;
  double full_weight_radius = 0.02;  ///< m
  double zero_weight_radius = 0.10;  ///< m
  MultiPointRows rows = MultiPointRows::NormalAtPointsBallAtCoP;
  /// true: in each frame the points lie in the sole plane through the measured CoP, i.e. their foot-Y
  /// is the CoP's foot-Y (only their X and Z are read), so they are where the foot meets the floor in
  /// any model. false: the points are used as given.
  bool points_at_cop_height = true;
  /// true: a sole point's distance weight f is the fraction of its row's demand that the solve meets
  /// (Dorn et al. 2012: 0 unconstrained, 1 fully constrained), i.e. its solver weight is
  /// row_weight_for_met_fraction(f, w_C, w_R). false: f is the solver weight itself, whose effect goes
  /// as w⁴ (a row of solver weight 0.5 is met to 99.8 %, one of 0.1 to 50 %).
  bool weight_is_met_fraction = true;

  /// Five points in the calcaneus frame of gait2392-family models (Rajagopal's included: same foot
  /// frame), Z mirrored for the left foot: heel lateral and medial, fifth and first metatarsal heads,
  /// hallux. Their Y (0) is replaced by the CoP's height when points_at_cop_height.
  static MultiPointParameters gait2392(bool left_foot) {
    MultiPointParameters p;
    const double z = left_foot ? -1.0 : 1.0;
    p.points_B = {Eigen::Vector3d(0.010, 0.0, -0.05 * z), Eigen::Vector3d(0.000, 0.0, 0.03 * z),
                  Eigen::Vector3d(0.135, 0.0, 0.07 * z), Eigen::Vector3d(0.205, 0.0, -0.05 * z),
                  Eigen::Vector3d(0.275, 0.0, 0.02 * z)};
    return p;
  }

  /// Contact points the model uses: the CoP (index 0) and the sole points (1…N) for
  /// NormalAtPointsBallAtCoP, the sole points (0…N−1) for BallAtEachPoint.
  int contact_points() const {
    return static_cast<int>(points_B.size()) + (rows == MultiPointRows::NormalAtPointsBallAtCoP ? 1 : 0);
  }
  /// Index into points_B of contact point p, or −1 for the CoP.
  int sole_point(int p) const { return rows == MultiPointRows::NormalAtPointsBallAtCoP ? p - 1 : p; }

  /// Where contact point p is on the foot (foot frame, m) for the CoP at p_BoCoP_B.
  Eigen::Vector3d point_B(int p, const Eigen::Vector3d& p_BoCoP_B) const {
    const int i = sole_point(p);
    if (i < 0) return p_BoCoP_B;
    Eigen::Vector3d point = points_B.at(static_cast<std::size_t>(i));
    if (points_at_cop_height) point.y() = p_BoCoP_B.y();
    return point;
  }

  /// Weight of Ball primitive `axis` (0 FootLinX, 1 FootLinY, 2 FootLinZ) at contact point p for the
  /// CoP at p_BoCoP_B.
  double row_weight(int p, int axis, const Eigen::Vector3d& p_BoCoP_B) const {
    const int i = sole_point(p);
    if (i < 0) return 1.0;
    if (rows == MultiPointRows::NormalAtPointsBallAtCoP && axis != 1) return 0.0;
    return weight(static_cast<std::size_t>(i), p_BoCoP_B);
  }

  /// @throws std::invalid_argument naming `contact` for no points, non-finite points or radii, or
  ///         radii that are negative or out of order.
  void check(const std::string& contact) const {
    require(!points_B.empty(), "contact '", contact, "': MultiPoint needs at least one point");
    for (std::size_t i = 0; i < points_B.size(); ++i)
      require(points_B[i].allFinite(), "contact '", contact, "': MultiPoint point ", i, " is not finite");
    require(std::isfinite(full_weight_radius) && std::isfinite(zero_weight_radius) && full_weight_radius >= 0.0 &&
                zero_weight_radius >= full_weight_radius,
            "contact '", contact, "': MultiPoint radii must satisfy 0 <= full (", full_weight_radius, " m) <= zero (",
            zero_weight_radius, " m)");
  }

  /// Distance weight of sole point i (index into points_B) for the CoP at p_BoCoP_B (foot frame, m).
  double weight(std::size_t i, const Eigen::Vector3d& p_BoCoP_B) const {
    const Eigen::Vector3d d = points_B.at(i) - p_BoCoP_B;
    const double distance = std::hypot(d.x(), d.z());
    return 1.0 - raised_cosine_step(distance, full_weight_radius, zero_weight_radius);
  }
};

}  // namespace stance::contact
