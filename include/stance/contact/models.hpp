#pragma once
/// The contact models of the papers, literally as they define them (DESIGN §5.1).

#include "stance/contact/composition.hpp"
#include "stance/contact/primitives.hpp"

namespace stance::contact {

/// 000_…, 002_…: four rows in ground axes; reactions Fx Fy Fz My.
using Rolling = decltype(NonPenetrate{} + NoSlipX{} + NoSlipZ{} + NoTwistY{});
/// 000_…: forces only, no moment.
using Point = decltype(HoldX{} + HoldY{} + HoldZ{});
/// 000_…: forces and all moments.
using Weld = decltype(Point{} + HoldRotX{} + HoldRotY{} + HoldRotZ{});
/// 001_…, foot axes, weights [1 1 1 | 0 0 0].
using Ball = decltype(FootLinX{} + FootLinY{} + FootLinZ{});
/// 001_…, [1 1 1 | 0 1 0].
using Universal = decltype(Ball{} + FootRotY{});
/// 001_…, [1 1 1 | 1 1 0].
using Hinge = decltype(Ball{} + FootRotX{} + FootRotY{});
/// 001_…, [1 1 1 | 1 1 1].
using FootWeld = decltype(Ball{} + FootRotX{} + FootRotY{} + FootRotZ{});

}  // namespace stance::contact
