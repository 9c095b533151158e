#include "taxidyn/structure/modal_model.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>

namespace taxidyn::structure {

const char* modeKindName(ModeKind k) {
  switch (k) {
    case ModeKind::Bounce: return "bounce";
    case ModeKind::Pitch: return "pitch";
    case ModeKind::Flexible: return "flexible";
  }
  return "?";
}

ModalModel ModalModel::truncated(int p) const {
  ModalModel m{beam, {kind.begin(), kind.begin() + p}, omega.head(p), zeta.head(p),
               gen_mass.head(p), phi.leftCols(p), grav_force.head(p)};
  return m;
}

namespace {

// Sign rule (spec §1): w at node 1 positive, else the first non-negligible w.
void fixSign(const Beam& beam, Eigen::Ref<Eigen::VectorXd> v) {
  double wmax = 0.0;
  for (int k = 0; k < beam.nodes(); ++k) wmax = std::max(wmax, std::abs(v(beam.wDof(k))));
  for (int k = 0; k < beam.nodes(); ++k) {
    const double w = v(beam.wDof(k));
    if (std::abs(w) >= 1e-9 * wmax) {
      if (w < 0) v = -v;
      return;
    }
  }
}

}  // namespace

ModalModel buildModalModel(const Beam& beam) {
  const int n = beam.dofs();
  const Eigen::MatrixXd& K = beam.K();
  const Eigen::MatrixXd& M = beam.M();

  // Rigid modes are constructed: bounce (w = 1) and pitch about the cg (w = x − x_cg, θ = 1).
  Eigen::MatrixXd phi(n, n);
  phi.setZero();
  for (int k = 0; k < beam.nodes(); ++k) {
    phi(beam.wDof(k), 0) = 1.0;
    phi(beam.wDof(k), 1) = beam.x(k) - beam.xcg();
    phi(beam.thetaDof(k), 1) = 1.0;
  }

  // Flexible modes: generalized eigenproblem; the two lowest span the rigid space.
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> es(K, M);
  const Eigen::VectorXd& lam = es.eigenvalues();
  const Eigen::MatrixXd& vec = es.eigenvectors();

  ModalModel m{beam, std::vector<ModeKind>(n, ModeKind::Flexible), Eigen::VectorXd::Zero(n),
               Eigen::VectorXd::Zero(n), Eigen::VectorXd::Ones(n), phi, Eigen::VectorXd()};
  m.kind[0] = ModeKind::Bounce;
  m.kind[1] = ModeKind::Pitch;
  m.gen_mass(0) = phi.col(0).dot(M * phi.col(0));
  m.gen_mass(1) = phi.col(1).dot(M * phi.col(1));
  for (int j = 2; j < n; ++j) {
    Eigen::VectorXd v = vec.col(j);
    // Remove any rigid content left by round-off, then unit generalized mass.
    for (int r = 0; r < 2; ++r) {
      v -= (phi.col(r).dot(M * v) / m.gen_mass(r)) * phi.col(r);
    }
    v /= std::sqrt(v.dot(M * v));
    fixSign(beam, v);
    m.phi.col(j) = v;
    m.omega(j) = std::sqrt(std::max(lam(j), 0.0));
    m.zeta(j) = beam.params().damping;
  }
  m.grav_force = m.phi.transpose() * beam.gravityLoad();
  return m;
}

}  // namespace taxidyn::structure
