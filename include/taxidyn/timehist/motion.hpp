#pragma once
// Vehicle motion along the runway (spec §3): constant speed.
#include <algorithm>
#include <vector>

#include "taxidyn/gear/gear.hpp"

namespace taxidyn::timehist {

struct MotionParams {
  double speed = 528.0;    // V, forward speed [length/time]
  double duration = 10.0;  // run length [time]
  double start = 0.0;      // runway position of the foremost gear at t = 0 [length]
};

// Runway position of each gear at t = 0: the foremost at motion.start, the others
// behind it by their distance aft of it [length].
inline std::vector<double> gearStartPositions(const std::vector<gear::GearParams>& gears, const MotionParams& motion) {
  double fore = gears.front().x;
  for (const gear::GearParams& g : gears) fore = std::min(fore, g.x);
  std::vector<double> x0;
  for (const gear::GearParams& g : gears) x0.push_back(motion.start - (g.x - fore));
  return x0;
}

}  // namespace taxidyn::timehist
