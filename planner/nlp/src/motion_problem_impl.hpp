// MotionProblem for one Taylor order N and expansion point: the interval evaluation that puts
// the constraint families' rows (constraints/, one file per family) and the cost terms (costs/)
// on top of ProblemLayout. Instantiated in motion_problem_taylor{4,5,6}.cpp and
// motion_problem_grid.cpp. Private to planner/nlp.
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
#include <limits>
#include <memory>
#include <numeric>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "constraints/collision_source.hpp"
#include "constraints/constraint_family.hpp"
#include "costs/cost_term.hpp"
#include "costs/torque_cost.hpp"
#include "mcpc/model/robot.hpp"
#include "mcpc/planner/interval_jacobian.hpp"
#include "mcpc/planner/interval_kinematics.hpp"
#include "mcpc/planner/motion_problem.hpp"
#include "mcpc/planner/thread_pool.hpp"
#include "mcpc/taylor/bernstein.hpp"
#include "partitioned_quasi_newton.hpp"
#include "posture_cost.hpp"
#include "problem_layout.hpp"
#include "problem_structure.hpp"

namespace mcpc::planner::detail {

template <int N, bool Grid>
class MotionProblemImpl final : public MotionProblem {
 public:
  static constexpr int M = N + 1;
  static constexpr int K = 36;
  using Dynamics = IntervalEvaluator<N, K>;
  using Kinematics = IntervalKinematics<N>;
  using Collisions = IntervalCollisions<N>;

  MotionProblemImpl(const Scenario& scenario, const ProblemOptions& options);

  const Scenario& scenario() const override { return scenario_; }
  const ProblemOptions& options() const override { return options_; }
  int threads() const override { return pool_.size(); }
  int variable_count() const override { return layout_.variable_count(); }
  int constraint_count() const override { return rows_; }
  int jacobian_nonzeros() const override { return nonzeros_; }
  void bounds(double* z_lower, double* z_upper, double* g_lower, double* g_upper) const override;
  Eigen::VectorXd variables(const TrajectoryGuess& guess) const override {
    return layout_.variables(guess);
  }
  Eigen::VectorXd variables(const Plan& plan) const override { return layout_.variables(plan); }
  bool objective(const double* z, double& f) override;
  bool gradient(const double* z, double* grad) override;
  bool constraints(const double* z, double* g) override;
  void jacobian_structure(int* rows, int* columns) const override;
  bool jacobian(const double* z, double* values) override;
  int cost_residual_count() const override { return residuals_; }
  bool cost_residuals(const double* z, double* r) override;
  int hessian_nonzeros() const override { return static_cast<int>(hess_rows_.size()); }
  void hessian_structure(int* rows, int* columns) const override;
  bool hessian(const double* z, double* values) override;
  bool lagrangian_hessian(const double* z, double obj_factor, const double* lambda,
                          double* values) override;
  void reset_hessian_memory() override { quasi_newton_.reset(); }
  std::pair<long, long> hessian_updates() const override {
    return {quasi_newton_.statistics().updates, quasi_newton_.statistics().skipped};
  }
  double update_margins(const double* z, bool cap) override;
  std::vector<MarginShortfall> margin_shortfalls(int count) const override;
  ConstraintInfo describe(int row) const override;
  Plan plan(const double* z) const override { return layout_.plan(z); }
  CostBreakdown cost_breakdown(const double* z) override;
  EvaluationTimes times() const override { return times_; }
  void reset_times() override { times_ = {}; }
  bool rebase(const Scenario& scenario, bool keep_margins) override;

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

