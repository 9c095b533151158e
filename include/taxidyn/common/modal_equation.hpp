#pragma once
// The modal equation of motion, one place for every method that integrates or
// synthesizes it: M_j q̈_j + 2 ζ_j ω_j M_j q̇_j + ω_j² M_j q_j = f_j, so
//   q̈_j = f_j / M_j − c_j q̇_j − k_j q_j,  c_j = 2 ζ_j ω_j,  k_j = ω_j².
#include <Eigen/Dense>

namespace taxidyn {

// The per-mode coefficients of the equation, from frequencies [rad/time], damping
// ratios and generalized masses.
struct ModalCoefficients {
  Eigen::VectorXd c, k, minv;  // 2ζω [1/time], ω² [1/time²], 1/M [1/mass]
  ModalCoefficients() = default;
  ModalCoefficients(const Eigen::VectorXd& omega, const Eigen::VectorXd& zeta, const Eigen::VectorXd& gen_mass)
      : c(2.0 * zeta.cwiseProduct(omega)), k(omega.cwiseProduct(omega)), minv(gen_mass.cwiseInverse()) {}
  // q̈ of a mode of coefficients minv, c, k under the modal force f at displacement q and
  // velocity qd, into qdd (for kernels that keep the coefficients in their own arrays).
  // T: double, or a vector of them (the synthesis's kernel: GCC vector extensions; by
  // reference, so that no vector crosses a call by value).
  template <class T>
  static void acceleration(T& qdd, const T& minv, const T& c, const T& k, const T& f, const T& q, const T& qd) {
    qdd = minv * f - c * qd - k * q;
  }
  // q̈ of mode j.
  double acceleration(int j, double f, double q, double qd) const {
    double qdd;
    acceleration(qdd, minv(j), c(j), k(j), f, q, qd);
    return qdd;
  }
  // The same for modes 0..n−1 at once (contiguous arrays; vectorizes).
  void accelerations(int n, const double* __restrict f, const double* __restrict q, const double* __restrict qd,
                     double* __restrict qdd) const {
    for (int j = 0; j < n; ++j) qdd[j] = acceleration(j, f[j], q[j], qd[j]);
  }
};

}  // namespace taxidyn
