// Muscle paths (muscle/path_kinematics.hpp): closed forms, g = −∂L/∂q by autodiff on every bundled
// model, the moment-arm identity L̇ = −g·u, and OpenSim's moment arms (docs/muscles.md).

#include "support/scalars.hpp"

#include <stance/algorithm/kinematics.hpp>
#include <stance/autodiff/autodiff.hpp>
#include <stance/muscle/path_kinematics.hpp>

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>

using namespace stance;
using stance::testing::relative_error;

namespace {

/// Ground and one body on a pin about z through the ground origin.
template <class S> Model<S> pin_model() {
  ModelBuilder<S> builder("pin");
  builder.add_body("arm", "ground", Joint<S>::pin("pin", "theta"),
                   MassProperties<S>::from_moments(S(1), Vector3<S>::Zero(), S(0.1), S(0.1), S(0.1)));
  return builder.build();
}

muscle::PathPoint fixed_point(const std::string& name, int body, const Eigen::Vector3d& p) {
  muscle::PathPoint pp;
  pp.name = name;
  pp.body = body;
  pp.p_BoP_B = p;
  return pp;
}

}  // namespace

TEMPLATE_LIST_TEST_CASE("A two-point path over a pin: L and the moment arm in closed form", "[muscle][path]",
                        stance::testing::Scalars) {
  using S = TestType;
  const Model<S> model = pin_model<S>();
  Data<S> data(model);
  // A on ground at (0, h, z1), B on the arm at (b, 0, z2): L² = b² + h² − 2bh sin θ + (z1 − z2)²,
  // so −∂L/∂θ = bh cos θ / L, the perpendicular distance of the pin axis from the line (signed).
  const double h = 0.3, b = 0.4, z1 = 0.05, z2 = -0.02;
  muscle::GeometryPath path;
  path.points = {fixed_point("A", 0, Eigen::Vector3d(0, h, z1)), fixed_point("B", 1, Eigen::Vector3d(b, 0, z2))};
  muscle::PathWorkspace<S> ws(model, path);
  for (const double theta : {-1.2, -0.3, 0.0, 0.7, 1.5}) {
    VectorX<S> q(1), u(1), tau = VectorX<S>::Zero(1);
    q(0) = S(theta);
    u(0) = S(0.9);
    forward_kinematics(model, data, q, u);
    const S L = muscle::compute_path(model, data, path, q, ws);
    const double L_exact = std::sqrt(b * b + h * h - 2 * b * h * std::sin(theta) + (z1 - z2) * (z1 - z2));
    const double r_exact = b * h * std::cos(theta) / L_exact;
    muscle::add_generalized_force(model, data, ws, S(1), tau);
    INFO("theta " << theta);
    // Tolerance: a handful of operations on O(1) numbers, algebra_tolerance of the scalar.
    CHECK(std::abs(scalar_value(L) - L_exact) < stance::testing::algebra_tolerance<S>());
    CHECK(std::abs(scalar_value(tau(0)) - r_exact) < stance::testing::algebra_tolerance<S>());
    // L̇ = ∂L/∂θ θ̇ = −r θ̇.
    CHECK(std::abs(scalar_value(muscle::lengthening_speed(model, data, ws, u)) + r_exact * 0.9) <
          stance::testing::algebra_tolerance<S>());
  }
}