  void setup_phase(int k);
  // What follows from the scenario's data, not its shape (the constructor's and rebase()'s).
  void make_families_and_costs();
  void reset_coefficients();
  void index_posture_hessian();
  // The structure a phase's rows give the problem: equal for two windows of the same shape.
  static bool same_structure(const PhaseSetup& a, const PhaseSetup& b);
  void setup_interval(int k, int i);
  void fill_parameters(const IntervalSetup& iv, IntervalParameters& in, const double* z) const;
  // The view of ∂ρ/∂(locals) of a source with `locals` columns (0: an empty view), its storage
  // grown on first use to the largest interval's locals (then never again).
  LocalJacobian local_jacobian(typename Workspace::PhaseBuffers& b, int source, int locals) const {
    const Eigen::Index rows = b.jac[static_cast<std::size_t>(source)].rows();
    std::vector<double>& storage = b.jl[static_cast<std::size_t>(source)];
    const std::size_t need =
        static_cast<std::size_t>(rows) * static_cast<std::size_t>(most_locals_);
    if (locals > 0 && storage.size() < need) storage.resize(need);
    return LocalJacobian(locals > 0 ? storage.data() : nullptr, locals > 0 ? rows : 0, locals);
  }
  template <std::size_t... Source>
  std::array<LocalJacobian, sizeof...(Source)> local_jacobians(
      typename Workspace::PhaseBuffers& b, int locals, std::index_sequence<Source...>) const {
    return {local_jacobian(b, static_cast<int>(Source), locals)...};
  }
  void phase_coefficients(const double* z);
  bool evaluate(const double* z, bool with_jacobian);
  double row_margin(const IntervalSetup& iv, const RowSpec& spec) const;
  int local_of(const IntervalSetup& iv, int var) const {
    const auto it = std::lower_bound(iv.locals.begin(), iv.locals.end(), var);
    return it != iv.locals.end() && *it == var ? static_cast<int>(it - iv.locals.begin()) : -1;
  }
  const RowFamily& family_of(const RowSpec& spec) const {
    return *families_[static_cast<std::size_t>(spec.family)];
  }
  bool regularised(const RowSpec& spec) const {
    return regularised_[static_cast<std::size_t>(spec.family)];
  }
  // Where a row of an interval is evaluated, for its family's hooks.
  RowSite row_site(const IntervalSetup& iv, const RowSpec& spec) const {
    RowSite site;
    site.phase = iv.phase;
    site.interval = iv.index;
    site.end_knot = iv.end_knot;
    site.phase_start = iv.index == 0 && spec.m == 0 && !iv.end_knot;
    site.phase_end = Grid ? iv.end_knot : iv.index == kIntervalsPerPhase - 1 && spec.m == N;
    return site;
  }
  static constexpr int kDyn = source_index(IntervalSource::dynamics);
  static constexpr int kKin = source_index(IntervalSource::kinematics);
  static constexpr int kCol = source_index(IntervalSource::collision);
  TaylorExpansion expansion() const {
    return Grid ? TaylorExpansion::interval_start : TaylorExpansion::interval_midpoint;
  }

