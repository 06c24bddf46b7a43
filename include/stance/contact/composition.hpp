#pragma once
/// Compile-time composition of primitives (docs/design.md#primitives): `A + B` is the contact model
/// whose rows are A's then B's. Models flatten, so `+` is associative; a primitive may appear only once.

#include "stance/contact/primitive.hpp"

#include <array>
#include <tuple>
#include <type_traits>

namespace stance::contact {

namespace detail {
template <class T, class... Ts> inline constexpr bool contains_v = (std::is_same_v<T, Ts> || ...);
template <class... Ts> struct all_distinct : std::true_type {};
template <class T, class... Ts>
struct all_distinct<T, Ts...> : std::bool_constant<!contains_v<T, Ts...> && all_distinct<Ts...>::value> {};
}  // namespace detail

template <class... Ps> struct ContactModel {
  static_assert((is_primitive_v<Ps> && ...), "a contact model is made of primitives");
  static_assert(detail::all_distinct<Ps...>::value, "a primitive appears twice in a contact model");

  using Primitives = std::tuple<Ps...>;
  static constexpr int kPrimitives = static_cast<int>(sizeof...(Ps));
  static constexpr int kRows = (0 + ... + Ps::kRows);
  static constexpr unsigned kReactions = (0u | ... | Ps::kReactions);
  static constexpr std::array<std::string_view, sizeof...(Ps)> kNames{Ps::kName...};
  static constexpr std::array<int, sizeof...(Ps)> kRowsOf{Ps::kRows...};
  static constexpr std::array<Activation, sizeof...(Ps)> kActivations{Ps::kActivation...};

  /// Writes the model's rows in declaration order into C (kRows × n) and b (kRows).
  template <class S, class DC, class DB>
  static void rows(const ContactKinematics<S>& k, const RowOptions& options, const Eigen::MatrixBase<DC>& C_out,
                   const Eigen::MatrixBase<DB>& b_out) {
    DC& C = const_cast<DC&>(C_out.derived());
    DB& b = const_cast<DB&>(b_out.derived());
    int row = 0;
    (
        [&] {
          Ps::rows(k, options, C.middleRows(row, Ps::kRows), b.segment(row, Ps::kRows));
          row += Ps::kRows;
        }(),
        ...);
  }

  /// 6 × kRows: each row's unit wrench [moment; force] at P in ground axes, in declaration order.
  template <class S> static Eigen::Matrix<S, 6, kRows> wrench_directions(const ContactKinematics<S>& k) {
    Eigen::Matrix<S, 6, kRows> W;
    int row = 0;
    ((W.template middleCols<Ps::kRows>(row) = Ps::wrench_directions(k), row += Ps::kRows), ...);
    return W;
  }

  /// The reaction wrench on the foot at P in ground axes, [M; F] (N·m, N), for each column of the
  /// multipliers λ (kRows × k) of this contact's rows (docs/design.md#acceleration-rows), written to
  /// `wrench_out` (6 × k).
  template <class S, class DL, class DW>
  static void reaction(const ContactKinematics<S>& k, const Eigen::MatrixBase<DL>& lambda, const Eigen::MatrixBase<DW>& wrench_out) {
    const_cast<DW&>(wrench_out.derived()).noalias() = wrench_directions(k) * lambda;
  }
};

template <class T> struct is_contact_model : std::false_type {};
template <class... Ps> struct is_contact_model<ContactModel<Ps...>> : std::true_type {};

namespace detail {
template <class T> struct as_contact_model { using type = ContactModel<T>; };
template <class... Ps> struct as_contact_model<ContactModel<Ps...>> { using type = ContactModel<Ps...>; };
template <class A, class B> struct concat;
template <class... As, class... Bs> struct concat<ContactModel<As...>, ContactModel<Bs...>> {
  using type = ContactModel<As..., Bs...>;
};
template <class T> inline constexpr bool composable_v = is_primitive_v<T> || is_contact_model<T>::value;
}  // namespace detail

template <class A, class B, class = std::enable_if_t<detail::composable_v<A> && detail::composable_v<B>>>
constexpr auto operator+(A, B) {
  return typename detail::concat<typename detail::as_contact_model<A>::type, typename detail::as_contact_model<B>::type>::type{};
}

}  // namespace stance::contact