TEST_CASE("Conditional points: inclusive range ±1e-5 on the raw q; moving points: OpenSim's clamp quirk",
          "[muscle][path]") {
  ModelBuilder<double> builder("pin");
  builder.add_body("arm", "ground", Joint<double>::pin("pin", "theta"),
                   MassProperties<double>::from_moments(1.0, Eigen::Vector3d::Zero(), 0.1, 0.1, 0.1));
  builder.coordinate("theta").range_min = -1.0;
  builder.coordinate("theta").range_max = 1.0;
  const Model<double> model = builder.build();
  Data<double> data(model);
  muscle::GeometryPath path;
  path.points = {fixed_point("A", 0, Eigen::Vector3d(0, 0.3, 0)), fixed_point("C", 1, Eigen::Vector3d(0.1, 0, 0)),
                 fixed_point("B", 1, Eigen::Vector3d(0.4, 0, 0))};
  path.points[1].kind = muscle::PathPointKind::Conditional;
  path.points[1].coordinate = 0;
  path.points[1].range_min = -0.5;
  path.points[1].range_max = 0.2;
  muscle::PathWorkspace<double> ws(model, path);
  const auto active_at = [&](double theta) {
    const Eigen::VectorXd q = Eigen::VectorXd::Constant(1, theta);
    forward_kinematics(model, data, q);
    muscle::compute_path(model, data, path, q, ws);
    return ws.num_active;
  };
  CHECK(active_at(-0.5 - 0.9e-5) == 3);
  CHECK(active_at(-0.5 - 1.1e-5) == 2);
  CHECK(active_at(0.2 + 0.9e-5) == 3);
  CHECK(active_at(0.2 + 1.1e-5) == 2);
  CHECK(active_at(0.0) == 3);
  path.points[1].coordinate = -1;  // none connected: never active
  CHECK(active_at(0.0) == 2);

  // A moving point x = f(θ) = θ² + 0.5 (a 3-knot SimmSpline on [−2, 2] is the parabola): at θ = 1.5, outside
  // the range [−1, 1], the location is f(1) and the derivative f'(1.5) = 3, not f'(1) = 2.
  path.points[1].kind = muscle::PathPointKind::Moving;
  path.points[1].coordinate = 0;
  path.points[1].location[0] = CoordinateFunction<double>::simm_spline({-2, 0, 2}, {4.5, 0.5, 4.5});
  path.points[1].location[1] = CoordinateFunction<double>::constant(0.05);
  for (const double theta : {0.4, 1.5, -1.25}) {
    INFO("theta " << theta);
    const Eigen::VectorXd q = Eigen::VectorXd::Constant(1, theta);
    forward_kinematics(model, data, q);
    muscle::compute_path(model, data, path, q, ws);
    REQUIRE(ws.num_active == 3);
    const double clamped = std::clamp(theta, -1.0, 1.0);
    CHECK(std::abs(ws.active[1].p_BoP_B(0) - (clamped * clamped + 0.5)) < 1e-14);
    CHECK(ws.active[1].p_BoP_B(1) == 0.05);
    CHECK(std::abs(ws.active[1].dp_dq_B(0) - 2 * theta) < 1e-14);
    CHECK(ws.active[1].coordinate == 0);
  }
}

TEST_CASE("The wrapping seam: two inserted points with an arc between them", "[muscle][path]") {
  // Ground point A, arm point B, and two points W1, W2 fixed in the arm inserted between them with an
  // arc length s on the segment W1–W2, as a wrap over an object on the arm would insert them.
  const Model<double> model = pin_model<double>();
  Data<double> data(model);
  muscle::GeometryPath path;
  path.points = {fixed_point("A", 0, Eigen::Vector3d(0, 0.3, 0.02)), fixed_point("B", 1, Eigen::Vector3d(0.4, 0, 0))};
  muscle::PathWorkspace<double> ws(model, 4);
  const Eigen::Vector3d w1(0.1, 0.05, 0), w2(0.2, 0.04, 0);
  const double arc = 0.125;
  for (const double theta : {-0.4, 0.3, 1.1}) {
    INFO("theta " << theta);
    const Eigen::VectorXd q = Eigen::VectorXd::Constant(1, theta), u = Eigen::VectorXd::Constant(1, 0.7);
    forward_kinematics(model, data, q, u);
    muscle::select_active_points(model, data, path, q, ws);
    muscle::ActivePoint<double> a;
    a.body = 1;
    a.wrap = 0;
    a.p_BoP_B = w2;
    a.p_GoP_G = data.X_GB[1].apply(w2);
    ws.insert(1, a);
    a.p_BoP_B = w1;
    a.p_GoP_G = data.X_GB[1].apply(w1);
    a.arc_length_to_next = arc;
    ws.insert(1, a);
    REQUIRE(ws.num_active == 4);
    CHECK(ws.active[1].p_BoP_B == w1);
    CHECK(ws.active[3].point == 1);
    const double L = muscle::measure_segments(ws);
    const Eigen::Vector3d A = path.points[0].p_BoP_B;
    const Eigen::Vector3d W1 = data.X_GB[1].apply(w1), W2 = data.X_GB[1].apply(w2), B = data.X_GB[1].apply(path.points[1].p_BoP_B);
    CHECK(std::abs(L - ((W1 - A).norm() + arc + (B - W2).norm())) < 1e-15);
    // Only the ground–arm segment A–W1 exerts a torque: unit force along W1 → A at W1, about z.
    Eigen::VectorXd g = Eigen::VectorXd::Zero(1);
    muscle::add_generalized_force(model, data, ws, 1.0, g);
    const Eigen::Vector3d e = (A - W1).normalized();
    CHECK(std::abs(g(0) - W1.cross(e)(2)) < 1e-15);
    // Points fixed in the arm: the arc does not change, so L̇ = −g·u.
    CHECK(std::abs(muscle::lengthening_speed(model, data, ws, u) + g(0) * 0.7) < 1e-15);
  }
  muscle::ActivePoint<double> extra;
  CHECK_THROWS_AS(ws.insert(0, extra), std::invalid_argument);  // full: capacity 4
}