  // The problem's own copy: the layout and the families refer to it; rebase() replaces its
  // contents (never the object).
  Scenario scenario_;
  const ProblemOptions options_;
  ProblemLayout layout_;
  // The posture and final-posture terms: their residuals follow the intervals', their Hessian
  // entries are the diagonal ones of their variables (posture_hessian_index_, per term).
  PostureCost posture_;
  int posture_residual_begin_ = 0;
  std::vector<int> posture_hessian_index_;
  // The constraint families (constraints/families.cpp) and, per family, whether the contact
  // regularisation penalises its rows.
  std::vector<std::unique_ptr<RowFamily>> families_;
  std::vector<bool> regularised_;
  std::vector<std::unique_ptr<CostTerm>> costs_;
  std::vector<const CostTerm*> row_costs_;  // the terms that take a part of the rows' entries
  std::vector<PhaseSetup> phases_;
  std::vector<IntervalSetup> intervals_;
  std::vector<int> schedule_;  // the intervals in the order the pool takes them
  int small_rows_ = 0;
  long small_nonzeros_ = 0;
  int rows_ = 0;
  int nonzeros_ = 0;
  ThreadPool pool_;
  std::vector<Workspace> workspaces_;
  int most_locals_ = 0;  // the largest interval's local variables
  // Current coefficients of the orientation rows (per phase, parallel to terms) and their
  // derivatives with respect to the placement's roll, pitch, yaw.
  std::vector<std::vector<double>> coefficients_;
  std::vector<std::vector<std::array<double, 3>>> coefficient_derivatives_;
  // Per interval: the margins of its dynamics and kinematics outputs.
  std::vector<std::array<Eigen::VectorXd, kIntervalSources>> margins_;  // [interval][source]
  bool margins_capped_ = false;
  bool measured_at_solution_ = false;  // the margins were last measured uncapped (at a solution)
  // Per row, at the last update_margins: (shortfall, margin before, margin after), scaled.
  std::vector<std::array<double, 3>> shortfalls_;
  // Cache of the last evaluation.
  Eigen::VectorXd z_cached_;
  bool values_valid_ = false, jacobian_valid_ = false, eval_ok_ = false;
  double cost_ = 0.0;
  Eigen::VectorXd g_, grad_, jac_;
  // The cost's residuals and, once hessian() has been asked for, its Gauss–Newton Hessian: per
  // interval a dense block over its locals (evaluated with the Jacobian), summed into the entries.
  int residuals_ = 0;
  Eigen::VectorXd residual_;
  std::vector<int> hess_rows_, hess_cols_;
  std::vector<Eigen::MatrixXd> hess_blocks_;
  // Per interval: its share of the cost and of the gradient (costs/cost_term.hpp).
  std::vector<IntervalCost> interval_costs_;
  bool hessian_mode_ = false, hessian_valid_ = false;
  // The constraints' curvature, one element per interval (lagrangian_hessian).
  PartitionedQuasiNewton quasi_newton_;
  EvaluationTimes times_;
};

// --- implementation ------------------------------------------------------------------------------

template <int N, bool Grid>
MotionProblemImpl<N, Grid>::MotionProblemImpl(const Scenario& scenario,
                                              const ProblemOptions& options)
    : scenario_(scenario),
      options_(options),
      layout_(scenario_, options_),
      posture_(scenario_, layout_),
      pool_(options.threads > 0
                ? options.threads
                : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()))) {
  make_families_and_costs();
  for (int k = 0; k < layout_.phases(); ++k) setup_phase(k);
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
  small_rows_ = static_cast<int>(layout_.small_rows().size());
  for (const SmallRow& row : layout_.small_rows())
    small_nonzeros_ += static_cast<long>(row.vars.size());
  rows_ = small_rows_;
  long nonzeros = small_nonzeros_;
  // Grid: the knots are the interval starts and, on one more setup, the phase's end.
  for (int k = 0; k < layout_.phases(); ++k)
    for (int i = 0; i < kIntervalsPerPhase + (Grid ? 1 : 0); ++i) {
      setup_interval(k, std::min(i, kIntervalsPerPhase - 1));
      IntervalSetup& iv = intervals_.back();
      iv.end_knot = i == kIntervalsPerPhase;
      iv.row_begin = rows_;
      iv.jac_begin = nonzeros;
      iv.residual_begin = residuals_;
      residuals_ += phases_[static_cast<std::size_t>(k)].residuals;
      rows_ += static_cast<int>(phases_[static_cast<std::size_t>(k)].rows.size());
      for (const auto& r : iv.row_locals) nonzeros += static_cast<long>(r.size());
    }
  posture_residual_begin_ = residuals_;
  residuals_ += posture_.residual_count();
  if (nonzeros > 2'000'000'000L) throw std::invalid_argument("problem too large");
  nonzeros_ = static_cast<int>(nonzeros);
  // The pool takes the intervals with the most Jacobian entries (the double supports) first, so
  // that a short one ends the evaluation; each writes only its own rows, entries and share, and
  // the shares are summed in interval order: the order of execution changes no result.
  schedule_.resize(intervals_.size());
  std::iota(schedule_.begin(), schedule_.end(), 0);
  auto entries = [&](int v) {  // the interval's Jacobian entries, up to the next one's
    const std::size_t next = static_cast<std::size_t>(v) + 1;
    return (next < intervals_.size() ? intervals_[next].jac_begin : nonzeros) -
           intervals_[static_cast<std::size_t>(v)].jac_begin;
  };
  std::stable_sort(schedule_.begin(), schedule_.end(),
                   [&](int a, int b) { return entries(a) > entries(b); });
  margins_.resize(intervals_.size());
  for (std::size_t v = 0; v < intervals_.size(); ++v) {
    const PhaseSetup& ph = phases_[static_cast<std::size_t>(intervals_[v].phase)];
    margins_[v][kDyn].setZero(ph.torque_outputs + 3 * [&] {
      int points = 0;
      for (const auto& s : ph.surfaces) points += static_cast<int>(s.frames.size());
      return points;
    }());
    margins_[v][kKin].setZero(ph.kinematic_outputs);
    margins_[v][kCol].setZero(static_cast<Eigen::Index>(ph.collisions.size()));
  }
  reset_coefficients();
  g_.setZero(rows_);
  grad_.setZero(layout_.variable_count());
  jac_.setZero(nonzeros_);
  residual_.setZero(residuals_);
  build_hessian_structure(intervals_, layout_.variable_count(), hess_rows_, hess_cols_);
  hess_blocks_.resize(intervals_.size());
  for (std::size_t v = 0; v < intervals_.size(); ++v) {
    const auto nl = static_cast<Eigen::Index>(intervals_[v].locals.size());
    hess_blocks_[v].setZero(nl, nl);
  }
  index_posture_hessian();
  std::vector<PartitionedQuasiNewton::Element> elements;
  for (const IntervalSetup& iv : intervals_)
    elements.push_back({&iv.locals, iv.row_begin, &iv.row_locals, iv.jac_begin, &iv.hessian_index});
  quasi_newton_ = PartitionedQuasiNewton(std::move(elements), layout_.variable_count(), nonzeros_);
  interval_costs_.resize(intervals_.size());
  for (std::size_t v = 0; v < intervals_.size(); ++v)
    interval_costs_[v].gradient.setZero(static_cast<long>(intervals_[v].locals.size()));
  // The residuals' Jacobian of the largest interval, so that no evaluation allocates.
  int most_residuals = 0;
  for (const IntervalSetup& iv : intervals_) {
    most_residuals =
        std::max(most_residuals, phases_[static_cast<std::size_t>(iv.phase)].residuals);
    most_locals_ = std::max(most_locals_, static_cast<int>(iv.locals.size()));
  }
  for (Workspace& w : workspaces_) {
    w.residual_jacobian.setZero(most_residuals, most_locals_);
    w.row_entries.assign(static_cast<std::size_t>(most_locals_), 0.0);
  }
}

template <int N, bool Grid>
void MotionProblemImpl<N, Grid>::make_families_and_costs() {
  families_ = make_row_families();
  regularised_.clear();
  for (const auto& family : families_) regularised_.push_back(family->regularised());
  // The cost terms, in the order of their sums: per interval torque, contact, jerk; per phase
  // time, jerk (eq. 6.1 and the contact regularisation; posture_ adds the posture terms).
  costs_.clear();
  row_costs_.clear();
  costs_.push_back(std::make_unique<TorqueCost<N, Grid>>(scenario_.cost.torque));
  costs_.push_back(make_contact_regularisation(options_.contact_regularisation, Grid, M));
  costs_.push_back(make_time_cost(scenario_.cost.time));
  costs_.push_back(make_jerk_cost(scenario_.cost.jerk));
  for (const auto& cost : costs_)
    if (cost->has_row_gradient()) row_costs_.push_back(cost.get());
}

template <int N, bool Grid>
void MotionProblemImpl<N, Grid>::reset_coefficients() {
  coefficients_.resize(phases_.size());
  coefficient_derivatives_.resize(phases_.size());
  for (std::size_t k = 0; k < phases_.size(); ++k) {
    coefficients_[k].resize(phases_[k].terms.size());
    for (std::size_t t = 0; t < phases_[k].terms.size(); ++t)
      coefficients_[k][t] = phases_[k].terms[t].coefficient;
    coefficient_derivatives_[k].assign(phases_[k].terms.size(), {0.0, 0.0, 0.0});
  }
}

template <int N, bool Grid>
void MotionProblemImpl<N, Grid>::index_posture_hessian() {
  posture_hessian_index_.clear();
  for (const PostureCost::Term& t : posture_.terms()) {
    int e = -1;  // the diagonal entry (t.var, t.var): in the structure, sorted by row
    const auto row = std::equal_range(hess_rows_.begin(), hess_rows_.end(), t.var);
    for (auto it = row.first; it != row.second; ++it)
      if (hess_cols_[static_cast<std::size_t>(it - hess_rows_.begin())] == t.var)
        e = static_cast<int>(it - hess_rows_.begin());
    if (e < 0) throw std::logic_error("a posture term's variable has no Hessian diagonal entry");
    posture_hessian_index_.push_back(e);
  }
}

template <int N, bool Grid>
bool MotionProblemImpl<N, Grid>::same_structure(const PhaseSetup& a, const PhaseSetup& b) {
  if (a.rows.size() != b.rows.size() || a.terms.size() != b.terms.size() ||
      a.surfaces.size() != b.surfaces.size() || a.frames.size() != b.frames.size() ||
      a.collisions.size() != b.collisions.size() || a.residuals != b.residuals ||
      a.cost_residuals != b.cost_residuals || a.varying_rows != b.varying_rows)
    return false;
  for (std::size_t r = 0; r < a.rows.size(); ++r) {
    const RowSpec &x = a.rows[r], &y = b.rows[r];
    if (x.family != y.family || x.record != y.record || x.m != y.m ||
        x.term_begin != y.term_begin || x.term_count != y.term_count ||
        x.placement != y.placement || x.component != y.component)
      return false;
  }
  for (std::size_t t = 0; t < a.terms.size(); ++t)
    if (a.terms[t].source != b.terms[t].source || a.terms[t].output != b.terms[t].output)
      return false;
  for (std::size_t c = 0; c < a.surfaces.size(); ++c)
    if (a.surfaces[c].frames != b.surfaces[c].frames || a.surfaces[c].alpha != b.surfaces[c].alpha)
      return false;
  for (std::size_t f = 0; f < a.frames.size(); ++f)
    if (a.frames[f].frame != b.frames[f].frame ||
        a.frames[f].orientation != b.frames[f].orientation)
      return false;
  return true;
}

// The new scenario's layout, families, costs and rows; the structure they give is compared with
// the problem's, and a scenario of another shape is undone (rebuilt from the previous one).
template <int N, bool Grid>
bool MotionProblemImpl<N, Grid>::rebase(const Scenario& next, bool keep_margins) {
  if (next.phases.size() != scenario_.phases.size() ||
      next.coordinate_count() != scenario_.coordinate_count() ||
      next.robot.model.joint_count() != scenario_.robot.model.joint_count())
    return false;
  const int variables = layout_.variable_count();
  const std::vector<SmallRow> small_rows = layout_.small_rows();
  const int posture_residuals = posture_.residual_count();
  const std::vector<int> posture_vars = [&] {
    std::vector<int> vars;
    for (const PostureCost::Term& t : posture_.terms()) vars.push_back(t.var);
    return vars;
  }();
  std::vector<PhaseSetup> previous_phases = std::move(phases_);
  Scenario previous = std::move(scenario_);
  const auto take = [&](Scenario&& scenario) {
    scenario_ = std::move(scenario);
    layout_ = ProblemLayout(scenario_, options_);
    posture_ = PostureCost(scenario_, layout_);
    make_families_and_costs();
    phases_.clear();
    for (int k = 0; k < layout_.phases(); ++k) setup_phase(k);
  };
  take(Scenario(next));
  bool same =
      layout_.variable_count() == variables && layout_.small_rows().size() == small_rows.size() &&
      posture_.residual_count() == posture_residuals &&
      posture_.terms().size() == posture_vars.size() && phases_.size() == previous_phases.size();
  for (std::size_t r = 0; same && r < small_rows.size(); ++r)
    same = layout_.small_rows()[r].vars == small_rows[r].vars;
  for (std::size_t t = 0; same && t < posture_vars.size(); ++t)
    same = posture_.terms()[t].var == posture_vars[t];
  for (std::size_t k = 0; same && k < phases_.size(); ++k)
    same = same_structure(phases_[k], previous_phases[k]);
  if (!same) {
    take(std::move(previous));
    reset_coefficients();
    return false;
  }
  reset_coefficients();
  index_posture_hessian();
  values_valid_ = jacobian_valid_ = hessian_valid_ = false;
  if (!keep_margins) {
    for (auto& interval : margins_)
      for (Eigen::VectorXd& margin : interval) margin.setZero();
    margins_capped_ = false;
  }
  // Kept margins are a start: the next measurement (at this window's solution) replaces them
  // instead of only growing them, as the rounds of one window's solve do.
  measured_at_solution_ = false;
  return true;
}

template <int N, bool Grid>
void MotionProblemImpl<N, Grid>::setup_phase(int k) {
  PhaseSetup ph = build_phase(scenario_, layout_, families_, k, Grid ? 1 : M);
  ph.residuals = 0;
  for (const auto& cost : costs_) {
    ph.cost_residuals.push_back(cost->interval_residuals(ph, layout_));
    ph.residuals += ph.cost_residuals.back();
  }
  phases_.push_back(std::move(ph));
}

template <int N, bool Grid>
void MotionProblemImpl<N, Grid>::setup_interval(int k, int i) {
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
  intervals_.push_back(std::move(iv));
}

template <int N, bool Grid>
void MotionProblemImpl<N, Grid>::fill_parameters(const IntervalSetup& iv, IntervalParameters& in,
                                                 const double* z) const {
  const Phase& phase = scenario_.phases[static_cast<std::size_t>(iv.phase)];
  in.interval = iv.index;
  in.phase_s = layout_.duration(iv.phase);
  in.local = layout_.points(iv.phase).middleCols(iv.index, 4);
  in.beta_start.resize(phase.placements.size());  // sized per phase at set-up: no allocation
  in.beta_end.resize(phase.placements.size());
  for (std::size_t a = 0; a < phase.placements.size(); ++a) {
    in.beta_start[a] = layout_.share(iv.phase, static_cast<int>(a), false, z);
    in.beta_end[a] = layout_.share(iv.phase, static_cast<int>(a), true, z);
  }
}

// The coefficients of the rows whose families make them depend on z (contact orientation).
template <int N, bool Grid>
void MotionProblemImpl<N, Grid>::phase_coefficients(const double* z) {
  for (std::size_t k = 0; k < phases_.size(); ++k) {
    const PhaseSetup& ph = phases_[k];
    for (const int r : ph.varying_rows) {
      const RowSpec& spec = ph.rows[static_cast<std::size_t>(r)];
      const std::size_t t = static_cast<std::size_t>(spec.term_begin);
      family_of(spec).coefficients(spec, layout_, z, coefficients_[k].data() + t,
                                   coefficient_derivatives_[k].data() + t);
    }
  }
}

template <int N, bool Grid>
double MotionProblemImpl<N, Grid>::row_margin(const IntervalSetup& iv, const RowSpec& spec) const {
  if (Grid) return 0.0;
  const std::size_t v = static_cast<std::size_t>(&iv - intervals_.data());
  const PhaseSetup& ph = phases_[static_cast<std::size_t>(iv.phase)];
  double margin = 0.0;
  for (int t = spec.term_begin; t < spec.term_begin + spec.term_count; ++t) {
    const Term& term = ph.terms[static_cast<std::size_t>(t)];
    // The term's coefficient at the last phase_coefficients (constant ones never change).
    const double coef =
        coefficients_[static_cast<std::size_t>(iv.phase)][static_cast<std::size_t>(t)];
    const Eigen::VectorXd& m = margins_[v][static_cast<std::size_t>(source_index(term.source))];
    margin += std::abs(coef) * m(term.output);
  }
  if (margins_capped_) margin = std::min(margin, options_.margin_cap * spec.range);
  return margin;
}

template <int N, bool Grid>
void MotionProblemImpl<N, Grid>::bounds(double* z_lower, double* z_upper, double* g_lower,
                                        double* g_upper) const {
  layout_.variable_bounds(z_lower, z_upper);
  posture_.narrow_bounds(z_lower, z_upper);
  const auto& small = layout_.small_rows();
  for (int r = 0; r < small_rows_; ++r) {
    const SmallRow& row = small[static_cast<std::size_t>(r)];
    g_lower[r] = row.lower <= -1e19 ? -2e19 : row.lower * row.scale;
    g_upper[r] = row.upper >= 1e19 ? 2e19 : row.upper * row.scale;
  }
  for (const IntervalSetup& iv : intervals_) {
    const PhaseSetup& ph = phases_[static_cast<std::size_t>(iv.phase)];
    for (std::size_t r = 0; r < ph.rows.size(); ++r) {
      const RowSpec& spec = ph.rows[r];
      double lower = spec.lower, upper = spec.upper;
      const RowFamily& family = family_of(spec);
      const RowSite site = row_site(iv, spec);
      family.interval_bounds(spec, site, lower, upper);
      double margin = row_margin(iv, spec);
      if (family.margin_widens(spec, site)) margin = -margin;
      if (lower > -1e19) lower += margin;
      if (upper < 1e19) upper -= margin;
      if (lower > upper) lower = upper = 0.5 * (lower + upper);
      const std::size_t row = static_cast<std::size_t>(iv.row_begin) + r;
      g_lower[row] = lower <= -1e19 ? -2e19 : lower * spec.scale;
      g_upper[row] = upper >= 1e19 ? 2e19 : upper * spec.scale;
    }
  }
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
  pool_.run(static_cast<int>(intervals_.size()), [&](int k, int worker) {
    const int v = schedule_[static_cast<std::size_t>(k)];
    Workspace& w = workspaces_[static_cast<std::size_t>(worker)];
    const IntervalSetup& iv = intervals_[static_cast<std::size_t>(v)];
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
  for (std::size_t u = 0; u < intervals_.size(); ++u) {
    const std::size_t v = options_.reverse_summation ? intervals_.size() - 1 - u : u;
    const IntervalCost& share = interval_costs_[v];
    cost_ += share.cost;
    if (!with_jacobian) continue;
    const std::vector<int>& locals = intervals_[v].locals;
    for (std::size_t l = 0; l < locals.size(); ++l) grad_(locals[l]) += share.gradient(l);
    grad_(layout_.duration_var(intervals_[v].phase)) += share.duration;
  }
  // The cost terms' parts per phase (time, jerk), in one sum as eq. (6.1) orders them.
  double phase_costs = 0.0;
  for (int k = 0; k < layout_.phases(); ++k)
    for (const auto& cost : costs_) cost->phase_value(layout_, k, phase_costs, grad_.data());
  cost_ += phase_costs;
  cost_ += posture_.evaluate(z, grad_.data(), residual_.data() + posture_residual_begin_);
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
bool MotionProblemImpl<N, Grid>::objective(const double* z, double& f) {
  if (!evaluate(z, false)) return false;
  f = cost_;
  return true;
}

template <int N, bool Grid>
CostBreakdown MotionProblemImpl<N, Grid>::cost_breakdown(const double* z) {
  if (!evaluate(z, false))
    throw std::runtime_error("the contact-force distribution is singular at this point");
  layout_.load(z);  // the cached evaluation may be older than the layout's last load
  CostBreakdown parts;
  for (const IntervalCost& share : interval_costs_) {
    parts.torque += share.cost - share.contact;
    parts.contact += share.contact;
  }
  std::vector<double> scratch(static_cast<std::size_t>(layout_.variable_count()), 0.0);
  for (const auto& cost : costs_) {
    double value = 0.0;
    for (int k = 0; k < layout_.phases(); ++k) cost->phase_value(layout_, k, value, scratch.data());
    if (std::string(cost->name()) == "time") parts.time = value;
    if (std::string(cost->name()) == "jerk") parts.jerk = value;
  }
  parts.posture = posture_.posture_cost(z);
  parts.final_posture = posture_.final_posture_cost(z);
  return parts;
}

template <int N, bool Grid>
bool MotionProblemImpl<N, Grid>::cost_residuals(const double* z, double* r) {
  if (!evaluate(z, false)) return false;
  std::copy(residual_.data(), residual_.data() + residuals_, r);
  return true;
}

template <int N, bool Grid>
void MotionProblemImpl<N, Grid>::hessian_structure(int* rows, int* columns) const {
  std::copy(hess_rows_.begin(), hess_rows_.end(), rows);
  std::copy(hess_cols_.begin(), hess_cols_.end(), columns);
}

// From the first call on, every Jacobian evaluation also computes the intervals' blocks.
template <int N, bool Grid>
bool MotionProblemImpl<N, Grid>::hessian(const double* z, double* values) {
  hessian_mode_ = true;
  if (!hessian_valid_) jacobian_valid_ = false;
  if (!evaluate(z, true)) return false;
  std::fill(values, values + hess_rows_.size(), 0.0);
  for (std::size_t v = 0; v < intervals_.size(); ++v) {
    const std::vector<int>& index = intervals_[v].hessian_index;
    const Eigen::MatrixXd& H = hess_blocks_[v];
    std::size_t p = 0;
    for (Eigen::Index a = 0; a < H.rows(); ++a)
      for (Eigen::Index b = 0; b <= a; ++b) values[index[p++]] += H(a, b);
  }
  const std::vector<PostureCost::Term>& terms = posture_.terms();
  for (std::size_t t = 0; t < terms.size(); ++t)
    values[posture_hessian_index_[t]] += 2.0 * terms[t].weight;
  return true;
}

template <int N, bool Grid>
bool MotionProblemImpl<N, Grid>::lagrangian_hessian(const double* z, double obj_factor,
                                                    const double* lambda, double* values) {
  if (!hessian(z, values)) return false;
  for (std::size_t k = 0; k < hess_rows_.size(); ++k) values[k] *= obj_factor;
  quasi_newton_.update(z, jac_.data(), lambda);
  quasi_newton_.add(values);
  return true;
}

template <int N, bool Grid>
bool MotionProblemImpl<N, Grid>::gradient(const double* z, double* grad) {
  if (!evaluate(z, true)) return false;
  std::copy(grad_.data(), grad_.data() + grad_.size(), grad);
  return true;
}

template <int N, bool Grid>
bool MotionProblemImpl<N, Grid>::constraints(const double* z, double* g) {
  if (!evaluate(z, false)) return false;
  std::copy(g_.data(), g_.data() + rows_, g);
  return true;
}

template <int N, bool Grid>
void MotionProblemImpl<N, Grid>::jacobian_structure(int* rows, int* columns) const {
  long e = 0;
  const auto& small = layout_.small_rows();
  for (int r = 0; r < small_rows_; ++r)
    for (int v : small[static_cast<std::size_t>(r)].vars) {
      rows[e] = r;
      columns[e++] = v;
    }
  for (const IntervalSetup& iv : intervals_)
    for (std::size_t r = 0; r < iv.row_locals.size(); ++r)
      for (int l : iv.row_locals[r]) {
        rows[e] = iv.row_begin + static_cast<int>(r);
        columns[e++] = iv.locals[static_cast<std::size_t>(l)];
      }
}

template <int N, bool Grid>
bool MotionProblemImpl<N, Grid>::jacobian(const double* z, double* values) {
  if (!evaluate(z, true)) return false;
  std::copy(jac_.data(), jac_.data() + nonzeros_, values);
  return true;
}

template <int N, bool Grid>
double MotionProblemImpl<N, Grid>::update_margins(const double* z, bool cap) {
  if (Grid) return 0.0;
  layout_.load(z);
  phase_coefficients(z);
  shortfalls_.assign(static_cast<std::size_t>(rows_), {0.0, 0.0, 0.0});
  for (const IntervalSetup& iv : intervals_) {
    const PhaseSetup& ph = phases_[static_cast<std::size_t>(iv.phase)];
    for (std::size_t r = 0; r < ph.rows.size(); ++r)
      shortfalls_[static_cast<std::size_t>(iv.row_begin) + r][1] =
          std::abs(row_margin(iv, ph.rows[r])) * ph.rows[r].scale;
  }
  // After the first measurement at a solution, margins only grow: a round whose solution moved
  // where a margin shrank could otherwise spend that slack and raise the margin again, and the
  // rounds oscillated on the kick (docs/planner.md).
  const bool monotone = !cap && measured_at_solution_;
  const auto previous = monotone ? margins_ : decltype(margins_){};
  std::atomic<bool> ok{true};
  pool_.run(static_cast<int>(intervals_.size()), [&](int k, int worker) {
    const int v = schedule_[static_cast<std::size_t>(k)];
    Workspace& w = workspaces_[static_cast<std::size_t>(worker)];
    const IntervalSetup& iv = intervals_[static_cast<std::size_t>(v)];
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
  if (!ok) throw std::runtime_error("the contact-force distribution is singular at this point");
  if (monotone)
    for (std::size_t v = 0; v < intervals_.size(); ++v) {
      for (int source = 0; source < kIntervalSources; ++source)
        margins_[v][static_cast<std::size_t>(source)] =
            margins_[v][static_cast<std::size_t>(source)].cwiseMax(
                previous[v][static_cast<std::size_t>(source)]);
    }
  measured_at_solution_ = !cap;
  margins_capped_ = cap;
  Eigen::VectorXd g(rows_), zl(variable_count()), zu(variable_count()), gl(rows_), gu(rows_);
  values_valid_ = false;
  if (!constraints(z, g.data())) return 1e19;
  bounds(zl.data(), zu.data(), gl.data(), gu.data());
  // A row whose value at z breaks its new bound by less than a third of its new margin is still
  // covered with γ ≥ 2 (the margin is γ = 3 times the measured gap): only a larger shortfall asks
  // for another solve.
  double worst = 0.0;
  for (const IntervalSetup& iv : intervals_) {
    const PhaseSetup& ph = phases_[static_cast<std::size_t>(iv.phase)];
    for (std::size_t r = 0; r < ph.rows.size(); ++r) {
      const int row = iv.row_begin + static_cast<int>(r);
      const double margin = std::abs(row_margin(iv, ph.rows[r])) * ph.rows[r].scale;
      const double shortfall =
          std::max(g(row) - gu(row) - margin / 3.0, gl(row) - g(row) - margin / 3.0);
      worst = std::max(worst, shortfall);
      auto& entry = shortfalls_[static_cast<std::size_t>(row)];
      entry[0] = shortfall;
      entry[2] = margin;
    }
  }
  return worst;
}

template <int N, bool Grid>
std::vector<MarginShortfall> MotionProblemImpl<N, Grid>::margin_shortfalls(int count) const {
  std::vector<int> rows;
  for (int r = 0; r < static_cast<int>(shortfalls_.size()); ++r) {
    const auto& e = shortfalls_[static_cast<std::size_t>(r)];
    if (e[0] > 0.0 || e[1] != e[2]) rows.push_back(r);
  }
  const auto larger = [&](int a, int b) {
    return shortfalls_[static_cast<std::size_t>(a)][0] >
           shortfalls_[static_cast<std::size_t>(b)][0];
  };
  const std::size_t kept = std::min(rows.size(), static_cast<std::size_t>(std::max(0, count)));
  std::partial_sort(rows.begin(), rows.begin() + static_cast<long>(kept), rows.end(), larger);
  std::vector<MarginShortfall> out;
  for (std::size_t i = 0; i < kept; ++i) {
    const auto& e = shortfalls_[static_cast<std::size_t>(rows[i])];
    out.push_back({describe(rows[i]), e[0], e[1], e[2]});
  }
  return out;
}

template <int N, bool Grid>
ConstraintInfo MotionProblemImpl<N, Grid>::describe(int row) const {
  return describe_row(row, layout_.small_rows(), intervals_, phases_, families_);
}

}  // namespace mcpc::planner::detail
