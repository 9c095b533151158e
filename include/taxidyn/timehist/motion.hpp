#pragma once
// Vehicle motion along the runway (spec §3): constant speed.
namespace taxidyn::timehist {

struct MotionParams {
  double speed = 528.0;    // V, forward speed [length/time]
  double duration = 10.0;  // run length [time]
  double start = 0.0;      // runway position of the foremost gear at t = 0 [length]
};

}  // namespace taxidyn::timehist