// ---- the bundled models ----------------------------------------------------------------------------

#include "support/data_files.hpp"
#include "support/random_model.hpp"

#include <stance/io/osim.hpp>
#include <stance/io/storage.hpp>

#include <filesystem>
#include <iostream>
#include <sstream>

namespace {

/// Every bundled .osim file with muscles (all but the double pendulum), sorted.
std::vector<std::string> muscle_models() {
  std::vector<std::string> out;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(stance::testing::kData))
    if (entry.is_regular_file() && entry.path().extension() == ".osim" && entry.path().filename() != "double_pendulum.osim")
      out.push_back(entry.path().string());
  std::sort(out.begin(), out.end());
  return out;
}

/// A configuration drawn uniformly within every coordinate's range (±1 where a range is unbounded),
/// so that every moving point is inside its clamp range.
Eigen::VectorXd random_configuration(const Model<double>& model, stance::testing::Rng& rng) {
  Eigen::VectorXd q(model.nq());
  for (int i = 0; i < model.nq(); ++i) {
    const Coordinate<double>& c = model.coordinate(i);
    const double lo = std::isfinite(c.range_min) ? c.range_min : -1.0;
    const double hi = std::isfinite(c.range_max) ? c.range_max : 1.0;
    q(i) = rng.uniform(lo, hi);
  }
  return q;
}

/// Unit-tension generalized forces of `muscles` at q, one column per muscle; lengths in `L`.
Eigen::MatrixXd unit_forces(const Model<double>& model, Data<double>& data, const std::vector<io::OsimMuscle>& muscles,
                            const Eigen::VectorXd& q, Eigen::VectorXd& L) {
  forward_kinematics(model, data, q);
  Eigen::MatrixXd g = Eigen::MatrixXd::Zero(model.nv(), static_cast<Eigen::Index>(muscles.size()));
  L.resize(static_cast<Eigen::Index>(muscles.size()));
  for (std::size_t m = 0; m < muscles.size(); ++m) {
    muscle::PathWorkspace<double> ws(model, muscles[m].path);
    L(static_cast<Eigen::Index>(m)) = muscle::compute_path(model, data, muscles[m].path, q, ws);
    muscle::add_generalized_force(model, data, ws, 1.0, g.col(static_cast<Eigen::Index>(m)));
  }
  return g;
}

Eigen::VectorXd values_of(const VectorX<AutoDiff1>& v) {
  Eigen::VectorXd out(v.size());
  for (Eigen::Index i = 0; i < v.size(); ++i) out(i) = v(i).value();
  return out;
}

/// The muscles of `file` that do not wrap (wrapping is not part of this layer yet).
std::vector<io::OsimMuscle> non_wrapping(const io::OsimModel& file) {
  std::vector<io::OsimMuscle> out;
  for (const io::OsimMuscle& m : file.muscles)
    if (m.path.wraps.empty()) out.push_back(m);
  return out;
}

}  // namespace

