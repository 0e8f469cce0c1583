// Evaluating a polynomial from its coefficients, lowest order first (Horner's rule).
#pragma once

namespace mcpc::model {

// p(s) = c[0] + s (c[1] + s (c[2] + … + s c[count − 1])), with `count` ≥ 1 coefficients read as
// c[k] (an Eigen vector or row, a std::array, …). count − 1 multiplications and additions.
template <typename S, typename Coefficients>
S horner(const Coefficients& c, int count, const S& s) {
  S result = c[count - 1];
  for (int k = count - 2; k >= 0; --k) result = result * s + c[k];
  return result;
}

}  // namespace mcpc::model
