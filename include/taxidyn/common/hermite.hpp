#pragma once
// Cubic Hermite interpolation on one interval: the value and slope at x of the cubic
// that takes values r0, r1 and slopes d0, d1 at x0 < x1. Its slope is continuous across
// samples when neighbouring intervals share the slope at their common sample (C¹); its
// curvature jumps. The runway's sampled profiles and the plain hybrid's decoupling
// estimate (the higher modes between samples, synth::HigherModes) use it.
namespace taxidyn {

struct HermiteValue {
  double value;
  double slope;  // d value / dx
};

inline HermiteValue hermite(double x, double x0, double x1, double r0, double r1, double d0, double d1) {
  const double h = x1 - x0;
  const double t = (x - x0) / h;
  const double t2 = t * t;
  const double t3 = t2 * t;
  // Basis functions and their derivatives in t.
  const double h00 = 2 * t3 - 3 * t2 + 1, h10 = t3 - 2 * t2 + t, h01 = -2 * t3 + 3 * t2, h11 = t3 - t2;
  const double g00 = 6 * t2 - 6 * t, g10 = 3 * t2 - 4 * t + 1, g01 = -6 * t2 + 6 * t, g11 = 3 * t2 - 2 * t;
  return {h00 * r0 + h10 * h * d0 + h01 * r1 + h11 * h * d1, (g00 * r0 + g01 * r1) / h + g10 * d0 + g11 * d1};
}

}  // namespace taxidyn
