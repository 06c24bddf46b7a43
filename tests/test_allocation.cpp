// No algorithm allocates on the heap once its Data exists, nor a solver or an IAA frame once they are
// constructed. The counter (support/allocation_counter.hpp) replaces every operator new and, on
// glibc, malloc and its family, so this executable is kept apart from the other tests; its first
// tests show that it sees the allocations Eigen, the standard library and an aligned new make.

#include <stance/samples/reference_gait_model.hpp>
#include "support/allocation_counter.hpp"
#include "support/random_model.hpp"

#include <stance/contact/constraint_system.hpp>
#include <stance/iaa/engine.hpp>
#include <stance/contact/models.hpp>
#include <stance/solver/constrained_solver.hpp>
#include <stance/solver/weighted_solver.hpp>

#include <Eigen/Cholesky>
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdlib>
#include <new>
#include <string>
#include <vector>

// With STANCE_DATA_DIR and pugixml (tests/CMakeLists.txt defines it when stance::osim exists), the
// engine test also runs on the running model loaded from its .osim file.
#if defined(STANCE_DATA_DIR) && __has_include(<pugixml.hpp>)
#define STANCE_ALLOCATION_LOADED_MODEL 1
#include <stance/io/osim.hpp>
#endif

namespace counter = stance::testing::allocation_counter;

namespace {
/// Allocations made by `f`.
template <class F> long count_allocations(F&& f) { return counter::count(f); }

/// Under a sanitizer that owns the allocator nothing is counted: the code still runs (and the
/// sanitizer checks it), the counts are not checked, and the test says so.
bool counting() {
  if (!counter::active()) WARN("allocation counting is off (a sanitizer owns the allocator): counts not checked");
  return counter::active();
}

/// Runs `f` and checks that it allocated and released no block.
template <class F> void check_allocates_nothing(F&& f) {
  const counter::Count c = counter::measure(f);
  if (!counting()) return;
  CAPTURE(c.allocations, c.bytes, c.frees);
  CHECK(c.allocations == 0);
  CHECK(c.bytes == 0);
  CHECK(c.frees == 0);
}

// Where a pointer escapes, so that the compiler cannot remove an allocation whose memory is unused.
void* volatile g_escaped = nullptr;
// The C allocator through volatile pointers, so that a malloc/free pair cannot be removed either.
void* (*volatile g_malloc)(std::size_t) = std::malloc;
void* (*volatile g_calloc)(std::size_t, std::size_t) = std::calloc;
void* (*volatile g_realloc)(void*, std::size_t) = std::realloc;
void (*volatile g_free)(void*) = std::free;

struct alignas(64) OverAligned {
  double x[8];
};
}  // namespace

