#pragma once
// Elementwise pow and tanh over arrays, written so the compiler vectorizes them (SSE2,
// or AVX2 where the processor has it): the two transcendental functions of the strut
// (air spring, seal friction), which the time history evaluates ~150,000 times in the
// reference run. libm's scalar calls cost ~20 ns each there, a third of the engine.
//
// Every lane computes the same IEEE operations in the same order (no FMA contraction,
// no reassociation), so a value does not depend on the batch it is in, its position in
// it, or the instruction set chosen at run time: the scalar forms below are batches of
// one and give the same bits.
//
// Accuracy (tests/common/vecmath_test.cpp): pow within (4 + |y·ln x|) ulp of the exact
// value, the log's rounding carried through exp; within 4 ulp on the air spring's range
// (x = V0/(V0 − A·s) ≤ 6, y = n ≤ 1.4); libm's is 0.5–1 ulp. tanh within 3 ulp, odd to
// the bit. Outside pow's fast path (x not positive and normal, |y·ln x| > 700, input not
// finite) the element is computed by std::pow.

namespace taxidyn::vm {

// out[i] = x[i]^y[i], i < n. out must not overlap x or y.
void pow(const double* x, const double* y, double* out, int n);
// out[i] = tanh(x[i]), i < n. out must not overlap x.
void tanh(const double* x, double* out, int n);

inline double pow(double x, double y) {
  double r;
  pow(&x, &y, &r, 1);
  return r;
}
inline double tanh(double x) {
  double r;
  tanh(&x, &r, 1);
  return r;
}

}  // namespace taxidyn::vm
