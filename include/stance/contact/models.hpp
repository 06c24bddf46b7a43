#pragma once
/// The contact models of the papers, literally as they define them (docs/design.md#primitives).

#include "stance/contact/composition.hpp"
#include "stance/contact/primitives.hpp"

namespace stance::contact {

/// Hamner et al. 2013, Hamner et al. 2010: four rows in ground axes; reactions Fx Fy Fz My.
using Rolling = decltype(NonPenetrate{} + NoSlipX{} + NoSlipZ{} + NoTwistY{});
/// Hamner et al. 2013: forces only, no moment.
using Point = decltype(HoldX{} + HoldY{} + HoldZ{});
/// Hamner et al. 2013: forces and all moments.
using Weld = decltype(Point{} + HoldRotX{} + HoldRotY{} + HoldRotZ{});
/// Dorn et al. 2012, foot axes, weights [1 1 1 | 0 0 0].
using Ball = decltype(FootLinX{} + FootLinY{} + FootLinZ{});
/// Dorn et al. 2012, [1 1 1 | 0 1 0].
using Universal = decltype(Ball{} + FootRotY{});
/// Dorn et al. 2012, [1 1 1 | 1 1 0].
using Hinge = decltype(Ball{} + FootRotX{} + FootRotY{});
/// Dorn et al. 2012, [1 1 1 | 1 1 1].
using FootWeld = decltype(Ball{} + FootRotX{} + FootRotY{} + FootRotZ{});

}  // namespace stance::contact
