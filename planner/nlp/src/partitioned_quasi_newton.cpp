#include "partitioned_quasi_newton.hpp"

#include <algorithm>
#include <cmath>

namespace mcpc::planner::detail {

namespace {
// The update rule. SR1 (from B = 0) models indefinite curvature, but on the weight shift its blocks
// were so indefinite that IPOPT's inertia correction added δ ≈ 1e4 on most iterations (703
// iterations against Gauss–Newton's 385, docs/convergence.md); Powell's damped BFGS keeps every
// block positive definite (Nocedal and Wright, procedure 18.2), so Gauss–Newton + blocks is too.
constexpr bool kDampedBfgs = true;
// SR1 skips an update whose denominator |rᵀs| is below this fraction of ‖r‖‖s‖ (Nocedal and
// Wright, eq. 6.26): the update would be unbounded.
constexpr double kSr1Skip = 1e-8;
// Damped BFGS: the first update of a block starts from B = (sᵀy / sᵀs) I, and skips a step
// without positive curvature. (‖y‖/‖s‖, the largest curvature, made the weight shift's steps
// tiny: 260 iterations at μ = 0.1 with the dual infeasibility stuck near 60.)
constexpr double kDamping = 0.2;
}  // namespace

PartitionedQuasiNewton::PartitionedQuasiNewton(std::vector<Element> elements, int variables,
                                               long jacobian_nonzeros)
    : elements_(std::move(elements)), jacobian_nonzeros_(jacobian_nonzeros) {
  std::size_t largest = 0;
  blocks_.resize(elements_.size());
  for (std::size_t v = 0; v < elements_.size(); ++v) {
    const std::size_t nl = elements_[v].locals->size();
    largest = std::max(largest, nl);
    blocks_[v].setZero(static_cast<Eigen::Index>(nl), static_cast<Eigen::Index>(nl));
  }
  z_last_.setZero(variables);
  jacobian_last_.assign(static_cast<std::size_t>(jacobian_nonzeros), 0.0);
  s_.setZero(static_cast<Eigen::Index>(largest));
  y_.setZero(static_cast<Eigen::Index>(largest));
  r_.setZero(static_cast<Eigen::Index>(largest));
}

void PartitionedQuasiNewton::reset() {
  for (Eigen::MatrixXd& B : blocks_) B.setZero();
  has_last_ = false;
  statistics_ = {};
}

void PartitionedQuasiNewton::update(const double* z, const double* jacobian, const double* lambda) {
  const long nz = z_last_.size();
  const bool same = has_last_ && std::equal(z, z + nz, z_last_.data());
  if (has_last_ && !same) {
    for (std::size_t v = 0; v < elements_.size(); ++v) {
      const Element& e = elements_[v];
      const std::vector<int>& locals = *e.locals;
      const Eigen::Index nl = static_cast<Eigen::Index>(locals.size());
      auto s = s_.head(nl);
      auto y = y_.head(nl);
      auto r = r_.head(nl);
      for (Eigen::Index l = 0; l < nl; ++l) {
        const int var = locals[static_cast<std::size_t>(l)];
        s(l) = z[var] - z_last_(var);
      }
      const double s_norm = s.norm();
      if (s_norm == 0.0) {
        ++statistics_.skipped;
        continue;
      }
      y.setZero();
      long entry = e.jac_begin;
      const std::vector<std::vector<int>>& rows = *e.row_locals;
      for (std::size_t row = 0; row < rows.size(); ++row) {
        const double mult = lambda[e.row_begin + static_cast<int>(row)];
        for (const int l : rows[row]) {
          y(l) += mult * (jacobian[entry] - jacobian_last_[static_cast<std::size_t>(entry)]);
          ++entry;
        }
      }
      Eigen::MatrixXd& B = blocks_[v];
      if (kDampedBfgs) {
        if (B.isZero(0.0)) {
          // The mean curvature along the first step, sᵀy / sᵀs (none seen: wait for a step
          // with positive curvature).
          const double scale = s.dot(y) / (s_norm * s_norm);
          if (!(scale > 0.0)) {
            ++statistics_.skipped;
            continue;
          }
          B.diagonal().setConstant(scale);
        }
        r.noalias() = B * s;  // Bs
        const double sBs = s.dot(r), sy = s.dot(y);
        if (!(sBs > 0.0)) {
          ++statistics_.skipped;
          continue;
        }
        const double theta = sy >= kDamping * sBs ? 1.0 : (1.0 - kDamping) * sBs / (sBs - sy);
        // y ← θ y + (1 − θ) B s, then B ← B − Bs sᵀB / sᵀBs + y yᵀ / sᵀy (sᵀy ≥ 0.2 sᵀBs > 0).
        y = theta * y + (1.0 - theta) * r;
        const double sy_damped = s.dot(y);
        B.noalias() -= (r / sBs) * r.transpose();
        B.noalias() += (y / sy_damped) * y.transpose();
        ++statistics_.updates;
        continue;
      }
      r.noalias() = y - B * s;
      const double denominator = r.dot(s);
      if (!(std::abs(denominator) > kSr1Skip * s_norm * r.norm())) {
        ++statistics_.skipped;
        continue;
      }
      B.noalias() += (r / denominator) * r.transpose();
      ++statistics_.updates;
    }
  }
  std::copy(z, z + nz, z_last_.data());
  std::copy(jacobian, jacobian + jacobian_nonzeros_, jacobian_last_.data());
  has_last_ = true;
}

void PartitionedQuasiNewton::add(double* values) const {
  for (std::size_t v = 0; v < elements_.size(); ++v) {
    const Eigen::MatrixXd& B = blocks_[v];
    const std::vector<int>& index = *elements_[v].hessian_index;
    std::size_t p = 0;
    for (Eigen::Index a = 0; a < B.rows(); ++a)
      for (Eigen::Index b = 0; b <= a; ++b) values[index[p++]] += B(a, b);
  }
}

}  // namespace mcpc::planner::detail
