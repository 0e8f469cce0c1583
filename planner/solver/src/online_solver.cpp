#include "mcpc/planner/online_solver.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <stdexcept>
#include <utility>
#include <vector>

namespace mcpc::planner {
namespace {

using Clock = std::chrono::steady_clock;
constexpr double kInfinite = 1e19;    // |bound| at or beyond: no bound (the problem writes 2e19)
constexpr double kKappaSigma = 1e10;  // IPOPT's κ_Σ: bound multipliers within μ/(κ w) … κ μ/w
constexpr double kKappaEpsilon = 10.0;  // μ decreases when the barrier error is below κ_ε μ

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// The interior-point iteration on one problem (one call of solve_online).
class Iteration {
 public:
  Iteration(MotionProblem& problem, const OnlineSettings& settings, OnlineReport& report,
            Clock::time_point start)
      : p_(problem), s_(settings), report_(report), start_(start) {
    n_ = p_.variable_count();
    m_ = p_.constraint_count();
    zl_.resize(n_);
    zu_.resize(n_);
    gl_.resize(m_);
    gu_.resize(m_);
    jr_.resize(static_cast<std::size_t>(p_.jacobian_nonzeros()));
    jc_.resize(jr_.size());
    p_.jacobian_structure(jr_.data(), jc_.data());
    jv_.resize(static_cast<Eigen::Index>(jr_.size()));
    hr_.resize(static_cast<std::size_t>(p_.hessian_nonzeros()));
    hc_.resize(hr_.size());
    p_.hessian_structure(hr_.data(), hc_.data());
    hv_.resize(static_cast<Eigen::Index>(hr_.size()));
    read_bounds();
    analyse();
  }

  // Bounds with the problem's current margins (again after a margin round).
  void read_bounds() {
    p_.bounds(zl_.data(), zu_.data(), gl_.data(), gu_.data());
    for (int i = 0; i < m_; ++i)
      if (gl_(i) > gu_(i))
        gl_(i) = gu_(i) = 0.5 * (gl_(i) + gu_(i));  // a margin wider than its range: its middle
  }

  // The free variables, the row kinds, each row's entries and the groups of inequality rows
  // sharing their columns.
  void analyse() {
    position_.assign(static_cast<std::size_t>(n_), -1);
    free_.clear();
    for (int j = 0; j < n_; ++j)
      if (zl_(j) < zu_(j)) {
        position_[static_cast<std::size_t>(j)] = static_cast<int>(free_.size());
        free_.push_back(j);
      }
    nf_ = static_cast<int>(free_.size());
    kind_.assign(static_cast<std::size_t>(m_), 0);
    equality_.clear();
    for (int i = 0; i < m_; ++i) {
      if (gl_(i) == gu_(i)) {
        kind_[static_cast<std::size_t>(i)] = 1;
        equality_.push_back(i);
      } else if (gl_(i) > -kInfinite || gu_(i) < kInfinite) {
        kind_[static_cast<std::size_t>(i)] = 2;
      }
    }
    // Entries per row (free columns only), sorted by column.
    std::vector<std::vector<std::pair<int, int>>> rows(static_cast<std::size_t>(m_));
    for (std::size_t k = 0; k < jr_.size(); ++k) {
      const int col = position_[static_cast<std::size_t>(jc_[k])];
      if (col >= 0) rows[static_cast<std::size_t>(jr_[k])].push_back({col, static_cast<int>(k)});
    }
    std::map<std::vector<int>, int> by_pattern;
    groups_.clear();
    row_group_.assign(static_cast<std::size_t>(m_), -1);
    for (int i = 0; i < m_; ++i) {
      auto& entries = rows[static_cast<std::size_t>(i)];
      std::sort(entries.begin(), entries.end());
      if (kind_[static_cast<std::size_t>(i)] != 2 || entries.empty()) continue;
      std::vector<int> pattern;
      for (const auto& e : entries)
        if (pattern.empty() || pattern.back() != e.first) pattern.push_back(e.first);
      auto [it, inserted] = by_pattern.try_emplace(pattern, static_cast<int>(groups_.size()));
      if (inserted) {
        Group group;
        group.columns = pattern;
        groups_.push_back(std::move(group));
      }
      Group& g = groups_[static_cast<std::size_t>(it->second)];
      g.row_start.push_back(static_cast<int>(g.entry_k.size()));
      g.rows.push_back(i);
      std::size_t at = 0;
      for (const auto& e : entries) {
        while (g.columns[at] != e.first) ++at;
        g.entry_position.push_back(static_cast<int>(at));
        g.entry_k.push_back(e.second);
      }
      row_group_[static_cast<std::size_t>(i)] = it->second;
    }
    for (Group& g : groups_) g.row_start.push_back(static_cast<int>(g.entry_k.size()));
    // Variables pinned by an equality row of one free entry.
    pinned_.assign(static_cast<std::size_t>(n_), 0);
    pins_.clear();
    for (const int i : equality_) {
      const auto& entries = rows[static_cast<std::size_t>(i)];
      if (entries.size() != 1) continue;
      const int j = free_[static_cast<std::size_t>(entries[0].first)];
      pinned_[static_cast<std::size_t>(j)] = 1;
      pins_.push_back({i, j, entries[0].second});
    }
    // Equality rows' entries.
    eq_entries_.clear();
    for (std::size_t e = 0; e < equality_.size(); ++e)
      for (const auto& entry : rows[static_cast<std::size_t>(equality_[e])])
        eq_entries_.push_back({static_cast<int>(e), entry.first, entry.second});
    M_.resize(nf_, nf_);
    JE_.resize(static_cast<Eigen::Index>(equality_.size()), nf_);
  }

