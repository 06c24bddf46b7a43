// Muscle force models (muscle/smooth_segmented_function.hpp, pennation.hpp, thelen2003.hpp,
// millard2012.hpp, muscle_model.hpp): curve identities, independent values, derivatives against
// autodiff and central differences, the pennation model in closed form, every branch of the
// rigid-tendon force, float/double/autodiff instantiation, and the errors.

#include "support/allocation_counter.hpp"
#include "support/scalars.hpp"

#include <stance/muscle/muscle_model.hpp>

#include <catch2/catch.hpp>

#include <cmath>
#include <random>
#include <string>
#include <vector>

using namespace stance;
using namespace stance::muscle;

namespace {

/// The message of the std::invalid_argument `f` throws; fails the test if it throws none.
template <class F> std::string invalid_argument_message(F&& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  FAIL("no std::invalid_argument");
  return {};
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

/// The curves of a default Millard muscle with damping (β = 0.1: the active minimum and the at-v_max
/// slopes forced to 0, as the fact values below assume).
const Millard2012Muscle& default_millard() {
  static const Millard2012Muscle muscle{Millard2012Parameters{}};
  return muscle;
}

/// x samples spread over a curve's Bézier domain and beyond it on both sides.
std::vector<double> samples(const SmoothSegmentedFunction& f) {
  std::vector<double> xs;
  const double a = f.x_min(), b = f.x_max(), w = b - a;
  for (int i = -10; i <= 110; ++i) xs.push_back(a + w * (i + 0.37) / 100.0);
  return xs;
}

/// Whether x is within `h` of a knot (segment joint or end) of f.
bool near_knot(const SmoothSegmentedFunction& f, double x, double h) {
  for (int k = 0; k < f.segments(); ++k)
    if (std::abs(x - f.control_x(k)[0]) <= h || std::abs(x - f.control_x(k)[5]) <= h) return true;
  return false;
}

std::vector<const SmoothSegmentedFunction*> default_curves() {
  const Millard2012Muscle& m = default_millard();
  return {&m.tendon_force_length_curve(), &m.active_force_length_curve(), &m.fiber_force_length_curve(),
          &m.force_velocity_curve()};
}

}  // namespace

TEST_CASE("Thelen's tendon curve: f_SE(e0) = 1, its constants and the fact sheet's values", "[muscle][force]") {
  const ThelenTendonCurve f(0.033);
  // Closed forms of the constants (docs/muscles.md#force-from-the-states), computed here apart.
  const double e3 = std::exp(3.0);
  const double toe = 99.0 * 0.033 * e3 / (166.0 * e3 - 67.0);
  CHECK(f.strain_toe() == Approx(0.0200843127499).epsilon(1e-12));
  CHECK(f.strain_toe() == Approx(toe).epsilon(1e-15));
  CHECK(f.linear_stiffness() == Approx(51.8749011978).epsilon(1e-11));
  // f_SE(e0) = 0.67 + 0.33 in exact arithmetic: one rounding of each term.
  CHECK(std::abs(f(0.033) - 1.0) <= 4e-16);
  // The fact sheet's values are given to 8 decimals: half a unit of the last place.
  CHECK(std::abs(f(0.02) - 0.32565371) <= 5e-9);
  CHECK(std::abs(f(0.01) - 0.05971400) <= 5e-9);
  CHECK(f(0.0) == 0.0);
  CHECK(f(-0.01) == 0.0);
  // C¹ at the toe: values and slopes on both sides of ε_toe agree to the step (1e-9) times the
  // curvature of the exponential (≈ 1e4), plus rounding.
  const double h = 1e-9;
  const AutoDiff1 left = f(seeded(toe - h, 1.0)), right = f(seeded(toe + h, 1.0));
  CHECK(std::abs(right.value() - left.value()) <= 2 * h * 52 + 1e-15);
  CHECK(std::abs(right.derivatives()(0) - left.derivatives()(0)) <= 1e-4);
  CHECK(left.derivatives()(0) == Approx(f.linear_stiffness()).epsilon(1e-6));
}

TEST_CASE("Millard curves: identities and the fact sheet's independent values", "[muscle][force]") {
  const Millard2012Muscle& m = default_millard();
  const SmoothSegmentedFunction& fse = m.tendon_force_length_curve();
  const SmoothSegmentedFunction& fl = m.active_force_length_curve();
  const SmoothSegmentedFunction& fpe = m.fiber_force_length_curve();
  const SmoothSegmentedFunction& fv = m.force_velocity_curve();
  // Identities: f_SE(1.049) lies on the linear continuation, whose slope is the Bézier's end slope
  // (rounding of a few 1e-16 times k ≈ 28); the others are knots, exact to the Bézier's rounding.
  CHECK(std::abs(fse.value(1.049) - 1.0) <= 1e-13);
  CHECK(std::abs(fl.value(1.0) - 1.0) <= 1e-14);
  CHECK(std::abs(fv.value(0.0) - 1.0) <= 1e-14);
  CHECK(std::abs(fpe.value(1.7) - 1.0) <= 1e-14);
  CHECK(fse.x_max() == Approx(1.0371212121).epsilon(1e-10));
  // Values the fact sheet computed independently, to 7 digits (half a unit of the last place).
  CHECK(std::abs(fse.value(1.02) - 0.2609360) <= 5e-8);
  CHECK(std::abs(fse.value(1.03) - 0.4793987) <= 5e-8);
  CHECK(std::abs(fl.value(0.75) - 0.8260375) <= 5e-8);
  CHECK(std::abs(fl.value(1.3) - 0.6840320) <= 5e-8);
  CHECK(std::abs(fpe.value(1.2) - 0.0496920) <= 5e-8);
  CHECK(std::abs(fpe.value(1.5) - 0.4602615) <= 5e-8);
  CHECK(std::abs(fv.value(-0.5) - 0.1580856) <= 5e-8);
  CHECK(std::abs(fv.value(0.5) - 1.3311316) <= 5e-8);
  const ActiveForceLengthParameters rajagopal{0.25, 0.77, 1.9, 0.75, 0.0};
  CHECK(std::abs(active_force_length_curve(rajagopal, 0.0).value(0.75) - 0.8482897) <= 5e-8);
  // Outside the domain: 0 left of the tendon's slack and the passive curve's start, the minimum of the
  // active curve (0 when damped), lines with the end slopes beyond.
  CHECK(std::abs(fse.value(0.99)) <= 1e-15);
  CHECK(std::abs(fpe.value(0.9)) <= 1e-15);
  CHECK(std::abs(fl.value(0.2)) <= 1e-15);
  CHECK(std::abs(fl.value(2.5)) <= 1e-15);
  const double k = 1.375 / 0.049;
  CHECK(fse.value(1.1) == Approx(2.0 / 3.0 + k * (1.1 - fse.x_max())).epsilon(1e-13));
  CHECK(fpe.value(1.8) == Approx(1.0 + (2.0 / 0.7) * 0.1).epsilon(1e-13));
}

TEST_CASE("Segmented curves: dy/dx against autodiff and central differences", "[muscle][force]") {
  double worst_ad = 0.0, worst_fd = 0.0;
  for (const SmoothSegmentedFunction* f : default_curves()) {
    for (double x : samples(*f)) {
      const CurveValue<double> v = f->evaluate(x);
      const CurveValue<AutoDiff1> a = f->evaluate(seeded(x, 1.0));
      // Values: every scalar evaluates at the same u, so the values agree to rounding.
      CHECK(std::abs(a.value.value() - v.value) <= 4e-16 * std::max(1.0, std::abs(v.value)));
      worst_ad = std::max(worst_ad, std::abs(a.value.derivatives()(0) - v.derivative) / std::max(1.0, std::abs(v.derivative)));
      const double h = 1e-6 * (f->x_max() - f->x_min());
      if (near_knot(*f, x, 20 * h)) continue;  // the second derivative jumps at a knot
      const double fd = (f->value(x + h) - f->value(x - h)) / (2 * h);
      worst_fd = std::max(worst_fd, std::abs(fd - v.derivative) / std::max(1.0, std::abs(v.derivative)));
    }
  }
  INFO("worst autodiff " << worst_ad << ", worst central difference " << worst_fd);
  // Autodiff: the chain rule gives y′(u)·(1/x′(u)), the same quotient as dy/dx by another order of
  // operations: rounding, amplified where x′(u) is small (1.2e-14 seen).
  CHECK(worst_ad <= 1e-12);
  // Central differences with h = 1e-6 of the curve's domain w: truncation h² y'''/6 (|y'''| w³ stays
  // below ~1e3 on these curves) plus rounding ε|y|/h, about 1e-8 on the tendon's 0.037-wide domain.
  CHECK(worst_fd <= 5e-8);
}

TEST_CASE("Segmented curves: continuous in value and slope at every segment joint", "[muscle][force]") {
  for (const SmoothSegmentedFunction* f : default_curves()) {
    for (int k = 0; k < f->segments(); ++k) {
      for (double knot : {f->control_x(k)[0], f->control_x(k)[5]}) {
        const double d = 1e-9;
        const CurveValue<double> left = f->evaluate(knot - d), right = f->evaluate(knot + d);
        INFO(f->name() << " at x = " << knot);
        // Across 2d the value moves by 2d·slope; the slope by 2d·y'' (|y''| < 1e4 on these curves).
        CHECK(std::abs(right.value - left.value) <= 2 * d * std::max(1.0, std::abs(left.derivative)) + 1e-14);
        CHECK(std::abs(right.derivative - left.derivative) <= 2e-5);
        // The knot itself: the segment's end point, its y.
        const double y_end = f->control_x(k)[0] == knot ? f->control_y(k)[0] : f->control_y(k)[5];
        CHECK(std::abs(f->value(knot) - y_end) <= 1e-15);
      }
    }
  }
}

TEST_CASE("Segmented curves: the corner's control points and the C-shape check", "[muscle][force]") {
  // One corner from (0, 0, slope 0) to (1, 1, slope 2): the tangents meet at X = (0.5, 0); with
  // curviness 0.5, c = 0.5, P1 = P2 = (0.25, 0), P3 = P4 = (0.75, 0.5).
  const SmoothSegmentedFunction f({{0.0, 0.0, 0.0}, {1.0, 1.0, 2.0}}, {0.5}, "corner");
  const std::array<double, 6> x = {0.0, 0.25, 0.25, 0.75, 0.75, 1.0}, y = {0.0, 0.0, 0.0, 0.5, 0.5, 1.0};
  for (int i = 0; i < 6; ++i) {
    CHECK(f.control_x(0)[static_cast<std::size_t>(i)] == Approx(x[static_cast<std::size_t>(i)]).margin(1e-15));
    CHECK(f.control_y(0)[static_cast<std::size_t>(i)] == Approx(y[static_cast<std::size_t>(i)]).margin(1e-15));
  }
  // At u = 1/2 the Bézier is at (Σ C(5,i) x_i / 32, Σ C(5,i) y_i / 32) = (16/32, 8.5/32).
  CHECK(f.value(0.5) == Approx(8.5 / 32).epsilon(1e-14));
  CHECK(f.derivative(0.0) == Approx(0.0).margin(1e-15));
  CHECK(f.derivative(1.0) == Approx(2.0).epsilon(1e-14));
  // Tangents that meet far behind the start (an S) or a peak between the ends are refused.
  const std::string s = invalid_argument_message([] {
    SmoothSegmentedFunction({{0.0, 0.0, 0.1}, {1.0, 1.0, 0.2}}, {0.5}, "my_curve");
  });
  CHECK(contains(s, "my_curve"));
  CHECK(contains(s, "not C-shaped"));
  CHECK(contains(invalid_argument_message([] {
                   SmoothSegmentedFunction({{0.0, 0.0, 2.0}, {1.0, 1.0, -1.0}}, {0.5}, "peak");
                 }),
                 "not C-shaped"));
  CHECK(contains(invalid_argument_message([] {
                   SmoothSegmentedFunction({{0.0, 0.0, 0.0}, {0.0, 1.0, 2.0}}, {0.5}, "c");
                 }),
                 "must increase"));
  CHECK(contains(invalid_argument_message([] {
                   SmoothSegmentedFunction({{0.0, 0.0, 0.0}, {1.0, 1.0, 2.0}}, {1.5}, "c");
                 }),
                 "curviness must be in [0, 1]"));
  CHECK(contains(invalid_argument_message([] { SmoothSegmentedFunction({{0.0, 0.0, 0.0}}, {}, "c"); }), "2 to 6 knots"));
  CHECK(contains(invalid_argument_message([] {
                   SmoothSegmentedFunction({{0.0, 0.0, 0.0}, {1.0, std::nan(""), 2.0}}, {0.5}, "c");
                 }),
                 "not finite"));
  // The root solve is exact to rounding wherever x falls, ends included.
  for (double xv : {0.0, 1e-12, 0.3, 0.999999999999, 1.0}) {
    const CurveValue<AutoDiff1> v = f.evaluate(seeded(xv, 1.0));
    CHECK(std::isfinite(v.value.value()));
    CHECK(std::isfinite(v.value.derivatives()(0)));
  }
}

TEST_CASE("Pennation: the constant-height parallelogram in closed form", "[muscle][force]") {
  const double lo = 0.12, phi_o = 0.3, phi_max = kDefaultMaximumPennationAngle;
  const FixedWidthPennation p(lo, phi_o, phi_max);
  const double h = lo * std::sin(phi_o);
  CHECK(p.height() == Approx(h).epsilon(1e-15));
  CHECK(p.minimum_fiber_length() == Approx(h / 0.99498743710661997).epsilon(1e-14));  // sin(acos 0.1) = √0.99
  CHECK(p.pennation_angle(lo) == Approx(phi_o).epsilon(1e-14));
  CHECK(p.pennation_angle(0.2) == Approx(std::asin(h / 0.2)).epsilon(1e-15));
  CHECK(p.pennation_angle(0.5 * p.minimum_fiber_length()) == phi_max);
  CHECK(p.pennation_angle(p.minimum_fiber_length()) == phi_max);
  CHECK(p.clamp_fiber_length(0.001) == p.minimum_fiber_length());
  CHECK(p.clamp_fiber_length(0.1) == 0.1);
  // Rigid tendon: l_M cos φ = L − l_s when L − l_s ≥ l_min cos φ_max.
  const double l_m = p.rigid_tendon_fiber_length(0.35, 0.25);
  CHECK(l_m == Approx(std::sqrt(h * h + 0.01)).epsilon(1e-15));
  CHECK(tendon_length(0.35, l_m, p.cos_pennation_angle(l_m)) == Approx(0.25).epsilon(1e-14));
  // cos φ by √(1 − sin²φ) against cos of the angle, on every branch (rounding of a few ε).
  for (double l : {0.001, p.minimum_fiber_length(), 0.04, lo, 0.3})
    CHECK(std::abs(p.cos_pennation_angle(l) - std::cos(p.pennation_angle(l))) <= 4e-16);
  CHECK(p.rigid_tendon_fiber_length(0.25 + 0.05 * p.minimum_fiber_length(), 0.25) == p.minimum_fiber_length());
  // φ_o = 0: no pennation and no minimum; φ_max = 0: the minimum is 1 % of l_o.
  const FixedWidthPennation straight(lo, 0.0, phi_max);
  CHECK(straight.minimum_fiber_length() == 0.0);
  CHECK(straight.pennation_angle(0.05) == 0.0);
  CHECK(straight.cos_pennation_angle(0.05) == 1.0);
  CHECK(FixedWidthPennation(lo, 0.0, 0.0).minimum_fiber_length() == Approx(0.01 * lo).epsilon(1e-15));
  CHECK(contains(invalid_argument_message([] { FixedWidthPennation(0.0, 0.1, 1.0); }), "optimal_fiber_length"));
  CHECK(contains(invalid_argument_message([] { FixedWidthPennation(0.1, 2.0, 1.0); }), "pennation_angle_at_optimal"));
  CHECK(contains(invalid_argument_message([] { FixedWidthPennation(0.1, 0.1, 2.0); }), "maximum_pennation_angle"));
}

TEST_CASE("Thelen2003Muscle: F_T from the path and fiber lengths, clamp included", "[muscle][force]") {
  Thelen2003Parameters p;
  p.max_isometric_force = 1119.0;
  p.optimal_fiber_length = 0.0564;
  p.tendon_slack_length = 0.0822;
  p.pennation_angle_at_optimal = 0.1396;
  p.fmax_tendon_strain = 0.033;
  const Thelen2003Muscle m(p);
  // Independent: φ = asin(h/l_M), ε = (L − l_M cos φ)/l_s − 1, Thelen's f_SE written out here.
  const auto fse = [](double e) {
    const double e3 = std::exp(3.0), toe = 99.0 * 0.033 * e3 / (166.0 * e3 - 67.0);
    if (e > toe) return 0.67 / (0.033 - toe) * (e - toe) + 0.33;
    if (e > 0) return 0.33 / (e3 - 1.0) * (std::exp(3.0 * e / toe) - 1.0);
    return 0.0;
  };
  const double h = 0.0564 * std::sin(0.1396);
  for (double l_m : {0.04, 0.0564, 0.07}) {
    for (double L : {0.13, 0.137, 0.145}) {
      const double phi = std::asin(h / l_m);
      const double expected = 1119.0 * fse((L - l_m * std::cos(phi)) / 0.0822 - 1.0);
      CHECK(m.tendon_force(L, l_m) == Approx(expected).epsilon(1e-13).margin(1e-12));
    }
  }
  // A fiber state below l_min is clamped to it, at φ_max.
  const double l_min = h / std::sin(kDefaultMaximumPennationAngle);
  const double L = 0.0822 * 1.02 + l_min * 0.1;
  CHECK(m.tendon_force(L, 0.1 * l_min) == Approx(1119.0 * fse(0.02)).epsilon(1e-12));
  // Activation and the fiber curves do not enter: other γ, k_PE, Af, Flen give the same F_T.
  Thelen2003Parameters q = p;
  q.kshape_active = 0.3;
  q.kshape_passive = 7.0;
  q.af = 0.1;
  q.flen = 1.2;
  CHECK(Thelen2003Muscle(q).tendon_force(0.137, 0.05) == m.tendon_force(0.137, 0.05));
  Thelen2003Parameters bad = p;
  bad.tendon_slack_length = 0.0;
  CHECK(contains(invalid_argument_message([&] { Thelen2003Muscle{bad}; }), "tendon_slack_length"));
  bad = p;
  bad.max_isometric_force = -1.0;
  CHECK(contains(invalid_argument_message([&] { Thelen2003Muscle{bad}; }), "max_isometric_force"));
  bad = p;
  bad.optimal_fiber_length = 0.0;
  CHECK(contains(invalid_argument_message([&] { Thelen2003Muscle{bad}; }), "optimal_fiber_length"));
}

TEST_CASE("Millard2012 finalize adjustments and minimum fiber length", "[muscle][force]") {
  Millard2012Parameters p;
  p.fiber_damping = 0.0005;  // below 0.001: undamped
  const Millard2012Muscle undamped(p);
  CHECK(undamped.fiber_damping() == 0.0);
  // Undamped elastic: the active minimum becomes 0.1 (the file's 0.1 is kept; 0.02 is raised) and the
  // at-v_max slopes half the near ones (0.125, 0.075), seen on the linear continuations.
  p.active_force_length.minimum_value = 0.02;
  const Millard2012Muscle raised(p);
  CHECK(raised.active_force_length_curve().value(0.3) == Approx(0.1).epsilon(1e-14));
  CHECK(raised.force_velocity_curve().value(-1.5) == Approx(-0.5 * 0.125).epsilon(1e-12));
  CHECK(raised.force_velocity_curve().value(1.5) == Approx(1.4 + 0.5 * 0.075).epsilon(1e-12));
  // Damped, or rigid: forced to 0.
  p.fiber_damping = 0.1;
  p.active_force_length.minimum_value = 0.2;
  p.force_velocity.concentric_slope_at_vmax = 0.2;
  const Millard2012Muscle damped(p);
  CHECK(damped.fiber_damping() == 0.1);
  CHECK(std::abs(damped.active_force_length_curve().value(0.3)) <= 1e-15);
  CHECK(std::abs(damped.force_velocity_curve().value(-1.5)) <= 1e-15);
  p.fiber_damping = 0.0;
  p.ignore_tendon_compliance = true;
  p.minimum_activation = -0.5;
  const Millard2012Muscle rigid(p);
  CHECK(std::abs(rigid.active_force_length_curve().value(0.3)) <= 1e-15);
  CHECK(rigid.minimum_activation() == 0.0);
  // l_min = max(SignificantReal, x₀ l_o, l_min,pennation).
  Millard2012Parameters q;
  q.optimal_fiber_length = 0.2;
  CHECK(Millard2012Muscle(q).minimum_fiber_length() == Approx(0.4441 * 0.2).epsilon(1e-15));
  q.pennation_angle_at_optimal = 0.6;
  const double pen_min = 0.2 * std::sin(0.6) / std::sin(kDefaultMaximumPennationAngle);
  CHECK(Millard2012Muscle(q).minimum_fiber_length() == Approx(pen_min).epsilon(1e-15));
  // Optional curve properties all or none.
  q.tendon_force_length.curviness = 0.4;
  CHECK(contains(invalid_argument_message([&] { Millard2012Muscle{q}; }), "all three or none"));
  q.tendon_force_length.stiffness_at_one_norm_force = 30.0;
  q.tendon_force_length.norm_force_at_toe_end = 0.6;
  CHECK_NOTHROW(Millard2012Muscle{q});
  q.fiber_force_length.stiffness_at_low_force = 0.3;
  CHECK(contains(invalid_argument_message([&] { Millard2012Muscle{q}; }), "FiberForceLengthCurve"));
  // A force-velocity curve whose isometric slope is too shallow for a corner.
  Millard2012Parameters r;
  r.force_velocity.isometric_slope = 0.1;
  const std::string message = invalid_argument_message([&] { Millard2012Muscle{r}; });
  CHECK(contains(message, "ForceVelocityCurve"));
  CHECK(contains(message, "not C-shaped"));
}

TEST_CASE("Millard2012 elastic tendon: F_o f_SE(l_T/l_s) from lengths only", "[muscle][force]") {
  Millard2012Parameters p;
  p.max_isometric_force = 2700.0;
  p.optimal_fiber_length = 0.109;
  p.tendon_slack_length = 0.326;
  p.pennation_angle_at_optimal = 0.2;
  const Millard2012Muscle m(p);
  const MuscleModel model = m;
  const double h = 0.109 * std::sin(0.2);
  for (double l_m : {0.08, 0.109, 0.13}) {
    const double L = 0.326 * 1.025 + l_m * std::cos(std::asin(h / l_m));
    const double expected = 2700.0 * default_millard().tendon_force_length_curve().value(1.025);
    CHECK(m.elastic_tendon_force(L, l_m) == Approx(expected).epsilon(1e-12));
    // Activation and L̇ are ignored.
    CHECK(tendon_force(model, L, 3.0, 0.7, l_m) == m.elastic_tendon_force(L, l_m));
    CHECK(tendon_force(model, L, -1.0, 0.0, l_m) == m.elastic_tendon_force(L, l_m));
  }
  // Fiber state clamped to l_min = 0.4441 l_o.
  const double l_min = m.minimum_fiber_length();
  CHECK(l_min == Approx(0.4441 * 0.109).epsilon(1e-15));
  const double L = 0.35;
  CHECK(m.elastic_tendon_force(L, 0.01) == m.elastic_tendon_force(L, l_min));
  CHECK(needs_fiber_length(model));
  CHECK_FALSE(needs_activation(model));
}

TEST_CASE("Millard2012 rigid tendon: the force, buckling, the clamps and the >= 0 rule", "[muscle][force]") {
  Millard2012Parameters p;
  p.max_isometric_force = 1000.0;
  p.optimal_fiber_length = 0.1;
  p.tendon_slack_length = 0.2;
  p.pennation_angle_at_optimal = 0.2;
  p.fiber_damping = 0.01;
  p.ignore_tendon_compliance = true;
  const Millard2012Muscle m(p);
  const MuscleModel model = m;
  CHECK(needs_activation(model));
  CHECK_FALSE(needs_fiber_length(model));
  const double h = 0.1 * std::sin(0.2);
  const SmoothSegmentedFunction& fl = m.active_force_length_curve();
  const SmoothSegmentedFunction& fpe = m.fiber_force_length_curve();
  const SmoothSegmentedFunction& fv = m.force_velocity_curve();
  // Independent: l_M = √(h² + (L − l_s)²), cos φ = (L − l_s)/l_M, ṽ = L̇ cos φ/(l_o v_max).
  for (double L : {0.27, 0.3, 0.32}) {
    for (double L_dot : {-0.4, 0.0, 0.3}) {
      for (double a : {0.05, 0.6}) {
        const double l_m = std::sqrt(h * h + (L - 0.2) * (L - 0.2));
        const double cos_phi = (L - 0.2) / l_m;
        const double v = L_dot * cos_phi / (0.1 * 10.0);
        const double expected =
            std::max(0.0, 1000.0 * (a * fl.value(l_m / 0.1) * fv.value(v) + fpe.value(l_m / 0.1) + 0.01 * v)) * cos_phi;
        CHECK(tendon_force(model, L, L_dot, a, -1.0) == Approx(expected).epsilon(1e-12));
      }
    }
  }
  // Activation clamped to [a_min, 1].
  CHECK(m.rigid_tendon_force(0.3, 0.1, 0.0) == m.rigid_tendon_force(0.3, 0.1, 0.01));
  CHECK(m.rigid_tendon_force(0.3, 0.1, 1.7) == m.rigid_tendon_force(0.3, 0.1, 1.0));
  CHECK(m.rigid_tendon_force(0.3, 0.1, 0.0) != m.rigid_tendon_force(0.3, 0.1, 0.02));
  // Fast shortening at a short fiber: f_V = 0 beyond −v_max, f_PE = 0 below l_o, and β ṽ < 0: the
  // sum is negative and the force is 0, not a push; slower, it is positive.
  CHECK(m.rigid_tendon_force(0.27, -1.5, 1.0) == 0.0);
  CHECK(m.rigid_tendon_force(0.27, -0.5, 1.0) > 0.0);
  // A fiber shorter than l_min (path shorter than l_s + x₀ l_o): clamped, no force.
  CHECK(m.rigid_tendon_force(0.2 + 0.3 * 0.1, 0.2, 1.0) == 0.0);
  CHECK(m.rigid_tendon_force(0.2 + 0.5 * 0.1, 0.2, 1.0) > 0.0);
  // Buckling: with φ_o = 0.6 the pennation minimum exceeds x₀ l_o, so a path shorter than
  // l_s + l_min cos φ_max gives l_M = l_min exactly and a tendon shorter than l_s. Lengthening
  // (L̇ > 0) would make the fiber "not clamped" (at l_min but ṽ > 0) and push F_T > 0; the buckled
  // tendon's v_M = 0 makes it clamped: F_T = 0.
  Millard2012Parameters b = p;
  b.pennation_angle_at_optimal = 0.6;
  const Millard2012Muscle steep(b);
  const double l_min = steep.minimum_fiber_length();
  REQUIRE(l_min == Approx(steep.pennation().minimum_fiber_length()).epsilon(1e-15));
  CHECK(steep.rigid_tendon_force(0.2 + 0.05 * l_min, 0.5, 1.0) == 0.0);
  CHECK(steep.rigid_tendon_force(0.2 + 0.2 * l_min, 0.5, 1.0) > 0.0);  // above l_min cos φ_max: not buckled
}

TEMPLATE_LIST_TEST_CASE("Muscle forces in float, double and autodiff agree with double", "[muscle][force]",
                        stance::testing::Scalars) {
  using S = TestType;
  // float: the curves' root solve is in double, the rest in float: a few float roundings (1e-7)
  // amplified by the tendon's stiffness (F_o k l/l_s ≈ 30 per unit strain): 2e-3 relative.
  const double tolerance = stance::testing::algebra_tolerance<S>();
  Thelen2003Parameters tp;
  tp.pennation_angle_at_optimal = 0.15;
  tp.fmax_tendon_strain = 0.033;
  Millard2012Parameters ep;
  ep.pennation_angle_at_optimal = 0.15;
  Millard2012Parameters rp = ep;
  rp.ignore_tendon_compliance = true;
  const std::vector<MuscleModel> models = {Thelen2003Muscle(tp), Millard2012Muscle(ep), Millard2012Muscle(rp)};
  for (const MuscleModel& model : models) {
    for (double L : {0.29, 0.3, 0.31}) {
      const double expected = tendon_force(model, L, 0.2, 0.5, 0.1);
      const S got = tendon_force(model, S(L), S(0.2), S(0.5), S(0.1));
      INFO(class_name(model) << " at L = " << L);
      CHECK(std::abs(scalar_value(got) - expected) <= tolerance * std::max(1.0, std::abs(expected)));
    }
  }
  for (const SmoothSegmentedFunction* f : default_curves())
    for (double x : samples(*f)) {
      const CurveValue<double> d = f->evaluate(x);
      const CurveValue<S> v = f->evaluate(S(x));
      CHECK(std::abs(scalar_value(v.value) - d.value) <= tolerance * std::max(1.0, std::abs(d.value)));
      CHECK(std::abs(scalar_value(v.derivative) - d.derivative) <= tolerance * std::max(1.0, std::abs(d.derivative)));
    }
}

TEST_CASE("Muscle forces: dF_T/dL by autodiff against central differences", "[muscle][force]") {
  Thelen2003Parameters tp;
  tp.pennation_angle_at_optimal = 0.15;
  tp.fmax_tendon_strain = 0.033;
  Millard2012Parameters ep;
  ep.pennation_angle_at_optimal = 0.15;
  Millard2012Parameters rp = ep;
  rp.ignore_tendon_compliance = true;
  const std::vector<MuscleModel> models = {Thelen2003Muscle(tp), Millard2012Muscle(ep), Millard2012Muscle(rp)};
  for (const MuscleModel& model : models) {
    for (double L : {0.291, 0.3, 0.313}) {
      for (int which = 0; which < 3; ++which) {  // d/dL, d/dL̇, d/dl_M
        const auto force = [&](double dl) {
          return tendon_force(model, L + (which == 0 ? dl : 0.0), 0.2 + (which == 1 ? dl : 0.0), 0.5,
                              0.1 + (which == 2 ? dl : 0.0));
        };
        const AutoDiff1 ad = tendon_force(model, seeded(L, which == 0 ? 1.0 : 0.0), seeded(0.2, which == 1 ? 1.0 : 0.0),
                                          seeded(0.5, 0.0), seeded(0.1, which == 2 ? 1.0 : 0.0));
        const double h = 1e-7;
        const double fd = (force(h) - force(-h)) / (2 * h);
        INFO(class_name(model) << " L = " << L << " derivative " << which);
        // Central differences at h = 1e-7 m: rounding ε |F|/h ≈ 1e-6 N/m on forces of ~1e3 N, and a
        // truncation h² F''' that is smaller; relative 1e-6 of the slope (≥ 1e3 N/m) covers both.
        CHECK(std::abs(ad.derivatives()(0) - fd) <= 1e-6 * std::max(1e3, std::abs(fd)));
      }
    }
  }
}

TEST_CASE("tendon_force refuses inputs that are not numbers", "[muscle][force]") {
  const MuscleModel thelen = Thelen2003Muscle();
  Millard2012Parameters rp;
  rp.ignore_tendon_compliance = true;
  const MuscleModel rigid = Millard2012Muscle(rp);
  const double nan = std::nan("");
  CHECK(contains(invalid_argument_message([&] { tendon_force(thelen, 0.3, 0.0, 0.5, nan); }), "fiber length"));
  CHECK(contains(invalid_argument_message([&] { tendon_force(thelen, 0.3, 0.0, 0.5, 0.0); }), "fiber length"));
  CHECK(contains(invalid_argument_message([&] { tendon_force(thelen, nan, 0.0, 0.5, 0.1); }), "path length"));
  CHECK(contains(invalid_argument_message([&] { tendon_force(rigid, 0.3, nan, 0.5, 0.1); }), "lengthening speed"));
  CHECK(contains(invalid_argument_message([&] { tendon_force(rigid, 0.3, 0.0, nan, 0.1); }), "activation"));
  CHECK_NOTHROW(tendon_force(rigid, 0.3, 0.0, 0.5, nan));  // a rigid tendon reads no fiber length
  CHECK(std::string(class_name(thelen)) == "Thelen2003Muscle");
  CHECK(std::string(class_name(rigid)) == "Millard2012EquilibriumMuscle");
}

TEST_CASE("tendon_force allocates nothing, in double and autodiff", "[muscle][force]") {
  namespace counter = stance::testing::allocation_counter;
  if (!counter::active()) {
    WARN("allocations are not counted in this build (a sanitizer owns the allocator): nothing checked");
    return;
  }
  Millard2012Parameters rp;
  rp.ignore_tendon_compliance = true;
  const std::vector<MuscleModel> models = {Thelen2003Muscle(), Millard2012Muscle(), Millard2012Muscle(rp)};
  double sink = 0.0;
  const long allocations = counter::count([&] {
    for (const MuscleModel& model : models)
      for (double L : {0.25, 0.3, 0.35}) {
        sink += tendon_force(model, L, 0.1, 0.5, 0.1);
        sink += tendon_force(model, seeded(L, 1.0), seeded(0.1, 0.0), seeded(0.5, 0.0), seeded(0.1, 0.0)).value();
      }
  });
  CHECK(allocations == 0);
  CHECK(std::isfinite(sink));
}

TEST_CASE("Segmented curves: random tendon, passive and active curves solve to rounding", "[muscle][force]") {
  std::mt19937 random(2012);
  const auto uniform = [&](double a, double b) { return std::uniform_real_distribution<double>(a, b)(random); };
  int curves = 0, refused = 0;
  for (int trial = 0; trial < 200; ++trial) {
    TendonForceLengthParameters t;
    t.strain_at_one_norm_force = uniform(0.01, 0.1);
    t.stiffness_at_one_norm_force = uniform(1.2, 5.0) / t.strain_at_one_norm_force;
    t.norm_force_at_toe_end = uniform(0.1, 0.9);
    t.curviness = uniform(0.0, 1.0);
    FiberForceLengthParameters f;
    f.strain_at_zero_force = uniform(-0.1, 0.1);
    f.strain_at_one_norm_force = f.strain_at_zero_force + uniform(0.3, 1.0);
    const double span = f.strain_at_one_norm_force - f.strain_at_zero_force;
    f.stiffness_at_one_norm_force = uniform(1.2, 5.0) / span;
    f.stiffness_at_low_force = uniform(0.05, 0.9) / span;
    f.curviness = uniform(0.0, 1.0);
    ActiveForceLengthParameters a;
    a.min_norm_active_fiber_length = uniform(0.3, 0.5);
    a.transition_norm_fiber_length = uniform(0.6, 0.8);
    a.max_norm_active_fiber_length = uniform(1.5, 2.0);
    a.shallow_ascending_slope = uniform(0.3, 1.0);
    std::vector<SmoothSegmentedFunction> built;
    try {
      built.push_back(tendon_force_length_curve(t));
      built.push_back(fiber_force_length_curve(f));
      built.push_back(active_force_length_curve(a, uniform(0.0, 0.2)));
    } catch (const std::invalid_argument& e) {
      CHECK(contains(e.what(), "not C-shaped"));  // the only refusal these ranges can meet
      ++refused;
      continue;
    }
    // f_SE(1 + e) lies on the linear continuation, whose slope is the Bézier's end slope
    // (y₅ − y₄)/(x₅ − x₄): a difference of control points (1 − c) apart that loses digits for small
    // curviness (2.3e-12 seen at curviness 0.06).
    CHECK(std::abs(built[0].value(1.0 + t.strain_at_one_norm_force) - 1.0) <= 1e-11);
    CHECK(std::abs(built[1].value(1.0 + f.strain_at_one_norm_force) - 1.0) <= 1e-13);
    CHECK(std::abs(built[2].value(1.0) - 1.0) <= 1e-13);
    for (const SmoothSegmentedFunction& c : built) {
      ++curves;
      for (double x : samples(c)) {
        const CurveValue<double> v = c.evaluate(x);
        const CurveValue<AutoDiff1> d = c.evaluate(seeded(x, 1.0));
        // As for the default curves.
        CHECK(std::abs(d.value.value() - v.value) <= 4e-16 * std::max(1.0, std::abs(v.value)));
        CHECK(std::abs(d.value.derivatives()(0) - v.derivative) <= 1e-12 * std::max(1.0, std::abs(v.derivative)));
      }
    }
  }
  INFO(curves << " curves built, " << refused << " parameter sets refused");
  CHECK(curves >= 300);
}