TEST_CASE("g = −∂L/∂q by autodiff on every bundled model, conditional points on and off", "[muscle][path][autodiff]") {
  const std::vector<std::string> files = muscle_models();
  REQUIRE(files.size() == 10);
  for (const std::string& path : files) {
    INFO(path);
    const io::OsimModel file = io::read_osim(path);
    const Model<double>& model = file.model;
    const Model<AutoDiff1> model_ad = model.cast<AutoDiff1>();
    Data<double> data(model);
    Data<AutoDiff1> data_ad(model_ad);
    // Wrapping muscles (Rajagopal's 42) are left out until wrapping lands.
    const std::vector<io::OsimMuscle> muscles = non_wrapping(file);
    REQUIRE(!muscles.empty());
    std::vector<muscle::PathWorkspace<AutoDiff1>> ws_ad;
    for (const io::OsimMuscle& m : muscles) ws_ad.emplace_back(model_ad, m.path);
    stance::testing::Rng rng(26);
    int conditional_on = 0, conditional_off = 0, moving = 0;
    double worst = 0.0, worst_speed = 0.0;
    for (int trial = 0; trial < 6; ++trial) {
      const Eigen::VectorXd q = random_configuration(model, rng);
      Eigen::VectorXd L;
      const Eigen::MatrixXd g = unit_forces(model, data, muscles, q, L);
      forward_kinematics(model, data, q);
      for (const io::OsimMuscle& m : muscles) {
        int expected_active = 0;
        for (const muscle::PathPoint& p : m.path.points) {
          if (p.kind == muscle::PathPointKind::Moving) ++moving;
          if (p.kind != muscle::PathPointKind::Conditional) {
            ++expected_active;
            continue;
          }
          const bool on = q(p.coordinate) >= p.range_min - 1e-5 && q(p.coordinate) <= p.range_max + 1e-5;
          (on ? conditional_on : conditional_off) += 1;
          expected_active += on;
        }
        muscle::PathWorkspace<double> ws(model, m.path);
        muscle::compute_path(model, data, m.path, q, ws);
        CHECK(ws.num_active == expected_active);
      }
      // Column k of ∂L/∂q: the derivative of every muscle's length along q̇ = e_k.
      Eigen::MatrixXd dL_dq(model.nv(), g.cols());
      for (int k = 0; k < model.nq(); ++k) {
        const VectorX<AutoDiff1> q_ad = seeded(q, Eigen::VectorXd::Unit(model.nq(), k));
        forward_kinematics(model_ad, data_ad, q_ad);
        for (std::size_t m = 0; m < muscles.size(); ++m) {
          const AutoDiff1 Lm = muscle::compute_path(model_ad, data_ad, muscles[m].path, q_ad, ws_ad[m]);
          CHECK(Lm.value() == Approx(L(static_cast<Eigen::Index>(m))).epsilon(1e-14));
          dL_dq(k, static_cast<Eigen::Index>(m)) = Lm.derivatives()(0);
        }
      }
      worst = std::max(worst, relative_error(g, (-dL_dq).eval()));
      // L̇ = −g·u at random speeds (the moment-arm identity), with the speeds' kinematics.
      const Eigen::VectorXd u = rng.vector(model.nv(), 2.0);
      forward_kinematics(model, data, q, u);
      for (std::size_t m = 0; m < muscles.size(); ++m) {
        muscle::PathWorkspace<double> ws(model, muscles[m].path);
        muscle::compute_path(model, data, muscles[m].path, q, ws);
        const double speed = muscle::lengthening_speed(model, data, ws, u);
        const double expected = -g.col(static_cast<Eigen::Index>(m)).dot(u);
        worst_speed = std::max(worst_speed, std::abs(speed - expected) / std::max(1.0, std::abs(expected)));
      }
    }
    std::ostringstream line;
    const std::filesystem::path p(path);
    line << (p.parent_path().filename() / p.filename()).string() << ": " << muscles.size() << " muscles, worst |g + dL/dq| "
         << worst << ", |Ldot + g.u| " << worst_speed << "; conditional points on " << conditional_on << ", off "
         << conditional_off << ", moving " << moving << " (6 configurations)";
    std::cout << "muscle paths vs autodiff, " << line.str() << "\n";
    INFO(line.str());
    // Tolerance: g and ∂L/∂q are the same sums of products of O(1) transforms and O(0.1 m) positions,
    // in different orders: rounding of a few ulps of the 1 m scale, 1e-12 leaves a 1e3 margin.
    CHECK(worst < 1e-12);
    CHECK(worst_speed < 1e-12);
    const int conditional = std::accumulate(muscles.begin(), muscles.end(), 0, [](int n, const io::OsimMuscle& m) {
      return n + static_cast<int>(std::count_if(m.path.points.begin(), m.path.points.end(), [](const auto& p) {
               return p.kind == muscle::PathPointKind::Conditional;
             }));
    });
    if (conditional > 0) {
      CHECK(conditional_on > 0);
      CHECK(conditional_off > 0);
    }
  }
}

