#pragma once
// Free-free Euler–Bernoulli beam: finite-element assembly (spec §1).
#include <Eigen/Dense>

namespace taxidyn::structure {

// A uniform beam of equal elements; x is measured aft from node 1.
struct BeamParams {
  int elements = 12;        // number of equal elements [-]
  double length = 1200.0;   // total length [length]
  double weight = 55296.0;  // total weight [force]
  double ei = 2.9e9;        // bending rigidity [force·length²]
  double damping = 0.02;    // modal damping ratio of the flexible modes [-]
  double gravity = 386.088; // gravitational acceleration [length/time²]
};

// Assembled FE model. Global DOF numbering follows the spec: w at nodes 0..N-1,
// then θ at nodes 0..N-1 (0-based here; the spec's coordinate k is index k-1).
class Beam {
 public:
  explicit Beam(const BeamParams& p);

  int nodes() const { return nodes_; }
  int elements() const { return nodes_ - 1; }
  int dofs() const { return 2 * nodes_; }
  int wDof(int node) const { return node; }             // index of w at node
  int thetaDof(int node) const { return nodes_ + node; }  // index of θ at node
  double x(int node) const { return node * le_; }        // node position [length]
  double elementLength() const { return le_; }
  double massPerLength() const { return mbar_; }         // [mass/length]
  double totalMass() const { return mbar_ * le_ * elements(); }  // [mass]
  double xcg() const { return 0.5 * le_ * elements(); }  // centre of mass [length]
  double pitchInertia() const;                           // about the cg [mass·length²]
  const BeamParams& params() const { return p_; }

  // Element matrices for [w_a, θ_a, w_b, θ_b] (all elements are equal).
  const Eigen::Matrix4d& ke() const { return ke_; }
  const Eigen::Matrix4d& me() const { return me_; }
  // Global DOF indices of element e's end vector.
  Eigen::Vector4i elementDofs(int e) const {
    return {wDof(e), thetaDof(e), wDof(e + 1), thetaDof(e + 1)};
  }

  const Eigen::MatrixXd& K() const { return K_; }
  const Eigen::MatrixXd& M() const { return M_; }
  // Consistent nodal load of the beam's own weight (downward) [force, force·length].
  const Eigen::VectorXd& gravityLoad() const { return pgrav_; }
  // m_e·g_e: the element's weight as end forces (upward support reactions).
  Eigen::Vector4d elementWeight() const;

 private:
  BeamParams p_;
  int nodes_;
  double le_;
  double mbar_;
  Eigen::Matrix4d ke_, me_;
  Eigen::MatrixXd K_, M_;
  Eigen::VectorXd pgrav_;
};

}  // namespace taxidyn::structure
