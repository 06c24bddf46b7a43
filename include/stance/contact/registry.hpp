#pragma once
/// The named contact models that stance ships, in one list: the command-line tools, their help
/// texts, the demo's plots and the tests all read it, so a model added here is offered everywhere.
///
/// Each entry has the name used on command lines and in output files, a one-line description, how
/// its rows are solved (hard constraints, or weighted least squares for the time-dependent models)
/// and a factory that places the model on a foot body. The models are those of Hamner et al. 2010
/// and 2013 (Rolling, Point, Weld) and of Dorn et al. 2012 (the foot-axis models, SinglePoint and
/// MultiPoint); see docs/contact-models.md.

#include "stance/contact/constraint_system.hpp"

#include <array>
#include <string>
#include <string_view>

namespace stance::contact {

/// How a contact model's rows are solved.
enum class Solve {
  Hard,      ///< every row holds exactly (rank-revealing constrained solve)
  Weighted,  ///< rows weighted in [0, 1], weighted least squares
};

/// One named contact model.
template <class S> struct ContactModelEntry {
  std::string_view name;         ///< command-line and output name, lower case ("rolling")
  std::string_view description;  ///< one line: its rows and the paper that defines it
  Solve solve = Solve::Hard;
  /// The contact model on `body`, named `name` in outputs, with the activation parameters `activation`.
  Contact<S> (*make)(const std::string& name, const std::string& body, const ActivationParameters& activation) = nullptr;
};

namespace detail {

template <class ContactModelT, class S>
Contact<S> make_at_cop(const std::string& name, const std::string& body, const ActivationParameters& p) {
  return Contact<S>::template at_cop<ContactModelT>(name, body, p);
}

/// A time-dependent model with its default parameters.
template <class TimeDependentModel, class S>
Contact<S> make_time_dependent(const std::string& name, const std::string& body, const ActivationParameters& p) {
  return Contact<S>::time_dependent(name, body, TimeDependentModel{}, p);
}

/// MultiPoint: a Ball at the CoP and the foot-normal row at gait2392's five calcaneus points (in the
/// sole plane through the CoP), mirrored for a body whose name ends in "_l" (OpenSim's naming of
/// left-side bodies).
template <class S> Contact<S> make_multi_point(const std::string& name, const std::string& body, const ActivationParameters& p) {
  const bool left = body.size() >= 2 && body.compare(body.size() - 2, 2, "_l") == 0;
  return Contact<S>::time_dependent(name, body, MultiPoint::gait2392(left), p);
}

}  // namespace detail

/// Every named contact model, in the order the tools list and compare them.
template <class S = double> const std::array<ContactModelEntry<S>, 9>& contact_models() {
  static const std::array<ContactModelEntry<S>, 9> models = {{
      {"rolling", "NonPenetrate + NoSlipX + NoSlipZ + NoTwistY at the CoP, ground axes (Hamner et al. 2010, 2013)", Solve::Hard,
       &detail::make_at_cop<Rolling, S>},
      {"point", "HoldX + HoldY + HoldZ at the CoP: forces, no moment (Hamner et al. 2013)", Solve::Hard, &detail::make_at_cop<Point, S>},
      {"weld", "Point + HoldRotX + HoldRotY + HoldRotZ at the CoP: forces and moments (Hamner et al. 2013)", Solve::Hard,
       &detail::make_at_cop<Weld, S>},
      {"ball", "FootLinX + FootLinY + FootLinZ at the CoP, foot axes (Dorn et al. 2012)", Solve::Hard, &detail::make_at_cop<Ball, S>},
      {"universal", "Ball + FootRotY (Dorn et al. 2012)", Solve::Hard, &detail::make_at_cop<Universal, S>},
      {"hinge", "Ball + FootRotX + FootRotY: free about the foot's Z (Dorn et al. 2012)", Solve::Hard, &detail::make_at_cop<Hinge, S>},
      {"footweld", "Ball + FootRotX + FootRotY + FootRotZ, foot axes (Dorn et al. 2012)", Solve::Hard, &detail::make_at_cop<FootWeld, S>},
      {"singlepoint", "FootWeld at the CoP, rotational weights Hinge -> FootWeld -> Ball along the foot (Dorn et al. 2012)",
       Solve::Weighted, &detail::make_time_dependent<SinglePoint, S>},
      {"multipoint", "Ball at the CoP + foot-normal rows at five sole points, weighted by their distance from the CoP (Dorn et al. 2012)", Solve::Weighted,
       &detail::make_multi_point<S>},
  }};
  return models;
}

/// The names of `contact_models()`, joined by `separator` (for help texts and messages).
template <class S = double> std::string contact_model_list(std::string_view separator = ", ") {
  std::string out;
  for (const ContactModelEntry<S>& m : contact_models<S>()) {
    if (!out.empty()) out += separator;
    out += m.name;
  }
  return out;
}

/// The entry named `name`. @throws std::invalid_argument naming `name` and every known model.
template <class S = double> const ContactModelEntry<S>& contact_model(std::string_view name) {
  for (const ContactModelEntry<S>& m : contact_models<S>())
    if (m.name == name) return m;
  throw std::invalid_argument(stance::detail::concat("unknown contact model '", name, "' (known: ", contact_model_list<S>(), ")"));
}

}  // namespace stance::contact