TEST_CASE("Hamner's 92 paths in float and autodiff agree with double", "[muscle][path]") {
  const io::OsimModel file = io::read_osim(
      stance::testing::data_path("running_hamner2010_subject02_iaa/subject02_running_RRA_cycle02_sim02_07_v232.osim"));
  const Model<double>& model = file.model;
  const Model<float> model_f = model.cast<float>();
  const Model<AutoDiff1> model_ad = model.cast<AutoDiff1>();
  Data<double> data(model);
  Data<float> data_f(model_f);
  Data<AutoDiff1> data_ad(model_ad);
  stance::testing::Rng rng(7);
  const Eigen::VectorXd q = random_configuration(model, rng), u = rng.vector(model.nv(), 2.0);
  forward_kinematics(model, data, q, u);
  forward_kinematics(model_f, data_f, q.cast<float>().eval(), u.cast<float>().eval());
  const VectorX<AutoDiff1> q_ad = seeded(q, u), u_ad = seeded(u, Eigen::VectorXd::Zero(model.nv()));
  forward_kinematics(model_ad, data_ad, q_ad, u_ad);
  double worst_f = 0.0, worst_ad = 0.0;
  for (const io::OsimMuscle& m : file.muscles) {
    INFO(m.name);
    muscle::PathWorkspace<double> ws(model, m.path);
    muscle::PathWorkspace<float> ws_f(model_f, m.path);
    muscle::PathWorkspace<AutoDiff1> ws_ad(model_ad, m.path);
    Eigen::VectorXd g = Eigen::VectorXd::Zero(model.nv());
    VectorX<float> g_f = VectorX<float>::Zero(model.nv());
    VectorX<AutoDiff1> g_ad = VectorX<AutoDiff1>::Zero(model.nv());
    Eigen::Vector3d values, values_f, values_ad;
    values(0) = muscle::compute_path(model, data, m.path, q, ws);
    values_f(0) = static_cast<double>(muscle::compute_path(model_f, data_f, m.path, q.cast<float>().eval(), ws_f));
    const AutoDiff1 L_ad = muscle::compute_path(model_ad, data_ad, m.path, q_ad, ws_ad);
    values_ad(0) = L_ad.value();
    values(1) = muscle::lengthening_speed(model, data, ws, u);
    values_f(1) = static_cast<double>(muscle::lengthening_speed(model_f, data_f, ws_f, u.cast<float>().eval()));
    values_ad(1) = muscle::lengthening_speed(model_ad, data_ad, ws_ad, u_ad).value();
    values(2) = values_f(2) = values_ad(2) = 0.0;
    muscle::add_generalized_force(model, data, ws, 1.0, g);
    muscle::add_generalized_force(model_f, data_f, ws_f, 1.0f, g_f);
    muscle::add_generalized_force(model_ad, data_ad, ws_ad, AutoDiff1(1.0), g_ad);
    // The AD length's derivative along q̇ = u is L̇.
    CHECK(std::abs(L_ad.derivatives()(0) - values(1)) < 1e-12);
    worst_f = std::max({worst_f, relative_error(values, values_f), relative_error(g, g_f.cast<double>().eval())});
    worst_ad = std::max({worst_ad, relative_error(values, values_ad), relative_error(g, values_of(g_ad))});
  }
  std::cout << "muscle paths, Hamner 92 muscles: float vs double " << worst_f << ", autodiff values vs double "
            << worst_ad << "\n";
  // float: ~100 operations on O(1) numbers at 6e-8 rounding each (measured 7e-7). Autodiff values
  // are the double operations, a few in another order inside Eigen's AD expressions: a few ulps.
  CHECK(worst_f < 1e-5);
  CHECK(worst_ad < 1e-14);
}

