// MotionProblemBase: the problem's parts that do not depend on the Taylor order, compiled once
// (motion_problem_base.hpp).
#include "motion_problem_base.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

namespace mcpc::planner::detail {

MotionProblemBase::MotionProblemBase(const Scenario& scenario, const ProblemOptions& options,
                                     int order, bool grid, TorqueCostFactory torque_cost)
    : order_(order),
      grid_(grid),
      points_(order + 1),
      torque_cost_(torque_cost),
      scenario_(scenario),
      options_(options),
      layout_(scenario_, options_),
      posture_(scenario_, layout_),
      pool_(options.threads > 0
                ? options.threads
                : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()))) {
  make_families_and_costs();
  for (int k = 0; k < layout_.phases(); ++k) setup_phase(k);
}

bool MotionProblemBase::fits(const ProblemShape& shape) const {
  if (shape.order != order_ || shape.grid != grid_ || shape.variables != layout_.variable_count() ||
      shape.small_row_vars.size() != layout_.small_rows().size() ||
      shape.residuals - shape.posture_residual_begin != posture_.residual_count() ||
      shape.posture_vars.size() != posture_.terms().size() || shape.phases.size() != phases_.size())
    return false;
  for (std::size_t r = 0; r < shape.small_row_vars.size(); ++r)
    if (layout_.small_rows()[r].vars != shape.small_row_vars[r]) return false;
  for (std::size_t t = 0; t < shape.posture_vars.size(); ++t)
    if (posture_.terms()[t].var != shape.posture_vars[t]) return false;
  for (std::size_t k = 0; k < phases_.size(); ++k)
    if (!same_structure(phases_[k], shape.phases[k])) return false;
  return true;
}