TEST_CASE("the allocation counter sees Eigen's temporaries, a vector's growth and every new", "[allocation][counter]") {
  if (!counting()) return;
  REQUIRE(counter::counts_c_allocator());
  SECTION("a 37 x 37 product and a Cholesky solve: Eigen's aligned_malloc, i.e. std::malloc") {
    Eigen::MatrixXd A = Eigen::MatrixXd::Random(37, 37);
    A = (A * A.transpose()).eval() + 37.0 * Eigen::MatrixXd::Identity(37, 37);
    const Eigen::VectorXd b = Eigen::VectorXd::Random(37);
    Eigen::VectorXd x(37);
    const counter::Count c = counter::measure([&] { x = (A * A).llt().solve(b); });
    // At least the product's temporary and the factor's matrix, each 37 x 37 doubles.
    CHECK(c.allocations >= 2);
    CHECK(c.bytes >= 2 * 37 * 37 * static_cast<long>(sizeof(double)));
    CHECK(c.frees == c.allocations);
    CHECK(x.allFinite());
  }
  SECTION("a std::vector that grows") {
    const counter::Count c = counter::measure([] {
      std::vector<double> v;
      for (int i = 0; i < 100; ++i) v.push_back(i);
      g_escaped = v.data();
    });
    CHECK(c.allocations >= 2);  // 100 push_backs from empty reallocate more than once
    CHECK(c.frees == c.allocations);
  }
  SECTION("each form of operator new once, each operator delete once") {
    const counter::Count c = counter::measure([] {
      OverAligned* wide = new OverAligned;  // the aligned operator new (alignas 64)
      g_escaped = wide;
      delete wide;
      OverAligned* wides = new OverAligned[3];
      g_escaped = wides;
      delete[] wides;
      double* plain = new double(1.0);
      g_escaped = plain;
      delete plain;
      double* plains = new double[5];
      g_escaped = plains;
      delete[] plains;
      OverAligned* nothrow_wide = new (std::nothrow) OverAligned;
      g_escaped = nothrow_wide;
      delete nothrow_wide;
      double* nothrow_plain = new (std::nothrow) double(2.0);
      g_escaped = nothrow_plain;
      delete nothrow_plain;
    });
    CHECK(c.allocations == 6);
    CHECK(c.frees == 6);
    CHECK(c.bytes >= static_cast<long>(4 * sizeof(OverAligned) + 6 * sizeof(double)));
  }
  SECTION("malloc, calloc, realloc, posix_memalign, aligned_alloc and free") {
    const counter::Count c = counter::measure([] {
      void* p = g_malloc(100);
      g_escaped = p;
      p = g_realloc(p, 100000);  // a new block, the old one released
      g_escaped = p;
      g_free(p);
      void* z = g_calloc(10, 8);
      g_escaped = z;
      g_free(z);
      void* a = nullptr;
      REQUIRE(posix_memalign(&a, 64, 256) == 0);
      g_escaped = a;
      g_free(a);
      void* b = std::aligned_alloc(64, 256);
      g_escaped = b;
      g_free(b);
      g_free(nullptr);  // not a block: not counted
    });
    CHECK(c.allocations == 5);
    CHECK(c.frees == 5);
    CHECK(c.bytes == 100 + 100000 + 80 + 256 + 256);
  }
  SECTION("fixed-size arithmetic allocates nothing") {
    Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Random();
    Eigen::Matrix<double, 6, 1> x = Eigen::Matrix<double, 6, 1>::Random();
    CHECK(count_allocations([&] { x = (A * A.transpose() + Eigen::Matrix<double, 6, 6>::Identity()).llt().solve(x); }) == 0);
    CHECK(x.allFinite());
  }
}

TEST_CASE("the algorithms allocate nothing after Data is built", "[allocation]") {
  using namespace stance;
  for (const Model<double>& model : {samples::make_reference_gait_model(), stance::testing::random_tree(3, 40)}) {
    Data<double> data(model);
    stance::testing::Rng rng(1);
    const Eigen::VectorXd q1 = rng.vector(model.nv()), u = rng.vector(model.nv()), tau = rng.vector(model.nv());
    // Two poses in turn: Data's joint cache would serve a repeated q without evaluating the joints.
    const Eigen::VectorXd q2 = q1 + rng.vector(model.nv(), 0.1);
    bool second = false;
    Eigen::VectorXd q = q1;
    Eigen::VectorXd qdd = Eigen::VectorXd::Zero(model.nv());
    Eigen::MatrixXd J3(3, model.nv()), J6(6, model.nv());
    ContactKinematics<double> contact(model.nv());
    Eigen::MatrixXd C(contact::Rolling::kRows, model.nv());
    Eigen::VectorXd b(contact::Rolling::kRows);
    Eigen::MatrixXd C_weld(contact::Weld::kRows, model.nv());
    Eigen::VectorXd b_weld(contact::Weld::kRows);
    contact::RowOptions simbody_rows;  // the OpenSim policy's rows: Simbody's Weld orientation equations
    simbody_rows.simbody_orientation_rows = true;
    const int body = model.num_bodies() - 1;
    const Eigen::Vector3d p(0.1, 0.0, 0.05);
    auto run_all = [&] {
      second = !second;
      q = second ? q2 : q1;
      forward_kinematics(model, data, q);
      forward_kinematics(model, data, q, u);
      rnea(model, data, q, u, tau);
      gravity_force(model, data, q);
      velocity_force(model, data, q, u);
      crba(model, data, q);
      qdd = aba(model, data, q, u, tau);
      forward_kinematics(model, data, q, u);
      point_jacobian(model, data, body, p, J3);
      frame_jacobian(model, data, body, p, J6);
      center_of_mass_jacobian(model, data, J3);
      (void)point_jdotu(model, data, body, p);
      (void)center_of_mass(model, data);
      (void)center_of_mass_jdotu(model, data);
      (void)centroidal_momentum(model, data);
      (void)kinetic_energy(model, data);
      compute_contact_kinematics(model, data, body, p, contact);
      contact::Rolling::rows(contact, contact::RowOptions(), C, b);
      contact::Rolling::rows(contact, simbody_rows, C, b);
      contact::Weld::rows(contact, simbody_rows, C_weld, b_weld);
      contact::FootWeld::rows(contact, simbody_rows, C_weld, b_weld);
    };
    run_all();  // warm-up
    INFO("model " << model.name());
    // Both models have joints of 2, 4 or 5 dof, which the ABA handles at a dynamic size: their
    // temporaries must stay off the heap too.
    CHECK(std::any_of(model.joints().begin(), model.joints().end(), [](const Joint<double>& joint) {
      return joint.dof() == 2 || joint.dof() == 4 || joint.dof() == 5;
    }));
    check_allocates_nothing(run_all);
  }
}

