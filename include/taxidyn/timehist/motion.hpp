#pragma once
// Vehicle motion along the runway (airframe spec §4): a start speed and a constant
// acceleration (0: constant speed, the reference's; < 0: a rollout that stops and holds).
// One Motion answers the distance run X(t), the speed V(t) and the time t(X) at which a
// distance is reached: every stage that needs where the wheels are asks it.
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "taxidyn/gear/gear.hpp"

namespace taxidyn::timehist {

struct MotionParams {
  double speed = 528.0;       // V(0), forward speed at t = 0 [length/time]
  double acceleration = 0.0;  // dV/dt until V reaches 0 (then it holds) [length/time²]
  double duration = 10.0;     // run length [time]
  double start = 0.0;         // runway position of the foremost gear at t = 0 [length]
};

class Motion {
 public:
  explicit Motion(const MotionParams& p)
      : v0_(p.speed),
        a_(p.acceleration),
        t_stop_(a_ < 0 ? -v0_ / a_ : std::numeric_limits<double>::infinity()),
        x_stop_(a_ < 0 ? -0.5 * v0_ * v0_ / a_ : std::numeric_limits<double>::infinity()) {}

  // X(t) = V0·t + a·t²/2 (exactly V0·t at constant speed), held after a stop.
  double distance(double t) const {
    if (a_ == 0.0) return v0_ * t;
    if (t >= t_stop_) return x_stop_;
    return v0_ * t + 0.5 * a_ * t * t;
  }
  double speed(double t) const {
    if (a_ == 0.0) return v0_;
    return t >= t_stop_ ? 0.0 : v0_ + a_ * t;
  }
  // The time X reaches x ≥ 0, +inf if it never does (stopped short of it). The root of
  // a·t²/2 + V0·t − x in the form without cancellation: 2x / (V0 + sqrt(V0² + 2ax)).
  double timeAt(double x) const {
    if (a_ == 0.0) return x / v0_;
    if (x >= x_stop_) return x == x_stop_ ? t_stop_ : std::numeric_limits<double>::infinity();
    return 2.0 * x / (v0_ + std::sqrt(v0_ * v0_ + 2.0 * a_ * x));
  }

 private:
  double v0_, a_, t_stop_, x_stop_;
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