  // A variable pinned by an equality row over it alone (a single support's force share, whose
  // share sum fixes it at 1, its upper bound) keeps no bound: the pair would be degenerate (the
  // row's and the bound's multipliers cancel at any size; IPOPT's drift to 1e9).
  bool has_lower_x(int j) const {
    return zl_(j) > -kInfinite && !pinned_[static_cast<std::size_t>(j)];
  }
  bool has_upper_x(int j) const {
    return zu_(j) < kInfinite && !pinned_[static_cast<std::size_t>(j)];
  }
  bool has_lower_s(int i) const { return gl_(i) > -kInfinite; }
  bool has_upper_s(int i) const { return gu_(i) < kInfinite; }
  bool inequality(int i) const { return kind_[static_cast<std::size_t>(i)] == 2; }

  // A value pushed inside [l, u] by `push` relative to max(1, |bound|), at most push of the range.
  static double inside(double v, double l, double u, double push) {
    const bool lo = l > -kInfinite, hi = u < kInfinite;
    double pl = push * std::max(1.0, std::abs(l)), pu = push * std::max(1.0, std::abs(u));
    if (lo && hi) {
      pl = std::min(pl, push * (u - l));
      pu = std::min(pu, push * (u - l));
    }
    if (lo) v = std::max(v, l + pl);
    if (hi) v = std::min(v, u - pu);
    return v;
  }

  // The starting point: variables and slacks pushed inside, multipliers from `warm` (or 0) with
  // each bound multiplier at least μ over its distance.
  bool start(const Eigen::VectorXd& z0, const WarmStart* warm, double mu) {
    mu_ = mu;
    const bool w = warm && warm->valid();
    warm_ = w;
    const double push = w ? s_.warm_push : s_.cold_push;
    x_ = w ? warm->z : z0;
    for (int j = 0; j < n_; ++j)
      x_(j) = zl_(j) == zu_(j) ? zl_(j) : inside(x_(j), zl_(j), zu_(j), push);
    // IPOPT's multipliers (and this solver's WarmStart) are those of the unscaled cost f; the
    // iteration's are those of σ f.
    const double sigma = s_.objective_scaling;
    lambda_ = w && warm->lambda.size() == m_ ? Eigen::VectorXd(sigma * warm->lambda)
                                             : Eigen::VectorXd::Zero(m_);
    zL_ = Eigen::VectorXd::Zero(n_);
    zU_ = Eigen::VectorXd::Zero(n_);
    const bool bound_multipliers = w && warm->z_lower.size() == n_ && warm->z_upper.size() == n_;
    for (int j : free_) {
      if (has_lower_x(j))
        zL_(j) =
            std::max(bound_multipliers ? sigma * warm->z_lower(j) : 0.0, mu / (x_(j) - zl_(j)));
      if (has_upper_x(j))
        zU_(j) =
            std::max(bound_multipliers ? sigma * warm->z_upper(j) : 0.0, mu / (zu_(j) - x_(j)));
    }
    if (!evaluate_values(x_, f_, g_) || !evaluate_derivatives(x_)) return false;
    // A pinned variable's bound multipliers go into its row's: a λ_row − z_L + z_U unchanged.
    if (bound_multipliers)
      for (const Pin& pin : pins_) {
        const double a = jv_(pin.k);
        if (a != 0.0)
          lambda_(pin.row) +=
              sigma * (warm->z_upper(pin.variable) - warm->z_lower(pin.variable)) / a;
      }
    slacks_.resize(m_);
    vL_ = Eigen::VectorXd::Zero(m_);
    vU_ = Eigen::VectorXd::Zero(m_);
    push_slacks(push);
    for (int i = 0; i < m_; ++i) {
      if (!inequality(i)) {
        if (kind_[static_cast<std::size_t>(i)] == 0) lambda_(i) = 0.0;
        continue;
      }
      if (has_lower_s(i)) vL_(i) = std::max(std::max(-lambda_(i), 0.0), mu / (slacks_(i) - gl_(i)));
      if (has_upper_s(i)) vU_(i) = std::max(std::max(lambda_(i), 0.0), mu / (gu_(i) - slacks_(i)));
    }
    return true;
  }

  // Slacks at the rows' values, pushed inside their (possibly new) bounds; multipliers of a bound
  // that moved kept positive.
  // A row outside its bounds (a perturbed start) gets its slack pushed by violated_push: a slack
  // 1e-8 from its bound leaves the step no room (the fraction-to-boundary rule cut the weight
  // shift's perturbed windows' steps to 1e-3).
  void push_slacks(double push) {
    for (int i = 0; i < m_; ++i) {
      if (!inequality(i)) {
        slacks_(i) = 0.0;
        continue;
      }
      const bool violated = g_(i) < gl_(i) || g_(i) > gu_(i);
      slacks_(i) =
          inside(g_(i), gl_(i), gu_(i), violated ? std::max(push, s_.violated_push) : push);
    }
  }
  void after_margin_round() {
    read_bounds();
    push_slacks(s_.warm_push);
    for (int i = 0; i < m_; ++i) {
      if (!inequality(i)) continue;
      if (has_lower_s(i)) vL_(i) = std::max(vL_(i), mu_ / (slacks_(i) - gl_(i)));
      if (has_upper_s(i)) vU_(i) = std::max(vU_(i), mu_ / (gu_(i) - slacks_(i)));
    }
    filter_mu_ = -1.0;
  }

