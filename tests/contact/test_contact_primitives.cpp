// Contact primitives and their composition: the compile-time algebra, and every primitive's rows
// against autodiff of its constrained velocity, in every scalar.

#include "support/random_model.hpp"
#include "support/scalars.hpp"

#include <stance/contact/models.hpp>
#include <stance/contact/verify.hpp>

#include <catch2/catch.hpp>

using namespace stance;
using namespace stance::contact;
using stance::testing::relative_error;

// The algebra, checked by the compiler (Hamner et al. 2013, Dorn et al. 2012, docs/design.md#primitives).
static_assert(Rolling::kRows == 4 && Point::kRows == 3 && Weld::kRows == 6);
static_assert(Ball::kRows == 3 && Universal::kRows == 4 && Hinge::kRows == 5 && FootWeld::kRows == 6);
static_assert(Rolling::kReactions == (kFx | kFy | kFz | kMy));
static_assert(Point::kReactions == (kFx | kFy | kFz));
static_assert(Weld::kReactions == (kFx | kFy | kFz | kMx | kMy | kMz));
static_assert(Ball::kReactions == (kFootFx | kFootFy | kFootFz));
static_assert(FootWeld::kReactions == (kFootFx | kFootFy | kFootFz | kFootMx | kFootMy | kFootMz));
static_assert(std::is_same_v<Rolling, ContactModel<NonPenetrate, NoSlipX, NoSlipZ, NoTwistY>>);
static_assert(std::is_same_v<decltype((NonPenetrate{} + NoSlipX{}) + NoSlipZ{}), decltype(NonPenetrate{} + (NoSlipX{} + NoSlipZ{}))>);
static_assert(std::is_same_v<decltype((Point{} + HoldRotX{}) + (HoldRotY{} + HoldRotZ{})), Weld>);
static_assert(Rolling::kNames[0] == "NonPenetrate" && Rolling::kNames[3] == "NoTwistY");

namespace {

struct Case {
  Model<double> model;
  Eigen::VectorXd q, u;
  int body;
  Eigen::Vector3d p;
};

Case random_case(std::uint64_t seed) {
  Case c{stance::testing::random_tree(seed, 30), {}, {}, 0, {}};
  stance::testing::Rng rng(seed + 1000);
  c.q = rng.vector(c.model.nv(), 1.5);
  c.u = rng.vector(c.model.nv(), 2.0);
  c.body = rng.integer(1, c.model.num_bodies() - 1);
  c.p = rng.vector(0.2);
  return c;
}

/// NonPenetrate with its bias off by 1 %: the verification must catch it.
struct WrongBias : AxisRow<RowAxes::Ground, RowKind::Linear, 1> {
  static constexpr std::string_view kName = "WrongBias";
  static constexpr Activation kActivation = Activation::Contact;
  template <class S, class DC, class DB>
  static void rows(const ContactKinematics<S>& k, const RowOptions& o, const Eigen::MatrixBase<DC>& C, const Eigen::MatrixBase<DB>& b) {
    AxisRow<RowAxes::Ground, RowKind::Linear, 1>::rows(k, o, C, b);
    const_cast<DB&>(b.derived())(0) *= S(1.01);
  }
};

/// HoldRotZ with the Simbody Weld's bias of the opposite sign, +(ω·a)(ω·b): the verification must catch it.
struct WrongWeldSign : AxisRow<RowAxes::Ground, RowKind::Angular, 2> {
  static constexpr std::string_view kName = "WrongWeldSign";
  static constexpr Activation kActivation = Activation::Contact;
  template <class S, class DC, class DB>
  static void rows(const ContactKinematics<S>& k, const RowOptions& o, const Eigen::MatrixBase<DC>& C, const Eigen::MatrixBase<DB>& b) {
    AxisRow<RowAxes::Ground, RowKind::Angular, 2>::rows(k, o, C, b);
    if (o.simbody_orientation_rows) const_cast<DB&>(b.derived())(0) += S(2) * k.w_GB_G(0) * k.w_GB_G(1);
  }
};

/// The angular row `P` about `axis` of its axes F with and without `simbody_orientation_rows`: the
/// same C, and biases that differ by −ω'_(axis+1) ω'_(axis+2), ω' the foot's angular velocity in F's axes.
template <class P> void check_orientation_bias(const ContactKinematics<double>& k, int axis) {
  const Eigen::Index n = k.J.cols();
  Eigen::MatrixXd C0(1, n), C1(1, n);
  Eigen::VectorXd b0(1), b1(1);
  RowOptions simbody;
  simbody.simbody_orientation_rows = true;
  P::rows(k, RowOptions(), C0, b0);
  P::rows(k, simbody, C1, b1);
  const Eigen::Matrix3d R_GF = P::kFootAxes ? k.R_GB : Eigen::Matrix3d::Identity();
  const Eigen::Vector3d w_F = R_GF.transpose() * k.w_GB_G;
  INFO(P::kName);
  CHECK(C0 == C1);
  CHECK(b1(0) - b0(0) == Approx(-w_F((axis + 1) % 3) * w_F((axis + 2) % 3)).epsilon(1e-13));
}

}  // namespace

