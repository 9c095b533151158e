#include "taxidyn/loads/load_recovery.hpp"

#include <algorithm>
#include <cstring>

namespace taxidyn::loads {

const char* gearQuantityName(GearQuantity q) {
  switch (q) {
    case GearQuantity::StrutForce: return "strut_force";
    case GearQuantity::TireForce: return "tire_force";
    case GearQuantity::Stroke: return "stroke";
    case GearQuantity::StrokeRate: return "stroke_rate";
  }
  return "?";
}

const char* gearQuantityUnit(GearQuantity q) {
  switch (q) {
    case GearQuantity::StrutForce:
    case GearQuantity::TireForce: return "force";
    case GearQuantity::Stroke: return "length";
    case GearQuantity::StrokeRate: return "length/time";
  }
  return "";
}

LoadRecovery::LoadRecovery(const structure::ModalModel& m)
    : p_(m.modes()),
      names_(m.channel_names),
      units_(m.channel_units),
      aq_(m.map_q),
      av_(m.map_v),
      aa_(m.map_a),
      af_(m.map_f),
      c_(m.map_c) {
  // The lift is an input after the gears.
  if (m.hasLift()) {
    af_.conservativeResize(Eigen::NoChange, af_.cols() + 1);
    af_.col(af_.cols() - 1) = m.map_l;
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

namespace {

constexpr int kRowsAtOnce = 4;  // samples summed together: the map read once for them

// Channel block `a` ((nx + ng + 1) × kBlock: the inputs' columns, then the constant) on
// S samples: y[s][k] = c_k + Σ_j a_jk·x_s[j] + Σ_g a_gk·f_s[g], each channel summed in
// input order, a product then a sum per term (the file is built without FMA
// contraction): the same bits for a sample whether it comes alone or with others, on
// AVX2 or the baseline. Taking S samples at a time reads the block once for them: on
// many modes it is too large for the first-level cache.
typedef double V4 __attribute__((vector_size(32)));
// Unaligned: the map and the rows are plain doubles. Always inlined (a V4 passed by
// value would cross a call boundary).
[[gnu::always_inline]] inline void load4(V4& v, const double* p) { std::memcpy(&v, p, sizeof v); }

template <int S>
[[gnu::always_inline]] inline void mapRows(const double* __restrict a, int nx, int ng, const double* const* x,
                                           const double* const* f, double* const* y, int n) {
  // Channels 0–3 of the block in lo, 4–7 in hi, per sample.
  const double* c = a + static_cast<size_t>(nx + ng) * 8;
  V4 lo[S], hi[S];
  for (int s = 0; s < S; ++s) load4(lo[s], c), load4(hi[s], c + 4);
  // The modal inputs' columns, then the forces': each times its value, per sample.
  auto add = [&](int count, const double* const* v) {
    for (int j = 0; j < count; ++j, a += 8) {
      V4 al, ah;
      load4(al, a);
      load4(ah, a + 4);
      for (int s = 0; s < S; ++s) {
        const double vj = v[s][j];
        lo[s] += al * vj;
        hi[s] += ah * vj;
      }
    }
  };
  add(nx, x);
  add(ng, f);
  for (int s = 0; s < S; ++s) {
    double out[8];
    std::memcpy(out, &lo[s], sizeof lo[s]);
    std::memcpy(out + 4, &hi[s], sizeof hi[s]);
    std::copy(out, out + n, y[s]);
  }
}

// `rows` ≤ kRowsAtOnce samples: all together when there are that many, else one by one.
#if defined(__x86_64__) && !defined(TAXIDYN_NO_CLONES)
__attribute__((target_clones("arch=x86-64-v4", "avx2", "default")))
#endif
void mapSamples(int rows, const double* a, int nx, int ng, const double* const* x, const double* const* f,
                double* const* y, int n) {
  if (rows == kRowsAtOnce) {
    mapRows<kRowsAtOnce>(a, nx, ng, x, f, y, n);
    return;
  }
  for (int s = 0; s < rows; ++s) mapRows<1>(a, nx, ng, x + s, f + s, y + s, n);
}

}  // namespace

void LoadRecovery::apply(const stream::Chunk& modal, const stream::Chunk& forces,
                         stream::Chunk& out, int col0, int every) const {
  static_assert(kBlock == 8, "mapRows is built for blocks of 8 channels");
  const int nc = channels();
  if (nc == 0) return;  // a run of gear channels only: no column col0 to address
  const int ng = static_cast<int>(af_.cols());
  // One matrix-vector product per sample: y = c + [A_q A_v A_a]·[q; q̇; q̈] + A_f·F,
  // a block of channels at a time in registers, kRowsAtOnce samples together.
  const int nx = 3 * p_, ni = nx + ng;
  const double* x[kRowsAtOnce];
  const double* f[kRowsAtOnce];
  double* y[kRowsAtOnce];
  int i = modal.firstRowOf(every);
  for (; i < modal.rows; i += kRowsAtOnce * every) {
    const int rows = std::min(kRowsAtOnce, (modal.rows - i + every - 1) / every);
    for (int b = 0; b < blocks_; ++b) {
      for (int s = 0; s < rows; ++s) {
        x[s] = &modal.data(i + s * every, 0);
        f[s] = &forces.data(i + s * every, 0);
        y[s] = &out.data(i + s * every, col0 + b * kBlock);
      }
      const double* a = &amap_[static_cast<size_t>(b) * (ni + 1) * kBlock];
      const int n = std::min(kBlock, nc - b * kBlock);
      mapSamples(rows, a, nx, ng, x, f, y, n);
    }
  }
}

}  // namespace taxidyn::loads