TEST_CASE("the constrained solver allocates nothing after construction", "[allocation][solver]") {
  using namespace stance;
  const Model<double> model = samples::make_reference_gait_model();
  Data<double> data(model);
  const int n = model.nv(), k = 124;
  const Eigen::VectorXd q = samples::reference_gait_pose(), u = Eigen::VectorXd::Constant(n, 0.3);
  forward_kinematics(model, data, q, u);
  // Two feet: Rolling on the right calcaneus, Weld on the left (10 rows), as in one IAA frame.
  ContactKinematics<double> right(n), left(n);
  compute_contact_kinematics(model, data, model.body_index("calcn_r"), Eigen::Vector3d(0.1, -0.01, 0), right);
  compute_contact_kinematics(model, data, model.body_index("calcn_l"), Eigen::Vector3d(0.1, -0.01, 0), left);
  Eigen::MatrixXd C(10, n);
  Eigen::VectorXd b(10);
  contact::Rolling::rows(right, contact::RowOptions(), C.topRows<4>(), b.head<4>());
  contact::Weld::rows(left, contact::RowOptions(), C.bottomRows<6>(), b.tail<6>());
  stance::testing::Rng rng(2);
  Eigen::MatrixXd F(n, k), B = Eigen::MatrixXd::Zero(10, k), lambda(10, k), qdd(n, k);
  for (int j = 0; j < k; ++j) F.col(j) = rng.vector(n);
  B.col(k - 1) = b;
  ConstrainedSolver<double> solver(n, 12);
  const Eigen::MatrixXd& M = crba(model, data, q);
  auto frame = [&] {
    solver.factor(M, C);
    solver.solve_multipliers(F, B, lambda);
    solver.solve(F, B, lambda, qdd);
  };
  frame();  // warm-up
  check_allocates_nothing(frame);
  CHECK(solver.rank() == 10);

  // The weighted solver on the same rows: the first six soft with weights in (0, 1], the last four
  // equality rows (as coordinate couplers are), held exactly.
  WeightedConstrainedSolver<double> weighted(n, 12);
  Eigen::VectorXd w(10);
  w << 0.9, 0.7, 1.0, 0.5, 0.3, 1.0, 1.0, 1.0, 1.0, 1.0;
  auto weighted_frame = [&] {
    weighted.factor(M, C, w, 4);
    weighted.solve_multipliers(F, B, lambda);
    weighted.solve(F, B, lambda, qdd);
  };
  weighted_frame();  // warm-up
  check_allocates_nothing(weighted_frame);
  CHECK(weighted.rows() == 10);
  CHECK(weighted.equality_rows() == 4);
  CHECK(qdd.allFinite());
}