TEMPLATE_LIST_TEST_CASE("every primitive's rows equal autodiff of its constrained velocity", "[contact][autodiff]", AllPrimitives) {
  using P = TestType;
  STATIC_REQUIRE(ContactModel<P>::kRows == P::kRows);
  for (std::uint64_t seed = 0; seed < 12; ++seed) {
    const Case c = random_case(seed);
    for (bool opensim_bias : {true, false})
      for (bool simbody_orientation : {false, true}) {
        RowOptions options;
        options.opensim_twist_bias = opensim_bias;
        options.simbody_orientation_rows = simbody_orientation;
        INFO(P::kName << ", seed " << seed << ", opensim twist bias " << opensim_bias << ", Simbody orientation rows "
                      << simbody_orientation);
        // Tolerance: AD and the analytic rows differ only by rounding in O(n) products.
        CHECK(verify_contact_rows<P>(c.model, c.q, c.u, c.body, c.p, options) < 1e-12);
      }
    // The row is the unit wrench's power: C = Wᵀ [J_ω; J_P], so Cᵀλ is the generalized force of W λ.
    Data<double> data(c.model);
    forward_kinematics(c.model, data, c.q, c.u);
    ContactKinematics<double> k(c.model.nv());
    compute_contact_kinematics(c.model, data, c.body, c.p, k);
    Eigen::MatrixXd C(P::kRows, c.model.nv());
    Eigen::VectorXd b(P::kRows);
    P::rows(k, RowOptions(), C, b);
    CHECK(relative_error(C, ContactModel<P>::wrench_directions(k).transpose() * k.J) < 1e-15);
  }
}

TEST_CASE("the named models pass the verification; NoTwistY's bias options differ by -w_X w_Z", "[contact][autodiff]") {
  const Case c = random_case(77);
  CHECK(verify_contact_rows<Rolling>(c.model, c.q, c.u, c.body, c.p) < 1e-12);
  CHECK(verify_contact_rows<Weld>(c.model, c.q, c.u, c.body, c.p) < 1e-12);
  CHECK(verify_contact_rows<FootWeld>(c.model, c.q, c.u, c.body, c.p) < 1e-12);
  CHECK(verify_contact_rows<Hinge>(c.model, c.q, c.u, c.body, c.p) < 1e-12);

  Data<double> data(c.model);
  forward_kinematics(c.model, data, c.q, c.u);
  ContactKinematics<double> k(c.model.nv());
  compute_contact_kinematics(c.model, data, c.body, c.p, k);
  Eigen::MatrixXd C1(1, c.model.nv()), C2(1, c.model.nv());
  Eigen::VectorXd b1(1), b2(1);
  RowOptions plain;
  plain.opensim_twist_bias = false;
  NoTwistY::rows(k, RowOptions(), C1, b1);
  NoTwistY::rows(k, plain, C2, b2);
  CHECK(C1 == C2);
  CHECK(b1(0) - b2(0) == Approx(-k.w_GB_G(0) * k.w_GB_G(2)).epsilon(1e-14));
  // The plain row is HoldRotY's.
  HoldRotY::rows(k, RowOptions(), C1, b1);
  CHECK(C1 == C2);
  CHECK(b1(0) == b2(0));
  // A verification that cannot fail is no verification: a wrong bias is caught.
  CHECK(verify_contact_rows<WrongBias>(c.model, c.q, c.u, c.body, c.p) > 1e-6);
}

