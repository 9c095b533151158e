#pragma once
// The runway's smooth interpolant of sampled profiles (internal to the runway stage):
// common/hermite.hpp's cubic as a profile sample, so the integrators need no breakpoint
// at the samples.
#include "taxidyn/common/hermite.hpp"
#include "taxidyn/runway/profile.hpp"

namespace taxidyn::runway {

inline ProfileSample hermite(double x, double x0, double x1, double r0, double r1, double d0, double d1) {
  const HermiteValue v = taxidyn::hermite(x, x0, x1, r0, r1, d0, d1);
  return {v.value, v.slope};
}

}  // namespace taxidyn::runway
