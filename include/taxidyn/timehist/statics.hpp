#pragma once
// Static equilibrium on the flat runway (spec §4): the initial state of every run.
#include <Eigen/Dense>
#include <vector>

#include "taxidyn/gear/gear.hpp"
#include "taxidyn/structure/modal_model.hpp"

namespace taxidyn::timehist {

struct StaticEquilibrium {
  std::vector<gear::GearStatic> gears;  // per gear: load R, stroke s_0, tire deflection δ_0
  Eigen::VectorXd q;  // static modal coordinates of all modes of the model (rigid = 0) [modal]
};

// Gear loads from the rigid-body statics of the beam (two gears), then s_0, δ_0 and
// the elastic static deflection q_j = φ_jᵀ(P_grav + P_gear)/(M_j ω_j²) per flexible
// mode. The deflection in p modes is the first p entries (the truncated statics).
// Throws ConfigError if the gear layout is statically indeterminate or unstable.
StaticEquilibrium solveStatics(const structure::ModalModel& model,
                               const std::vector<gear::GearParams>& gears);

}  // namespace taxidyn::timehist
