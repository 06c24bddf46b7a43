#pragma once
/// stance: constrained multibody dynamics and induced acceleration analysis. Umbrella header.

#include "stance/algorithm/aba.hpp"
#include "stance/algorithm/center_of_mass.hpp"
#include "stance/algorithm/crba.hpp"
#include "stance/algorithm/dynamics_terms.hpp"
#include "stance/algorithm/energy.hpp"
#include "stance/algorithm/jacobian.hpp"
#include "stance/algorithm/kinematics.hpp"
#include "stance/algorithm/momentum.hpp"
#include "stance/algorithm/rnea.hpp"
#include "stance/contact/activation.hpp"
#include "stance/contact/contact_set.hpp"
#include "stance/contact/models.hpp"
#include "stance/model/data.hpp"
#include "stance/model/model.hpp"
#include "stance/solver/constrained_solver.hpp"
#include "stance/solver/weighted_solver.hpp"