  // The cost and the rows at x. With `derivatives`, the Jacobian is evaluated with them (one pass
  // over the intervals; the problem caches it, so that evaluate_derivatives at the same point,
  // once the trial point is accepted, costs nothing more).
  bool evaluate_values(const Eigen::VectorXd& x, double& f, Eigen::VectorXd& g,
                       bool derivatives = false) {
    const Clock::time_point t = Clock::now();
    g.resize(m_);
    jv_trial_.resize(jv_.size());
    const bool ok = (!derivatives || p_.jacobian(x.data(), jv_trial_.data())) &&
                    p_.objective(x.data(), f) && p_.constraints(x.data(), g.data()) &&
                    std::isfinite(f) && g.allFinite();
    report_.evaluation_seconds += seconds_since(t);
    return ok;
  }
  bool evaluate_derivatives(const Eigen::VectorXd& x) {
    const Clock::time_point t = Clock::now();
    grad_.resize(n_);
    const bool ok = p_.gradient(x.data(), grad_.data()) && p_.jacobian(x.data(), jv_.data());
    report_.evaluation_seconds += seconds_since(t);
    return ok && grad_.allFinite() && jv_.allFinite();
  }
  bool evaluate_hessian() {
    const Clock::time_point t = Clock::now();
    bool ok;
    if (s_.hessian == Hessian::partitioned_quasi_newton) {
      ok = p_.lagrangian_hessian(x_.data(), s_.objective_scaling, lambda_.data(), hv_.data());
    } else {
      ok = p_.hessian(x_.data(), hv_.data());
      hv_ *= s_.objective_scaling;
    }
    report_.evaluation_seconds += seconds_since(t);
    return ok && hv_.allFinite();
  }

  // The largest amount a row is outside its bounds (variables stay inside by construction).
  double violation(const Eigen::VectorXd& g) const {
    double v = 0.0;
    for (int i = 0; i < m_; ++i) v = std::max({v, gl_(i) - g(i), g(i) - gu_(i)});
    return v;
  }

  // The scaled optimality error of the barrier problem at μ (IPOPT's E_μ, s_max = 100).
  double error(double mu) {
    // Dual residual on the free variables: σ∇f + Jᵀλ − z_L + z_U.
    rd_ = s_.objective_scaling * grad_;
    for (std::size_t k = 0; k < jr_.size(); ++k)
      rd_(jc_[k]) += jv_(static_cast<Eigen::Index>(k)) * lambda_(jr_[k]);
    rd_ -= zL_;
    rd_ += zU_;
    double dual = 0.0, primal = 0.0, complementarity = 0.0, multipliers = lambda_.lpNorm<1>();
    double bound_multipliers = 0.0;
    int pairs = 0;
    for (int j : free_) {
      dual = std::max(dual, std::abs(rd_(j)));
      if (has_lower_x(j)) {
        complementarity = std::max(complementarity, std::abs((x_(j) - zl_(j)) * zL_(j) - mu));
        bound_multipliers += zL_(j);
        ++pairs;
      }
      if (has_upper_x(j)) {
        complementarity = std::max(complementarity, std::abs((zu_(j) - x_(j)) * zU_(j) - mu));
        bound_multipliers += zU_(j);
        ++pairs;
      }
    }
    for (int i = 0; i < m_; ++i) {
      const int kind = kind_[static_cast<std::size_t>(i)];
      if (kind == 1) primal = std::max(primal, std::abs(g_(i) - gl_(i)));
      if (kind != 2) continue;
      primal = std::max(primal, std::abs(g_(i) - slacks_(i)));
      dual = std::max(dual, std::abs(-lambda_(i) - vL_(i) + vU_(i)));
      if (has_lower_s(i)) {
        complementarity = std::max(complementarity, std::abs((slacks_(i) - gl_(i)) * vL_(i) - mu));
        bound_multipliers += vL_(i);
        ++pairs;
      }
      if (has_upper_s(i)) {
        complementarity = std::max(complementarity, std::abs((gu_(i) - slacks_(i)) * vU_(i) - mu));
        bound_multipliers += vU_(i);
        ++pairs;
      }
    }
    const double s_max = 100.0;
    const double sd =
        std::max(s_max, (multipliers + bound_multipliers) / std::max(1, m_ + pairs)) / s_max;
    const double sc = std::max(s_max, bound_multipliers / std::max(1, pairs)) / s_max;
    parts_[0] = dual / sd;
    parts_[1] = primal;
    parts_[2] = complementarity / sc;
    return std::max({dual / sd, primal, complementarity / sc});
  }