TEST_CASE("Rajagopal's non-wrapping moment arms equal OpenSim's MuscleAnalysis", "[muscle][path][opensim]") {
  const std::string dir = stance::testing::data_path("running_rajagopal2016_subject01/");
  const io::OsimModel file = io::read_osim(dir + "subject01_RRA_Adjusted.osim");
  const Model<double>& model = file.model;
  Data<double> data(model);
  const std::vector<io::OsimMuscle> muscles = non_wrapping(file);
  REQUIRE(muscles.size() == 38);
  const std::vector<muscle::CouplerIndices> couplers = muscle::resolve_couplers(model, file.couplers);
  REQUIRE(couplers.size() == 2);  // the patellae follow the knees
  const io::Table states = io::read_storage(dir + "cmc_states.sto");
  // 4.0-beta labels: <joint>/<coordinate>/value.
  std::vector<Eigen::Index> q_column(static_cast<std::size_t>(model.nq()), -1);
  for (std::size_t k = 0; k < states.labels.size(); ++k) {
    const std::string& label = states.labels[k];
    const std::size_t end = label.rfind("/value");
    if (end == std::string::npos || end + 6 != label.size()) continue;
    const std::size_t begin = label.rfind('/', end - 1);
    const std::string name = label.substr(begin + 1, end - begin - 1);
    if (model.has_coordinate(name))
      q_column[static_cast<std::size_t>(model.coordinate_index(name))] = static_cast<Eigen::Index>(k);
  }
  for (int i = 0; i < model.nq(); ++i) REQUIRE(q_column[static_cast<std::size_t>(i)] >= 0);
  struct Arms {
    std::string coordinate;
    io::Table table;
    double worst = 0.0;
    std::string worst_muscle;
  };
  std::vector<Arms> arms;
  for (const char* c : {"hip_flexion_r", "knee_angle_r", "ankle_angle_r"})
    arms.push_back(Arms{c, io::read_storage(dir + "cmc_MuscleAnalysis_MomentArm_" + c + ".sto"), 0.0, ""});
  Eigen::VectorXd q(model.nq()), c_work(model.nq());
  double worst_coupler = 0.0;
  int compared = 0;
  const Eigen::Index rows = static_cast<Eigen::Index>(states.time.size());
  for (Eigen::Index r = 0; r < rows; ++r) {
    for (int i = 0; i < model.nq(); ++i) q(i) = states.values(r, q_column[static_cast<std::size_t>(i)]);
    for (const muscle::CouplerIndices& cp : couplers)
      worst_coupler = std::max(worst_coupler, std::abs(q(cp.dependent) - cp.function(q(cp.independent))));
    Eigen::VectorXd L;
    const Eigen::MatrixXd g = unit_forces(model, data, muscles, q, L);
    for (Arms& a : arms) {
      REQUIRE(a.table.time[static_cast<std::size_t>(r)] == states.time[static_cast<std::size_t>(r)]);
      const int k = model.coordinate_index(a.coordinate);
      for (std::size_t m = 0; m < muscles.size(); ++m) {
        const double r_k = muscle::moment_arm(couplers, q, g.col(static_cast<Eigen::Index>(m)), k, c_work);
        const double d = std::abs(r_k - a.table.values(r, a.table.column(muscles[m].name)));
        if (d > a.worst) {
          a.worst = d;
          a.worst_muscle = muscles[m].name;
        }
        ++compared;
      }
    }
  }
  std::cout << "muscle moment arms vs OpenSim, Rajagopal, 38 non-wrapping muscles x " << rows
            << " CMC states rows (worst |patella coupler residual| of the states " << worst_coupler << " rad):";
  for (const Arms& a : arms) std::cout << " " << a.coordinate << " " << a.worst << " m (" << a.worst_muscle << ")";
  std::cout << "\n";
  CHECK(compared == 3 * 38 * rows);
  // Tolerance: the files print 8 decimals, so 5e-9 m is the data's own rounding (measured 5.2e-9).
  for (const Arms& a : arms) {
    INFO(a.coordinate << ": worst " << a.worst << " m for " << a.worst_muscle);
    CHECK(a.worst < 1e-8);
  }
}

