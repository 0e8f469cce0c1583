#include "mcpc/planner/finite_difference_hessian.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

namespace mcpc::planner {
namespace {

// A colouring: per variable its colour (-1: in no entry, never perturbed), and the count.
struct Colouring {
  std::vector<int> colour;
  int sparse_colours = 0, dense_colours = 0;
  int total() const { return sparse_colours + dense_colours; }
};

// Greedy colouring, the variables of highest degree first (Welsh and Powell's order). A sparse
// column may not share its colour with a sparse column that has a sparse neighbour in common
// with it (itself included), a dense column not with a dense column that has any neighbour in
// common with it (file comment of the header).
Colouring colour(const std::vector<std::vector<int>>& adjacent, const std::vector<int>& order,
                 const std::vector<char>& dense) {
  const std::size_t n = adjacent.size();
  Colouring out;
  out.colour.assign(n, -1);
  std::vector<int> forbidden;  // forbidden[c] == j: colour c is taken near column j
  for (const bool dense_pass : {false, true}) {
    const int offset = dense_pass ? out.sparse_colours : 0;
    int used = 0;
    forbidden.clear();
    for (const int j : order) {
      if (static_cast<bool>(dense[static_cast<std::size_t>(j)]) != dense_pass) continue;
      if (adjacent[static_cast<std::size_t>(j)].empty()) continue;
      for (const int i : adjacent[static_cast<std::size_t>(j)]) {
        if (!dense_pass && dense[static_cast<std::size_t>(i)]) continue;
        for (const int k : adjacent[static_cast<std::size_t>(i)]) {
          if (static_cast<bool>(dense[static_cast<std::size_t>(k)]) != dense_pass) continue;
          const int c = out.colour[static_cast<std::size_t>(k)];
          if (c >= 0) forbidden[static_cast<std::size_t>(c - offset)] = j;
        }
      }
      int c = 0;
      while (c < used && forbidden[static_cast<std::size_t>(c)] == j) ++c;
      if (c == used) {
        ++used;
        forbidden.push_back(-1);
      }
      out.colour[static_cast<std::size_t>(j)] = offset + c;
    }
    (dense_pass ? out.dense_colours : out.sparse_colours) = used;
  }
  return out;
}

}  // namespace

FiniteDifferenceHessian::FiniteDifferenceHessian(MotionProblem& problem, bool gauss_newton_cost)
    : problem_(problem), gauss_newton_cost_(gauss_newton_cost), n_(problem.variable_count()) {
  const int nh = problem.hessian_nonzeros();
  std::vector<int> rows(static_cast<std::size_t>(nh)), cols(static_cast<std::size_t>(nh));
  problem.hessian_structure(rows.data(), cols.data());
  std::vector<std::vector<int>> adjacent(static_cast<std::size_t>(n_));
  for (int e = 0; e < nh; ++e) {
    const int r = rows[static_cast<std::size_t>(e)], c = cols[static_cast<std::size_t>(e)];
    if (r < 0 || r >= n_ || c < 0 || c >= n_)
      throw std::invalid_argument("FiniteDifferenceHessian: Hessian entry " + std::to_string(e) +
                                  " (" + std::to_string(r) + ", " + std::to_string(c) +
                                  ") is outside the " + std::to_string(n_) + " variables");
    adjacent[static_cast<std::size_t>(r)].push_back(c);
    if (r != c) adjacent[static_cast<std::size_t>(c)].push_back(r);
  }
  // A variable in some entry is its own neighbour (the diagonal, whether or not it is listed).
  for (int j = 0; j < n_; ++j) {
    std::vector<int>& a = adjacent[static_cast<std::size_t>(j)];
    if (a.empty()) continue;
    a.push_back(j);
    std::sort(a.begin(), a.end());
    a.erase(std::unique(a.begin(), a.end()), a.end());
  }
  std::vector<int> order(static_cast<std::size_t>(n_));
  std::iota(order.begin(), order.end(), 0);
  const auto degree = [&](int j) { return adjacent[static_cast<std::size_t>(j)].size(); };
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return degree(a) > degree(b); });
  const std::size_t most = n_ > 0 ? degree(order.front()) : 0;
  // The dense threshold: of a few fractions of the largest degree, the one with fewest colours.
  Colouring best;
  std::vector<char> best_dense;
  for (const double fraction : {1.0, 0.75, 0.5, 0.35, 0.25, 0.15}) {
    std::vector<char> dense(static_cast<std::size_t>(n_), 0);
    for (int j = 0; j < n_; ++j)
      dense[static_cast<std::size_t>(j)] =
          fraction < 1.0 && static_cast<double>(degree(j)) > fraction * static_cast<double>(most);
    Colouring c = colour(adjacent, order, dense);
    if (best_dense.empty() || c.total() < best.total()) {
      best = std::move(c);
      best_dense = std::move(dense);
    }
  }
  dense_count_ = static_cast<int>(std::count(best_dense.begin(), best_dense.end(), 1));
  dense_colours_ = best.dense_colours;
  groups_.resize(static_cast<std::size_t>(best.total()));
  for (int j = 0; j < n_; ++j)
    if (best.colour[static_cast<std::size_t>(j)] >= 0)
      groups_[static_cast<std::size_t>(best.colour[static_cast<std::size_t>(j)])].columns.push_back(
          j);
  // Each entry from the columns that determine it: a dense column in every row, a sparse column
  // in the sparse rows.
  for (int e = 0; e < nh; ++e) {
    const int r = rows[static_cast<std::size_t>(e)], c = cols[static_cast<std::size_t>(e)];
    const bool dr = best_dense[static_cast<std::size_t>(r)] != 0;
    const bool dc = best_dense[static_cast<std::size_t>(c)] != 0;
    const bool from_c = dc || !dr;              // column c, row r
    const bool from_r = r != c && (dr || !dc);  // column r, row c
    const double weight = from_c && from_r ? 0.5 : 1.0;
    if (from_c)
      groups_[static_cast<std::size_t>(best.colour[static_cast<std::size_t>(c)])].picks.push_back(
          {e, r, c, weight});
    if (from_r)
      groups_[static_cast<std::size_t>(best.colour[static_cast<std::size_t>(r)])].picks.push_back(
          {e, c, r, weight});
  }
  jac_rows_.resize(static_cast<std::size_t>(problem.jacobian_nonzeros()));
  jac_cols_.resize(jac_rows_.size());
  problem.jacobian_structure(jac_rows_.data(), jac_cols_.data());
  jac_values_.setZero(static_cast<Eigen::Index>(jac_rows_.size()));
  base_.setZero(n_);
  perturbed_.setZero(n_);
  point_.setZero(n_);
  step_.setZero(n_);
  if (gauss_newton_cost_) cost_hessian_.setZero(nh);
}