  // The search direction at μ: assembles M, factorises it (δ I added until Cholesky succeeds),
  // the equality rows by the Schur complement. False when no factorisation succeeded.
  bool assemble() {
    const Clock::time_point t = Clock::now();
    const double sigma = s_.objective_scaling;
    // r_x = σ∇f + Jᵀλ − μ/(x − x_l) + μ/(x_u − x) on the free variables.
    rx_.setZero(nf_);
    for (int a = 0; a < nf_; ++a) rx_(a) = sigma * grad_(free_[static_cast<std::size_t>(a)]);
    for (std::size_t k = 0; k < jr_.size(); ++k) {
      const int col = position_[static_cast<std::size_t>(jc_[k])];
      if (col >= 0) rx_(col) += jv_(static_cast<Eigen::Index>(k)) * lambda_(jr_[k]);
    }
    sx_.setZero(nf_);
    for (int a = 0; a < nf_; ++a) {
      const int j = free_[static_cast<std::size_t>(a)];
      if (has_lower_x(j)) {
        const double w = x_(j) - zl_(j);
        rx_(a) -= mu_ / w;
        sx_(a) += zL_(j) / w;
      }
      if (has_upper_x(j)) {
        const double w = zu_(j) - x_(j);
        rx_(a) += mu_ / w;
        sx_(a) += zU_(j) / w;
      }
    }
    // Per inequality row: Σ_s, r_s = −λ − μ/(s − l) + μ/(u − s), c = g − s, d = Σ_s c + r_s.
    ss_.setZero(m_);
    rs_.setZero(m_);
    for (int i = 0; i < m_; ++i) {
      if (!inequality(i)) continue;
      rs_(i) = -lambda_(i);
      if (has_lower_s(i)) {
        const double w = slacks_(i) - gl_(i);
        ss_(i) += vL_(i) / w;
        rs_(i) -= mu_ / w;
      }
      if (has_upper_s(i)) {
        const double w = gu_(i) - slacks_(i);
        ss_(i) += vU_(i) / w;
        rs_(i) += mu_ / w;
      }
    }
    // M's lower triangle: W, Σ_x, the groups' J_gᵀ Σ J_g.
    M_.setZero();
    for (std::size_t k = 0; k < hr_.size(); ++k) {
      const int a = position_[static_cast<std::size_t>(hr_[k])],
                c = position_[static_cast<std::size_t>(hc_[k])];
      if (a < 0 || c < 0) continue;
      M_(std::max(a, c), std::min(a, c)) += hv_(static_cast<Eigen::Index>(k));
    }
    for (const Group& g : groups_) {
      const Eigen::Index rows = static_cast<Eigen::Index>(g.rows.size()),
                         cols = static_cast<Eigen::Index>(g.columns.size());
      A_.setZero(rows, cols);
      for (Eigen::Index r = 0; r < rows; ++r) {
        const double scale = std::sqrt(ss_(g.rows[static_cast<std::size_t>(r)]));
        for (int e = g.row_start[static_cast<std::size_t>(r)];
             e < g.row_start[static_cast<std::size_t>(r) + 1]; ++e)
          A_(r, g.entry_position[static_cast<std::size_t>(e)]) +=
              scale * jv_(g.entry_k[static_cast<std::size_t>(e)]);
      }
      P_.setZero(cols, cols);
      P_.selfadjointView<Eigen::Lower>().rankUpdate(A_.transpose());
      for (Eigen::Index c = 0; c < cols; ++c)
        for (Eigen::Index r = c; r < cols; ++r) {
          const int a = g.columns[static_cast<std::size_t>(r)],
                    bcol = g.columns[static_cast<std::size_t>(c)];
          M_(std::max(a, bcol), std::min(a, bcol)) += P_(r, c);
        }
    }
    for (int a = 0; a < nf_; ++a) M_(a, a) += sx_(a) + s_.proximal;
    // The equality rows' augmentation ρ J_Eᵀ J_E (its right side in solve_direction): the same
    // step, and M positive definite where W + Σ is only so on the rows' null space (a pinned
    // share's column has almost nothing else).
    const Eigen::Index me = static_cast<Eigen::Index>(equality_.size());
    JE_.setZero(me, nf_);
    for (const auto& e : eq_entries_) JE_(e.row, e.col) += jv_(e.k);
    if (me > 0) M_.selfadjointView<Eigen::Lower>().rankUpdate(JE_.transpose(), s_.augmentation);
    // Cholesky, with δ I when M is not positive definite.
    double delta = 0.0;
    for (;;) {
      ++report_.factorisations;
      if (delta > 0.0) {
        work_ = M_;
        work_.diagonal().array() += delta;
        llt_.compute(work_);
      } else {
        llt_.compute(M_);
      }
      if (llt_.info() == Eigen::Success) break;
      delta = delta == 0.0 ? std::max(1e-8, 0.3 * last_delta_) : 10.0 * delta;
      if (delta > 1e20) {
        report_.kkt_seconds += seconds_since(t);
        return false;
      }
    }
    last_delta_ = delta;
    report_.regularisation = std::max(report_.regularisation, delta);
    // Equality rows: S = J_E M⁻¹ J_Eᵀ (with a tiny δ_c, which keeps a rank-deficient set of
    // equality rows solvable), factorised once for the direction and its corrections.
    if (me > 0) {
      Y_ = llt_.solve(JE_.transpose());
      S_ = JE_ * Y_;
      S_.diagonal().array() += 1e-12 * std::max(1.0, S_.diagonal().cwiseAbs().maxCoeff());
      schur_.compute(S_);
      if (schur_.info() != Eigen::Success) {
        report_.kkt_seconds += seconds_since(t);
        return false;
      }
    }
    report_.kkt_seconds += seconds_since(t);
    return true;
  }

  // The step for the residuals c of the rows (equality: g − c_E; inequality: g − s) with the last
  // factorisation: dλ_E = S⁻¹ (J_E M⁻¹ b + c_E), dx = M⁻¹ (b − J_Eᵀ dλ_E), then the eliminated
  // parts ds = J_I dx + c, dλ_I = Σ_s ds + r_s.
  bool solve_direction(const Eigen::VectorXd& c) {
    const Clock::time_point t = Clock::now();
    // b = −r_x − J_Iᵀ d.
    b_ = -rx_;
    for (std::size_t k = 0; k < jr_.size(); ++k) {
      const int row = jr_[k], col = position_[static_cast<std::size_t>(jc_[k])];
      if (col < 0 || !inequality(row)) continue;
      const double d = ss_(row) * c(row) + rs_(row);
      b_(col) -= jv_(static_cast<Eigen::Index>(k)) * d;
    }
    const Eigen::Index me = static_cast<Eigen::Index>(equality_.size());
    for (Eigen::Index e = 0; e < me; ++e)
      b_ -= s_.augmentation * c(equality_[static_cast<std::size_t>(e)]) * JE_.row(e).transpose();
    dx_ = llt_.solve(b_);
    dlambda_E_.setZero(me);
    if (me > 0) {
      Eigen::VectorXd rhs = JE_ * dx_;
      for (Eigen::Index e = 0; e < me; ++e) rhs(e) += c(equality_[static_cast<std::size_t>(e)]);
      dlambda_E_ = schur_.solve(rhs);
      dx_ -= Y_ * dlambda_E_;
    }
    ds_.setZero(m_);
    for (std::size_t k = 0; k < jr_.size(); ++k) {
      const int row = jr_[k], col = position_[static_cast<std::size_t>(jc_[k])];
      if (col >= 0 && inequality(row)) ds_(row) += jv_(static_cast<Eigen::Index>(k)) * dx_(col);
    }
    dlambda_.setZero(m_);
    for (int i = 0; i < m_; ++i) {
      if (!inequality(i)) continue;
      ds_(i) += c(i);
      dlambda_(i) = ss_(i) * ds_(i) + rs_(i);
    }
    for (Eigen::Index e = 0; e < me; ++e)
      dlambda_(equality_[static_cast<std::size_t>(e)]) = dlambda_E_(e);
    report_.kkt_seconds += seconds_since(t);
    return dx_.allFinite() && ds_.allFinite() && dlambda_.allFinite();
  }