void MotionProblemBase::complete_shape(ProblemShape& shape) const {
  shape.order = order_;
  shape.grid = grid_;
  shape.variables = layout_.variable_count();
  shape.phases = phases_;
  shape.small_row_vars.clear();
  for (const SmallRow& row : layout_.small_rows()) {
    shape.small_row_vars.push_back(row.vars);
    shape.small_nonzeros += static_cast<long>(row.vars.size());
  }
  shape.small_rows = static_cast<int>(layout_.small_rows().size());
  shape.rows = shape.small_rows;
  long nonzeros = shape.small_nonzeros;
  for (IntervalSetup& iv : shape.intervals) {
    const PhaseSetup& ph = phases_[static_cast<std::size_t>(iv.phase)];
    iv.row_begin = shape.rows;
    iv.jac_begin = nonzeros;
    iv.residual_begin = shape.residuals;
    shape.residuals += ph.residuals;
    shape.rows += static_cast<int>(ph.rows.size());
    for (const auto& r : iv.row_locals) nonzeros += static_cast<long>(r.size());
  }
  shape.posture_residual_begin = shape.residuals;
  shape.residuals += posture_.residual_count();
  if (nonzeros > 2'000'000'000L) throw std::invalid_argument("problem too large");
  shape.nonzeros = static_cast<int>(nonzeros);
  // The pool takes the intervals with the most Jacobian entries (the double supports) first, so
  // that a short one ends the evaluation; each writes only its own rows, entries and share, and
  // the shares are summed in interval order: the order of execution changes no result.
  const std::vector<IntervalSetup>& intervals = shape.intervals;
  shape.schedule.resize(intervals.size());
  std::iota(shape.schedule.begin(), shape.schedule.end(), 0);
  auto entries = [&](int v) {  // the interval's Jacobian entries, up to the next one's
    const std::size_t next = static_cast<std::size_t>(v) + 1;
    return (next < intervals.size() ? intervals[next].jac_begin : nonzeros) -
           intervals[static_cast<std::size_t>(v)].jac_begin;
  };
  std::stable_sort(shape.schedule.begin(), shape.schedule.end(),
                   [&](int a, int b) { return entries(a) > entries(b); });
  build_hessian_structure(shape.intervals, layout_.variable_count(), shape.hessian_rows,
                          shape.hessian_columns);
  // The posture terms' diagonal entries (t.var, t.var): in the structure, sorted by row.
  shape.posture_vars.clear();
  shape.posture_hessian_index.clear();
  for (const PostureCost::Term& t : posture_.terms()) {
    shape.posture_vars.push_back(t.var);
    int e = -1;
    const auto row = std::equal_range(shape.hessian_rows.begin(), shape.hessian_rows.end(), t.var);
    for (auto it = row.first; it != row.second; ++it)
      if (shape.hessian_columns[static_cast<std::size_t>(it - shape.hessian_rows.begin())] == t.var)
        e = static_cast<int>(it - shape.hessian_rows.begin());
    if (e < 0) throw std::logic_error("a posture term's variable has no Hessian diagonal entry");
    shape.posture_hessian_index.push_back(e);
  }
  // The residuals' Jacobian of the largest interval, so that no evaluation allocates.
  for (const IntervalSetup& iv : intervals) {
    shape.most_residuals =
        std::max(shape.most_residuals, phases_[static_cast<std::size_t>(iv.phase)].residuals);
    shape.most_locals = std::max(shape.most_locals, static_cast<int>(iv.locals.size()));
  }
}

void MotionProblemBase::adopt_shape(std::shared_ptr<const ProblemShape> shape) {
  shape_ = std::move(shape);
  const std::vector<IntervalSetup>& intervals = shape_->intervals;
  margins_.resize(intervals.size());
  for (std::size_t v = 0; v < intervals.size(); ++v) {
    const PhaseSetup& ph = phases_[static_cast<std::size_t>(intervals[v].phase)];
    margins_[v][kDyn].setZero(ph.torque_outputs + 3 * [&] {
      int points = 0;
      for (const auto& s : ph.surfaces) points += static_cast<int>(s.frames.size());
      return points;
    }());
    margins_[v][kKin].setZero(ph.kinematic_outputs);
    margins_[v][kCol].setZero(static_cast<Eigen::Index>(ph.collisions.size()));
  }
  reset_coefficients();
  g_.setZero(shape_->rows);
  grad_.setZero(layout_.variable_count());
  jac_.setZero(shape_->nonzeros);
  residual_.setZero(shape_->residuals);
  hess_blocks_.resize(intervals.size());
  for (std::size_t v = 0; v < intervals.size(); ++v) {
    const auto nl = static_cast<Eigen::Index>(intervals[v].locals.size());
    hess_blocks_[v].setZero(nl, nl);
  }
  // The elements refer to the shape's intervals: the shape outlives them (shape_ holds it).
  std::vector<PartitionedQuasiNewton::Element> elements;
  for (const IntervalSetup& iv : intervals)
    elements.push_back({&iv.locals, iv.row_begin, &iv.row_locals, iv.jac_begin, &iv.hessian_index});
  quasi_newton_ =
      PartitionedQuasiNewton(std::move(elements), layout_.variable_count(), shape_->nonzeros);
  interval_costs_.resize(intervals.size());
  for (std::size_t v = 0; v < intervals.size(); ++v)
    interval_costs_[v].gradient.setZero(static_cast<long>(intervals[v].locals.size()));
}

// The new scenario's layout, families, costs and rows (the data), checked against the shape,
// which is never rebuilt nor changed; a scenario of another shape is undone (the data derived
// again from the previous one).
bool MotionProblemBase::rebase(const Scenario& next, bool keep_margins) {
  if (next.phases.size() != scenario_.phases.size() ||
      next.coordinate_count() != scenario_.coordinate_count() ||
      next.robot.model.joint_count() != scenario_.robot.model.joint_count())
    return false;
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
  if (!fits(*shape_)) {
    take(std::move(previous));
    reset_coefficients();
    return false;
  }
  reset_coefficients();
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

void MotionProblemBase::make_families_and_costs() {
  families_ = make_row_families();
  regularised_.clear();
  for (const auto& family : families_) regularised_.push_back(family->regularised());
  // The cost terms, in the order of their sums: per interval torque, contact, jerk; per phase
  // time, jerk (eq. 6.1 and the contact regularisation; posture_ adds the posture terms).
  costs_.clear();
  row_costs_.clear();
  costs_.push_back(torque_cost_(scenario_.cost.torque));
  costs_.push_back(make_contact_regularisation(options_.contact_regularisation, grid_, points_));
  costs_.push_back(make_time_cost(scenario_.cost.time));
  costs_.push_back(make_jerk_cost(scenario_.cost.jerk));
  for (const auto& cost : costs_)
    if (cost->has_row_gradient()) row_costs_.push_back(cost.get());
}

void MotionProblemBase::reset_coefficients() {
  coefficients_.resize(phases_.size());
  coefficient_derivatives_.resize(phases_.size());
  for (std::size_t k = 0; k < phases_.size(); ++k) {
    coefficients_[k].resize(phases_[k].terms.size());
    for (std::size_t t = 0; t < phases_[k].terms.size(); ++t)
      coefficients_[k][t] = phases_[k].terms[t].coefficient;
    coefficient_derivatives_[k].assign(phases_[k].terms.size(), {0.0, 0.0, 0.0});
  }
}

bool MotionProblemBase::same_structure(const PhaseSetup& a, const PhaseSetup& b) {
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

void MotionProblemBase::setup_phase(int k) {
  PhaseSetup ph = build_phase(scenario_, layout_, families_, k, grid_ ? 1 : points_);
  ph.residuals = 0;
  for (const auto& cost : costs_) {
    ph.cost_residuals.push_back(cost->interval_residuals(ph, layout_));
    ph.residuals += ph.cost_residuals.back();
  }
  phases_.push_back(std::move(ph));
}

void MotionProblemBase::fill_parameters(const IntervalSetup& iv, IntervalParameters& in,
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

void MotionProblemBase::phase_coefficients(const double* z) {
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

double MotionProblemBase::row_margin(const IntervalSetup& iv, const RowSpec& spec) const {
  if (grid_) return 0.0;
  const std::size_t v = static_cast<std::size_t>(&iv - shape_->intervals.data());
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

void MotionProblemBase::bounds(double* z_lower, double* z_upper, double* g_lower,
                               double* g_upper) const {
  layout_.variable_bounds(z_lower, z_upper);
  posture_.narrow_bounds(z_lower, z_upper);
  const auto& small = layout_.small_rows();
  for (int r = 0; r < shape_->small_rows; ++r) {
    const SmallRow& row = small[static_cast<std::size_t>(r)];
    g_lower[r] = row.lower <= -1e19 ? -2e19 : row.lower * row.scale;
    g_upper[r] = row.upper >= 1e19 ? 2e19 : row.upper * row.scale;
  }
  for (const IntervalSetup& iv : shape_->intervals) {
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

bool MotionProblemBase::objective(const double* z, double& f) {
  if (!evaluate(z, false)) return false;
  f = cost_;
  return true;
}

CostBreakdown MotionProblemBase::cost_breakdown(const double* z) {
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

bool MotionProblemBase::cost_residuals(const double* z, double* r) {
  if (!evaluate(z, false)) return false;
  std::copy(residual_.data(), residual_.data() + shape_->residuals, r);
  return true;
}

void MotionProblemBase::hessian_structure(int* rows, int* columns) const {
  std::copy(shape_->hessian_rows.begin(), shape_->hessian_rows.end(), rows);
  std::copy(shape_->hessian_columns.begin(), shape_->hessian_columns.end(), columns);
}

bool MotionProblemBase::hessian(const double* z, double* values) {
  hessian_mode_ = true;
  if (!hessian_valid_) jacobian_valid_ = false;
  if (!evaluate(z, true)) return false;
  std::fill(values, values + shape_->hessian_rows.size(), 0.0);
  for (std::size_t v = 0; v < shape_->intervals.size(); ++v) {
    const std::vector<int>& index = shape_->intervals[v].hessian_index;
    const Eigen::MatrixXd& H = hess_blocks_[v];
    std::size_t p = 0;
    for (Eigen::Index a = 0; a < H.rows(); ++a)
      for (Eigen::Index b = 0; b <= a; ++b) values[index[p++]] += H(a, b);
  }
  const std::vector<PostureCost::Term>& terms = posture_.terms();
  for (std::size_t t = 0; t < terms.size(); ++t)
    values[shape_->posture_hessian_index[t]] += 2.0 * terms[t].weight;
  return true;
}

bool MotionProblemBase::lagrangian_hessian(const double* z, double obj_factor, const double* lambda,
                                           double* values) {
  if (!hessian(z, values)) return false;
  for (std::size_t k = 0; k < shape_->hessian_rows.size(); ++k) values[k] *= obj_factor;
  quasi_newton_.update(z, jac_.data(), lambda);
  quasi_newton_.add(values);
  return true;
}

bool MotionProblemBase::gradient(const double* z, double* grad) {
  if (!evaluate(z, true)) return false;
  std::copy(grad_.data(), grad_.data() + grad_.size(), grad);
  return true;
}

bool MotionProblemBase::constraints(const double* z, double* g) {
  if (!evaluate(z, false)) return false;
  std::copy(g_.data(), g_.data() + shape_->rows, g);
  return true;
}

void MotionProblemBase::jacobian_structure(int* rows, int* columns) const {
  long e = 0;
  const auto& small = layout_.small_rows();
  for (int r = 0; r < shape_->small_rows; ++r)
    for (int v : small[static_cast<std::size_t>(r)].vars) {
      rows[e] = r;
      columns[e++] = v;
    }
  for (const IntervalSetup& iv : shape_->intervals)
    for (std::size_t r = 0; r < iv.row_locals.size(); ++r)
      for (int l : iv.row_locals[r]) {
        rows[e] = iv.row_begin + static_cast<int>(r);
        columns[e++] = iv.locals[static_cast<std::size_t>(l)];
      }
}

bool MotionProblemBase::jacobian(const double* z, double* values) {
  if (!evaluate(z, true)) return false;
  std::copy(jac_.data(), jac_.data() + shape_->nonzeros, values);
  return true;
}

double MotionProblemBase::update_margins(const double* z, bool cap) {
  if (grid_) return 0.0;
  layout_.load(z);
  phase_coefficients(z);
  shortfalls_.assign(static_cast<std::size_t>(shape_->rows), {0.0, 0.0, 0.0});
  for (const IntervalSetup& iv : shape_->intervals) {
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
  const bool ok = measure_margins(z);
  if (!ok) throw std::runtime_error("the contact-force distribution is singular at this point");
  if (monotone)
    for (std::size_t v = 0; v < shape_->intervals.size(); ++v) {
      for (int source = 0; source < kIntervalSources; ++source)
        margins_[v][static_cast<std::size_t>(source)] =
            margins_[v][static_cast<std::size_t>(source)].cwiseMax(
                previous[v][static_cast<std::size_t>(source)]);
    }
  measured_at_solution_ = !cap;
  margins_capped_ = cap;
  Eigen::VectorXd g(shape_->rows), zl(variable_count()), zu(variable_count()), gl(shape_->rows),
      gu(shape_->rows);
  values_valid_ = false;
  if (!constraints(z, g.data())) return 1e19;
  bounds(zl.data(), zu.data(), gl.data(), gu.data());
  // A row whose value at z breaks its new bound by less than a third of its new margin is still
  // covered with γ ≥ 2 (the margin is γ = 3 times the measured gap): only a larger shortfall asks
  // for another solve.
  double worst = 0.0;
  for (const IntervalSetup& iv : shape_->intervals) {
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

std::vector<MarginShortfall> MotionProblemBase::margin_shortfalls(int count) const {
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

ConstraintInfo MotionProblemBase::describe(int row) const {
  return describe_row(row, layout_.small_rows(), shape_->intervals, phases_, families_);
}

}  // namespace mcpc::planner::detail
