// MotionProblem for one Taylor order N and expansion point: the interval evaluation that puts
// the constraint families' rows (constraints/, one file per family) and the cost terms (costs/)
// on top of ProblemLayout. Only what uses N is here (the interval evaluators, their workspaces,
// the evaluation, the margins' measurement, an interval's set-up from the evaluators'
// dependence); the rest is MotionProblemBase (motion_problem_base.hpp), compiled once.
// Instantiated in motion_problem_taylor{4,5,6}.cpp and motion_problem_grid.cpp. Private to
// planner/nlp.
//
// Per interval, its parameters (4 local control points per coordinate, the duration, the shares
// at the phase ends) map to a short list L of NLP variables (the free control points, and for a
// point continuity computes the previous phase's last three and both durations). The evaluators'
// ∂ρ/∂(parameters) is chained once into ∂ρ/∂L, then each row — a combination of a few ρ — takes its
// entries from there. The structure of every row is derived once from the evaluators'
// dependence() and the layout, never from values.
#pragma once

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "constraints/collision_source.hpp"
#include "costs/torque_cost.hpp"
#include "mcpc/model/robot.hpp"
#include "mcpc/planner/interval_jacobian.hpp"
#include "mcpc/planner/interval_kinematics.hpp"
#include "motion_problem_base.hpp"

namespace mcpc::planner::detail {

template <int N, bool Grid>
class MotionProblemImpl final : public MotionProblemBase {
 public:
  static constexpr int M = N + 1;
  static constexpr int K = 36;
  using Dynamics = IntervalEvaluator<N, K>;
  using Kinematics = IntervalKinematics<N>;
  using Collisions = IntervalCollisions<N>;

  // `shape`: another problem's, shared when this scenario fits it (else built).
  MotionProblemImpl(const Scenario& scenario, const ProblemOptions& options,
                    std::shared_ptr<const ProblemShape> shape = nullptr);

 private:
  struct Workspace {
    std::vector<std::unique_ptr<Dynamics>> dynamics;  // per phase
    std::vector<std::unique_ptr<Kinematics>> kinematics;
    // Grid: per phase, the same expanded at the end of the last interval (the final knot).
    std::vector<std::unique_ptr<Dynamics>> dynamics_end;
    std::vector<std::unique_ptr<Kinematics>> kinematics_end;
    // Per phase: the collision source (its outputs read the kinematics' ρ; one serves the grid's
    // final knot too) and the time this thread spent in it since the last evaluation.
    std::vector<std::unique_ptr<Collisions>> collisions;
    double collision_s = 0.0;
    // Per phase (their sizes differ from phase to phase, so that consecutive intervals of
    // different phases never resize a buffer): the interval's parameters, its Taylor
    // coefficients and, per interval source, ρ (outputs × points), ∂ρ/∂(parameters) and the
    // storage of ∂ρ/∂(locals) (a LocalJacobian view of its first columns).
    struct PhaseBuffers {
      IntervalParameters in;
      Eigen::MatrixXd coefficients;
      std::array<Eigen::MatrixXd, kIntervalSources> rho, jac;
      std::array<std::vector<double>, kIntervalSources> jl;
    };
    std::vector<PhaseBuffers> buffers;  // per phase
    std::vector<std::pair<int, double>> entries;
    std::vector<int> entry_begin;
    Eigen::MatrixXd residual_jacobian;  // the interval's cost residuals × its locals (top left)
    std::vector<double> row_entries;    // one row's Jacobian entries, while they are summed
    bool ok = true;
  };

