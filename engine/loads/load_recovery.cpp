#include "taxidyn/loads/load_recovery.hpp"

#include <algorithm>

namespace taxidyn::loads {

const char* recoveryName(Recovery r) { return r == Recovery::ModeDisplacement ? "md" : "fs"; }

const char* gearQuantityName(GearQuantity q) {
  switch (q) {
    case GearQuantity::StrutForce: return "strut_force";
    case GearQuantity::TireForce: return "tire_force";
    case GearQuantity::Stroke: return "stroke";
    case GearQuantity::StrokeRate: return "stroke_rate";
  }
  return "?";
}

int cutElement(const CutParams& cut) {
  return cut.side == CutSide::Aft ? cut.node : cut.node - 1;
}

double cutValue(const CutParams& cut, const Eigen::Vector4d& fe) {
  // Force of the aft part on the fore part: −(fore end) aft of a node, +(aft end) fore of it.
  const int i = cut.load == CutLoad::Shear ? 0 : 1;
  return cut.side == CutSide::Aft ? -fe(i) : fe(2 + i);
}

Eigen::Vector4d elementEndForces(const structure::Beam& beam, int element,
                                 const Eigen::VectorXd& u, const Eigen::VectorXd& udd) {
  const Eigen::Vector4i d = beam.elementDofs(element);
  Eigen::Vector4d ue, ae;
  for (int i = 0; i < 4; ++i) {
    ue(i) = u(d(i));
    ae(i) = udd(d(i));
  }
  return beam.ke() * ue + beam.me() * ae + beam.elementWeight();
}

LoadRecovery::LoadRecovery(const structure::ModalModel& modes,
                           const std::vector<int>& gear_nodes, const std::vector<CutParams>& cuts,
                           const OutputParams& out)
    : p_(modes.modes()) {
  const int ng = static_cast<int>(gear_nodes.size());
  int n = static_cast<int>(cuts.size() * out.recovery.size() + out.displacement_nodes.size() +
                           out.acceleration_nodes.size());
  aq_.setZero(n, p_);
  av_.setZero(n, p_);
  aa_.setZero(n, p_);
  af_.setZero(n, ng);
  c_.setZero(n);
  for (const CutParams& cut : cuts) {
    for (Recovery rec : out.recovery) addCut(modes, gear_nodes, cut, rec);
  }
  // Nodal outputs: w and ẅ from the mode shapes.
  for (int node : out.displacement_nodes) {
    aq_.row(names_.size()) = modes.wRow(node);
    names_.push_back("node" + std::to_string(node + 1) + ".w");
    units_.push_back("length");
  }
  for (int node : out.acceleration_nodes) {
    aa_.row(names_.size()) = modes.wRow(node);
    names_.push_back("node" + std::to_string(node + 1) + ".acc");
    units_.push_back("length/time^2");
  }
  joinMaps();
}

void LoadRecovery::joinMaps() {
  const int nc = channels(), ni = 3 * p_ + static_cast<int>(af_.cols());
  Eigen::MatrixXd a(nc, ni + 1);
  a << aq_, av_, aa_, af_, c_;
  blocks_ = (nc + kBlock - 1) / kBlock;
  amap_.assign(static_cast<size_t>(blocks_) * (ni + 1) * kBlock, 0.0);
  for (int b = 0; b < blocks_; ++b) {
    for (int j = 0; j <= ni; ++j) {
      for (int k = 0; k < kBlock && b * kBlock + k < nc; ++k) {
        amap_[(static_cast<size_t>(b) * (ni + 1) + j) * kBlock + k] = a(b * kBlock + k, j);
      }
    }
  }
}

void LoadRecovery::addCut(const structure::ModalModel& m, const std::vector<int>& gear_nodes,
                          const CutParams& cut, Recovery rec) {
  const structure::Beam& beam = m.beam;
  const int row = static_cast<int>(names_.size());
  names_.push_back(cut.name + "." + recoveryName(rec));
  units_.push_back(cut.load == CutLoad::Shear ? "force" : "force*length");
  const int e = cutElement(cut);
  const Eigen::Vector4i d = beam.elementDofs(e);

  if (rec == Recovery::ModeDisplacement) {
    // md: the cut's row of k_e·u_e, u from the modes (source Eq. 24).
    Eigen::Vector4d sel = Eigen::Vector4d::Zero();
    const int i = cut.load == CutLoad::Shear ? 0 : 1;
    if (cut.side == CutSide::Aft) sel(i) = -1.0; else sel(2 + i) = 1.0;
    const Eigen::RowVector4d krow = sel.transpose() * beam.ke();
    for (int k = 0; k < 4; ++k) aq_.row(row) += krow(k) * m.phi.row(d(k));
    return;
  }

  // fs: equilibrium of the free body fore of the cut, moments about the cut point.
  // V or M = Σ_{e∈E} r_eᵀ m_e (ü_e + g_e) − Σ_{k∈N} r_kᵀ (F_strut,k − (C u̇)_k),
  // r = rigid virtual motion of the free body (translation, or rotation about the cut).
  const double xc = beam.x(cut.node);
  const int last_node = cut.side == CutSide::Aft ? cut.node : cut.node - 1;  // nodes 0..last_node
  const int n_elem = cut.side == CutSide::Aft ? cut.node : cut.node;         // elements 0..n_elem-1
  auto rw = [&](int node) { return cut.load == CutLoad::Shear ? 1.0 : beam.x(node) - xc; };
  const double rt = cut.load == CutLoad::Shear ? 0.0 : 1.0;

  Eigen::VectorXd z = Eigen::VectorXd::Zero(beam.dofs());   // Σ L_eᵀ m_e r_e
  for (int el = 0; el < n_elem; ++el) {
    const Eigen::Vector4d r(rw(el), rt, rw(el + 1), rt);
    const Eigen::Vector4d mr = beam.me() * r;
    const Eigen::Vector4i de = beam.elementDofs(el);
    for (int k = 0; k < 4; ++k) z(de(k)) += mr(k);
    c_(row) += r.dot(beam.elementWeight());
  }
  Eigen::VectorXd rho = Eigen::VectorXd::Zero(beam.dofs());  // r at the free body's nodes
  for (int k = 0; k <= last_node; ++k) {
    rho(beam.wDof(k)) = rw(k);
    rho(beam.thetaDof(k)) = rt;
  }
  aa_.row(row) = z.transpose() * m.phi;
  // Modal damping forces C·u̇ = M Σ_j φ_j 2ζ_jω_j q̇_j at the free body's DOFs.
  const Eigen::RowVectorXd rm = rho.transpose() * beam.M() * m.phi;
  av_.row(row) = rm.cwiseProduct((2.0 * m.zeta.cwiseProduct(m.omega)).transpose());
  for (size_t g = 0; g < gear_nodes.size(); ++g) {
    if (gear_nodes[g] <= last_node) af_(row, g) = -rw(gear_nodes[g]);
  }
}

LoadRecovery LoadRecovery::restricted(const std::vector<int>& keep,
                                      const Eigen::VectorXd& q_fixed) const {
  LoadRecovery r = *this;
  const int nk = static_cast<int>(keep.size());
  r.p_ = nk;
  r.aq_.resize(channels(), nk);
  r.av_.resize(channels(), nk);
  r.aa_.resize(channels(), nk);
  r.c_ = c_ + aq_ * q_fixed;
  for (int k = 0; k < nk; ++k) {
    const int j = keep[k];
    r.aq_.col(k) = aq_.col(j);
    r.av_.col(k) = av_.col(j);
    r.aa_.col(k) = aa_.col(j);
    r.c_ -= aq_.col(j) * q_fixed(j);
  }
  r.joinMaps();
  return r;
}

void LoadRecovery::apply(const stream::Chunk& modal, const stream::Chunk& forces,
                         stream::Chunk& out, int col0, int every) const {
  const int nc = channels();
  const int ng = static_cast<int>(af_.cols());
  // One matrix-vector product per sample: y = c + [A_q A_v A_a]·[q; q̇; q̈] + A_f·F,
  // a block of channels at a time in registers, each summed in input order.
  const int nx = 3 * p_, ni = nx + ng;
  for (int i = modal.firstRowOf(every); i < modal.rows; i += every) {
    const double* x = &modal.data(i, 0);
    const double* f = &forces.data(i, 0);
    double* y = &out.data(i, col0);
    for (int b = 0; b < blocks_; ++b) {
      const double* a = &amap_[static_cast<size_t>(b) * (ni + 1) * kBlock];
      using Block = Eigen::Matrix<double, kBlock, 1>;
      Block acc = Eigen::Map<const Block>(a + ni * kBlock);  // the constant
      for (int j = 0; j < nx; ++j, a += kBlock) acc += Eigen::Map<const Block>(a) * x[j];
      for (int g = 0; g < ng; ++g, a += kBlock) acc += Eigen::Map<const Block>(a) * f[g];
      const int n = std::min(kBlock, nc - b * kBlock);
      for (int k = 0; k < n; ++k) y[b * kBlock + k] = acc(k);
    }
  }
}

}  // namespace taxidyn::loads