  // The rows' residuals at (g, s): equality rows g − c_E, inequality rows g − s, others 0.
  void residuals(const Eigen::VectorXd& g, const Eigen::VectorXd& s, Eigen::VectorXd& c) const {
    c.setZero(m_);
    for (int i = 0; i < m_; ++i) {
      const int kind = kind_[static_cast<std::size_t>(i)];
      if (kind == 1) c(i) = g(i) - gl_(i);
      if (kind == 2) c(i) = g(i) - s(i);
    }
  }

  // Full-length steps of the bound multipliers (their Newton steps after the elimination).
  void multiplier_steps() {
    dzL_.setZero(n_);
    dzU_.setZero(n_);
    for (int a = 0; a < nf_; ++a) {
      const int j = free_[static_cast<std::size_t>(a)];
      if (has_lower_x(j)) {
        const double w = x_(j) - zl_(j);
        dzL_(j) = mu_ / w - zL_(j) - zL_(j) / w * dx_(a);
      }
      if (has_upper_x(j)) {
        const double w = zu_(j) - x_(j);
        dzU_(j) = mu_ / w - zU_(j) + zU_(j) / w * dx_(a);
      }
    }
    dvL_.setZero(m_);
    dvU_.setZero(m_);
    for (int i = 0; i < m_; ++i) {
      if (!inequality(i)) continue;
      if (has_lower_s(i)) {
        const double w = slacks_(i) - gl_(i);
        dvL_(i) = mu_ / w - vL_(i) - vL_(i) / w * ds_(i);
      }
      if (has_upper_s(i)) {
        const double w = gu_(i) - slacks_(i);
        dvU_(i) = mu_ / w - vU_(i) + vU_(i) / w * ds_(i);
      }
    }
  }

  // The largest step in (0, 1] that keeps every distance at least (1 − τ) of what it is.
  static double boundary_step(double distance, double change, double tau, double alpha) {
    if (change < 0.0) alpha = std::min(alpha, -tau * distance / change);
    return alpha;
  }
  double primal_step_limit(double tau) const {
    double alpha = 1.0;
    for (int a = 0; a < nf_; ++a) {
      const int j = free_[static_cast<std::size_t>(a)];
      if (has_lower_x(j)) alpha = boundary_step(x_(j) - zl_(j), dx_(a), tau, alpha);
      if (has_upper_x(j)) alpha = boundary_step(zu_(j) - x_(j), -dx_(a), tau, alpha);
    }
    for (int i = 0; i < m_; ++i) {
      if (!inequality(i)) continue;
      if (has_lower_s(i)) alpha = boundary_step(slacks_(i) - gl_(i), ds_(i), tau, alpha);
      if (has_upper_s(i)) alpha = boundary_step(gu_(i) - slacks_(i), -ds_(i), tau, alpha);
    }
    return alpha;
  }
  double dual_step_limit(double tau) const {
    double alpha = 1.0;
    for (int j : free_) {
      if (has_lower_x(j)) alpha = boundary_step(zL_(j), dzL_(j), tau, alpha);
      if (has_upper_x(j)) alpha = boundary_step(zU_(j), dzU_(j), tau, alpha);
    }
    for (int i = 0; i < m_; ++i) {
      if (!inequality(i)) continue;
      if (has_lower_s(i)) alpha = boundary_step(vL_(i), dvL_(i), tau, alpha);
      if (has_upper_s(i)) alpha = boundary_step(vU_(i), dvU_(i), tau, alpha);
    }
    return alpha;
  }

  // The barrier term −μ Σ log(distances) of φ_μ = σ f − μ Σ log(distances) at (x, s).
  double barrier(const Eigen::VectorXd& x, const Eigen::VectorXd& s) const {
    double b = 0.0;
    for (int j : free_) {
      if (has_lower_x(j)) b -= std::log(x(j) - zl_(j));
      if (has_upper_x(j)) b -= std::log(zu_(j) - x(j));
    }
    for (int i = 0; i < m_; ++i) {
      if (!inequality(i)) continue;
      if (has_lower_s(i)) b -= std::log(s(i) - gl_(i));
      if (has_upper_s(i)) b -= std::log(gu_(i) - s(i));
    }
    return mu_ * b;
  }
  // The directional derivative of the barrier part along (dx, ds).
  double barrier_slope() const {
    double d = 0.0;
    for (int a = 0; a < nf_; ++a) {
      const int j = free_[static_cast<std::size_t>(a)];
      d += s_.objective_scaling * grad_(j) * dx_(a);
      if (has_lower_x(j)) d -= mu_ * dx_(a) / (x_(j) - zl_(j));
      if (has_upper_x(j)) d += mu_ * dx_(a) / (zu_(j) - x_(j));
    }
    for (int i = 0; i < m_; ++i) {
      if (!inequality(i)) continue;
      if (has_lower_s(i)) d -= mu_ * ds_(i) / (slacks_(i) - gl_(i));
      if (has_upper_s(i)) d += mu_ * ds_(i) / (gu_(i) - slacks_(i));
    }
    return d;
  }