TEST_CASE("The moment arm under a coupler is −dL/dq_k along the coupled motion", "[muscle][path]") {
  // The Rajagopal quadriceps insert on the patella, whose coordinate follows the knee's by a
  // coupler; their paths wrap, so here recfem_r's points without its wrap: a femur → patella path.
  const io::OsimModel file =
      io::read_osim(stance::testing::data_path("running_rajagopal2016_subject01/subject01_RRA_Adjusted.osim"));
  const Model<double>& model = file.model;
  Data<double> data(model);
  const auto it = std::find_if(file.muscles.begin(), file.muscles.end(), [](const auto& m) { return m.name == "recfem_r"; });
  REQUIRE(it != file.muscles.end());
  muscle::GeometryPath path = it->path;
  path.wraps.clear();
  REQUIRE(std::any_of(path.points.begin(), path.points.end(),
                      [&](const auto& p) { return model.body(p.body).name == "patella_r"; }));
  const std::vector<muscle::CouplerIndices> couplers = muscle::resolve_couplers(model, file.couplers);
  const int knee = model.coordinate_index("knee_angle_r"), beta = model.coordinate_index("knee_angle_r_beta");
  muscle::PathWorkspace<double> ws(model, path);
  stance::testing::Rng rng(3);
  double worst = 0.0, coupled_part = 0.0;
  for (int trial = 0; trial < 8; ++trial) {
    Eigen::VectorXd q = random_configuration(model, rng);
    const auto on_manifold = [&](Eigen::VectorXd x) {
      for (const muscle::CouplerIndices& cp : couplers) x(cp.dependent) = cp.function(x(cp.independent));
      return x;
    };
    q = on_manifold(q);
    forward_kinematics(model, data, q);
    muscle::compute_path(model, data, path, q, ws);
    Eigen::VectorXd g = Eigen::VectorXd::Zero(model.nv()), c(model.nq());
    muscle::add_generalized_force(model, data, ws, 1.0, g);
    const double r = muscle::moment_arm(couplers, q, g, knee, c);
    CHECK(c(knee) == 1.0);
    coupled_part = std::max(coupled_part, std::abs(c(beta) * g(beta)));
    // Central differences of L along the coupled motion, h = 1e-5 rad: truncation h²·L''' ~ 1e-11 m.
    const double h = 1e-5;
    auto length_at = [&](double dq) {
      Eigen::VectorXd x = q;
      x(knee) += dq;
      x = on_manifold(x);
      forward_kinematics(model, data, x);
      return muscle::compute_path(model, data, path, x, ws);
    };
    const double fd = -(length_at(h) - length_at(-h)) / (2 * h);
    worst = std::max(worst, std::abs(r - fd));
  }
  std::cout << "moment arm under the patella coupler vs central differences: worst " << worst
            << " m (coupled part of the arm up to " << coupled_part << " m)\n";
  CHECK(coupled_part > 1e-3);  // the coupler matters: without it the arm would be off by this much
  // Tolerance: truncation ~1e-11 m plus rounding 1e-16 m / 1e-5 ≈ 1e-11 m.
  CHECK(worst < 1e-9);
}

#include "support/allocation_counter.hpp"

#include <stance/trial/native_muscles.hpp>

TEST_CASE("A frame of Hamner's 92 native muscles allocates nothing", "[muscle][path][allocation]") {
  // BM_MuscleForces' frame: NativeMuscles::Evaluator::evaluate (kinematics, paths, g on each
  // path's support, L̇, tendon forces from the CMC states) and the columns, after a first frame.
  namespace counter = stance::testing::allocation_counter;
  if (!counter::active()) {
    WARN("allocations are not counted in this build (a sanitizer owns the allocator): nothing checked");
    return;
  }
  const std::string folder = stance::testing::data_path("running_hamner2010_subject02_iaa/");
  const io::OsimModel osim = io::read_osim(folder + "subject02_running_RRA_cycle02_sim02_07_v232.osim");
  const io::Table states = io::read_storage(folder + "subject02_running_CMC_states_at_IAA_times.sto");
  const trial::TrialKinematics k = trial::kinematics_from_states(osim.model, states);
  trial::NativeMuscles muscles(osim);
  muscles.use_states(states);
  REQUIRE(muscles.size() == 92);
  trial::NativeMuscles::Evaluator evaluator(muscles);
  Eigen::MatrixXd F(osim.model.nv(), 92);
  const Eigen::VectorXd q0 = k.q.row(10).transpose(), u0 = k.u.row(10).transpose();
  const Eigen::VectorXd q1 = k.q.row(11).transpose(), u1 = k.u.row(11).transpose();
  evaluator.evaluate(q0, u0, k.time[10], 10);
  const long allocations = counter::count([&] {
    evaluator.evaluate(q1, u1, k.time[11], 11);
    evaluator.columns(F);
    evaluator.evaluate(q0, u0, k.time[10], 10);
    evaluator.support_columns(F);
  });
  CHECK(allocations == 0);
  CHECK(F.array().isFinite().all());
  CHECK((evaluator.tensions().array() > 0.0).any());
}