TEST_CASE("Simbody's Weld orientation rows: verified, biased by -(w.a)(w.b), HoldRotY = NoTwistY", "[contact][autodiff]") {
  RowOptions simbody;
  simbody.simbody_orientation_rows = true;
  for (std::uint64_t seed : {77u, 78u, 79u}) {
    const Case c = random_case(seed);
    INFO("seed " << seed);
    // Tolerance: as above, rounding in O(n) products.
    CHECK(verify_contact_rows<Weld>(c.model, c.q, c.u, c.body, c.p, simbody) < 1e-12);
    CHECK(verify_contact_rows<FootWeld>(c.model, c.q, c.u, c.body, c.p, simbody) < 1e-12);
    CHECK(verify_contact_rows<Universal>(c.model, c.q, c.u, c.body, c.p, simbody) < 1e-12);
    CHECK(verify_contact_rows<Hinge>(c.model, c.q, c.u, c.body, c.p, simbody) < 1e-12);
    CHECK(verify_contact_rows<Rolling>(c.model, c.q, c.u, c.body, c.p, simbody) < 1e-12);
    // A bias of the wrong sign is caught.
    CHECK(verify_contact_rows<WrongWeldSign>(c.model, c.q, c.u, c.body, c.p, simbody) > 1e-6);

    Data<double> data(c.model);
    forward_kinematics(c.model, data, c.q, c.u);
    ContactKinematics<double> k(c.model.nv());
    compute_contact_kinematics(c.model, data, c.body, c.p, k);
    REQUIRE(k.w_GB_G.cwiseAbs().minCoeff() > 1e-3);  // every pair's bias is nonzero: the checks can fail
    check_orientation_bias<HoldRotX>(k, 0);
    check_orientation_bias<HoldRotY>(k, 1);
    check_orientation_bias<HoldRotZ>(k, 2);
    check_orientation_bias<FootRotX>(k, 0);
    check_orientation_bias<FootRotY>(k, 1);
    check_orientation_bias<FootRotZ>(k, 2);

    // The flag leaves the linear rows and NoTwistY alone.
    using Others = decltype(Rolling{} + Point{} + Ball{});
    const int n = c.model.nv();
    Eigen::MatrixXd C0(Others::kRows, n), C1(Others::kRows, n);
    Eigen::VectorXd b0(Others::kRows), b1(Others::kRows);
    Others::rows(k, RowOptions(), C0, b0);
    Others::rows(k, simbody, C1, b1);
    CHECK(C0 == C1);
    CHECK(b0 == b1);
    // Simbody's Weld about Y in ground axes holds OpenSim's twist pair (ground X, the foot axis along Z).
    Eigen::MatrixXd C_twist(1, n), C_weld(1, n);
    Eigen::VectorXd b_twist(1), b_weld(1);
    NoTwistY::rows(k, RowOptions(), C_twist, b_twist);
    HoldRotY::rows(k, simbody, C_weld, b_weld);
    CHECK(C_twist == C_weld);
    CHECK(b_twist(0) == Approx(b_weld(0)).epsilon(1e-14));
  }
}

TEST_CASE("composition stacks the primitives' rows in declaration order", "[contact]") {
  const Case c = random_case(5);
  Data<double> data(c.model);
  forward_kinematics(c.model, data, c.q, c.u);
  ContactKinematics<double> k(c.model.nv());
  compute_contact_kinematics(c.model, data, c.body, c.p, k);
  const int n = c.model.nv();
  Eigen::MatrixXd C(Rolling::kRows, n), row(1, n);
  Eigen::VectorXd b(Rolling::kRows), b_row(1);
  Rolling::rows(k, RowOptions(), C, b);
  NonPenetrate::rows(k, RowOptions(), row, b_row);
  CHECK((C.row(0) == row.row(0)));
  CHECK(b(0) == b_row(0));
  NoSlipX::rows(k, RowOptions(), row, b_row);
  CHECK((C.row(1) == row.row(0)));
  NoSlipZ::rows(k, RowOptions(), row, b_row);
  CHECK((C.row(2) == row.row(0)));
  NoTwistY::rows(k, RowOptions(), row, b_row);
  CHECK((C.row(3) == row.row(0)));
  CHECK(b(3) == b_row(0));
  // Point's rows are the point Jacobian; a Ball in foot axes spans the same space (a_P = 0 either way).
  Eigen::MatrixXd Cp(3, n), Cb(3, n), J(3, n);
  Eigen::VectorXd bp(3), bb(3);
  Point::rows(k, RowOptions(), Cp, bp);
  Ball::rows(k, RowOptions(), Cb, bb);
  point_jacobian(c.model, data, c.body, c.p, J);
  CHECK(relative_error(Cp, J) == 0.0);
  CHECK(relative_error(k.R_GB * Cb, Cp) < 1e-13);
  CHECK(relative_error(k.R_GB * bb, bp) < 1e-13);
}