TEST_CASE("a constraint-system frame allocates nothing after construction, hard and weighted", "[allocation][constraint-system]") {
  using namespace stance;
  using contact::Contact;
  const Model<double> model = samples::make_reference_gait_model();
  Data<double> data(model);
  const int n = model.nv(), k = 124;
  const Eigen::VectorXd q = samples::reference_gait_pose(), u = Eigen::VectorXd::Constant(n, 0.3);
  forward_kinematics(model, data, q, u);
  std::vector<contact::ContactInput> inputs(2);
  const char* feet[2] = {"calcn_r", "calcn_l"};
  for (int i = 0; i < 2; ++i) {
    inputs[static_cast<std::size_t>(i)].cop_G = data.X_GB[model.body_index(feet[i])].apply(Eigen::Vector3d(0.1, -0.02, 0.0));
    inputs[static_cast<std::size_t>(i)].force_G = Eigen::Vector3d(20.0, 600.0, 5.0);
  }
  const Eigen::MatrixXd M = crba(model, data, q);
  forward_kinematics(model, data, q, u);
  stance::testing::Rng rng(3);
  Eigen::MatrixXd F(n, k);
  for (int j = 0; j < k; ++j) F.col(j) = rng.vector(n, 30.0);
  contact::ConstraintSystemOptions iterate;
  iterate.max_passes = 3;
  std::vector<contact::ConstraintSystem<double>> sets;
  sets.emplace_back(model, std::vector<Contact<double>>{Contact<double>::at_cop<contact::Rolling>("right", "calcn_r"),
                                                        Contact<double>::at_cop<contact::Weld>("left", "calcn_l")},
                    iterate);
  sets.emplace_back(model, std::vector<Contact<double>>{
                               Contact<double>::time_dependent("right", "calcn_r", contact::SinglePoint{}),
                               Contact<double>::time_dependent("left", "calcn_l", contact::MultiPoint::gait2392(true))});
  // Coupler rows (a spline, as the patella's) with the contacts: written by prepare(data, inputs, q, u).
  const std::vector<CoordinateCoupler> couplers = {
      {"mtp_r", "mtp_angle_r", "knee_angle_r", CoordinateFunction<double>::simm_spline({-2.0, -1.0, 0.0, 1.0}, {0.1, 0.3, -0.2, 0.0})},
      {"elbow_r", "elbow_flex_r", "arm_flex_r", CoordinateFunction<double>::linear(0.5, 0.1)}};
  // With a locked and a prescribed coordinate too: the lock's row is constant, the prescription's bias
  // p̈(t) is evaluated every frame.
  const ModelConstraints model_rows(couplers, {"subtalar_angle_r"},
                                    {PrescribedCoordinate{"wrist_flex_l", CoordinateFunction<double>::natural_cubic_spline(
                                                                              {0.0, 0.4, 0.8, 1.2}, {0.1, 0.2, -0.1, 0.0})}});
  sets.emplace_back(model, std::vector<Contact<double>>{Contact<double>::at_cop<contact::Rolling>("right", "calcn_r"),
                                                        Contact<double>::at_cop<contact::Point>("left", "calcn_l")},
                    contact::ConstraintSystemOptions{}, model_rows);
  for (contact::ConstraintSystem<double>& set : sets) {
    Eigen::MatrixXd B = Eigen::MatrixXd::Zero(set.max_rows(), k), lambda(set.max_rows(), k), qdd(n, k);
    auto frame = [&] {
      if (set.model_rows() == 0)
        set.prepare(data, inputs);
      else
        set.prepare(data, inputs, q, u, 0.5);
      set.settle(M, F.col(0));
      const Eigen::Index m = set.rows();
      B.topRows(m).col(k - 1) = set.bias();
      set.solve_multipliers(F, B.topRows(m), lambda.topRows(m));
      set.solve(F, B.topRows(m), lambda.topRows(m), qdd);
    };
    frame();  // warm-up
    CAPTURE(set.weighted(), set.rows());
    CHECK(set.rows() > 0);
    check_allocates_nothing(frame);
  }
}