  // The view of ∂ρ/∂(locals) of a source with `locals` columns (0: an empty view), its storage
  // grown on first use to the largest interval's locals (then never again).
  LocalJacobian local_jacobian(typename Workspace::PhaseBuffers& b, int source, int locals) const {
    const Eigen::Index rows = b.jac[static_cast<std::size_t>(source)].rows();
    std::vector<double>& storage = b.jl[static_cast<std::size_t>(source)];
    const std::size_t need =
        static_cast<std::size_t>(rows) * static_cast<std::size_t>(shape_->most_locals);
    if (locals > 0 && storage.size() < need) storage.resize(need);
    return LocalJacobian(locals > 0 ? storage.data() : nullptr, locals > 0 ? rows : 0, locals);
  }
  template <std::size_t... Source>
  std::array<LocalJacobian, sizeof...(Source)> local_jacobians(
      typename Workspace::PhaseBuffers& b, int locals, std::index_sequence<Source...>) const {
    return {local_jacobian(b, static_cast<int>(Source), locals)...};
  }
  static std::unique_ptr<CostTerm> torque_cost(double weight) {
    return std::make_unique<TorqueCost<N, Grid>>(weight);
  }
  // The interval's locals and each row's, from the evaluators' dependence and the layout.
  IntervalSetup setup_interval(int k, int i) const;
  bool evaluate(const double* z, bool with_jacobian) override;
  bool measure_margins(const double* z) override;
  TaylorExpansion expansion() const {
    return Grid ? TaylorExpansion::interval_start : TaylorExpansion::interval_midpoint;
  }