TEMPLATE_LIST_TEST_CASE("contact rows in every scalar agree with double", "[contact][scalar]", stance::testing::Scalars) {
  using S = TestType;
  const Case c = random_case(9);
  const Model<S> model = c.model.template cast<S>();
  Data<double> data(c.model);
  Data<S> data_s(model);
  forward_kinematics(c.model, data, c.q, c.u);
  forward_kinematics(model, data_s, c.q.template cast<S>().eval(), c.u.template cast<S>().eval());
  ContactKinematics<double> k(c.model.nv());
  ContactKinematics<S> k_s(c.model.nv());
  compute_contact_kinematics(c.model, data, c.body, c.p, k);
  compute_contact_kinematics(model, data_s, c.body, Vector3<S>(c.p.template cast<S>()), k_s);
  Eigen::MatrixXd C(Weld::kRows + Rolling::kRows + FootWeld::kRows, c.model.nv());
  Eigen::VectorXd b(C.rows());
  MatrixX<S> C_s(C.rows(), C.cols());
  VectorX<S> b_s(C.rows());
  using All = decltype(Weld{} + Rolling{} + FootWeld{});
  for (bool simbody_orientation : {false, true}) {
    RowOptions options;
    options.simbody_orientation_rows = simbody_orientation;
    INFO("Simbody orientation rows " << simbody_orientation);
    All::rows(k, options, C, b);
    All::rows(k_s, options, C_s, b_s);
    CHECK(relative_error(C, C_s) < stance::testing::algebra_tolerance<S>());
    CHECK(relative_error(b, b_s) < stance::testing::algebra_tolerance<S>());
    // The constrained velocities that verify_contact_rows differentiates, in S, at a frozen frame
    // other than the current one (so that b and a are not yet the frame's axes).
    const Eigen::Matrix3d R_frozen = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix() * k.R_GB;
    const Matrix3<S> R_frozen_s = R_frozen.template cast<S>();
    Eigen::VectorXd g(All::kRows);
    VectorX<S> g_s(All::kRows);
    int row = 0;
    std::apply([&](auto... primitive) {
      ((g.segment<decltype(primitive)::kRows>(row) = decltype(primitive)::velocity(k, R_frozen, options),
        g_s.template segment<decltype(primitive)::kRows>(row) = decltype(primitive)::velocity(k_s, R_frozen_s, options),
        row += decltype(primitive)::kRows), ...);
    }, All::Primitives{});
    CHECK(relative_error(g, g_s) < stance::testing::algebra_tolerance<S>());
  }
}

TEST_CASE("contact kinematics rejects bad input, naming it", "[contact][errors]") {
  const Case c = random_case(3);
  Data<double> data(c.model);
  forward_kinematics(c.model, data, c.q, c.u);
  ContactKinematics<double> k(c.model.nv());
  CHECK_THROWS_WITH(compute_contact_kinematics(c.model, data, 99, c.p, k), Catch::Contains("body index 99"));
  CHECK_THROWS_WITH(compute_contact_kinematics(c.model, data, 0, c.p, k), Catch::Contains("cannot be ground"));
  CHECK_THROWS_WITH(compute_contact_kinematics(c.model, data, 1, Eigen::Vector3d(0, std::nan(""), 0), k),
                    Catch::Contains("contact point on body 'b0' is not finite"));
  ContactKinematics<double> wrong(c.model.nv() + 1);
  CHECK_THROWS_WITH(compute_contact_kinematics(c.model, data, 1, c.p, wrong), Catch::Contains("sized for"));
}
