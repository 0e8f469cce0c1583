// Minimum of a non-polynomial function over an interval (collision distance, paper section 5.3):
// golden-section search with an a-posteriori check.
//
// Golden-section search finds the minimum of a unimodal function on [lo, hi] to a tolerance in
// t, shrinking the bracket by 1/φ per evaluation. A distance along a motion need not be unimodal,
// so the result is checked afterwards: f is sampled at `check_samples` evenly spaced points
// (endpoints included) and if a sample is lower than the search's minimum by more than
// `value_tolerance`, the search restarts on the two grid cells around the best sample (at most
// `max_restarts` times). `verified` says the final minimum is no higher than every check sample.
// The check can only detect wells wider than the grid spacing; it is a check, not a proof.
#pragma once

#include <cmath>
#include <utility>

namespace mcpc::taylor {

struct GoldenSectionOptions {
  double t_tolerance = 1e-6;       // stop when the bracket is shorter than this (same unit as t)
  double value_tolerance = 1e-12;  // slack of the a-posteriori comparison (unit of f)
  int max_evaluations = 200;       // per search
  int check_samples = 17;          // a-posteriori grid, endpoints included (>= 2)
  int max_restarts = 3;
};

struct GoldenSectionResult {
  double t = 0.0;         // argmin found
  double value = 0.0;     // f(t)
  int evaluations = 0;    // all calls of f, check included
  int restarts = 0;       // how often the check moved the search
  bool verified = false;  // final value <= every check sample + value_tolerance
};

namespace detail {

// One golden-section search on [lo, hi]; endpoints are candidates too (minimum on the boundary).
template <typename F>
std::pair<double, double> golden_section_search(F& f, double lo, double hi,
                                                const GoldenSectionOptions& options,
                                                int& evaluations) {
  constexpr double kInvPhi = 0.61803398874989484820;  // 1/φ = φ - 1
  double a = lo, b = hi;
  double x1 = b - kInvPhi * (b - a), x2 = a + kInvPhi * (b - a);
  double f1 = f(x1), f2 = f(x2);
  evaluations += 2;
  int budget = options.max_evaluations - 2;
  while (b - a > options.t_tolerance && budget-- > 0) {
    if (f1 <= f2) {
      b = x2;
      x2 = x1;
      f2 = f1;
      x1 = b - kInvPhi * (b - a);
      f1 = f(x1);
    } else {
      a = x1;
      x1 = x2;
      f1 = f2;
      x2 = a + kInvPhi * (b - a);
      f2 = f(x2);
    }
    ++evaluations;
  }
  std::pair<double, double> best = f1 <= f2 ? std::pair{x1, f1} : std::pair{x2, f2};
  const double f_lo = f(lo), f_hi = f(hi);
  evaluations += 2;
  if (f_lo < best.second) best = {lo, f_lo};
  if (f_hi < best.second) best = {hi, f_hi};
  return best;
}

}  // namespace detail

template <typename F>
GoldenSectionResult golden_section_minimum(F&& f, double lo, double hi,
                                           const GoldenSectionOptions& options = {}) {
  GoldenSectionResult result;
  auto [t, v] = detail::golden_section_search(f, lo, hi, options, result.evaluations);
  const int samples = options.check_samples < 2 ? 2 : options.check_samples;
  const double step = (hi - lo) / static_cast<double>(samples - 1);
  for (;;) {
    int best_index = -1;
    double best_sample = v;
    for (int i = 0; i < samples; ++i) {
      const double ti = lo + step * i;
      const double fi = f(ti);
      ++result.evaluations;
      if (fi < best_sample - options.value_tolerance) {
        best_sample = fi;
        best_index = i;
      }
    }
    if (best_index < 0) {
      result.verified = true;
      break;
    }
    // A lower sample than the search found: the function is not unimodal here. Keep the sample
    // and refine around it.
    t = lo + step * best_index;
    v = best_sample;
    if (result.restarts == options.max_restarts) break;
    ++result.restarts;
    const double sub_lo = std::fmax(lo, t - step), sub_hi = std::fmin(hi, t + step);
    auto [t2, v2] = detail::golden_section_search(f, sub_lo, sub_hi, options, result.evaluations);
    if (v2 < v) {
      t = t2;
      v = v2;
    }
  }
  result.t = t;
  result.value = v;
  return result;
}

}  // namespace mcpc::taylor