bool FiniteDifferenceHessian::lagrangian_gradient(const double* z, double obj_factor,
                                                  const double* lambda, double* out) {
  if (!problem_.gradient(z, out) || !problem_.jacobian(z, jac_values_.data())) return false;
  for (int j = 0; j < n_; ++j) out[j] *= obj_factor;
  for (std::size_t e = 0; e < jac_rows_.size(); ++e)
    out[jac_cols_[e]] += jac_values_(static_cast<Eigen::Index>(e)) * lambda[jac_rows_[e]];
  return true;
}

bool FiniteDifferenceHessian::evaluate(const double* z, double obj_factor, const double* lambda,
                                       double* values) {
  const auto start = std::chrono::steady_clock::now();
  ++evaluations_;
  const auto done = [&](bool ok) {
    seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return ok;
  };
  const int nh = problem_.hessian_nonzeros();
  std::fill(values, values + nh, 0.0);
  const double differenced = gauss_newton_cost_ ? 0.0 : obj_factor;  // σ of the differences
  if (gauss_newton_cost_) {
    if (!problem_.hessian(z, cost_hessian_.data())) return done(false);
    for (int e = 0; e < nh; ++e) values[e] = obj_factor * cost_hessian_(e);
  }
  if (!lagrangian_gradient(z, differenced, lambda, base_.data())) return done(false);
  point_ = Eigen::Map<const Eigen::VectorXd>(z, n_);
  const double root_eps = std::sqrt(std::numeric_limits<double>::epsilon());
  for (const Group& group : groups_) {
    for (const int j : group.columns) {
      const double zj = z[j];
      point_(j) = zj + root_eps * std::max(1.0, std::abs(zj));
      step_(j) = point_(j) - zj;  // the step as represented
    }
    const bool ok = lagrangian_gradient(point_.data(), differenced, lambda, perturbed_.data());
    for (const int j : group.columns) point_(j) = z[j];
    if (!ok) return done(false);
    for (const Pick& p : group.picks)
      values[p.entry] += p.weight * (perturbed_(p.row) - base_(p.row)) / step_(p.column);
  }
  return done(true);
}

}  // namespace mcpc::planner