  // The filter's test of a trial point (θ_t, φ_t) from (θ, φ) along a direction of slope
  // ∇φᵀd (Wächter and Biegler 2006, with IPOPT's constants): not in the filter's forbidden
  // region, and either Armijo on φ (an "f-type" step: the infeasibility is small and the
  // direction descends well) or a sufficient decrease of θ or φ.
  bool acceptable_trial(double theta, double phi, double theta_t, double phi_t, double alpha,
                        double slope, bool& f_type) const {
    f_type = false;
    if (!std::isfinite(phi_t) || theta_t > theta_max_) return false;
    for (const auto& [theta_j, phi_j] : filter_)
      if (theta_t >= theta_j && phi_t >= phi_j) return false;
    const double noise = 1e-13 * std::max(1.0, std::abs(phi));
    if (theta <= theta_min_ && slope < 0.0 &&
        alpha * std::pow(-slope, 2.3) > std::pow(theta, 1.1)) {
      f_type = true;
      return phi_t <= phi + 1e-4 * alpha * slope + noise;
    }
    return theta_t <= (1.0 - 1e-5) * theta || phi_t <= phi - 1e-8 * theta + noise;
  }
  void reset_filter(double theta) {
    filter_.clear();
    theta_max_ = warm_ ? std::max(s_.warm_theta_max, 10.0 * theta) : 1e4 * std::max(1.0, theta);
    theta_min_ = 1e-4 * std::max(1.0, theta);
  }

  // A trial point x + α dx, s + α ds: evaluated, its θ and φ. False when not evaluable.
  bool trial(double alpha, Eigen::VectorXd& xt, Eigen::VectorXd& st, Eigen::VectorXd& gt,
             double& ft, double& theta_t, double& phi_t, bool derivatives = false) {
    xt = x_;
    for (int a = 0; a < nf_; ++a) xt(free_[static_cast<std::size_t>(a)]) += alpha * dx_(a);
    st = slacks_ + alpha * ds_;
    for (int i = 0; i < m_; ++i)
      if (!inequality(i)) st(i) = 0.0;
    if (!evaluate_values(xt, ft, gt, derivatives)) return false;
    residuals(gt, st, c_trial_);
    theta_t = c_trial_.lpNorm<1>();
    phi_t = s_.objective_scaling * ft + barrier(xt, st);
    return std::isfinite(phi_t);
  }

  // One Newton step with the filter line search and up to four second-order corrections (the
  // rows' residuals at the rejected full step folded into the right side, solved with the same
  // factorisation). Returns 0: taken; 1: no acceptable step; 2: no direction (a factorisation
  // failed, or an evaluation at the accepted point failed).
  int step() {
    if (!evaluate_hessian() || !assemble()) return 2;
    residuals(g_, slacks_, c_);
    if (!solve_direction(c_)) return 2;
    ++report_.newton_steps;
    multiplier_steps();
    const double tau = std::max(0.99, 1.0 - mu_);
    const double alpha_max = primal_step_limit(tau);
    const double alpha_dual = dual_step_limit(tau);
    cut_short_ = alpha_max < s_.raise_below;
    const double theta = c_.lpNorm<1>();
    const double phi = s_.objective_scaling * f_ + barrier(x_, slacks_);
    if (filter_mu_ != mu_) {
      reset_filter(theta);
      filter_mu_ = mu_;
    }
    const double slope = barrier_slope();
    dx0_ = dx_;
    ds0_ = ds_;
    const Eigen::VectorXd dlambda0 = dlambda_;
    double alpha = alpha_max, taken = 0.0;
    bool accepted = false, f_type = false;
    Eigen::VectorXd xt(n_), st(m_), gt(m_);
    double ft = 0.0, theta_t = 0.0, phi_t = 0.0;
    for (int attempt = 0; attempt <= s_.max_backtracks; ++attempt, alpha *= 0.5) {
      if (attempt > 0) ++report_.backtracks;
      // The first trial point with its Jacobian: warm steps are mostly taken whole.
      if (!trial(alpha, xt, st, gt, ft, theta_t, phi_t, attempt == 0 && warm_)) continue;
      if (acceptable_trial(theta, phi, theta_t, phi_t, alpha, slope, f_type)) {
        accepted = true;
        taken = alpha;
        break;
      }
      if (attempt == 0 && theta_t >= theta) {
        // Second-order corrections from the full step.
        c_soc_ = alpha * c_ + c_trial_;
        double theta_soc_old = theta;
        for (int p = 0; p < 4 && !accepted; ++p) {
          if (!solve_direction(c_soc_)) break;
          const double alpha_soc = primal_step_limit(tau);
          if (!trial(alpha_soc, xt, st, gt, ft, theta_t, phi_t)) break;
          if (acceptable_trial(theta, phi, theta_t, phi_t, alpha, slope, f_type)) {
            accepted = true;
            taken = alpha_soc;
            ++report_.corrections;
            break;
          }
          if (theta_t > 0.99 * theta_soc_old) break;
          theta_soc_old = theta_t;
          c_soc_ = alpha_soc * c_soc_ + c_trial_;
        }
        if (accepted) break;
        dx_ = dx0_;
        ds_ = ds0_;
      }
    }
    if (s_.trace) {
      const double e = error(mu_);
      std::fprintf(stderr, "  E_mu %.3e (dual %.2e primal %.2e complementarity %.2e);", e,
                   parts_[0], parts_[1], parts_[2]);
      std::fprintf(stderr,
                   "  mu %.2e alpha_max %.3e alpha %.3e dual %.3e theta %.3e -> %.3e phi %.6e -> "
                   "%.6e slope %.3e |dx| %.3e %s\n",
                   mu_, alpha_max, accepted ? taken : 0.0, alpha_dual, theta, theta_t, phi, phi_t,
                   slope, dx0_.lpNorm<Eigen::Infinity>(),
                   accepted ? (f_type ? "f" : "h") : "rejected");
    }
    if (!accepted) return 1;
    if (!f_type) filter_.push_back({(1.0 - 1e-5) * theta, phi - 1e-8 * theta});
    x_.swap(xt);
    slacks_.swap(st);
    g_.swap(gt);
    f_ = ft;
    lambda_ += taken * dlambda0;
    zL_ += alpha_dual * dzL_;
    zU_ += alpha_dual * dzU_;
    vL_ += alpha_dual * dvL_;
    vU_ += alpha_dual * dvU_;
    // Keep the bound multipliers within [μ/(κ w), κ μ/w] (IPOPT's safeguard).
    const auto clamp = [&](double& v, double w) {
      v = std::clamp(v, mu_ / (kKappaSigma * w), kKappaSigma * mu_ / w);
    };
    for (int j : free_) {
      if (has_lower_x(j)) clamp(zL_(j), x_(j) - zl_(j));
      if (has_upper_x(j)) clamp(zU_(j), zu_(j) - x_(j));
    }
    for (int i = 0; i < m_; ++i) {
      if (!inequality(i)) continue;
      if (has_lower_s(i)) clamp(vL_(i), slacks_(i) - gl_(i));
      if (has_upper_s(i)) clamp(vU_(i), gu_(i) - slacks_(i));
    }
    return evaluate_derivatives(x_) ? 0 : 2;
  }

