// A user-defined constraint primitive composed with the shipped ones and verified in one call.
//
// `NoSlipAlongFootX` holds the contact point still along the foot's long axis (frozen for the
// frame) — e.g. to model a heel that may slide sideways but not fore-aft. It costs one struct.
// `custom_primitive --wrong` verifies two deliberately wrong versions of it instead, and exits 0 only
// if the verification catches both.
#include <stance/contact/models.hpp>
#include <stance/contact/verify.hpp>
#include <stance/stance.hpp>

#include <cstring>
#include <iostream>

namespace {

using namespace stance;
using namespace stance::contact;

struct NoSlipAlongFootX : AxisRow<RowAxes::Foot, RowKind::Linear, /*axis*/ 0> {
  static constexpr std::string_view kName = "NoSlipAlongFootX";
  static constexpr Activation kActivation = Activation::FrictionCone;
};

// Two mistakes a user could make, for --wrong: the bias left out, and the row along ground X instead
// of the foot's X (the velocity it constrains is still along the foot's X).
struct WithoutBias : NoSlipAlongFootX {
  static constexpr std::string_view kName = "WithoutBias";
  template <class S, class DC, class DB>
  static void rows(const ContactKinematics<S>& k, const RowOptions& options, const Eigen::MatrixBase<DC>& C_out,
                   const Eigen::MatrixBase<DB>& b_out) {
    NoSlipAlongFootX::rows(k, options, C_out, b_out);
    const_cast<DB&>(b_out.derived())(0) = S(0);
  }
};
struct GroundAxisRow : NoSlipAlongFootX {
  static constexpr std::string_view kName = "GroundAxisRow";
  template <class S, class DC, class DB>
  static void rows(const ContactKinematics<S>& k, const RowOptions& options, const Eigen::MatrixBase<DC>& C_out,
                   const Eigen::MatrixBase<DB>& b_out) {
    AxisRow<RowAxes::Ground, RowKind::Linear, 0>::rows(k, options, C_out, b_out);
  }
};

// A user model: press into the ground, no fore-aft slip along the foot, no twist.
using HeelSlide = decltype(NonPenetrate{} + NoSlipAlongFootX{} + NoTwistY{});
static_assert(HeelSlide::kRows == 3);
static_assert(HeelSlide::kReactions == (kFy | kFootFx | kMy));

}  // namespace

int main(int argc, char* argv[]) {
  ModelBuilder<double> builder("leg");
  builder.add_body("shank", "ground", Joint<double>::free("ground_shank", {"rx", "ry", "rz", "tx", "ty", "tz"}),
                   MassProperties<double>::from_moments(3.5, {0, -0.2, 0}, 0.05, 0.005, 0.05));
  builder.add_body("foot", "shank", Joint<double>::ball("ankle", {"ankle_x", "ankle_y", "ankle_z"}),
                   MassProperties<double>::from_moments(1.2, {0.1, -0.02, 0}, 0.001, 0.005, 0.005),
                   Transform<double>::translation({0, -0.43, 0}));
  const Model<double> model = builder.build();
  Eigen::VectorXd q(9), u(9);
  q << 0.1, 0.2, -0.1, 0.0, 1.0, 0.0, 0.3, -0.2, 0.1;
  u << 1.0, -0.5, 2.0, 0.3, -0.2, 0.1, 1.5, 0.7, -0.4;
  const int foot = model.body_index("foot");
  const Eigen::Vector3d p_BoP_B(0.05, -0.05, 0);
  // Tolerance: C and b against autodiff derivatives of the same kinematics in double, entries of
  // O(1) (m, rad, m/s); rounding leaves about 1e-15, and 1e-12 still catches any wrong term.
  constexpr double kTolerance = 1e-12;
  if (argc == 2 && std::strcmp(argv[1], "--wrong") == 0) {
    const double without_bias = verify_contact_rows<WithoutBias>(model, q, u, foot, p_BoP_B);
    const double ground_axis = verify_contact_rows<GroundAxisRow>(model, q, u, foot, p_BoP_B);
    std::cout << "largest error against autodiff: without the bias " << without_bias << ", along ground X " << ground_axis
              << " (each must exceed " << kTolerance << ")\n";
    return without_bias > kTolerance && ground_axis > kTolerance ? 0 : 1;
  }
  const double error = verify_contact_rows<HeelSlide>(model, q, u, foot, p_BoP_B);
  std::cout << "HeelSlide: " << HeelSlide::kRows << " rows (";
  for (std::string_view name : HeelSlide::kNames) std::cout << ' ' << name;
  std::cout << " ), largest error of C and b against autodiff: " << error << "\n";
  return error <= kTolerance ? 0 : 1;
}
