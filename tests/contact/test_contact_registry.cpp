// The registry of named contact models (contact/registry.hpp): every entry builds the model its name
// says, in every scalar, and the list is what the tools and the demo's scripts read.
#include <stance/contact/registry.hpp>

#include "support/scalars.hpp"

#include <catch2/catch.hpp>

#include <set>
#include <string>

using namespace stance;
using stance::testing::Scalars;

namespace {

/// The rows each named model must have: the compositions of Hamner et al. 2010/2013 and Dorn et al.
/// 2012, counted from their definitions (not from ContactModelRows), and per point for MultiPoint.
int expected_rows(const std::string& name) {
  if (name == "rolling") return 4;
  if (name == "point" || name == "ball" || name == "multipoint") return 3;
  if (name == "universal") return 4;
  if (name == "hinge") return 5;
  return 6;  // weld, footweld, singlepoint
}

}  // namespace

TEMPLATE_LIST_TEST_CASE("every registered contact model builds the model its name says", "[contact][registry]", Scalars) {
  using S = TestType;
  contact::ActivationParameters p;
  p.force_threshold = 17.0;
  std::set<std::string> names;
  for (const contact::ContactModelEntry<S>& entry : contact::contact_models<S>()) {
    const std::string name(entry.name);
    INFO(name);
    CHECK(names.insert(name).second);  // unique
    CHECK_FALSE(entry.description.empty());
    REQUIRE(entry.make != nullptr);
    const contact::Contact<S> c = entry.make("foot", "calcn_l", p);
    CHECK(c.name == "foot");
    CHECK(c.body == "calcn_l");
    CHECK(c.activation.force_threshold == 17.0);
    CHECK(c.contact_model.rows == expected_rows(name));
    CHECK(c.time_dependent() == (entry.solve == contact::Solve::Weighted));
    CHECK(&contact::contact_model<S>(name) == &entry);
  }
  CHECK(names == std::set<std::string>{"rolling", "point", "weld", "ball", "universal", "hinge", "footweld", "singlepoint",
                                       "multipoint"});
}

TEST_CASE("MultiPoint's points are mirrored for a left foot", "[contact][registry]") {
  const contact::ContactModelEntry<double>& multi = contact::contact_model("multipoint");
  const contact::Contact<double> right = multi.make("r", "calcn_r", {});
  const contact::Contact<double> left = multi.make("l", "calcn_l", {});
  // The CoP and five sole points.
  REQUIRE(right.points() == 6);
  REQUIRE(left.points() == 6);
  const contact::MultiPoint* r = right.time_dependent_model<contact::MultiPoint>();
  const contact::MultiPoint* l = left.time_dependent_model<contact::MultiPoint>();
  REQUIRE(r != nullptr);
  REQUIRE(l != nullptr);
  CHECK(right.time_dependent_model<contact::SinglePoint>() == nullptr);
  REQUIRE(r->points_B.size() == 5);
  for (int i = 0; i < 5; ++i) {
    const auto& pr = r->points_B[static_cast<std::size_t>(i)];
    const auto& pl = l->points_B[static_cast<std::size_t>(i)];
    CHECK(pl.x() == pr.x());
    CHECK(pl.y() == pr.y());
    CHECK(pl.z() == -pr.z());
  }
}

TEST_CASE("an unknown contact model name is an error that lists the known ones", "[contact][registry]") {
  CHECK(contact::contact_model_list() == "rolling, point, weld, ball, universal, hinge, footweld, singlepoint, multipoint");
  CHECK(contact::contact_model_list("|").find("rolling|point|") == 0);
  try {
    contact::contact_model("rollin");
    FAIL("no exception");
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    CHECK(what.find("'rollin'") != std::string::npos);
    CHECK(what.find("rolling, point") != std::string::npos);
  }
}