  WarmStart point() const {
    const double unscale = 1.0 / s_.objective_scaling;
    WarmStart w;
    w.z = x_;
    w.z_lower = unscale * zL_;
    w.z_upper = unscale * zU_;
    w.lambda = unscale * lambda_;
    return w;
  }

  MotionProblem& p_;
  const OnlineSettings& s_;
  OnlineReport& report_;
  Clock::time_point start_;
  int n_ = 0, m_ = 0, nf_ = 0;
  Eigen::VectorXd zl_, zu_, gl_, gu_;
  std::vector<int> jr_, jc_, hr_, hc_;
  Eigen::VectorXd jv_, hv_, jv_trial_;
  std::vector<int> position_, free_, equality_, row_group_;
  std::vector<char> kind_;  // per row: 0 no bound, 1 equality, 2 inequality
  struct Group {
    std::vector<int> columns;  // free positions, ascending
    std::vector<int> rows, row_start;
    std::vector<int> entry_position, entry_k;
  };
  std::vector<Group> groups_;
  struct EqualityEntry {
    int row, col, k;
  };
  std::vector<EqualityEntry> eq_entries_;
  std::vector<char> pinned_;  // per variable
  struct Pin {
    int row, variable, k;  // the equality row, its variable, its Jacobian entry
  };
  std::vector<Pin> pins_;
  // The iterate.
  Eigen::VectorXd x_, slacks_, lambda_, zL_, zU_, vL_, vU_, g_, grad_;
  double f_ = 0.0, mu_ = 0.1, last_delta_ = 0.0;
  bool cut_short_ = false, warm_ = false;
  double parts_[3] = {0, 0, 0};  // the last error's dual, primal and complementarity parts
  // Work.
  Eigen::VectorXd rd_, rx_, sx_, ss_, rs_, b_, dx_, ds_, dlambda_, dlambda_E_, dzL_, dzU_, dvL_,
      dvU_;
  Eigen::MatrixXd M_, work_, A_, P_, JE_, Y_, S_;
  Eigen::LLT<Eigen::MatrixXd> llt_;
  Eigen::LDLT<Eigen::MatrixXd> schur_;
  Eigen::VectorXd c_, c_soc_, c_trial_, dx0_, ds0_;
  double theta_max_ = 0.0, theta_min_ = 0.0, filter_mu_ = -1.0;
  std::vector<std::pair<double, double>> filter_;  // (θ, φ) pairs
};

}  // namespace

SolveResult solve_online(MotionProblem& problem, const Eigen::VectorXd& z0,
                         const OnlineSettings& settings, const WarmStart* warm,
                         OnlineMemory* memory, OnlineReport* report_out) {
  if (settings.hessian == Hessian::limited_memory)
    throw std::invalid_argument(
        "online solver: the L-BFGS Hessian is IPOPT's; choose gauss-newton or "
        "partitioned-quasi-newton");
  const Clock::time_point start = Clock::now();
  OnlineReport local;
  OnlineReport& report = report_out ? *report_out : local;
  report = OnlineReport{};
  SolveResult result;
  problem.reset_times();
  const bool warm_start = warm && warm->valid();
  const bool taylor = problem.options().discretisation == Discretisation::taylor;
  const auto finish = [&]() -> SolveResult {
    result.seconds = seconds_since(start);
    result.times = problem.times();
    result.solver_seconds = result.seconds - result.times.intervals - result.times.rest;
    report.newton_steps = result.iterations;
    return result;
  };
  const Eigen::VectorXd& first = warm_start ? warm->z : z0;
  if (first.size() != problem.variable_count()) {
    result.status = "Invalid_Start";
    return finish();
  }
  // Margins at the start (capped, as IPOPT's solve()); update_margins throws where the contact
  // distribution is singular: a failed solve.
  const auto margins = [&](const Eigen::VectorXd& z, bool cap, double& moved) {
    try {
      moved = problem.update_margins(z.data(), cap);
      return true;
    } catch (const std::exception& e) {
      result.status = std::string("Margins_Not_Evaluable: ") + e.what();
      return false;
    }
  };
  double moved = 0.0;
  if (taylor && settings.measure_start_margins && !margins(first, true, moved)) return finish();

  double mu = settings.mu_cold;
  if (warm_start) {
    mu = memory && memory->mu > 0.0 ? memory->mu : settings.mu_warm;
    mu = std::clamp(mu, settings.mu_min, settings.mu_warm_max);
  }
  report.mu_start = mu;
  Iteration it(problem, settings, report, start);
  if (!it.start(z0, warm, mu)) {
    result.status = "Evaluation_Failed";
    return finish();
  }
  struct Best {
    bool valid = false;
    double cost = 0.0;
    WarmStart point;
  } best;
  int acceptable_in_row = 0, cut_short_in_row = 0, round = 0;
  std::string status;
  bool success = false;
  bool returned_best = false;
  for (int iteration = 0;; ++iteration) {
    // Convergence tests at the current point (the warm start included).
    const double viol = it.violation(it.g_);
    const bool feasible = viol <= settings.acceptable_violation;
    const double e0 = it.error(0.0);
    report.optimality_error = e0;
    if (feasible && (!best.valid || it.f_ < best.cost)) {
      best.valid = true;
      best.cost = it.f_;
      best.point = it.point();
    }
    const bool optimal = feasible && e0 <= settings.tolerance;
    acceptable_in_row = feasible && e0 <= settings.acceptable_tolerance ? acceptable_in_row + 1 : 0;
    if (optimal || acceptable_in_row >= settings.acceptable_iterations) {
      status = optimal                        ? "Solve_Succeeded"
               : iteration == 0 && warm_start ? "Warm_Start_Acceptable"
                                              : "Solved_To_Acceptable_Level";
      // Margins at the solution: settled when the solution meets the bounds they give.
      if (!taylor) {
        success = true;
        break;
      }
      if (!margins(it.x_, false, moved)) {
        break;
      }
      // Settled, and every row within its re-measured bounds (a row may break a new bound by
      // less than a third of its margin and still count as settled: another round then).
      it.read_bounds();
      if (moved <= settings.margin_settle && it.violation(it.g_) <= settings.acceptable_violation) {
        success = true;
        break;
      }
      if (++round >= std::max(1, settings.max_margin_rounds)) {
        status = "Margins_Did_Not_Settle";
        break;
      }
      it.after_margin_round();
      best.valid = false;
      acceptable_in_row = 0;
      continue;
    }
    if (settings.deadline_s > 0.0 && seconds_since(start) >= settings.deadline_s) {
      result.deadline = true;
      status = "Deadline";
      break;
    }
    if (result.iterations >= settings.max_iterations) {
      status = "Iteration_Cap";
      break;
    }
    // The barrier parameter: down when the barrier problem is solved well enough for it.
    while (it.mu_ > settings.mu_min && it.error(it.mu_) <= kKappaEpsilon * it.mu_)
      it.mu_ = std::max(settings.mu_min, std::min(0.2 * it.mu_, std::pow(it.mu_, 1.5)));
    const int outcome = it.step();
    ++result.iterations;
    if (outcome == 2) {
      status = "Error_In_Step_Computation";
      break;
    }
    if (outcome == 1) {
      // No acceptable step: the barrier raised tenfold (the filter starts anew), at most up to
      // mu_warm_max, before giving up.
      if (it.mu_ < settings.mu_warm_max) {
        it.mu_ = std::min(10.0 * it.mu_, settings.mu_warm_max);
        ++report.mu_raises;
        cut_short_in_row = 0;
        continue;
      }
      status = "Line_Search_Failed";
      break;
    }
    // Up again when the bounds cut two steps in a row short: the start is far from the small
    // barrier's central path.
    cut_short_in_row = it.cut_short_ ? cut_short_in_row + 1 : 0;
    if (cut_short_in_row >= 2 && it.mu_ < settings.mu_warm_max) {
      it.mu_ = std::min(10.0 * it.mu_, settings.mu_warm_max);
      ++report.mu_raises;
      cut_short_in_row = 0;
    }
  }
  result.rounds = round + 1;
  report.mu_final = it.mu_;
  // The next call starts where this one ended, one barrier decrease further when it succeeded
  // (an acceptable stop comes before the decrease test would have lowered μ): a μ raised for a
  // perturbed start comes down again over the following cycles.
  if (memory)
    memory->mu =
        success ? std::max(settings.mu_min, std::min(0.2 * it.mu_, std::pow(it.mu_, 1.5))) : it.mu_;
  const bool last_feasible = it.violation(it.g_) <= settings.acceptable_violation;
  result.solution = it.point();
  result.cost = it.f_;
  if (!success && status != "Margins_Did_Not_Settle" &&
      status.rfind("Margins_Not_Evaluable", 0) != 0) {
    // Stopped short of a solution: the last iterate when every row holds there, else the best
    // feasible one seen in this margin round.
    if (!last_feasible && best.valid) {
      result.solution = best.point;
      result.cost = best.cost;
      returned_best = true;
    }
    const bool feasible = last_feasible || best.valid;
    if (status == "Deadline") {
      status = feasible ? "Deadline_Feasible" : "Deadline_Infeasible";
    } else if (status == "Iteration_Cap") {
      status = feasible ? "Iteration_Cap_Feasible" : "Maximum_Iterations_Exceeded";
    } else if (status == "Line_Search_Failed" && feasible) {
      status = "Feasible_No_Progress";
    }
    success = feasible;
  }
  report.returned = returned_best ? "best feasible" : "last";
  if (settings.trace)
    std::fprintf(stderr, "online solver: %s after %d Newton steps, mu %.1e, cost %.6g\n",
                 status.c_str(), result.iterations, it.mu_, result.cost);
  result.status = status;
  result.success = success;
  result.worst = worst_rows(problem, result.solution.z);
  result.violation = result.worst.empty() ? 0.0 : result.worst.front().amount;
  if (result.success && !result.worst.empty()) {
    result.success = false;  // never reached: every success is feasible by construction
    result.status += "_Infeasible";
  }
  return finish();
}

PlanningOutcome solve_online_to_plan(MotionProblem& problem, const Eigen::VectorXd& z0,
                                     const OnlineSettings& settings, const WarmStart* warm,
                                     OnlineMemory* memory, OnlineReport* report) {
  return planning_outcome(problem, z0, solve_online(problem, z0, settings, warm, memory, report));
}

}  // namespace mcpc::planner
