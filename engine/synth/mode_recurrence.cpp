#include "taxidyn/synth/mode_recurrence.hpp"

#include <unsupported/Eigen/MatrixFunctions>

namespace taxidyn::synth {

ModeRecurrence discretize(double omega, double zeta, double gen_mass, double h) {
  ModeRecurrence r;
  if (omega == 0.0) {  // ζω = 0 too
    // Rigid mode: double integration of a linear force, exactly.
    r.a << 1.0, h, 0.0, 1.0;
    r.b0 << h * h / 3.0 / gen_mass, h / 2.0 / gen_mass;
    r.b1 << h * h / 6.0 / gen_mass, h / 2.0 / gen_mass;
    return r;
  }
  // z = [q, q̇, f, ḟ]: ż = S z with ḟ constant over the step; E = exp(S h).
  Eigen::Matrix4d s = Eigen::Matrix4d::Zero();
  s(0, 1) = 1.0;
  s(1, 0) = -omega * omega;
  s(1, 1) = -2.0 * zeta * omega;
  s(1, 2) = 1.0 / gen_mass;
  s(2, 3) = 1.0;
  // Balance first (z' = D z makes every entry of order ω): unbalanced, the ω² entry
  // costs expm's scaling and squaring ~1e-11 of accuracy.
  const Eigen::Vector4d d(omega, 1.0, gen_mass * omega, gen_mass * omega * omega);
  const Eigen::Matrix4d sb = d.asDiagonal() * s * d.cwiseInverse().asDiagonal();
  const Eigen::Matrix4d e = d.cwiseInverse().asDiagonal() * (sb * h).exp() * d.asDiagonal();
  // x_{n+1} = E11 x_n + E12 f_n + E13 (f_{n+1} − f_n)/h.
  r.a = e.topLeftCorner<2, 2>();
  const Eigen::Vector2d e12 = e.block<2, 1>(0, 2);
  const Eigen::Vector2d e13 = e.block<2, 1>(0, 3) / h;
  r.b0 = e12 - e13;
  r.b1 = e13;
  return r;
}

}  // namespace taxidyn::synth
