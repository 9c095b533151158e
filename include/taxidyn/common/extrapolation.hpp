#pragma once

// Extrapolation of a sampled sequence past its latest sample.

namespace taxidyn {

// The parabola through the latest sample u0 and the two before it (u1, u2), h samples
// on: Newton's backward form u0 + ∇u·h + ∇²u·h(h + 1)/2. line(): the line through u0
// and u1 (∇²u = 0).
struct BackwardParabola {
  double u = 0.0, d1 = 0.0, d2 = 0.0;  // the latest value, its first and second backward differences

  BackwardParabola(double u0, double u1, double u2) : u(u0), d1(u0 - u1), d2((u0 - u1) - (u1 - u2)) {}
  static BackwardParabola line(double u0, double u1) {
    BackwardParabola p(u0, u1, u1);
    p.d2 = 0.0;
    return p;
  }
  double at(double h) const { return u + d1 * h + d2 * (h * (h + 1.0) / 2.0); }
};

}  // namespace taxidyn
