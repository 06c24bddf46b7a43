#pragma once
/// Time-dependent contact models (docs/design.md#weighted-rows): a contact model's rows, at one or
/// more points of the foot, with weights that change from frame to frame. Each is one type, like the
/// composed models (Rolling, Weld): its rows (`Rows`, a composed model), where its points are, the
/// weight of each row as a function of the frame's state, and a check of its parameters.
///
/// A time-dependent model is a type W with
///   using Rows = <a composed contact model>;             // the rows at each point
///   void check(const std::string& contact) const;        // @throws std::invalid_argument naming `contact`
///   int points() const;                                   // contact points, >= 1
///   ContactPoint point(int p) const;                      // where point p is on the foot
///   double weight(int p, int primitive, const RowWeightState& state) const;  // in [0, 1]
/// `Contact::time_dependent(name, body, W{…})` puts it on a foot; the constraint system then solves the
/// frame by weighted least squares. A row of weight 0 is off (RowReason::ZeroWeight).
///
/// The two of Dorn et al. 2012 (Fig. 1) are functions of the centre of pressure expressed in the foot
/// frame, so they change continuously as the CoP moves along the sole:
///  - SinglePoint: one point at the CoP in foot axes. Hinge ([1 1 1 | 1 1 0]) from heel strike, FootWeld
///    ([1 1 1 | 1 1 1]) at mid-stance, Ball ([1 1 1 | 0 0 0]) towards toe-off, switched by the CoP's
///    progression along the foot's X axis, each switch a C¹ ramp.
///  - MultiPoint: a Ball at the CoP (weight 1) and, at five points of the sole (in the plane through the
///    CoP), the foot-normal row only, whose weight falls from 1 to 0 with the point's distance from the
///    CoP (C¹ raised cosine), read as the fraction of the row's demand the solve meets. Tangential rows
///    at one point only: a turning rigid foot cannot hold several points at zero acceleration
///    (docs/contact-models.md#multipoint).

#include "stance/common.hpp"
#include "stance/contact/models.hpp"
#include "stance/solver/weighted_solver.hpp"

#include <cmath>
#include <memory>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

namespace stance::contact {

/// What a time-dependent model's weights may read in a frame.
struct RowWeightState {
  Eigen::Vector3d p_BoCoP_B = Eigen::Vector3d::Zero();  ///< the measured CoP on the foot (m, foot frame)
  LeastSquaresWeights least_squares;                    ///< the weighted solve's w_E, w_C, w_R
};

/// Where a contact point of a time-dependent model is on its foot in a frame.
struct ContactPoint {
  enum class Place {
    AtCoP,          ///< at the measured CoP, as the at-CoP models
    Fixed,          ///< at p_BoP_B
    InSolePlane,    ///< at p_BoP_B's foot X and Z, at the CoP's foot Y (the sole plane through the CoP)
  };
  Place place = Place::AtCoP;
  Eigen::Vector3d p_BoP_B = Eigen::Vector3d::Zero();  ///< m, foot frame; read unless AtCoP
};

/// A time-dependent model behind one interface, built once per contact (Contact::time_dependent): the
/// constraint system calls it every frame without allocating.
class RowWeighting {
 public:
  virtual ~RowWeighting() = default;
  virtual void check(const std::string& contact) const = 0;
  virtual int points() const = 0;
  virtual ContactPoint point(int p) const = 0;
  virtual double weight(int p, int primitive, const RowWeightState& state) const = 0;
};

namespace detail {
template <class W> class RowWeightingOf final : public RowWeighting {
 public:
  explicit RowWeightingOf(W model) : model_(std::move(model)) {}
  void check(const std::string& contact) const override { model_.check(contact); }
  int points() const override { return model_.points(); }
  ContactPoint point(int p) const override { return model_.point(p); }
  double weight(int p, int primitive, const RowWeightState& state) const override {
    return model_.weight(p, primitive, state);
  }
  const W& model() const { return model_; }

 private:
  W model_;
};
}  // namespace detail

/// `model` behind the RowWeighting interface.
template <class W> std::shared_ptr<const RowWeighting> make_row_weighting(W model) {
  static_assert(is_contact_model<typename W::Rows>::value, "a time-dependent model's Rows is a composed contact model");
  return std::make_shared<const detail::RowWeightingOf<W>>(std::move(model));
}

/// The model of type W behind `weighting`, or nullptr if it holds another type (or is empty).
template <class W> const W* row_weighting_as(const std::shared_ptr<const RowWeighting>& weighting) {
  const auto* of = dynamic_cast<const detail::RowWeightingOf<W>*>(weighting.get());
  return of == nullptr ? nullptr : &of->model();
}

/// A C¹ step from 0 (x ≤ a) to 1 (x ≥ b): the raised cosine ½(1 − cos(π (x − a)/(b − a))), whose
/// slope vanishes at both ends. For a = b it is the unit step at a (1 for x ≥ a).
inline double raised_cosine_step(double x, double a, double b) {
  if (x <= a) return x >= b ? 1.0 : 0.0;
  if (x >= b) return 1.0;
  const double pi = 3.14159265358979323846;
  return 0.5 * (1.0 - std::cos(pi * (x - a) / (b - a)));
}

/// SinglePoint: FootWeld's six rows at the CoP, with the rotational weights switched by the CoP's
/// position along the foot's X axis (foot frame, m). Defaults are
/// for the calcaneus frame of gait2392-family models (origin at the heel, X forward, the toe joint
/// about 0.18 m ahead): foot-flat once the CoP has left the heel pad, heel-off once it reaches the
/// metatarsal heads. Dorn et al. 2012 gives the sequence, not the numbers; these are stance's choice.
struct SinglePoint {
  using Rows = FootWeld;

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

  int points() const { return 1; }
  ContactPoint point(int) const { return ContactPoint{}; }
  /// FootWeld = FootLinX, FootLinY, FootLinZ (weight 1), FootRotX, FootRotY, FootRotZ (rotation_weights).
  double weight(int, int primitive, const RowWeightState& state) const {
    return primitive < 3 ? 1.0 : rotation_weights(state.p_BoCoP_B.x())(primitive - 3);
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
struct MultiPoint {
  using Rows = Ball;  ///< at each point (NormalAtPointsBallAtCoP: only FootLinY on at the sole points)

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
  static MultiPoint gait2392(bool left_foot) {
    MultiPoint p;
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

  int points() const { return contact_points(); }
  /// The CoP, or a sole point: in the sole plane through the CoP when points_at_cop_height.
  ContactPoint point(int p) const {
    const int i = sole_point(p);
    if (i < 0) return ContactPoint{};
    return ContactPoint{points_at_cop_height ? ContactPoint::Place::InSolePlane : ContactPoint::Place::Fixed,
                        points_B.at(static_cast<std::size_t>(i))};
  }
  /// The solver weight of Ball primitive `axis` at contact point p: row_weight, converted by
  /// row_weight_for_met_fraction at a sole point when weight_is_met_fraction.
  double weight(int p, int axis, const RowWeightState& state) const {
    const double f = row_weight(p, axis, state.p_BoCoP_B);
    if (!weight_is_met_fraction || sole_point(p) < 0) return f;
    return row_weight_for_met_fraction(f, state.least_squares.constraints, state.least_squares.regularization);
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