  std::vector<Workspace> workspaces_;  // per thread
};

// --- implementation ------------------------------------------------------------------------------

template <int N, bool Grid>
MotionProblemImpl<N, Grid>::MotionProblemImpl(const Scenario& scenario,
                                              const ProblemOptions& options,
                                              std::shared_ptr<const ProblemShape> shape)
    : MotionProblemBase(scenario, options, N, Grid, &torque_cost) {
  workspaces_.resize(static_cast<std::size_t>(pool_.size()));
  for (Workspace& w : workspaces_) {
    for (int k = 0; k < layout_.phases(); ++k) {
      const PhaseSetup& ph = phases_[static_cast<std::size_t>(k)];
      w.dynamics.push_back(
          std::make_unique<Dynamics>(scenario_.robot.model, ph.surfaces, expansion()));
      w.kinematics.push_back(std::make_unique<Kinematics>(
          scenario_.robot.model, ph.frames, static_cast<int>(ph.surfaces.size()), expansion()));
      w.collisions.push_back(std::make_unique<Collisions>(
          ph.collisions, w.kinematics.back()->dependence(), Grid, options_.collision_pruning));
      if (!Grid) continue;
      w.dynamics_end.push_back(std::make_unique<Dynamics>(scenario_.robot.model, ph.surfaces,
                                                          TaylorExpansion::interval_end));
      w.kinematics_end.push_back(std::make_unique<Kinematics>(scenario_.robot.model, ph.frames,
                                                              static_cast<int>(ph.surfaces.size()),
                                                              TaylorExpansion::interval_end));
    }
    w.buffers.resize(static_cast<std::size_t>(layout_.phases()));
    for (int k = 0; k < layout_.phases(); ++k) {
      IntervalParameters& in = w.buffers[static_cast<std::size_t>(k)].in;
      const std::size_t shares = scenario_.phases[static_cast<std::size_t>(k)].placements.size();
      in.local.resize(layout_.coordinates(), 4);
      in.beta_start.resize(shares);
      in.beta_end.resize(shares);
    }
  }
  if (!shape || !fits(*shape)) {
    // The first problem of its shape builds it. Grid: the knots are the interval starts and, on
    // one more setup, the phase's end.
    auto built = std::make_shared<ProblemShape>();
    for (int k = 0; k < layout_.phases(); ++k)
      for (int i = 0; i < kIntervalsPerPhase + (Grid ? 1 : 0); ++i) {
        built->intervals.push_back(setup_interval(k, std::min(i, kIntervalsPerPhase - 1)));
        built->intervals.back().end_knot = i == kIntervalsPerPhase;
      }
    complete_shape(*built);
    shape = std::move(built);
  }
  adopt_shape(std::move(shape));
  for (Workspace& w : workspaces_) {
    w.residual_jacobian.setZero(shape_->most_residuals, shape_->most_locals);
    w.row_entries.assign(static_cast<std::size_t>(shape_->most_locals), 0.0);
  }
}

template <int N, bool Grid>
IntervalSetup MotionProblemImpl<N, Grid>::setup_interval(int k, int i) const {
  const Scenario& s = scenario_;
  const PhaseSetup& ph = phases_[static_cast<std::size_t>(k)];
  const Phase& phase = s.phases[static_cast<std::size_t>(k)];
  const int nc = layout_.coordinates();
  IntervalSetup iv;
  iv.phase = k;
  iv.index = i;
  // Parameter columns -> the variables they can depend on.
  const Dynamics& probe_dyn = *workspaces_.front().dynamics[static_cast<std::size_t>(k)];
  const Kinematics& probe_kin = *workspaces_.front().kinematics[static_cast<std::size_t>(k)];
  const int params = probe_dyn.parameter_count();
  std::vector<std::vector<int>> param_vars(static_cast<std::size_t>(params));
  for (int c = 0; c < nc; ++c)
    for (int kk = 0; kk < 4; ++kk)
      param_vars[static_cast<std::size_t>(Dynamics::control_point_column(c, kk))] =
          layout_.point_structure(k, c, i + kk);
  param_vars[static_cast<std::size_t>(probe_dyn.duration_column())] = {layout_.duration_var(k)};
  for (std::size_t a = 0; a < phase.placements.size(); ++a) {
    param_vars[static_cast<std::size_t>(probe_dyn.beta_start_column(static_cast<int>(a)))] = {
        layout_.share_var(k, static_cast<int>(a), false)};
    param_vars[static_cast<std::size_t>(probe_dyn.beta_end_column(static_cast<int>(a)))] = {
        layout_.share_var(k, static_cast<int>(a), true)};
  }
  std::vector<int> locals;
  for (const auto& v : param_vars) locals.insert(locals.end(), v.begin(), v.end());
  // The variables the rows' families add (a placement's free components).
  std::vector<std::vector<int>> extra(ph.rows.size());
  for (std::size_t r = 0; r < ph.rows.size(); ++r) {
    const RowSpec& spec = ph.rows[r];
    if (!family_of(spec).has_extra_variables()) continue;
    family_of(spec).extra_variables(spec, layout_, extra[r]);
    locals.insert(locals.end(), extra[r].begin(), extra[r].end());
  }
  std::sort(locals.begin(), locals.end());
  locals.erase(std::unique(locals.begin(), locals.end()), locals.end());
  iv.locals = locals;
  // Per output, the locals it depends on.
  auto output_locals = [&](const auto& dependence, int o) {
    std::vector<int> out;
    for (int p = 0; p < params; ++p)
      if (dependence(o, p))
        for (int v : param_vars[static_cast<std::size_t>(p)]) out.push_back(local_of(iv, v));
    return out;
  };
  std::vector<std::vector<int>> dyn_locals(static_cast<std::size_t>(probe_dyn.output_count()));
  for (int o = 0; o < probe_dyn.output_count(); ++o)
    dyn_locals[static_cast<std::size_t>(o)] = output_locals(probe_dyn.dependence(), o);
  std::vector<std::vector<int>> kin_locals(static_cast<std::size_t>(probe_kin.output_count()));
  for (int o = 0; o < probe_kin.output_count(); ++o)
    kin_locals[static_cast<std::size_t>(o)] = output_locals(probe_kin.dependence(), o);
  const Collisions& probe_col = *workspaces_.front().collisions[static_cast<std::size_t>(k)];
  std::vector<std::vector<int>> col_locals(static_cast<std::size_t>(probe_col.output_count()));
  for (int o = 0; o < probe_col.output_count(); ++o)
    col_locals[static_cast<std::size_t>(o)] = output_locals(probe_col.dependence(), o);
  const std::array<const std::vector<std::vector<int>>*, kIntervalSources> source_locals = {
      &dyn_locals, &kin_locals, &col_locals};
  for (std::size_t r = 0; r < ph.rows.size(); ++r) {
    const RowSpec& spec = ph.rows[r];
    std::vector<int> row;
    for (int t = spec.term_begin; t < spec.term_begin + spec.term_count; ++t) {
      const Term& term = ph.terms[static_cast<std::size_t>(t)];
      const auto& from = (*source_locals[static_cast<std::size_t>(
          source_index(term.source))])[static_cast<std::size_t>(term.output)];
      row.insert(row.end(), from.begin(), from.end());
    }
    for (const int var : extra[r]) row.push_back(local_of(iv, var));
    std::sort(row.begin(), row.end());
    row.erase(std::unique(row.begin(), row.end()), row.end());
    iv.row_locals.push_back(std::move(row));
  }
  return iv;
}

template <int N, bool Grid>
bool MotionProblemImpl<N, Grid>::evaluate(const double* z, bool with_jacobian) {
  const int nz = layout_.variable_count();
  const bool same = z_cached_.size() == nz && std::equal(z, z + nz, z_cached_.data());
  if (same && values_valid_ && (!with_jacobian || jacobian_valid_)) return eval_ok_;
  hessian_valid_ = false;
  const auto start = std::chrono::steady_clock::now();
  z_cached_ = Eigen::Map<const Eigen::VectorXd>(z, nz);
  layout_.load(z);
  phase_coefficients(z);
  for (Workspace& w : workspaces_) w.ok = true;
  double* jac = jac_.data();
  double* g = g_.data();
  const auto intervals_start = std::chrono::steady_clock::now();
  pool_.run(static_cast<int>(shape_->intervals.size()), [&](int k, int worker) {
    const int v = shape_->schedule[static_cast<std::size_t>(k)];
    Workspace& w = workspaces_[static_cast<std::size_t>(worker)];
    const IntervalSetup& iv = shape_->intervals[static_cast<std::size_t>(v)];
    const PhaseSetup& ph = phases_[static_cast<std::size_t>(iv.phase)];
    // This interval's share of the cost and its gradient (over its locals, and its phase's
    // duration), summed in interval order after the pool: the same sums on any number of threads.
    IntervalCost& share = interval_costs_[static_cast<std::size_t>(v)];
    share.cost = share.duration = 0.0;
    Dynamics& dyn =
        *(iv.end_knot ? w.dynamics_end : w.dynamics)[static_cast<std::size_t>(iv.phase)];
    Kinematics& kin =
        *(iv.end_knot ? w.kinematics_end : w.kinematics)[static_cast<std::size_t>(iv.phase)];
    typename Workspace::PhaseBuffers& b = w.buffers[static_cast<std::size_t>(iv.phase)];
    fill_parameters(iv, b.in, z);
    const bool ok = with_jacobian
                        ? dyn.evaluate_with_jacobian(b.in, b.coefficients, b.rho[kDyn], b.jac[kDyn])
                        : dyn.evaluate(b.in, b.coefficients, b.rho[kDyn]);
    if (!ok) {
      w.ok = false;
      return;
    }
    kin.evaluate(b.in, b.rho[kKin], with_jacobian ? &b.jac[kKin] : nullptr);
    Collisions& col = *w.collisions[static_cast<std::size_t>(iv.phase)];
    if (col.output_count() > 0) {
      const auto collision_start = std::chrono::steady_clock::now();
      col.evaluate(b.rho[kKin], with_jacobian ? &b.jac[kKin] : nullptr,
                   margins_[static_cast<std::size_t>(v)][kCol], b.rho[kCol],
                   with_jacobian ? &b.jac[kCol] : nullptr);
      w.collision_s +=
          std::chrono::duration<double>(std::chrono::steady_clock::now() - collision_start).count();
    }
    // ∂ρ/∂(locals): views of the phase's buffers, as many columns as this interval has locals.
    const int nl = static_cast<int>(iv.locals.size());
    std::array<LocalJacobian, kIntervalSources> jls =
        local_jacobians(b, with_jacobian ? nl : 0, std::make_index_sequence<kIntervalSources>{});
    const std::vector<double>& coef = coefficients_[static_cast<std::size_t>(iv.phase)];
    const int at = iv.end_knot ? N : 0;  // grid: the column of ρ at the knot
    for (std::size_t r = 0; r < ph.rows.size(); ++r) {
      const RowSpec& spec = ph.rows[r];
      double value = 0.0;
      for (int q = 0; q < spec.term_count; ++q) {
        const int t = spec.term_begin +
                      (options_.reverse_summation ? spec.term_count - 1 - q : q);  // a test hook
        const Term& term = ph.terms[static_cast<std::size_t>(t)];
        const Eigen::MatrixXd& rho = b.rho[static_cast<std::size_t>(source_index(term.source))];
        value += coef[static_cast<std::size_t>(t)] * rho(term.output, spec.m + at);
      }
      const RowFamily& family = family_of(spec);
      if (family.has_target()) value -= family.target(spec, layout_, z);
      g[static_cast<std::size_t>(iv.row_begin) + r] = value * spec.scale;
    }
    // The cost terms' parts of this interval: values and residuals (torque, contact, jerk).
    IntervalCostContext context;
    context.layout = &layout_;
    context.phase = &ph;
    context.locals = &iv.locals;
    context.row_locals = &iv.row_locals;
    context.regularised = &regularised_;
    context.phase_index = iv.phase;
    context.interval = iv.index;
    context.end_knot = iv.end_knot;
    context.T = b.in.phase_s;
    context.h = b.in.phase_s / kIntervalsPerPhase;
    context.duration_local = local_of(iv, layout_.duration_var(iv.phase));
    for (int source = 0; source < kIntervalSources; ++source) {
      context.rho[static_cast<std::size_t>(source)] = &b.rho[static_cast<std::size_t>(source)];
      context.jl[static_cast<std::size_t>(source)] = &jls[static_cast<std::size_t>(source)];
    }
    context.g = g + iv.row_begin;
    context.entries = jac + iv.jac_begin;
    context.share = &share;
    double* residual = residual_.data() + iv.residual_begin;
    for (std::size_t c = 0; c < costs_.size(); ++c) {
      costs_[c]->interval_value(context, residual);
      residual += ph.cost_residuals[c];
    }
    if (!with_jacobian) return;
    // ∂ρ/∂L = ∂ρ/∂P · ∂P/∂L, column by column over the parameters' sources.
    const int nc = layout_.coordinates();
    jls[kDyn].setZero();
    jls[kKin].setZero();
    const bool collisions = w.collisions[static_cast<std::size_t>(iv.phase)]->output_count() > 0;
    if (collisions) jls[kCol].setZero();
    auto chain = [&](int column, int local, double d) {
      jls[kDyn].col(local).noalias() += d * b.jac[kDyn].col(column);
      if (column < 4 * nc) jls[kKin].col(local).noalias() += d * b.jac[kKin].col(column);
      if (collisions && column < 4 * nc)
        jls[kCol].col(local).noalias() += d * b.jac[kCol].col(column);
    };
    for (int c = 0; c < nc; ++c)
      for (int kk = 0; kk < 4; ++kk) {
        const PointExpression e = layout_.point(iv.phase, c, iv.index + kk);
        for (int t = 0; t < e.count; ++t)
          chain(Dynamics::control_point_column(c, kk), local_of(iv, e.vars[t]), e.grads[t]);
      }
    chain(dyn.duration_column(), local_of(iv, layout_.duration_var(iv.phase)), 1.0);
    const Phase& phase = scenario_.phases[static_cast<std::size_t>(iv.phase)];
    for (std::size_t s = 0; s < phase.placements.size(); ++s) {
      chain(dyn.beta_start_column(static_cast<int>(s)),
            local_of(iv, layout_.share_var(iv.phase, static_cast<int>(s), false)), 1.0);
      chain(dyn.beta_end_column(static_cast<int>(s)),
            local_of(iv, layout_.share_var(iv.phase, static_cast<int>(s), true)), 1.0);
    }
    // The cost terms' gradients over the locals (and the duration's part).
    share.gradient.setZero(nl);
    for (const auto& cost : costs_) cost->interval_gradient(context);
    // Row entries: each row's terms summed over all its locals, term by term (per entry the same
    // additions in the same order as entry by entry), then what the family adds (a placement's
    // free components), then what a cost term takes from the row (the contact regularisation).
    double* out = jac + iv.jac_begin;
    double* sums = w.row_entries.data();
    for (std::size_t r = 0; r < ph.rows.size(); ++r) {
      const RowSpec& spec = ph.rows[r];
      const std::vector<int>& locals = iv.row_locals[r];
      const std::size_t count = locals.size();
      std::fill(sums, sums + count, 0.0);
      for (int q = 0; q < spec.term_count; ++q) {
        const int t = spec.term_begin +
                      (options_.reverse_summation ? spec.term_count - 1 - q : q);  // a test hook
        const Term& term = ph.terms[static_cast<std::size_t>(t)];
        const LocalJacobian& jl = jls[static_cast<std::size_t>(source_index(term.source))];
        const double c = coef[static_cast<std::size_t>(t)];
        const double* row = jl.data() + (term.output * M + spec.m + at);
        const long stride = jl.outerStride();
        for (std::size_t i = 0; i < count; ++i) sums[i] += c * row[locals[i] * stride];
      }
      const RowFamily& family = family_of(spec);
      if (family.has_extra_variables()) {
        RowEvaluation evaluation;
        evaluation.layout = &layout_;
        for (int source = 0; source < kIntervalSources; ++source)
          evaluation.rho[static_cast<std::size_t>(source)] =
              &b.rho[static_cast<std::size_t>(source)];
        evaluation.column = spec.m + at;
        evaluation.terms = ph.terms.data();
        evaluation.coefficient_derivatives =
            coefficient_derivatives_[static_cast<std::size_t>(iv.phase)].data();
        for (std::size_t i = 0; i < count; ++i)
          family.add_extra_derivative(spec, iv.locals[static_cast<std::size_t>(locals[i])],
                                      evaluation, sums[i]);
      }
      for (std::size_t i = 0; i < count; ++i) *out++ = sums[i] * spec.scale;
      for (const CostTerm* cost : row_costs_) cost->row_gradient(context, r, sums);
    }
    if (!hessian_mode_) return;
    // Gauss–Newton: the residuals' Jacobian J over the locals, each term's rows, then 2 JᵀJ.
    auto J = w.residual_jacobian.topLeftCorner(ph.residuals, nl);
    J.setZero();
    const double* res = residual_.data() + iv.residual_begin;
    int row = 0;
    for (std::size_t c = 0; c < costs_.size(); ++c) {
      const int count = ph.cost_residuals[c];
      costs_[c]->interval_residual_jacobian(context, res + row, J.middleRows(row, count));
      row += count;
    }
    // H = 2 JᵀJ, lower triangle, column by column (Eigen's blocked rank update would take its
    // blocking buffers from the heap for the larger intervals).
    Eigen::MatrixXd& H = hess_blocks_[static_cast<std::size_t>(v)];
    for (int c = 0; c < nl; ++c)
      for (int r = c; r < nl; ++r) H(r, c) = 2.0 * J.col(r).dot(J.col(c));
  });
  const auto intervals_end = std::chrono::steady_clock::now();
  eval_ok_ = true;
  for (const Workspace& w : workspaces_) eval_ok_ = eval_ok_ && w.ok;
  // The collision family's share: its thread time, and what its sources pruned.
  for (Workspace& w : workspaces_) {
    times_.collisions += w.collision_s;
    w.collision_s = 0.0;
    for (const auto& col : w.collisions) {
      times_.collision_members += col->counts().members;
      times_.collision_pruned += col->counts().pruned;
      col->reset_counts();
    }
  }
  cost_ = 0.0;
  grad_.setZero();
  for (std::size_t u = 0; u < shape_->intervals.size(); ++u) {
    const std::size_t v = options_.reverse_summation ? shape_->intervals.size() - 1 - u : u;
    const IntervalCost& share = interval_costs_[v];
    cost_ += share.cost;
    if (!with_jacobian) continue;
    const std::vector<int>& locals = shape_->intervals[v].locals;
    for (std::size_t l = 0; l < locals.size(); ++l) grad_(locals[l]) += share.gradient(l);
    grad_(layout_.duration_var(shape_->intervals[v].phase)) += share.duration;
  }
  // The cost terms' parts per phase (time, jerk), in one sum as eq. (6.1) orders them.
  double phase_costs = 0.0;
  for (int k = 0; k < layout_.phases(); ++k)
    for (const auto& cost : costs_) cost->phase_value(layout_, k, phase_costs, grad_.data());
  cost_ += phase_costs;
  cost_ += posture_.evaluate(z, grad_.data(), residual_.data() + shape_->posture_residual_begin);
  layout_.small_row_values(z, g_.data());
  if (with_jacobian) layout_.small_row_jacobian(z, jac_.data());
  values_valid_ = true;
  jacobian_valid_ = with_jacobian;
  hessian_valid_ = with_jacobian && hessian_mode_;
  const auto end = std::chrono::steady_clock::now();
  const double intervals_s = std::chrono::duration<double>(intervals_end - intervals_start).count();
  times_.intervals += intervals_s;
  times_.rest += std::chrono::duration<double>(end - start).count() - intervals_s;
  ++times_.evaluations;
  times_.jacobians += with_jacobian;
  return eval_ok_;
}

template <int N, bool Grid>
bool MotionProblemImpl<N, Grid>::measure_margins(const double* z) {
  std::atomic<bool> ok{true};
  pool_.run(static_cast<int>(shape_->intervals.size()), [&](int k, int worker) {
    const int v = shape_->schedule[static_cast<std::size_t>(k)];
    Workspace& w = workspaces_[static_cast<std::size_t>(worker)];
    const IntervalSetup& iv = shape_->intervals[static_cast<std::size_t>(v)];
    Dynamics& dyn = *w.dynamics[static_cast<std::size_t>(iv.phase)];
    Kinematics& kin = *w.kinematics[static_cast<std::size_t>(iv.phase)];
    typename Workspace::PhaseBuffers& b = w.buffers[static_cast<std::size_t>(iv.phase)];
    fill_parameters(iv, b.in, z);
    if (!dyn.evaluate(b.in, b.coefficients, b.rho[kDyn]) ||
        !dyn.truncation_margin(b.in, b.coefficients, margins_[static_cast<std::size_t>(v)][kDyn],
                               options_.margin_safety)) {
      ok = false;
      return;
    }
    kin.evaluate(b.in, b.rho[kKin], nullptr);
    kin.truncation_margin(b.in, b.rho[kKin], margins_[static_cast<std::size_t>(v)][kKin],
                          options_.margin_safety);
    const Collisions& col = *w.collisions[static_cast<std::size_t>(iv.phase)];
    if (col.output_count() > 0)
      col.truncation_margin(b.rho[kKin], margins_[static_cast<std::size_t>(v)][kKin],
                            margins_[static_cast<std::size_t>(v)][kCol]);
  });
  return ok;
}

}  // namespace mcpc::planner::detail
