#pragma once
/// A composed contact model seen at run time: its primitives' names, row counts and activation rules,
/// and its rows and wrench directions through two function pointers. The compile-time model stays the
/// single source of truth (`ContactModelRows::of<Rolling>()` reads everything from the type); the run-time
/// view is what lets a constraint system hold feet of different contact models in one container, and lets a
/// command-line tool pick a model by name.

#include "stance/contact/composition.hpp"

#include <string>
#include <vector>

namespace stance::contact {

template <class S> struct ContactModelRows {
  using RowsRef = Eigen::Ref<MatrixX<S>, 0, Eigen::OuterStride<>>;
  using BiasRef = Eigen::Ref<VectorX<S>>;
  using WrenchRef = Eigen::Ref<Eigen::Matrix<S, 6, Eigen::Dynamic>, 0, Eigen::OuterStride<>>;

  int rows = 0;                              ///< kRows of the contact model
  unsigned reactions = 0;                    ///< kReactions
  std::vector<std::string> primitive_names;  ///< in declaration order
  std::vector<int> primitive_rows;           ///< rows of each primitive
  std::vector<int> primitive_first_row;      ///< first row of each primitive within the contact model
  std::vector<Activation> activations;       ///< activation rule of each primitive
  void (*write_rows)(const ContactKinematics<S>&, const RowOptions&, RowsRef C, BiasRef b) = nullptr;
  void (*write_wrench_directions)(const ContactKinematics<S>&, WrenchRef W) = nullptr;

  int primitives() const { return static_cast<int>(primitive_names.size()); }

  template <class ContactModelT> static ContactModelRows of() {
    static_assert(is_contact_model<ContactModelT>::value || is_primitive_v<ContactModelT>,
                  "ContactModelRows::of needs a contact model or a primitive");
    using Composed = typename detail::as_contact_model<ContactModelT>::type;
    ContactModelRows out;
    out.rows = Composed::kRows;
    out.reactions = Composed::kReactions;
    int first = 0;
    for (int i = 0; i < Composed::kPrimitives; ++i) {
      const auto index = static_cast<std::size_t>(i);
      out.primitive_names.emplace_back(Composed::kNames[index]);
      out.primitive_rows.push_back(Composed::kRowsOf[index]);
      out.primitive_first_row.push_back(first);
      out.activations.push_back(Composed::kActivations[index]);
      first += Composed::kRowsOf[index];
    }
    out.write_rows = [](const ContactKinematics<S>& k, const RowOptions& options, RowsRef C, BiasRef b) {
      Composed::rows(k, options, C, b);
    };
    out.write_wrench_directions = [](const ContactKinematics<S>& k, WrenchRef W) { W = Composed::wrench_directions(k); };
    return out;
  }
};

}  // namespace stance::contact