namespace {
/// One IAA frame (both feet Rolling, OpenSim's activation policy, 121 + 3 contributors), with and
/// without q̈, at two states in turn, after a warm-up at each. The actuator columns are dense, or
/// sparse (1–6 nonzeros each, muscle-like, in rows that differ between the two states): the sparse
/// product, and q̈ by M⁻¹ times the nonzeros.
void check_engine_frames(const stance::Model<double>& model, const Eigen::VectorXd& q0, bool sparse) {
  using namespace stance;
  const int n = model.nv(), a = 121;
  stance::testing::Rng rng(11);
  const Eigen::VectorXd q[2] = {q0, q0 + rng.vector(n, 0.02)};
  const Eigen::VectorXd u[2] = {rng.vector(n), rng.vector(n)};
  Eigen::MatrixXd F_of[2] = {Eigen::MatrixXd::Zero(n, a), Eigen::MatrixXd::Zero(n, a)};
  for (int s = 0; s < 2; ++s)
    for (int j = 0; j < a; ++j) {
      if (!sparse) {
        F_of[s].col(j) = rng.vector(n, 30.0);
        continue;
      }
      for (int t = 0; t <= j % 6; ++t) F_of[s]((5 * j + 3 * s + 7 * t) % n, j) = rng.uniform(-30.0, 30.0);
    }
  Data<double> data(model);
  forward_kinematics(model, data, q0);
  std::vector<contact::ContactInput> inputs(2);
  const char* feet[2] = {"calcn_r", "calcn_l"};
  for (int i = 0; i < 2; ++i) {
    inputs[static_cast<std::size_t>(i)].cop_G = data.X_GB[model.body_index(feet[i])].apply(Eigen::Vector3d(0.1, -0.02, 0.0));
    inputs[static_cast<std::size_t>(i)].force_G = Eigen::Vector3d(20.0, 600.0, 5.0);
  }
  std::vector<std::string> names;
  for (int j = 0; j < a; ++j) names.push_back("c" + std::to_string(j));
  for (bool with_qdd : {false, true}) {
    iaa::EngineOptions options;
    options.contacts.policy = contact::ActivationPolicy::OpenSim;
    options.compute_qdd = with_qdd;
    options.bodies = {"pelvis", "calcn_l"};
    iaa::Engine<double> engine(model, {contact::Contact<double>::at_cop<contact::Rolling>("right", "calcn_r"),
                                       contact::Contact<double>::at_cop<contact::Rolling>("left", "calcn_l")},
                               names, options);
    int which = 0;
    auto frame = [&] {
      engine.analyze(q[which], u[which], inputs, F_of[which]);
      which = 1 - which;
    };
    frame();
    frame();  // warm-up at both states
    CAPTURE(model.name(), sparse, with_qdd, engine.constraints().rows());
    CHECK(engine.constraints().rows() > 0);
    check_allocates_nothing([&] {
      frame();
      frame();
    });
    // The actuator columns given by their entries (Engine::analyze with SparseColumns).
    SparseColumns<double> entries_of[2] = {SparseColumns<double>(n, a), SparseColumns<double>(n, a)};
    for (int s = 0; s < 2; ++s) entries_of[s].set_columns(0, F_of[s]);
    auto entries_frame = [&] {
      engine.analyze(q[which], u[which], inputs, entries_of[which]);
      which = 1 - which;
    };
    entries_frame();
    entries_frame();
    check_allocates_nothing([&] {
      entries_frame();
      entries_frame();
    });
  }
}
}  // namespace

TEST_CASE("an IAA engine frame allocates nothing after construction", "[allocation][iaa]") {
  for (bool sparse : {false, true}) check_engine_frames(stance::samples::make_reference_gait_model(), stance::samples::reference_gait_pose(), sparse);
#ifdef STANCE_ALLOCATION_LOADED_MODEL
  const stance::Model<double> loaded =
      stance::io::read_osim(std::string(STANCE_DATA_DIR) + "/running_hamner2010_subject02_iaa/subject02_running_RRA_cycle02_sim02_07_v232.osim")
          .model;
  Eigen::VectorXd q0 = Eigen::VectorXd::Zero(loaded.nq());
  q0(loaded.coordinate_index("pelvis_ty")) = 0.95;
  q0(loaded.coordinate_index("knee_angle_l")) = -0.3;
  for (bool sparse : {false, true}) check_engine_frames(loaded, q0, sparse);
#endif
}


#ifdef STANCE_ALLOCATION_LOADED_MODEL
#include <stance/muscle/path_kinematics.hpp>

