// A user-defined constraint primitive composed with the shipped ones and verified in one call.
//
// `NoSlipAlongFootX` holds the contact point still along the foot's long axis (frozen for the
// frame) — e.g. to model a heel that may slide sideways but not fore-aft. It costs one struct.
#include <stance/contact/models.hpp>
#include <stance/contact/verify.hpp>
#include <stance/stance.hpp>

#include <iostream>

namespace {

using namespace stance;
using namespace stance::contact;

struct NoSlipAlongFootX : AxisRow</*foot axes*/ true, /*angular*/ false, /*axis*/ 0> {
  static constexpr std::string_view kName = "NoSlipAlongFootX";
  static constexpr Activation kActivation = Activation::FrictionCone;
};

// A user model: press into the ground, no fore-aft slip along the foot, no twist.
using HeelSlide = decltype(NonPenetrate{} + NoSlipAlongFootX{} + NoTwistY{});
static_assert(HeelSlide::kRows == 3);
static_assert(HeelSlide::kReactions == (kFy | kFootFx | kMy));

}  // namespace

int main() {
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
  const double error = verify_contact_rows<HeelSlide>(model, q, u, model.body_index("foot"), Eigen::Vector3d(0.05, -0.05, 0));
  std::cout << "HeelSlide: " << HeelSlide::kRows << " rows (";
  for (std::string_view name : HeelSlide::kNames) std::cout << ' ' << name;
  std::cout << " ), largest error of C and b against autodiff: " << error << "\n";
  return error < 1e-12 ? 0 : 1;
}
