#pragma once
// Exact orientation of three points given in single precision: the sign of twice the signed area
// of (a, b, c), positive when counter-clockwise. A floating-point filter answers almost every
// call (Shewchuk, "Adaptive precision floating-point arithmetic and fast robust geometric
// predicates", 1997, orient2d stage A); when its error bound cannot decide, the determinant is
// summed exactly as an expansion: products of two floats are exact in double, and their sum is
// accumulated with error-free two-sums.

#include <cmath>

namespace machtex::detail {

inline void two_sum(double a, double b, double* sum, double* error) {
  const double x = a + b;
  const double bv = x - a, av = x - bv;
  *sum = x;
  *error = (a - av) + (b - bv);
}

// Sign (-1, 0, 1) of det [b - a, c - a], exact for float inputs.
inline int orient2d_sign(float ax, float ay, float bx, float by, float cx, float cy) {
  const double detleft = (double(ax) - cx) * (double(by) - cy);
  const double detright = (double(ay) - cy) * (double(bx) - cx);
  const double det = detleft - detright;
  constexpr double kEpsilon = 1.1102230246251565e-16;  // 2^-53
  constexpr double kErrBound = (3.0 + 16.0 * kEpsilon) * kEpsilon;
  const double bound = kErrBound * (std::abs(detleft) + std::abs(detright));
  if (det > bound) return 1;
  if (-det > bound) return -1;
  // Exact: det = ax by - ax cy - bx ay + bx cy + cx ay - cx by, every product exact in double.
  const double terms[6] = {double(ax) * by, -double(ax) * cy, -double(bx) * ay,
                           double(bx) * cy, double(cx) * ay, -double(cx) * by};
  double e[7];
  int n = 0;
  for (double q : terms) {
    for (int i = 0; i < n; ++i) two_sum(q, e[i], &q, &e[i]);
    e[n++] = q;
  }
  for (int i = n - 1; i >= 0; --i)
    if (e[i] != 0) return e[i] > 0 ? 1 : -1;
  return 0;
}

}  // namespace machtex::detail
