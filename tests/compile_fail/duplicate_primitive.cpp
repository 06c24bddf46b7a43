// Must not compile: a contact model with the same primitive twice (docs/design.md#primitives). Built by the
// `duplicate_primitive_is_rejected` test, which expects the static_assert's message. With
// STANCE_COMPILE_FAIL_CONTROL defined it composes distinct primitives and must compile, so that the
// test fails for the right reason only.
#include <stance/contact/models.hpp>

int main() {
#ifdef STANCE_COMPILE_FAIL_CONTROL
  using Model = decltype(stance::contact::Point{} + stance::contact::HoldRotY{});
#else
  using Model = decltype(stance::contact::Point{} + stance::contact::HoldY{});
#endif
  return Model::kRows;
}