TEST_CASE("muscle paths: length, speed and generalized force of 92 muscles allocate nothing", "[allocation][muscle]") {
  const stance::io::OsimModel file = stance::io::read_osim(
      std::string(STANCE_DATA_DIR) + "/running_hamner2010_subject02_iaa/subject02_running_RRA_cycle02_sim02_07_v232.osim");
  const stance::Model<double>& model = file.model;
  REQUIRE(file.muscles.size() == 92);
  stance::Data<double> data(model);
  // One workspace for every path (sized for the longest) and one generalized-force column per muscle.
  int capacity = 0;
  for (const auto& m : file.muscles) capacity = std::max(capacity, static_cast<int>(m.path.points.size()));
  stance::muscle::PathWorkspace<double> ws(model, capacity);
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(model.nv(), 92);
  Eigen::VectorXd L(92), Ldot(92);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(model.nq()), u = Eigen::VectorXd::Constant(model.nv(), 0.3);
  q(model.coordinate_index("pelvis_ty")) = 0.95;
  q(model.coordinate_index("knee_angle_r")) = -1.6;  // conditional knee points on
  q(model.coordinate_index("knee_angle_l")) = -0.3;
  auto frame = [&] {
    stance::forward_kinematics(model, data, q, u);
    G.setZero();
    for (std::size_t m = 0; m < file.muscles.size(); ++m) {
      const Eigen::Index j = static_cast<Eigen::Index>(m);
      L(j) = stance::muscle::compute_path(model, data, file.muscles[m].path, q, ws);
      Ldot(j) = stance::muscle::lengthening_speed(model, data, ws, u);
      stance::muscle::add_generalized_force(model, data, ws, 1.0, G.col(j));
    }
  };
  frame();
  CHECK(G.cwiseAbs().sum() > 0.0);
  CHECK(L.minCoeff() > 0.0);
  check_allocates_nothing(frame);
}
#endif

#ifdef STANCE_ALLOCATION_LOADED_MODEL
#include <stance/muscle/path_wrapping.hpp>

TEST_CASE("muscle wrapping: Rajagopal's 42 wrapping paths allocate nothing", "[allocation][muscle]") {
  const stance::io::OsimModel file =
      stance::io::read_osim(std::string(STANCE_DATA_DIR) + "/running_rajagopal2016_subject01/subject01_RRA_Adjusted.osim");
  const stance::Model<double>& model = file.model;
  stance::Data<double> data(model);
  std::vector<const stance::io::OsimMuscle*> wrapping;
  for (const auto& m : file.muscles)
    if (!m.path.wraps.empty()) wrapping.push_back(&m);
  REQUIRE(wrapping.size() == 42);
  std::vector<stance::muscle::PathWorkspace<double>> ws;
  std::vector<stance::muscle::WrapWorkspace<double>> wrap_ws;
  for (const auto* m : wrapping) {
    ws.emplace_back(model, m->path);
    wrap_ws.emplace_back(m->path);
  }
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(model.nv(), 42);
  Eigen::VectorXd L(42);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(model.nq());
  q(model.coordinate_index("hip_flexion_r")) = 0.6;  // the gluteal and adductor cylinders engage
  q(model.coordinate_index("knee_angle_r")) = 1.2;   // the knee extensors wrap the femoral cylinder
  q(model.coordinate_index("knee_angle_l")) = 0.3;
  int wrapped = 0;
  auto frame = [&] {
    stance::forward_kinematics(model, data, q);
    G.setZero();
    wrapped = 0;
    for (std::size_t m = 0; m < wrapping.size(); ++m) {
      const Eigen::Index j = static_cast<Eigen::Index>(m);
      L(j) = stance::muscle::compute_path(model, data, wrapping[m]->path, file.wrap_objects, q, ws[m], wrap_ws[m]);
      stance::muscle::add_generalized_force(model, data, ws[m], 1.0, G.col(j));
      for (const auto& c : wrap_ws[m].chosen) wrapped += c.wraps();
    }
  };
  frame();
  CHECK(wrapped > 10);
  CHECK(L.minCoeff() > 0.0);
  check_allocates_nothing(frame);
}
#endif
