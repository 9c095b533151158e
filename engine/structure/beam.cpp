#include "taxidyn/structure/beam.hpp"

namespace taxidyn::structure {

Beam::Beam(const BeamParams& p) : p_(p), nodes_(p.elements + 1) {
  le_ = p.length / p.elements;
  mbar_ = p.weight / (p.gravity * p.length);
  const double L = le_;

  // Hermite cubic element: stiffness and consistent mass (spec §1).
  ke_ << 12, 6 * L, -12, 6 * L,
         6 * L, 4 * L * L, -6 * L, 2 * L * L,
         -12, -6 * L, 12, -6 * L,
         6 * L, 2 * L * L, -6 * L, 4 * L * L;
  ke_ *= p.ei / (L * L * L);
  me_ << 156, 22 * L, 54, -13 * L,
         22 * L, 4 * L * L, 13 * L, -3 * L * L,
         54, 13 * L, 156, -22 * L,
         -13 * L, -3 * L * L, -22 * L, 4 * L * L;
  me_ *= mbar_ * L / 420.0;

  // Assemble; gravity is the element weight as downward consistent nodal loads.
  const int n = dofs();
  K_.setZero(n, n);
  M_.setZero(n, n);
  pgrav_.setZero(n);
  const Eigen::Vector4d we = elementWeight();
  for (int e = 0; e < elements(); ++e) {
    const Eigen::Vector4i d = elementDofs(e);
    for (int i = 0; i < 4; ++i) {
      pgrav_(d(i)) -= we(i);
      for (int j = 0; j < 4; ++j) {
        K_(d(i), d(j)) += ke_(i, j);
        M_(d(i), d(j)) += me_(i, j);
      }
    }
  }
}

Eigen::Vector4d Beam::elementWeight() const {
  const Eigen::Vector4d g(p_.gravity, 0.0, p_.gravity, 0.0);
  return me_ * g;
}

double Beam::pitchInertia() const {
  // Bounce-pitch mass: u = w(x) = x − x_cg, θ = 1 through the consistent mass.
  Eigen::VectorXd u(dofs());
  for (int k = 0; k < nodes_; ++k) {
    u(wDof(k)) = x(k) - xcg();
    u(thetaDof(k)) = 1.0;
  }
  return u.dot(M_ * u);
}

}  // namespace taxidyn::structure
