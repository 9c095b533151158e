#include "taxidyn/gear/gear.hpp"

#include <algorithm>
#include <cmath>

#include "taxidyn/common/error.hpp"
#include "taxidyn/common/format.hpp"
#include "taxidyn/common/vecmath.hpp"

namespace taxidyn::gear {

bool airExhausted(const GearParams& g, double s) {
  return !(g.piston_area * s < g.air_volume);  // also true for NaN
}

namespace {

// Each law with a transcendental function in three parts, so that the batch below and
// the one-at-a-time form share them: the argument, the function (vm::pow, vm::tanh),
// and the force from its value.

// F_air = P_0·A_a·r^n, r = V_0/(V_0 − A_a·s), the gas compression ratio; r = 1 when
// extended past the top (s < 0), where the gas stays at P_0 (and 1^n is exactly 1).
double compression(const GearParams& g, double s) {
  return s < 0.0 ? 1.0 : g.air_volume / (g.air_volume - g.piston_area * s);
}
double airFromPower(const GearParams& g, double r_n) { return g.air_pressure * g.piston_area * r_n; }

// F_fric = F_c·tanh(ṡ/v_ε).
double frictionArgument(const GearParams& g, double sdot) { return sdot / g.friction_speed; }
double frictionFromTanh(const GearParams& g, double th) { return g.friction * th; }

}  // namespace

double airForce(const GearParams& g, double s) {
  return airFromPower(g, vm::pow(compression(g, s), g.polytropic));
}

double hydraulicForce(const GearParams& g, double sdot) {
  const double c = sdot >= 0.0 ? g.orifice_compression : g.orifice_extension;
  return c * sdot * std::abs(sdot);
}

double frictionForce(const GearParams& g, double sdot) {
  return frictionFromTanh(g, vm::tanh(frictionArgument(g, sdot)));
}

double stopForce(const GearParams& g, double s) {
  if (s < 0.0) return g.stop_stiffness * s;  // top-out: holds the hanging wheel
  if (s > g.stroke_max) return g.stop_stiffness * (s - g.stroke_max);  // bottoming
  return 0.0;
}

StrutForce strutForce(const GearParams& g, double s, double sdot) {
  return {airForce(g, s), hydraulicForce(g, sdot), frictionForce(g, sdot), stopForce(g, s)};
}

void strutForceTotals(const GearParams* gears, int ng, const double* s, const double* sdot,
                      double* total, int n) {
  // The laws above, their transcendental functions taken for the whole batch at once
  // (vecmath.hpp: the same bits as one at a time).
  constexpr int kBatch = 64;
  double ratio[kBatch], expo[kBatch], speed[kBatch], pw[kBatch], th[kBatch];
  for (int b = 0; b < n; b += kBatch) {
    const int m = std::min(n - b, kBatch);
    const int g0 = b % ng;  // the gear of element b
    for (int i = 0, g = g0; i < m; ++i, g = g + 1 == ng ? 0 : g + 1) {
      const GearParams& gi = gears[g];
      ratio[i] = compression(gi, s[b + i]);
      expo[i] = gi.polytropic;
      speed[i] = frictionArgument(gi, sdot[b + i]);
    }
    vm::pow(ratio, expo, pw, m);
    vm::tanh(speed, th, m);
    for (int i = 0, g = g0; i < m; ++i, g = g + 1 == ng ? 0 : g + 1) {
      const GearParams& gi = gears[g];
      const StrutForce f{airFromPower(gi, pw[i]), hydraulicForce(gi, sdot[b + i]),
                         frictionFromTanh(gi, th[i]), stopForce(gi, s[b + i])};
      total[b + i] = f.total();
    }
  }
}

double tireForce(const GearParams& g, double delta, double delta_dot) {
  if (!(delta > 0.0)) return 0.0;  // wheel off the ground
  return std::max(0.0, g.tire_stiffness * delta + g.tire_damping * delta_dot);
}

GearStatic staticState(const GearParams& g, double load) {
  const std::string key = "gear." + g.name;
  const double f0 = g.air_pressure * g.piston_area;
  double s0;
  if (load >= f0) {
    // Inside the air spring's range: invert F_air in closed form.
    s0 = g.air_volume / g.piston_area * (1.0 - std::pow(f0 / load, 1.0 / g.polytropic));
    if (s0 > g.stroke_max) {
      // On the bottoming stop: F_air(s) + k_stop (s − s_max) = R, solved by bisection.
      double lo = g.stroke_max;
      double hi = std::nextafter(g.air_volume / g.piston_area, 0.0);
      for (int it = 0; it < 200 && hi - lo > 0.0; ++it) {
        const double mid = 0.5 * (lo + hi);
        if (mid <= lo || mid >= hi) break;
        (airForce(g, mid) + stopForce(g, mid) > load ? hi : lo) = mid;
      }
      s0 = 0.5 * (lo + hi);
    }
  } else {
    // Below the preload: the strut sits on its top-out stop.
    s0 = (load - f0) / g.stop_stiffness;
  }
  // The stroke must carry the load (a load beyond what the air can hold has no root).
  const double residual = std::isfinite(s0) ? airForce(g, s0) + stopForce(g, s0) - load : NAN;
  if (!std::isfinite(load) || !std::isfinite(s0) || airExhausted(g, s0) ||
      !(std::abs(residual) <= 1e-9 * std::abs(load))) {
    throw ConfigError("", key,
                      "no static stroke carries the static load " + shortest(load) +
                          "; expected a strut that can carry it within its air volume");
  }
  return {load, s0, (load + g.unsprung_weight) / g.tire_stiffness};
}

double staticStiffness(const GearParams& g, double s) {
  if (s < 0) return g.stop_stiffness;
  // d/ds of P_0·A_a·(V_0/(V_0 − A_a·s))^n, plus the bottoming stop beyond s_max.
  const double air = g.polytropic * airForce(g, s) * g.piston_area / (g.air_volume - g.piston_area * s);
  return s > g.stroke_max ? air + g.stop_stiffness : air;
}

}  // namespace taxidyn::gear
