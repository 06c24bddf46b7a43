// Inverse dynamics under measured ground reactions (stance/trial/inverse_dynamics.hpp,
// stance/trial/ground_reactions.hpp): closed forms (a pendulum and a free body under known external
// forces), consistency with ABA and with M q̈ − G − V − Jᵀw, ground reactions read from the real GRF
// files, OpenSim's own inverse dynamics output for the gait10dof18musc and gait2392 walking trials,
// and clear errors for bad input.

#include <stance/algorithm/aba.hpp>
#include <stance/algorithm/crba.hpp>
#include <stance/algorithm/jacobian.hpp>
#include <stance/algorithm/rnea.hpp>
#include <stance/trial/ground_reactions.hpp>
#include <stance/trial/inverse_dynamics.hpp>
#include <stance/trial/metrics.hpp>
#include <stance/io/osim.hpp>
#include <stance/io/storage.hpp>

#include <Eigen/Dense>
#include "support/data_files.hpp"

#include <catch2/catch.hpp>
#include <pugixml.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <random>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

using namespace stance;
using trial::GrfInterpolation;

using stance::testing::data_path;
using stance::testing::kPi;

namespace {

constexpr double kDegree = kPi / 180.0;

/// The .osim files are parsed once per run.
const io::OsimModel& osim(const std::string& relative) {
  static std::map<std::string, std::unique_ptr<io::OsimModel>> cache;
  auto& slot = cache[relative];
  if (!slot) slot = std::make_unique<io::OsimModel>(io::read_osim(data_path(relative)));
  return *slot;
}
const Model<double>& gait10dof() { return osim("walking_gait10dof18musc_subject01/subject01.osim").model; }
const Model<double>& gait2392() { return osim("walking_gait2392_subject01/subject01_simbody.osim").model; }

/// A fresh folder for the malformed files of one test.
std::filesystem::path scratch_dir(const std::string& name) {
  std::random_device rd;
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("stance_invdyn_" + name + "_" + std::to_string(rd()));
  std::filesystem::create_directories(dir);
  return dir;
}

void write_file(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

/// Runs fn, which must throw E; every part must appear in the message.
template <class E, class Fn> void check_throws(Fn&& fn, const std::vector<std::string>& parts) {
  try {
    fn();
    FAIL("no exception thrown");
  } catch (const E& e) {
    const std::string message = e.what();
    INFO("message: " << message);
    for (const std::string& part : parts) CHECK(message.find(part) != std::string::npos);
  }
}

/// J_Fᵀ [T; F] with the frame Jacobian formed explicitly (the reference for the Jᵀw of the library).
Eigen::VectorXd explicit_generalized_force(const Model<double>& model, const Data<double>& data,
                                           const ExternalWrench<double>& w) {
  const Transform<double>& X_GB = data.X_GB[static_cast<std::size_t>(w.body)];
  const Eigen::Vector3d p_G = w.at_body_origin ? X_GB.p : w.p_GoP_G;
  const Eigen::Vector3d p_B = X_GB.R.transpose() * (p_G - X_GB.p);
  Eigen::MatrixXd J(6, model.nv());
  frame_jacobian(model, data, w.body, p_B, J);
  Eigen::Matrix<double, 6, 1> wrench;
  wrench << w.torque_G, w.force_G;
  return J.transpose() * wrench;
}

/// τ is linear in the bodies' inertias about their mass centres: column 3(b − 1) + k is ∂τ/∂I_kk of
/// body b (principal moment k, body axes), J_ωᵀ R (E_k α + ω × E_k ω), at every frame of `result`;
/// row f · (number of labels) + j is frame f, label j of `labels`.
Eigen::MatrixXd inertia_sensitivity(const Model<double>& model, const trial::InverseDynamicsResult& result,
                                    const std::vector<std::string>& labels) {
  Data<double> data(model);
  const Eigen::Index n_labels = static_cast<Eigen::Index>(labels.size());
  Eigen::MatrixXd A(result.num_frames() * n_labels, 3 * (model.num_bodies() - 1));
  Eigen::MatrixXd J(6, model.nv());
  for (Eigen::Index f = 0; f < result.num_frames(); ++f) {
    rnea(model, data, result.q.row(f).transpose(), result.u.row(f).transpose(), result.udot.row(f).transpose());
    for (int b = 1; b < model.num_bodies(); ++b) {
      const std::size_t bi = static_cast<std::size_t>(b);
      const Eigen::Vector3d alpha_B = data.a[bi].head<3>(), w_B = data.v[bi].head<3>();  // gravity is in the linear part only
      frame_jacobian(model, data, b, Eigen::Vector3d::Zero(), J);
      for (int k = 0; k < 3; ++k) {
        Eigen::Matrix3d E = Eigen::Matrix3d::Zero();
        E(k, k) = 1.0;
        const Eigen::VectorXd column = J.topRows<3>().transpose() * (data.X_GB[bi].R * (E * alpha_B + w_B.cross(E * w_B)));
        for (Eigen::Index j = 0; j < n_labels; ++j)
          A(f * n_labels + j, 3 * (b - 1) + k) = column(result.column(labels[static_cast<std::size_t>(j)]));
      }
    }
  }
  return A;
}

struct Comparison {
  std::string label;
  double rms_difference = 0.0;
  double max_difference = 0.0;
  double rms_reference = 0.0;
};

/// Per reference column: RMS and max of (ours − OpenSim's), RMS of OpenSim's, printed as a table.
std::vector<Comparison> compare(const trial::InverseDynamicsResult& ours, const io::Table& reference, const std::string& title) {
  std::vector<Comparison> out;
  std::ostringstream table;
  table << "\n" << title << " (" << reference.rows() << " frames): ours - OpenSim\n";
  char line[160];
  std::snprintf(line, sizeof line, "  %-26s %12s %12s %12s\n", "column", "RMS diff", "max |diff|", "RMS OpenSim");
  table << line;
  for (std::size_t k = 0; k < reference.labels.size(); ++k) {
    Comparison c;
    c.label = reference.labels[k];
    const Eigen::Index col = ours.column(c.label);
    double se = 0.0, sr = 0.0;
    for (Eigen::Index f = 0; f < reference.rows(); ++f) {
      const double d = ours.generalized_forces(f, col) - reference.values(f, static_cast<Eigen::Index>(k));
      se += d * d;
      sr += reference.values(f, static_cast<Eigen::Index>(k)) * reference.values(f, static_cast<Eigen::Index>(k));
      c.max_difference = std::max(c.max_difference, std::abs(d));
    }
    c.rms_difference = std::sqrt(se / static_cast<double>(reference.rows()));
    c.rms_reference = std::sqrt(sr / static_cast<double>(reference.rows()));
    std::snprintf(line, sizeof line, "  %-26s %12.3e %12.3e %12.4f\n", c.label.c_str(), c.rms_difference, c.max_difference,
                  c.rms_reference);
    table << line;
    out.push_back(c);
  }
  std::printf("%s", table.str().c_str());
  return out;
}

/// The frames of the reference must be ours: same count, same times (printed with 8 decimals).
void check_same_frames(const trial::InverseDynamicsResult& ours, const io::Table& reference) {
  REQUIRE(ours.num_frames() == reference.rows());
  for (Eigen::Index f = 0; f < reference.rows(); ++f)
    CHECK(ours.times[static_cast<std::size_t>(f)] == Approx(reference.time[static_cast<std::size_t>(f)]).margin(1e-8));
  const std::set<std::string> ours_labels(ours.labels.begin(), ours.labels.end());
  const std::set<std::string> reference_labels(reference.labels.begin(), reference.labels.end());
  CHECK(ours_labels == reference_labels);
}

/// A pendulum: a rod on a pin about ground Z at `kPivot`, mass centre kLength below the pivot.
constexpr double kMass = 2.0, kLength = 0.5, kIzz = 0.03;
const Eigen::Vector3d kPivot(0.1, 1.2, -0.3);

Model<double> pendulum(bool locked = false) {
  ModelBuilder<double> builder("pendulum");
  builder.add_body("rod", "ground", Joint<double>::pin("pivot", "theta"),
                   MassProperties<double>::from_moments(kMass, Eigen::Vector3d(0, -kLength, 0), 0.01, 0.02, kIzz),
                   Transform<double>(Eigen::Matrix3d::Identity(), kPivot));
  builder.coordinate("theta").locked = locked;
  return builder.build();
}

/// The pendulum's τ by hand: (I_zz + m L²) θ̈ + m g L sin θ − [(p − pivot) × F + T]_z (no velocity
/// term for a single pin).
double pendulum_tau(double theta, double theta_ddot, const std::vector<ExternalWrench<double>>& wrenches) {
  double tau = (kIzz + kMass * kLength * kLength) * theta_ddot + kMass * 9.80665 * kLength * std::sin(theta);
  for (const ExternalWrench<double>& w : wrenches) tau -= ((w.p_GoP_G - kPivot).cross(w.force_G) + w.torque_G).z();
  return tau;
}

// Small ExternalLoads and GRF files for the error tests. The <ExternalForce> starts on line 4.
std::string loads_xml(const std::string& body, const std::string& force_frame = "ground",
                      const std::string& point_frame = "ground", const std::string& force_id = "ground_force_v",
                      const std::string& datafile = "grf.mot", bool with_point = true) {
  return "<?xml version=\"1.0\" encoding=\"UTF-8\" ?>\n"
         "<OpenSimDocument Version=\"40000\">\n"
         "  <ExternalLoads name=\"loads\"><objects>\n"
         "    <ExternalForce name=\"right\">\n"
         "      <applied_to_body>" + body + "</applied_to_body>\n"
         "      <force_expressed_in_body>" + force_frame + "</force_expressed_in_body>\n"
         "      <point_expressed_in_body>" + point_frame + "</point_expressed_in_body>\n"
         "      <force_identifier>" + force_id + "</force_identifier>\n" +
         (with_point ? "      <point_identifier>ground_force_p</point_identifier>\n" : "") +
         "      <torque_identifier>ground_torque_</torque_identifier>\n"
         "    </ExternalForce>\n"
         "  </objects><groups/>\n"
         "  <datafile>" + datafile + "</datafile>\n"
         "  </ExternalLoads>\n"
         "</OpenSimDocument>\n";
}

/// Five rows at 0, 0.1, …, 0.4 s; every column is a straight line in time, so every interpolation
/// reproduces it exactly: column j (1-based) = j + 10 j t.
std::string grf_mot(const std::string& bad_cell = "") {
  std::string out = "grf\nversion=1\nnRows=5\nnColumns=10\ninDegrees=no\nendheader\n"
                    "time\tground_force_vx\tground_force_vy\tground_force_vz\tground_force_px\tground_force_py\t"
                    "ground_force_pz\tground_torque_x\tground_torque_y\tground_torque_z\n";
  for (int r = 0; r < 5; ++r) {
    const double t = 0.1 * r;
    std::ostringstream row;
    row << t;
    for (int j = 1; j <= 9; ++j) {
      if (r == 2 && j == 5 && !bad_cell.empty())
        row << '\t' << bad_cell;
      else
        row << '\t' << (j + 10.0 * j * t);
    }
    out += row.str() + "\n";
  }
  return out;
}

}  // namespace

// ---------------------------------------------------------------------------------------------------
// Closed forms.

TEST_CASE("inverse dynamics of a pendulum under an external force and torque equals the hand-derived value") {
  const Model<double> model = pendulum();
  Data<double> data(model);
  const double theta = 0.7, theta_dot = 1.3, theta_ddot = -2.1;
  const Eigen::VectorXd q = Eigen::VectorXd::Constant(1, theta);
  const Eigen::VectorXd u = Eigen::VectorXd::Constant(1, theta_dot);
  const Eigen::VectorXd qdd = Eigen::VectorXd::Constant(1, theta_ddot);

  ExternalWrench<double> w;
  w.body = 1;
  w.force_G = Eigen::Vector3d(3.0, -4.0, 5.0);
  w.p_GoP_G = kPivot + Eigen::Vector3d(0.2, -0.9, 0.05);
  w.torque_G = Eigen::Vector3d(0.4, -0.6, 0.8);

  // Hand-derived: I_O = 0.03 + 2·0.25 = 0.53 kg·m²; gravity 2·9.80665·0.5·sin 0.7; the force's moment
  // about the pivot, z = 0.2·(−4) − (−0.9)·3 = 1.9; the torque's z 0.8.
  const double expected = 0.53 * -2.1 + 2.0 * 9.80665 * 0.5 * std::sin(0.7) - (1.9 + 0.8);
  CHECK(pendulum_tau(theta, theta_ddot, {w}) == Approx(expected).epsilon(1e-14));
  const double tau = inverse_dynamics(model, data, q, u, qdd, std::vector<ExternalWrench<double>>{w})(0);
  CHECK(tau == Approx(expected).epsilon(1e-13));
  // No external loads: plain RNEA.
  CHECK(inverse_dynamics(model, data, q, u, qdd, {})(0) == Approx(expected + 2.7).epsilon(1e-13));

  // Only the component along the pin axis matters, and the point enters through (p − pivot) × F:
  // moving the point along F changes nothing.
  ExternalWrench<double> slid = w;
  slid.p_GoP_G += 0.37 * w.force_G;
  CHECK(inverse_dynamics(model, data, q, u, qdd, std::vector<ExternalWrench<double>>{slid})(0) ==
        Approx(expected).epsilon(1e-13));
}

TEST_CASE("inverse dynamics of a free body under a known external force equals Newton-Euler by hand") {
  // A free body (rotations X-Y-Z, then translations along ground X, Y, Z), mass centre at the body
  // origin. At zero angles and u = 0 the rotation columns are the ground axes about the body origin,
  // so τ_rot = I α − ((p − o) × F + T) and τ_trans = m (a − g) − F.
  ModelBuilder<double> builder("free body");
  const Eigen::Vector3d I_diag(0.1, 0.2, 0.3);
  builder.add_body("block", "ground", Joint<double>::free("free", {"rx", "ry", "rz", "tx", "ty", "tz"}),
                   MassProperties<double>::from_moments(3.0, Eigen::Vector3d::Zero(), I_diag(0), I_diag(1), I_diag(2)));
  const Model<double> model = builder.build();
  Data<double> data(model);
  Eigen::VectorXd q(6), u = Eigen::VectorXd::Zero(6), qdd(6);
  q << 0, 0, 0, 0.3, 1.0, -0.2;
  qdd << 0.5, -1.0, 2.0, 0.7, -0.4, 1.1;
  ExternalWrench<double> w;
  w.body = 1;
  w.force_G = Eigen::Vector3d(10.0, 20.0, -5.0);
  w.p_GoP_G = q.tail<3>() + Eigen::Vector3d(0.1, -0.05, 0.2);
  w.torque_G = Eigen::Vector3d(1.0, 2.0, 3.0);
  const Eigen::VectorXd tau = inverse_dynamics(model, data, q, u, qdd, std::vector<ExternalWrench<double>>{w});

  const Eigen::Vector3d r(0.1, -0.05, 0.2);
  const Eigen::Vector3d moment = r.cross(w.force_G) + w.torque_G;  // (−3.75, 2.5, 3.5) + T
  Eigen::VectorXd expected(6);
  expected.head<3>() = I_diag.cwiseProduct(qdd.head<3>()) - moment;
  expected.tail<3>() = 3.0 * (qdd.tail<3>() - Eigen::Vector3d(0, -9.80665, 0)) - w.force_G;
  CHECK((tau - expected).cwiseAbs().maxCoeff() < 1e-12);
  CHECK(expected(0) == Approx(0.05 - (-3.75 + 1.0)));  // the hand sums, written out for x and ty
  CHECK(expected(4) == Approx(3.0 * (-0.4 + 9.80665) - 20.0));

  // Without a point the force acts at the body origin.
  ExternalWrench<double> at_origin = w;
  at_origin.at_body_origin = true;
  at_origin.p_GoP_G = Eigen::Vector3d(99, 99, 99);  // ignored
  ExternalWrench<double> explicit_origin = w;
  explicit_origin.p_GoP_G = q.tail<3>();
  const Eigen::VectorXd a = inverse_dynamics(model, data, q, u, qdd, std::vector<ExternalWrench<double>>{at_origin});
  const Eigen::VectorXd b = inverse_dynamics(model, data, q, u, qdd, std::vector<ExternalWrench<double>>{explicit_origin});
  CHECK((a - b).cwiseAbs().maxCoeff() < 1e-13);
  CHECK(a(0) == Approx(0.05 - 1.0));
}

TEST_CASE("run_inverse_dynamics on a pendulum trial reproduces the closed form, and reports a locked coordinate") {
  // θ(t) = 0.2 + 0.5 t − 0.8 t²: a quadratic, which the natural quintic spline reproduces exactly (it
  // reproduces every polynomial of degree ≤ 2), so θ̇ and θ̈ = −1.6 are exact.
  io::Table table;
  table.name = "pendulum";
  table.labels = {"theta"};
  table.in_degrees = false;
  const int rows = 21;
  table.values.resize(rows, 1);
  for (int r = 0; r < rows; ++r) {
    const double t = 0.05 * r;
    table.time.push_back(t);
    table.values(r, 0) = 0.2 + 0.5 * t - 0.8 * t * t;
  }
  trial::InverseDynamicsOptions options;
  options.time_begin = 0.2;
  options.time_end = 0.8;
  const trial::InverseDynamicsResult result = trial::run_inverse_dynamics(pendulum(true), table, options);
  REQUIRE(result.num_frames() == 13);  // rows 0.20, 0.25, …, 0.80
  CHECK(result.times.front() == Approx(0.2));
  CHECK(result.times.back() == Approx(0.8));
  CHECK(result.labels == std::vector<std::string>{"theta_moment"});
  CHECK(result.kinematics_source == trial::KinematicsSource::Splines);
  CHECK(result.ground_reactions == "none");
  for (Eigen::Index f = 0; f < result.num_frames(); ++f) {
    const double t = result.times[static_cast<std::size_t>(f)];
    const double theta = 0.2 + 0.5 * t - 0.8 * t * t;
    CHECK(result.u(f, 0) == Approx(0.5 - 1.6 * t).margin(1e-9));
    CHECK(result.udot(f, 0) == Approx(-1.6).margin(1e-7));
    CHECK(result.generalized_forces(f, 0) == Approx(pendulum_tau(theta, -1.6, {})).margin(1e-7));
  }
  bool locked_reported = false;
  for (const std::string& w : result.warnings) locked_reported = locked_reported || (w.find("'theta' is locked") != std::string::npos);
  CHECK(locked_reported);
}

// ---------------------------------------------------------------------------------------------------
// One frame on the real models: Jᵀw against the explicit Jacobian, against M q̈ − G − V − Jᵀw, and
// back through ABA.

TEST_CASE("one frame of gait2392 under two foot wrenches: Jᵀw, M q̈ − G − V − Jᵀw and ABA agree") {
  const Model<double>& model = gait2392();
  Data<double> data(model);
  std::mt19937 rng(20240611);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const int n = model.nq();
  for (int trial = 0; trial < 5; ++trial) {
    Eigen::VectorXd q(n), u(n), tau_in(n);
    for (int i = 0; i < n; ++i) {
      const bool rotational = model.coordinate(i).kind == CoordinateKind::Rotational;
      q(i) = model.coordinate(i).default_value + (rotational ? 0.4 : 0.1) * unit(rng);
      u(i) = 1.5 * unit(rng);
      tau_in(i) = 20.0 * unit(rng);
    }
    forward_kinematics(model, data, q, u);
    std::vector<ExternalWrench<double>> wrenches(2);
    const int feet[2] = {model.body_index("calcn_r"), model.body_index("calcn_l")};
    for (int k = 0; k < 2; ++k) {
      wrenches[k].body = feet[k];
      // Braced lists are evaluated left to right (function arguments are not): the draws are ordered.
      const double d[8] = {unit(rng), unit(rng), unit(rng), unit(rng), unit(rng), unit(rng), unit(rng), unit(rng)};
      wrenches[k].force_G = Eigen::Vector3d(60.0 * d[0], 700.0 + 50.0 * d[1], 30.0 * d[2]);
      wrenches[k].p_GoP_G = data.X_GB[static_cast<std::size_t>(feet[k])].p + Eigen::Vector3d(0.1 * d[3], -0.03, 0.05 * d[4]);
      wrenches[k].torque_G = Eigen::Vector3d(0.5 * d[5], 8.0 * d[6], 0.5 * d[7]);
    }
    Eigen::VectorXd JTw = Eigen::VectorXd::Zero(n), JTw_explicit = Eigen::VectorXd::Zero(n);
    for (const ExternalWrench<double>& w : wrenches) {
      add_external_generalized_force(model, data, w, JTw);
      JTw_explicit += explicit_generalized_force(model, data, w);
    }
    // Both are sums of the same products in another order: rounding of N·m-sized terms.
    CHECK((JTw - JTw_explicit).cwiseAbs().maxCoeff() < 1e-11 * (1.0 + JTw.cwiseAbs().maxCoeff()));

    // q̈ from ABA under τ_in plus the wrenches; inverse dynamics must give τ_in back. The tolerance is
    // 1e-10 relative to the largest generalized force involved (ABA and RNEA each round at ~1e-15 of
    // it, amplified by the conditioning of M: light toes and talus give q̈ of order 1e4).
    const Eigen::VectorXd qdd = aba(model, data, q, u, tau_in + JTw);
    const Eigen::VectorXd tau = inverse_dynamics(model, data, q, u, qdd, wrenches);
    const double scale = 1.0 + (tau_in + JTw).cwiseAbs().maxCoeff();
    CHECK((tau - tau_in).cwiseAbs().maxCoeff() < 1e-10 * scale);

    // M q̈ − G − V − Jᵀw from CRBA and the bias forces.
    const Eigen::MatrixXd M = crba(model, data, q);
    const Eigen::VectorXd G = gravity_force(model, data, q);
    const Eigen::VectorXd V = velocity_force(model, data, q, u);
    forward_kinematics(model, data, q, u);
    const Eigen::VectorXd reference = M * qdd - G - V - JTw_explicit;
    CHECK((inverse_dynamics(model, data, q, u, qdd, wrenches) - reference).cwiseAbs().maxCoeff() <
          1e-10 * (1.0 + reference.cwiseAbs().maxCoeff() + (M * qdd).cwiseAbs().maxCoeff()));
  }
}

// ---------------------------------------------------------------------------------------------------
// Ground reactions.

TEST_CASE("ground reactions of the gait2392 walk: bodies, samples, interpolations and stance phases") {
  const Model<double>& model = gait2392();
  const std::string xml = data_path("walking_gait2392_subject01/subject01_walk1_grf.xml");
  const io::Table data = io::read_storage(data_path("walking_gait2392_subject01/subject01_walk1_grf.mot"));
  const trial::GroundReactions opensim = trial::GroundReactions::read(xml, model);
  REQUIRE(opensim.size() == 2);
  // subject01_walk1_grf.xml: ExternalForce_1 on calcn_r (ground_force_*), ExternalForce_2 on calcn_l (1_ground_force_*).
  CHECK(opensim.sources()[0].name == "ExternalForce_1");
  CHECK(opensim.sources()[0].body == model.body_index("calcn_r"));
  CHECK(opensim.sources()[1].body == model.body_index("calcn_l"));
  CHECK(opensim.sources()[0].has_point());
  CHECK(opensim.sources()[0].has_torque());
  CHECK(opensim.disabled().empty());
  // PROVENANCE.md: 600 Hz, 0–2.5 s, 1501 rows.
  CHECK(opensim.first_time() == 0.0);
  CHECK(opensim.last_time() == Approx(2.5));
  CHECK(data.rows() == 1501);
  CHECK(opensim.interpolation() == GrfInterpolation::OpenSim);

  // At the first row, the file's values (head of subject01_walk1_grf.mot).
  const ExternalWrench<double> right0 = opensim.wrench(0, 0.0);
  CHECK(right0.force_G.isApprox(Eigen::Vector3d(101.5119767, 745.4661142, -47.44870554), 1e-12));
  CHECK(right0.p_GoP_G.isApprox(Eigen::Vector3d(0.37898285, -0.0075, 0.12774652), 1e-12));
  CHECK(right0.torque_G.isApprox(Eigen::Vector3d(0, 13.53783445, 0), 1e-12));
  CHECK_FALSE(right0.at_body_origin);

  trial::GroundReactionOptions linear_options, cubic_options;
  linear_options.interpolation = GrfInterpolation::Linear;
  cubic_options.interpolation = GrfInterpolation::NaturalCubic;
  const trial::GroundReactions linear = trial::GroundReactions::read(xml, model, linear_options);
  const trial::GroundReactions cubic = trial::GroundReactions::read(xml, model, cubic_options);
  const Eigen::Index vy = data.column("ground_force_vy"), left_vy = data.column("1_ground_force_vy");
  const Eigen::Index left_px = data.column("1_ground_force_px"), left_ty = data.column("1_ground_torque_y");
  for (const Eigen::Index r : {Eigen::Index(1), Eigen::Index(600), Eigen::Index(1234), Eigen::Index(1500)}) {
    const double t = data.time[static_cast<std::size_t>(r)];
    for (const trial::GroundReactions* g : {&opensim, &linear, &cubic}) {
      // Every interpolant passes through the samples.
      const std::vector<ExternalWrench<double>> w = g->at(t);
      CHECK(w[0].force_G.y() == Approx(data.values(r, vy)).margin(1e-9));
      CHECK(w[1].force_G.y() == Approx(data.values(r, left_vy)).margin(1e-9));
      CHECK(w[1].p_GoP_G.x() == Approx(data.values(r, left_px)).margin(1e-12));
      CHECK(w[1].torque_G.y() == Approx(data.values(r, left_ty)).margin(1e-9));
    }
    // Between samples: linear is the mean of the neighbours; OpenSim's GCV spline and the natural
    // cubic spline are the same spline.
    const double t_previous = data.time[static_cast<std::size_t>(r - 1)];
    const double mid = 0.5 * (t + t_previous);
    CHECK(linear.wrench(0, mid).force_G.y() == Approx(0.5 * (data.values(r, vy) + data.values(r - 1, vy))).margin(1e-9));
    const ExternalWrench<double> a = opensim.wrench(1, mid), b = cubic.wrench(1, mid);
    CHECK((a.force_G - b.force_G).norm() < 1e-8);
    CHECK((a.p_GoP_G - b.p_GoP_G).norm() < 1e-11);
    CHECK((a.torque_G - b.torque_G).norm() < 1e-9);
  }

  // PROVENANCE.md: right stance 0.618–1.410 s, left stance 1.247–2.018 s; peak vGRF ~810 N.
  const std::vector<ExternalWrench<double>> at_1 = opensim.at(1.0);
  CHECK(at_1[0].force_G.y() > 300.0);
  CHECK(std::abs(at_1[1].force_G.y()) < 5.0);
  const std::vector<ExternalWrench<double>> at_17 = opensim.at(1.7);
  CHECK(std::abs(at_17[0].force_G.y()) < 5.0);
  CHECK(at_17[1].force_G.y() > 300.0);
  double peak = 0.0;
  for (double t = 1.247; t < 2.018; t += 0.001) peak = std::max(peak, opensim.wrench(1, t).force_G.y());
  CHECK(peak == Approx(810.0).epsilon(0.01));
}

TEST_CASE("ground reactions reproduce straight-line data exactly, and a force without a point acts at the body origin") {
  const std::filesystem::path dir = scratch_dir("lines");
  write_file(dir / "grf.mot", grf_mot());
  write_file(dir / "loads.xml", loads_xml("calcn_r"));
  write_file(dir / "no_point.xml", loads_xml("calcn_r", "ground", "ground", "ground_force_v", "grf.mot", false));
  const Model<double>& model = gait10dof();
  for (const GrfInterpolation how : {GrfInterpolation::Linear, GrfInterpolation::NaturalCubic, GrfInterpolation::OpenSim}) {
    INFO(trial::to_string(how));
    trial::GroundReactionOptions options;
    options.interpolation = how;
    const trial::GroundReactions g = trial::GroundReactions::read((dir / "loads.xml").string(), model, options);
    for (const double t : {0.0, 0.05, 0.137, 0.3, 0.4}) {
      const ExternalWrench<double> w = g.wrench(0, t);
      CHECK(w.body == model.body_index("calcn_r"));
      for (int axis = 0; axis < 3; ++axis) {
        const auto line = [t](int column) { return column + 10.0 * column * t; };
        CHECK(w.force_G(axis) == Approx(line(1 + axis)).margin(1e-11));
        CHECK(w.p_GoP_G(axis) == Approx(line(4 + axis)).margin(1e-11));
        CHECK(w.torque_G(axis) == Approx(line(7 + axis)).margin(1e-11));
      }
    }
    const trial::GroundReactions no_point = trial::GroundReactions::read((dir / "no_point.xml").string(), model, options);
    CHECK(no_point.wrench(0, 0.2).at_body_origin);
    CHECK_FALSE(no_point.sources()[0].has_point());
  }
  // Within the extrapolation limit the line is continued.
  trial::GroundReactionOptions lenient;
  lenient.extrapolation_limit = 1e-3;
  const trial::GroundReactions g = trial::GroundReactions::read((dir / "loads.xml").string(), model, lenient);
  CHECK(g.wrench(0, -5e-4).force_G.x() == Approx(1.0 - 10.0 * 5e-4).margin(1e-10));
  CHECK(g.wrench(0, 0.4 + 5e-4).force_G.x() == Approx(1.0 + 10.0 * (0.4 + 5e-4)).margin(1e-10));
  check_throws<io::FileError>([&] { g.wrench(0, -2e-3); }, {"grf.mot", "[0, 0.4]", "extrapolation limit"});
  std::filesystem::remove_all(dir);
}

// ---------------------------------------------------------------------------------------------------
// OpenSim's own inverse dynamics.

TEST_CASE("inverse dynamics of the gait10dof18musc walk matches OpenSim's subject01_walk_ID.sto") {
  const std::string folder = data_path("walking_gait10dof18musc_subject01/");
  // The settings are those of walk_Setup_ID.xml, read here; its paths point into the repository's
  // folder layout, flattened in data/ (PROVENANCE.md), so only the file names are kept.
  pugi::xml_document setup;
  REQUIRE(setup.load_file((folder + "walk_Setup_ID.xml").c_str()));
  const pugi::xml_node tool = setup.child("OpenSimDocument").child("InverseDynamicsTool");
  const auto file_name = [&](const char* element) {
    return std::filesystem::path(tool.child_value(element)).filename().string();
  };
  std::istringstream range(tool.child_value("time_range"));
  trial::InverseDynamicsOptions options;
  range >> options.time_begin >> options.time_end;
  options.lowpass_cutoff_hz = std::stod(tool.child_value("lowpass_cutoff_frequency_for_coordinates"));
  options.external_loads_file = folder + file_name("external_loads_file");
  REQUIRE(options.time_begin == 0.0);
  REQUIRE(options.time_end == 2.5);
  REQUIRE(options.lowpass_cutoff_hz == 6.0);
  REQUIRE(file_name("model_file") == "subject01.osim");
  const io::Table ik = io::read_storage(folder + file_name("coordinates_file"));
  const io::Table reference = io::read_storage(folder + file_name("output_gen_force_file"));

  const trial::InverseDynamicsResult result = trial::run_inverse_dynamics(gait10dof(), ik, options);
  INFO(result.kinematics);
  // OpenSim's frames: the padded, resampled grid from −2.5 s in steps of 0.01666666 s; its first
  // frame is the last grid time ≤ 0 (−5e-7 s), 151 frames (nRows of the reference).
  check_same_frames(result, reference);
  CHECK(reference.rows() == 151);
  CHECK(result.times.front() < 0.0);
  CHECK(result.frames_outside_coordinates == 1);
  CHECK(result.grf_interpolation == GrfInterpolation::OpenSim);
  CHECK(result.lowpass_cutoff_hz == 6.0);

  // Tolerance: OpenSim's output differs from ours by at most 1e-4 N·m or N (RMS ≤ 7e-5), the size of
  // the rounding in the files (the IK file prints 8 decimals of degrees, the GRF file 7–8 significant
  // digits, the models 17). 1e-3 is ten times that and 1e-4 of the smallest RMS moment (14 N·m): a
  // modelling difference — an inertia, a frame, a filter or spline step, a GRF point — shows at 1e-2
  // or more (see the gait2392 test, where only the inertias differ).
  for (const Comparison& c : compare(result, reference, "gait10dof18musc subject01 walk, 6 Hz, 0-2.5 s")) {
    INFO(c.label);
    CHECK(c.rms_difference < 1e-3);
    CHECK(c.max_difference < 2e-3);
  }
}

TEST_CASE("inverse dynamics of the gait2392 walk matches OpenSim's InverseDynamicsOutput.sto") {
  const std::string folder = data_path("walking_gait2392_subject01/");
  // PROVENANCE.md: subject01_Setup_InverseDynamics.xml (not bundled) used subject01_simbody.osim,
  // subject01_walk1_ik.mot, subject01_walk1_grf.xml and a 6 Hz low-pass; the output covers 0.4–1.6 s.
  trial::InverseDynamicsOptions options;
  options.time_begin = 0.4;
  options.time_end = 1.6;
  options.lowpass_cutoff_hz = 6.0;
  options.external_loads_file = folder + "subject01_walk1_grf.xml";
  const io::Table ik = io::read_storage(folder + "subject01_walk1_ik.mot");
  const io::Table reference = io::read_storage(folder + "InverseDynamicsOutput.sto");
  const io::OsimModel& subject = osim("walking_gait2392_subject01/subject01_simbody.osim");

  // Neither model has locked coordinates or couplers, so OpenSim's handling of them plays no part.
  CHECK(subject.couplers.empty());
  CHECK(osim("walking_gait10dof18musc_subject01/subject01.osim").couplers.empty());
  for (const Coordinate<double>& c : subject.model.coordinates()) CHECK_FALSE(c.locked);
  for (const Coordinate<double>& c : gait10dof().coordinates()) CHECK_FALSE(c.locked);

  const trial::InverseDynamicsResult as_is = trial::run_inverse_dynamics(subject.model, ik, options);
  // The reference frames start in the padding: 7 frames before the IK's first row at 0.5 s.
  check_same_frames(as_is, reference);
  CHECK(reference.rows() == 73);
  CHECK(as_is.frames_outside_coordinates == 7);
  const std::vector<Comparison> direct = compare(as_is, reference, "gait2392 subject01 walk1 with subject01_simbody.osim as bundled");

  for (const Comparison& c : direct) {
    INFO(c.label);
    if (c.label.find("_force") != std::string::npos) {
      // The translational columns agree to rounding, as in the gait10dof18musc test.
      CHECK(c.rms_difference < 1e-3);
      CHECK(c.max_difference < 2e-3);
    } else {
      // The rotational ones differ by up to 1.5 N·m, under 15 % of each moment's RMS (lumbar_rotation:
      // 12 %) and under 1 N·m RMS; the cause is below.
      CHECK(c.rms_difference < 0.15 * c.rms_reference + 1e-3);
      CHECK(c.rms_difference < 1.0);
    }
  }

  // The difference is in the bodies' rotational inertias alone: τ is linear in them, and a
  // least-squares fit of the 36 principal moments (3 per body) to the 73 × 23 differences removes it
  // down to rounding. Inertias do not enter the whole body's net force, which is why the translational
  // columns agree already.
  const Eigen::MatrixXd A = inertia_sensitivity(subject.model, as_is, reference.labels);
  const Eigen::Index n_labels = static_cast<Eigen::Index>(reference.labels.size());
  Eigen::VectorXd difference(A.rows());
  for (Eigen::Index f = 0; f < reference.rows(); ++f)
    for (Eigen::Index j = 0; j < n_labels; ++j)
      difference(f * n_labels + j) = reference.values(f, j) - as_is.generalized_forces(f, as_is.column(reference.labels[static_cast<std::size_t>(j)]));
  const Eigen::VectorXd delta = A.colPivHouseholderQr().solve(difference);
  const Eigen::VectorXd residual = difference - A * delta;
  std::printf("\ngait2392: after fitting the principal moments of inertia, ours - OpenSim\n");
  for (Eigen::Index j = 0; j < n_labels; ++j) {
    double se = 0.0;
    for (Eigen::Index f = 0; f < reference.rows(); ++f) se += residual(f * n_labels + j) * residual(f * n_labels + j);
    const double rms = std::sqrt(se / static_cast<double>(reference.rows()));
    std::printf("  %-26s RMS %10.3e\n", reference.labels[static_cast<std::size_t>(j)].c_str(), rms);
    INFO(reference.labels[static_cast<std::size_t>(j)]);
    CHECK(rms < 1e-3);  // the tolerance of the gait10dof18musc test
  }

  // The fitted inertias are those of the generic gait2392 model (the segments of gait10dof18musc.osim)
  // scaled by the subject's mass ratio only — what earlier versions of OpenSim's ScaleTool did — where
  // the bundled subject01_simbody.osim has them scaled by segment size too: OpenSim's reference was
  // computed with another scaling of the same model. Checked where the walk determines them well
  // (the bodies with large inertias, and the feet, which carry the GRF); the femur's and tibia's
  // moments other than Izz are poorly determined by 73 frames of walking. The toes' Izz fits
  // 0.000966 = 0.001 × mass ratio: the generic toes OpenSim scaled had Izz = 0.001, where
  // gait10dof18musc.osim's have 0.0001 (0.001 breaks the triangle inequality with 0.0001 and 0.0002).
  const Model<double>& generic = osim("walking_gait10dof18musc_subject01/gait10dof18musc.osim").model;
  std::printf("\ngait2392 principal moments of inertia (kg m^2): bundled, fitted to OpenSim's output, generic x mass ratio\n");
  const std::map<std::string, std::vector<int>> well_determined = {
      {"pelvis", {0, 1, 2}},  {"torso", {0, 1, 2}},   {"calcn_r", {0, 1, 2}}, {"calcn_l", {0, 1, 2}},
      {"talus_r", {0, 1, 2}}, {"talus_l", {0, 1, 2}}, {"toes_r", {0, 1}},     {"toes_l", {0, 1}},
      {"femur_r", {2}},       {"femur_l", {2}}};
  for (int b = 1; b < subject.model.num_bodies(); ++b) {
    const Body<double>& body = subject.model.body(b);
    const Body<double>& g = generic.body(generic.body_index(body.name));
    for (int k = 0; k < 3; ++k) {
      const double bundled = body.I_Bcm_B(k, k), fitted = bundled + delta(3 * (b - 1) + k);
      const double mass_scaled = g.I_Bcm_B(k, k) * body.mass / g.mass;
      std::printf("  %-8s I%c%c %12.6f %12.6f %12.6f\n", body.name.c_str(), "xyz"[k], "xyz"[k], bundled, fitted, mass_scaled);
      const auto it = well_determined.find(body.name);
      if (it != well_determined.end() && std::find(it->second.begin(), it->second.end(), k) != it->second.end()) {
        INFO(body.name << " I" << "xyz"[k] << "xyz"[k]);
        CHECK(fitted == Approx(mass_scaled).epsilon(0.01));
        CHECK(std::abs(bundled - mass_scaled) > 0.04 * mass_scaled);  // and the bundled one is not it
      }
    }
  }
}

// ---------------------------------------------------------------------------------------------------
// u and u̇ from tables; output as a storage file.

TEST_CASE("inverse dynamics from q, u, u̇ tables equals the spline driver at the same kinematics, in degrees") {
  const std::string folder = data_path("walking_gait10dof18musc_subject01/");
  trial::InverseDynamicsOptions options;
  options.lowpass_cutoff_hz = 6.0;
  options.time_begin = 0.5;
  options.time_end = 1.5;
  options.external_loads_file = folder + "subject01_walk_grf.xml";
  const Model<double>& model = gait10dof();
  const trial::InverseDynamicsResult splines = trial::run_inverse_dynamics(model, io::read_storage(folder + "subject01_walk_IK.mot"), options);
  REQUIRE(splines.num_frames() == 61);

  // Write the spline kinematics as three files in degrees (rotational coordinates only), as CMC does,
  // and read them back.
  const std::filesystem::path dir = scratch_dir("tables");
  const char* names[3] = {"q.sto", "u.sto", "udot.sto"};
  const Eigen::MatrixXd* blocks[3] = {&splines.q, &splines.u, &splines.udot};
  for (int k = 0; k < 3; ++k) {
    io::Table t;
    t.name = names[k];
    t.labels = splines.coordinates;
    t.time = splines.times;
    t.values = *blocks[k];
    for (int i = 0; i < model.nq(); ++i)
      if (model.coordinate(i).kind == CoordinateKind::Rotational) t.values.col(i) /= kDegree;
    t.in_degrees = true;
    io::write_storage((dir / names[k]).string(), t);
  }
  const io::Table q = io::read_storage((dir / "q.sto").string());
  const io::Table u = io::read_storage((dir / "u.sto").string());
  const io::Table udot = io::read_storage((dir / "udot.sto").string());
  trial::InverseDynamicsOptions table_options = options;
  table_options.time_begin = -1.0;
  table_options.time_end = 10.0;
  const trial::InverseDynamicsResult tables = trial::run_inverse_dynamics(model, q, u, udot, table_options);
  CHECK(tables.kinematics_source == trial::KinematicsSource::Tables);
  REQUIRE(tables.num_frames() == splines.num_frames());
  // write_storage prints max_digits10 digits: only the degree round trip rounds.
  CHECK((tables.q - splines.q).cwiseAbs().maxCoeff() < 1e-13);
  CHECK((tables.udot - splines.udot).cwiseAbs().maxCoeff() < 1e-10);
  CHECK((tables.generalized_forces - splines.generalized_forces).cwiseAbs().maxCoeff() < 1e-9);

  // Misaligned tables are rejected, naming the file.
  io::Table shifted = u;
  shifted.time[10] += 1e-4;
  check_throws<io::FileError>([&] { trial::run_inverse_dynamics(model, q, shifted, udot, table_options); },
                              {"u.sto", "row 11", "q.sto"});
  io::Table shorter = udot;
  shorter.time.pop_back();
  shorter.values.conservativeResize(shorter.values.rows() - 1, Eigen::NoChange);
  check_throws<io::FileError>([&] { trial::run_inverse_dynamics(model, q, u, shorter, table_options); },
                              {"udot.sto", "60 rows", "61"});
  std::filesystem::remove_all(dir);
}

TEST_CASE("CMC kinematics tables of gait2392 (wrong inDegrees headers) are read as degrees, u and u̇ as given") {
  const std::string folder = data_path("walking_gait2392_subject01/");
  const io::Table q = io::read_storage(folder + "subject01_walk1_Kinematics_q.sto");
  const io::Table u = io::read_storage(folder + "subject01_walk1_Kinematics_u.sto");
  const io::Table udot = io::read_storage(folder + "subject01_walk1_Kinematics_dudt.sto");
  trial::InverseDynamicsOptions options;
  options.angle_units = io::AngleUnits::Degrees;  // PROVENANCE.md: the headers say inDegrees=no, the values are degrees
  options.external_loads_file = folder + "subject01_walk1_grf.xml";
  options.time_begin = 0.6;
  options.time_end = 1.9;
  const Model<double>& model = gait2392();
  const trial::InverseDynamicsResult result = trial::run_inverse_dynamics(model, q, u, udot, options);
  // CMC writes 1 kHz rows: 0.600 … 1.900.
  REQUIRE(result.num_frames() == 1301);
  CHECK(result.times.front() == Approx(0.6));
  CHECK(result.times.back() == Approx(1.9));
  // The first data rows of the files (0.53 s), through the tables: a conversion only of rotations.
  const trial::InverseDynamicsResult first = [&] {
    trial::InverseDynamicsOptions o = options;
    o.time_begin = o.time_end = 0.53;
    return trial::run_inverse_dynamics(model, q, u, udot, o);
  }();
  REQUIRE(first.num_frames() == 1);
  const Eigen::Index tilt = first.column("pelvis_tilt"), tx = first.column("pelvis_tx");
  CHECK(first.q(0, tilt) == Approx(4.63337035 * kDegree).epsilon(1e-12));
  CHECK(first.q(0, tx) == Approx(0.58746651).epsilon(1e-12));
  CHECK(first.u(0, tilt) == Approx(-7.15426501 * kDegree).epsilon(1e-12));
  CHECK(first.u(0, tx) == Approx(-0.05183383).epsilon(1e-12));
  CHECK(first.udot(0, tilt) == Approx(-81.35716363 * kDegree).epsilon(1e-12));
  // u is the derivative of q in the same units, coordinate by coordinate: central differences over
  // 2 ms, compared in RMS over the trial. CMC's ankle, subtalar and mtp angles oscillate at ~50 Hz,
  // which 2 ms differences follow only roughly (RMS mismatch up to 9 % there, under 1 % for most
  // coordinates); a column mapped to the wrong coordinate, or speeds left in degrees (57×), fail by
  // far more.
  for (int i = 0; i < model.nq(); ++i) {
    double se = 0.0, su = 0.0;
    for (Eigen::Index f = 1; f + 1 < result.num_frames(); ++f) {
      const double dt = result.times[static_cast<std::size_t>(f + 1)] - result.times[static_cast<std::size_t>(f - 1)];
      const double d = (result.q(f + 1, i) - result.q(f - 1, i)) / dt - result.u(f, i);
      se += d * d;
      su += result.u(f, i) * result.u(f, i);
    }
    INFO(model.coordinate(i).name << ": RMS |dq/dt - u| " << std::sqrt(se / static_cast<double>(result.num_frames()))
                                  << ", RMS u " << std::sqrt(su / static_cast<double>(result.num_frames())));
    CHECK(std::sqrt(se) < 0.15 * std::sqrt(su));
  }
  // The ID still sees 1-2 body weights on the feet and a finite answer.
  CHECK(result.generalized_forces.allFinite());
  CHECK(result.ground_reactions.find("subject01_walk1_grf.mot") != std::string::npos);
}

TEST_CASE("the result writes an OpenSim storage file with OpenSim's labels") {
  const std::string folder = data_path("walking_gait10dof18musc_subject01/");
  trial::InverseDynamicsOptions options;
  options.lowpass_cutoff_hz = 6.0;
  options.time_begin = 0.0;  // walk_Setup_ID.xml; without it the frames would start in the padding at −1.25 s
  options.time_end = 2.5;
  options.external_loads_file = folder + "subject01_walk_grf.xml";
  const trial::InverseDynamicsResult result = trial::run_inverse_dynamics(gait10dof(), io::read_storage(folder + "subject01_walk_IK.mot"), options);
  const std::filesystem::path dir = scratch_dir("write");
  io::write_storage((dir / "id.sto").string(), result.to_table());
  const io::Table back = io::read_storage((dir / "id.sto").string());
  const io::Table reference = io::read_storage(folder + "subject01_walk_ID.sto");
  CHECK(back.labels == reference.labels);  // same order too: the model's q order is OpenSim's here
  CHECK(back.name == "Inverse Dynamics Generalized Forces");
  CHECK(back.in_degrees == std::optional<bool>(false));
  CHECK(back.rows() == reference.rows());
  CHECK((back.values - result.generalized_forces).cwiseAbs().maxCoeff() == 0.0);
  std::filesystem::remove_all(dir);
}

// ---------------------------------------------------------------------------------------------------
// Bad input.

TEST_CASE("bad ground reaction input is rejected with the file, line and offending value") {
  const Model<double>& model = gait10dof();
  const std::filesystem::path dir = scratch_dir("bad_grf");
  write_file(dir / "grf.mot", grf_mot());
  write_file(dir / "nan.mot", grf_mot("nan"));
  const auto xml = [&](const std::string& name, const std::string& text) {
    write_file(dir / name, text);
    return (dir / name).string();
  };

  SECTION("a body the model does not have") {
    const std::string path = xml("missing_body.xml", loads_xml("calcn_x"));
    check_throws<io::FileError>([&] { trial::GroundReactions::read(path, model); }, {"missing_body.xml:4:", "calcn_x"});
  }
  SECTION("a force applied to ground") {
    const std::string path = xml("ground.xml", loads_xml("ground"));
    check_throws<io::FileError>([&] { trial::GroundReactions::read(path, model); }, {"ground.xml:4:", "applied to ground"});
  }
  SECTION("a force expressed in a body frame") {
    const std::string path = xml("body_force.xml", loads_xml("calcn_r", "calcn_r"));
    check_throws<io::FileError>([&] { trial::GroundReactions::read(path, model); },
                                {"body_force.xml:4:", "expressed in body 'calcn_r'", "only forces expressed in ground"});
  }
  SECTION("a point expressed in a body frame") {
    const std::string path = xml("body_point.xml", loads_xml("calcn_r", "ground", "toes_r"));
    check_throws<io::FileError>([&] { trial::GroundReactions::read(path, model); },
                                {"body_point.xml:4:", "point is expressed in body 'toes_r'"});
  }
  SECTION("an identifier that matches no column") {
    const std::string path = xml("identifier.xml", loads_xml("calcn_r", "ground", "ground", "force_v"));
    check_throws<io::FileError>([&] { trial::GroundReactions::read(path, model); }, {"identifier.xml:4:", "force_v"});
  }
  SECTION("a non-finite value in a used column") {
    const std::string path = xml("nan.xml", loads_xml("calcn_r", "ground", "ground", "ground_force_v", "nan.mot"));
    check_throws<io::FileError>([&] { trial::GroundReactions::read(path, model); },
                                {"nan.mot", "ground_force_py", "time 0.2", "row 3"});
  }
  SECTION("a time outside the data") {
    const trial::GroundReactions g = trial::GroundReactions::read(xml("ok.xml", loads_xml("calcn_r")), model);
    CHECK_NOTHROW(g.at(0.4));
    check_throws<io::FileError>([&] { g.at(0.41); }, {"grf.mot", "time 0.41", "[0, 0.4]", "ok.xml"});
    check_throws<io::FileError>([&] { g.wrench(0, -0.01); }, {"grf.mot", "time -0.01"});
    check_throws<std::invalid_argument>([&] { g.wrench(1, 0.1); }, {"source 1 out of range"});
  }
  SECTION("a trial whose frames reach past the ground reaction data") {
    // The IK runs 0–2.5 s, this GRF file 0–0.4 s: the frames after 0.4 s are refused, naming both.
    trial::InverseDynamicsOptions options;
    options.external_loads_file = xml("short.xml", loads_xml("calcn_r"));
    const io::Table ik = io::read_storage(data_path("walking_gait10dof18musc_subject01/subject01_walk_IK.mot"));
    check_throws<io::FileError>([&] { trial::run_inverse_dynamics(model, ik, options); },
                                {"grf.mot", "[0, 0.4]", "subject01_walk_IK.mot"});
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("bad arguments are rejected with what is wrong") {
  const Model<double> model = pendulum();
  Data<double> data(model);
  const Eigen::VectorXd one = Eigen::VectorXd::Zero(1), two = Eigen::VectorXd::Zero(2);
  ExternalWrench<double> w;
  w.body = 1;
  SECTION("wrong sizes") {
    check_throws<std::invalid_argument>([&] { inverse_dynamics(model, data, two, one, one, {}); }, {"q", "size 2"});
    check_throws<std::invalid_argument>([&] { inverse_dynamics(model, data, one, one, two, {}); }, {"qdd", "size 2"});
    Eigen::VectorXd tau = Eigen::VectorXd::Zero(3);
    forward_kinematics(model, data, one);
    check_throws<std::invalid_argument>([&] { add_external_generalized_force(model, data, w, tau); },
                                        {"tau has size 3", "expected 1"});
  }
  SECTION("a wrench on ground, on no body, or not finite") {
    w.body = 0;
    check_throws<std::invalid_argument>([&] { inverse_dynamics(model, data, one, one, one, {w}); },
                                        {"external wrench 0", "body index 0"});
    w.body = 7;
    check_throws<std::invalid_argument>([&] { inverse_dynamics(model, data, one, one, one, {w}); }, {"body index 7"});
    w.body = 1;
    w.force_G.y() = std::nan("");
    check_throws<std::invalid_argument>([&] { inverse_dynamics(model, data, one, one, one, {ExternalWrench<double>{}, w}); },
                                        {"external wrench 0"});
    check_throws<std::invalid_argument>([&] { inverse_dynamics(model, data, one, one, one, {w}); },
                                        {"external wrench 0", "'rod'", "non-finite"});
  }
  SECTION("trial options") {
    const io::Table ik = io::read_storage(data_path("walking_gait10dof18musc_subject01/subject01_walk_IK.mot"));
    trial::InverseDynamicsOptions options;
    options.time_begin = 3.0;
    options.time_end = 4.0;
    check_throws<std::invalid_argument>([&] { trial::run_inverse_dynamics(gait10dof(), ik, options); },
                                        {"[3, 4]", "does not overlap", "subject01_walk_IK.mot"});
    options.time_begin = 1.0;
    options.time_end = 0.5;
    check_throws<std::invalid_argument>([&] { trial::run_inverse_dynamics(gait10dof(), ik, options); }, {"[1, 0.5]"});
    options = {};
    options.lowpass_cutoff_hz = 0.0;
    check_throws<std::invalid_argument>([&] { trial::run_inverse_dynamics(gait10dof(), ik, options); }, {"cutoff 0 Hz"});
    options.lowpass_cutoff_hz = 40.0;  // above the 30 Hz Nyquist frequency of the 60 Hz IK
    check_throws<std::invalid_argument>([&] { trial::run_inverse_dynamics(gait10dof(), ik, options); },
                                        {"subject01_walk_IK.mot", "cutoff 40"});
    options = {};
    options.external_loads_file = data_path("walking_gait10dof18musc_subject01/subject01_walk_grf.xml");
    options.ground_reactions = std::make_shared<const trial::GroundReactions>(
        trial::GroundReactions::read(options.external_loads_file, gait10dof()));
    check_throws<std::invalid_argument>([&] { trial::run_inverse_dynamics(gait10dof(), ik, options); }, {"not both"});
  }
  SECTION("a coordinates table without the model's coordinates") {
    io::Table table;
    table.file = "knees.mot";
    table.labels = {"knee"};
    table.time = {0, 1, 2, 3, 4, 5, 6};
    table.values = Eigen::MatrixXd::Zero(7, 1);
    check_throws<io::FileError>([&] { trial::run_inverse_dynamics(model, table); }, {"knees.mot", "no column"});
    trial::InverseDynamicsOptions strict;
    strict.allow_missing_coordinates = false;
    check_throws<io::FileError>([&] { trial::run_inverse_dynamics(model, table, strict); }, {"knees.mot", "theta"});
    table.labels = {"theta"};
    table.time = {0, 1, 2};
    table.values = Eigen::MatrixXd::Zero(3, 1);
    check_throws<io::FileError>([&] { trial::run_inverse_dynamics(model, table); }, {"knees.mot", "3 row(s)", "at least 6"});
  }
}

TEST_CASE("reaction metrics: RMS difference, NRMSE, stance percent and mean contributions by hand") {
  // Straight-line GRF data (column j = j + 10 j t) and a hand-made trial of five frames, the contact
  // loaded in frames 1–4 (stance 0.1–0.4 s). The simulated reaction is the measured one plus a known
  // offset per component, so every metric has a closed form.
  const std::filesystem::path dir = scratch_dir("metrics");
  write_file(dir / "grf.mot", grf_mot());
  write_file(dir / "loads.xml", loads_xml("calcn_r"));
  const Model<double>& model = gait10dof();
  trial::GroundReactionOptions linear;
  linear.interpolation = GrfInterpolation::Linear;
  const trial::GroundReactions loads = trial::GroundReactions::read((dir / "loads.xml").string(), model, linear);
  const auto line = [](int column, double t) { return column + 10.0 * column * t; };

  trial::TrialResult trial;
  trial.contacts = {"calcn_r"};
  trial.contributors = {"total", "ankle_r", "gravity", "velocity"};
  const std::vector<double> times = {0.0, 0.1, 0.2, 0.3, 0.4};
  const Eigen::Matrix<double, 6, 1> offset = (Eigen::Matrix<double, 6, 1>() << 1, -2, 3, 0.5, -0.25, 0).finished();
  for (std::size_t i = 0; i < 5; ++i) {
    trial::TrialFrame f;
    f.time = times[i];
    const bool loaded = i >= 1;
    f.activation.contacts.resize(1);
    f.activation.contacts[0].loaded = loaded;
    f.activation.contacts[0].p_BoCoP_B = Eigen::Vector3d(0.01 * static_cast<double>(i), 0.0, 0.0);
    f.inputs.resize(1);
    for (int a = 0; a < 3; ++a) f.inputs[0].force_G(a) = line(1 + a, f.time);
    Eigen::Matrix<double, 6, Eigen::Dynamic> reaction = Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, 4);
    for (int a = 0; a < 3; ++a) {
      reaction(3 + a, 0) = line(1 + a, f.time) + offset(a);      // force
      reaction(a, 0) = line(7 + a, f.time) + offset(3 + a);      // moment about the CoP
    }
    f.result.reactions = {reaction};
    f.result.com = Eigen::Matrix<double, 3, Eigen::Dynamic>::Zero(3, 4);
    f.result.com.col(1) = Eigen::Vector3d(static_cast<double>(i), 2.0 * static_cast<double>(i), 0.0);
    trial.frames.push_back(f);
  }
  const trial::ReactionComparison c = trial::compare_reactions(trial, 0, loads);
  REQUIRE(c.frames == std::vector<std::size_t>{1, 2, 3, 4});
  const std::vector<double> percent = {0.0, 100.0 / 3.0, 200.0 / 3.0, 100.0};
  for (std::size_t i = 0; i < 4; ++i) CHECK(c.percent[i] == Approx(percent[i]).margin(1e-12));
  CHECK(c.measured(2, 4) == Approx(line(8, 0.3)));  // the free moment's y at 0.3 s
  CHECK(c.cop_B(1, 0) == 0.02);                      // frame 2's CoP on the foot
  const trial::ReactionErrors e = trial::reaction_errors({c});
  CHECK(e.frames == 4);
  for (int k = 0; k < 6; ++k) {
    CHECK(e.rms_difference(k) == Approx(std::abs(offset(k))).margin(1e-12));
    // Peak |measured| of the increasing lines is at t = 0.4 s.
    const int column = k < 3 ? 1 + k : 7 + (k - 3);
    CHECK(e.peak_measured(k) == Approx(line(column, 0.4)));
    CHECK(e.nrmse(k) == Approx(std::abs(offset(k)) / line(column, 0.4)));
  }
  CHECK(e.total_force_nrmse == Approx(std::sqrt(std::pow(1.0 / line(1, 0.4), 2) + std::pow(2.0 / line(2, 0.4), 2) +
                                                std::pow(3.0 / line(3, 0.4), 2))));
  // Late stance (80–100 %) holds only the last frame: its simulated moment y is line(8, 0.4) − 0.25.
  const trial::ReactionErrors late = trial::reaction_errors({c}, 80.0, 100.0);
  CHECK(late.frames == 1);
  CHECK(late.rms_simulated(4) == Approx(std::abs(line(8, 0.4) - 0.25)));
  // Mean over the loaded frames 1–4 of (i, 2i, 0): (2.5, 5, 0).
  CHECK((trial::mean_com_contribution(trial, 0, "ankle_r") - Eigen::Vector3d(2.5, 5.0, 0.0)).norm() < 1e-14);
  CHECK_THROWS_WITH(trial::mean_com_contribution(trial, 0, "soleus"), Catch::Contains("no contributor 'soleus'"));
  std::filesystem::remove_all(dir);
}
