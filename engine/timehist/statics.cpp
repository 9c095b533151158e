#include "taxidyn/timehist/statics.hpp"

#include <cmath>

#include "taxidyn/common/error.hpp"
#include "taxidyn/common/format.hpp"

namespace taxidyn::timehist {

namespace {

// Loads of a statically determinate gear layout carrying the beam's weight.
std::vector<double> gearLoads(const structure::Beam& beam,
                              const std::vector<gear::GearParams>& gears) {
  const double w = beam.params().weight;
  const double xcg = beam.xcg();
  if (gears.size() == 2) {
    const double x1 = beam.x(gears[0].node);
    const double x2 = beam.x(gears[1].node);
    const double r1 = w * (x2 - xcg) / (x2 - x1);
    const double r2 = w * (xcg - x1) / (x2 - x1);
    if (!(r1 > 0.0) || !(r2 > 0.0)) {
      throw ConfigError("", "gear",
                        "the centre of mass (x = " + shortest(xcg) +
                            ") is not between the gears; expected gears on both sides of it");
    }
    return {r1, r2};
  }
  if (gears.size() == 1 && std::abs(beam.x(gears[0].node) - xcg) <= 1e-9 * beam.params().length) {
    return {w};
  }
  throw ConfigError("", "gear",
                    std::to_string(gears.size()) +
                        " gears; expected two gears (a statically determinate layout)");
}

}  // namespace

StaticEquilibrium solveStatics(const structure::ModalModel& model,
                               const std::vector<gear::GearParams>& gears) {
  const structure::Beam& beam = model.beam;
  StaticEquilibrium st;
  const std::vector<double> loads = gearLoads(beam, gears);
  Eigen::VectorXd p = beam.gravityLoad();
  for (size_t g = 0; g < gears.size(); ++g) {
    st.gears.push_back(gear::staticState(gears[g], loads[g]));
    p(beam.wDof(gears[g].node)) += loads[g];
  }
  // Elastic deflection in each flexible mode; rigid coordinates are the reference.
  st.q = Eigen::VectorXd::Zero(model.modes());
  for (int j = 0; j < model.modes(); ++j) {
    if (model.kind[j] != structure::ModeKind::Flexible) continue;
    const double w2 = model.omega(j) * model.omega(j);
    st.q(j) = model.phi.col(j).dot(p) / (model.gen_mass(j) * w2);
  }
  return st;
}

}  // namespace taxidyn::timehist
