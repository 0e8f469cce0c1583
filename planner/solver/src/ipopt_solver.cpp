#include "mcpc/planner/ipopt_solver.hpp"

#include "mcpc/planner/condensed_kkt.hpp"
#include "mcpc/planner/finite_difference_hessian.hpp"

#include <coin/IpIpoptApplication.hpp>
#include <coin/IpIpoptCalculatedQuantities.hpp>
#include <coin/IpTNLP.hpp>

#include <dlfcn.h>
#include <malloc.h>

#include <algorithm>
#include <chrono>
#include <climits>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <tuple>
#include <utility>
#include <variant>

namespace mcpc::planner {
namespace {

using Clock = std::chrono::steady_clock;

// A row holds when its value is within this of its bounds (scaled units): worst_rows' measure.
constexpr double kFeasibleViolation = 1e-6;

const char* status_name(Ipopt::SolverReturn status) {
  switch (status) {
    case Ipopt::SUCCESS:
      return "Solve_Succeeded";
    case Ipopt::MAXITER_EXCEEDED:
      return "Maximum_Iterations_Exceeded";
    case Ipopt::CPUTIME_EXCEEDED:
      return "Maximum_CpuTime_Exceeded";
    case Ipopt::STOP_AT_TINY_STEP:
      return "Search_Direction_Becomes_Too_Small";
    case Ipopt::STOP_AT_ACCEPTABLE_POINT:
      return "Solved_To_Acceptable_Level";
    case Ipopt::LOCAL_INFEASIBILITY:
      return "Infeasible_Problem_Detected";
    case Ipopt::USER_REQUESTED_STOP:
      return "User_Requested_Stop";
    case Ipopt::FEASIBLE_POINT_FOUND:
      return "Feasible_Point_Found";
    case Ipopt::DIVERGING_ITERATES:
      return "Diverging_Iterates";
    case Ipopt::RESTORATION_FAILURE:
      return "Restoration_Failed";
    case Ipopt::ERROR_IN_STEP_COMPUTATION:
      return "Error_In_Step_Computation";
    case Ipopt::INVALID_NUMBER_DETECTED:
      return "Invalid_Number_Detected";
    case Ipopt::TOO_FEW_DEGREES_OF_FREEDOM:
      return "Not_Enough_Degrees_Of_Freedom";
    case Ipopt::INVALID_OPTION:
      return "Invalid_Option";
    case Ipopt::OUT_OF_MEMORY:
      return "Insufficient_Memory";
    default:
      return "Internal_Error";
  }
}

// Process-wide settings for the linear algebra, made once before the first solve:
// - glibc's malloc keeps what MUMPS frees: no mmap for large blocks and no trimming of the heap.
//   MUMPS allocates and frees its workspaces at every factorisation; served by fresh mmap'd
//   pages, each one was page-faulted and zeroed again: keeping them cut the walk's IPOPT time by
//   36 % on this kernel (docs/planner.md). The heap then stays at its high-water mark.
// - OpenBLAS on one thread, when it is the BLAS loaded: MUMPS's fronts are too small for its
//   threads, which spun on the other core (wall time unchanged, twice the CPU) beside the
//   interval thread pool and, in the preview controller, the bridge.
void configure_linear_algebra_once() {
  static std::once_flag once;
  std::call_once(once, [] {
    mallopt(M_MMAP_MAX, 0);
    mallopt(M_TRIM_THRESHOLD, INT_MAX);
    using SetThreads = void (*)(int);
    if (auto set = reinterpret_cast<SetThreads>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads")))
      set(1);
  });
}

// The TNLP adapter: forwards to the MotionProblem, records the final primal-dual point.
class Adapter final : public Ipopt::TNLP {
 public:
  Adapter(MotionProblem& problem, const Eigen::VectorXd& z0, const WarmStart* warm,
          const SolveSettings& settings, int round, Clock::time_point start)
      : problem_(problem), z0_(z0), warm_(warm), settings_(settings), round_(round), start_(start) {
    // Everything the iterates' records use, allocated here, before IPOPT's first evaluation.
    const int n = problem.variable_count(), m = problem.constraint_count();
    f_x_.resize(n);
    g_x_.resize(n);
    g_.resize(m);
    best_z_.resize(n);
    z_lower_.resize(n);
    z_upper_.resize(n);
    g_lower_.resize(m);
    g_upper_.resize(m);
    problem.bounds(z_lower_.data(), z_upper_.data(), g_lower_.data(), g_upper_.data());
    best_.round = round;
  }

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac_g,
                    Ipopt::Index& nnz_h_lag, IndexStyleEnum& index_style) override {
    n = problem_.variable_count();
    m = problem_.constraint_count();
    nnz_jac_g = problem_.jacobian_nonzeros();
    nnz_h_lag = exact_interface() ? problem_.hessian_nonzeros() : 0;
    index_style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Ipopt::Index, Ipopt::Number* x_l, Ipopt::Number* x_u, Ipopt::Index,
                       Ipopt::Number* g_l, Ipopt::Number* g_u) override {
    problem_.bounds(x_l, x_u, g_l, g_u);
    return true;
  }
  bool get_starting_point(Ipopt::Index n, bool init_x, Ipopt::Number* x, bool init_z,
                          Ipopt::Number* z_L, Ipopt::Number* z_U, Ipopt::Index m, bool init_lambda,
                          Ipopt::Number* lambda) override {
    const bool warm = warm_ && warm_->valid();
    if (init_x) {
      const Eigen::VectorXd& from = warm ? warm_->z : z0_;
      std::copy(from.data(), from.data() + n, x);
    }
    if (init_z) {
      if (!warm || warm_->z_lower.size() != n) return false;
      std::copy(warm_->z_lower.data(), warm_->z_lower.data() + n, z_L);
      std::copy(warm_->z_upper.data(), warm_->z_upper.data() + n, z_U);
    }
    if (init_lambda) {
      if (!warm || warm_->lambda.size() != m) return false;
      std::copy(warm_->lambda.data(), warm_->lambda.data() + m, lambda);
    }
    return true;
  }
  bool eval_f(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Number& f) override {
    if (!problem_.objective(x, f)) return false;
    std::copy(x, x + n, f_x_.data());
    f_value_ = f;
    f_recorded_ = true;
    return true;
  }
  bool eval_grad_f(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number* grad) override {
    return problem_.gradient(x, grad);
  }
  bool eval_g(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Index m,
              Ipopt::Number* g) override {
    if (!problem_.constraints(x, g)) return false;
    std::copy(x, x + n, g_x_.data());
    std::copy(g, g + m, g_.data());
    g_recorded_ = true;
    return true;
  }
  bool eval_jac_g(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Index, Ipopt::Index,
                  Ipopt::Index* rows, Ipopt::Index* cols, Ipopt::Number* values) override {
    if (!values) {
      problem_.jacobian_structure(rows, cols);
      return true;
    }
    return problem_.jacobian(x, values);
  }
  // Gauss–Newton: the cost's Hessian times obj_factor, the multipliers' part left out.
  // Partitioned quasi-Newton: that plus the intervals' SR1 blocks for the multipliers' part.
  // Finite differences: the whole Lagrangian's, from differences of its analytic gradient.
  bool eval_h(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number obj_factor, Ipopt::Index,
              const Ipopt::Number* lambda, bool, Ipopt::Index nele_hess, Ipopt::Index* rows,
              Ipopt::Index* cols, Ipopt::Number* values) override {
    if (!exact_interface()) return false;
    if (!values) {
      problem_.hessian_structure(rows, cols);
      return true;
    }
    if (settings_.hessian == Hessian::partitioned_quasi_newton)
      return problem_.lagrangian_hessian(x, obj_factor, lambda, values);
    if (finite_difference_) return finite_difference_->evaluate(x, obj_factor, lambda, values);
    if (!problem_.hessian(x, values)) return false;
    for (Ipopt::Index k = 0; k < nele_hess; ++k) values[k] *= obj_factor;
    return true;
  }
  bool intermediate_callback(Ipopt::AlgorithmMode mode, Ipopt::Index iter, Ipopt::Number obj,
                             Ipopt::Number inf_pr, Ipopt::Number, Ipopt::Number, Ipopt::Number,
                             Ipopt::Number, Ipopt::Number, Ipopt::Number, Ipopt::Index,
                             const Ipopt::IpoptData*,
                             Ipopt::IpoptCalculatedQuantities* cq) override {
    iterations_ = iter;
    last_violation_ = inf_pr;
    const double recorded = mode == Ipopt::RegularMode ? record(iter, obj) : -1.0;
    const double elapsed = std::chrono::duration<double>(Clock::now() - start_).count();
    if (settings_.progress) settings_.progress({round_, iter, obj, inf_pr, elapsed, recorded});
    if (iter == 0 && warm_ && warm_->valid() && settings_.accept_warm_start &&
        mode == Ipopt::RegularMode && cq && acceptable(*cq)) {
      warm_accepted_ = true;
      return false;
    }
    if (settings_.deadline_s > 0.0 && elapsed >= settings_.deadline_s) {
      deadline_ = true;
      return false;
    }
    return !stalled(iter, obj, inf_pr);
  }
  // IPOPT's acceptable point at the warm start: its optimality error (scaled dual infeasibility,
  // constraint violation and complementarity, the measure its tolerances apply to) within
  // acceptable_tolerance and the rows within acceptable_violation: IPOPT makes its first
  // acceptable test only after a step, and a step from a solution is not small along the
  // directions the Gauss–Newton Hessian leaves nearly flat (it moved the weight shift's window
  // by 0.27 and 2.8e-2 off its rows, and took 4 iterations back).
  bool acceptable(Ipopt::IpoptCalculatedQuantities& cq) const {
    return cq.curr_nlp_error() <= settings_.acceptable_tolerance &&
           cq.unscaled_curr_nlp_constraint_violation(Ipopt::NORM_MAX) <=
               settings_.acceptable_violation;
  }
  // The current iterate, when the last evaluations of the cost and of the rows were both at one
  // point whose cost is the callback's: IPOPT calls this after accepting a trial point (its line
  // search's, or a second-order correction's) and evaluates nothing else before it, so that point
  // is the accepted iterate (OptimalityErrorConvergenceCheck::CheckConvergence, IPOPT 3.11; a
  // watchdog's return to a stored iterate re-uses cached values: no match, not recorded). The
  // callback's cost is IPOPT's unscaled one (obj_scaling_factor undone): equal to ours within
  // rounding. Records the point as the best when it is feasible and cheaper; returns its
  // violation (−1: not recorded). Allocates nothing.
  double record(int iter, double obj) {
    if (!f_recorded_ || !g_recorded_ || !(f_x_.array() == g_x_.array()).all() ||
        std::abs(obj - f_value_) > 1e-10 * std::max(1.0, std::abs(f_value_)))
      return -1.0;
    double violation = 0.0;
    for (Eigen::Index r = 0; r < g_.size(); ++r)
      violation = std::max({violation, g_(r) - g_upper_(r), g_lower_(r) - g_(r)});
    for (Eigen::Index j = 0; j < f_x_.size(); ++j)
      violation = std::max({violation, f_x_(j) - z_upper_(j), z_lower_(j) - f_x_(j)});
    ++best_.recorded;
    if (violation <= kFeasibleViolation && (!best_.found || f_value_ < best_.cost)) {
      best_.found = true;
      best_.iteration = iter;
      best_.violation = violation;
      best_.cost = f_value_;
      best_z_ = f_x_;  // same size: a copy, no allocation
    }
    return violation;
  }
  // Feasible, and no relative decrease of stall_decrease since the last one that was.
  bool stalled(int iter, double obj, double inf_pr) {
    if (settings_.stall_iterations <= 0 || inf_pr > settings_.acceptable_violation) return false;
    if (reference_iteration_ < 0 ||
        obj < reference_cost_ - settings_.stall_decrease * std::abs(reference_cost_)) {
      reference_cost_ = obj;
      reference_iteration_ = iter;
      return false;
    }
    stalled_ = iter - reference_iteration_ >= settings_.stall_iterations;
    return stalled_;
  }
  void finalize_solution(Ipopt::SolverReturn status, Ipopt::Index n, const Ipopt::Number* x,
                         const Ipopt::Number* z_L, const Ipopt::Number* z_U, Ipopt::Index m,
                         const Ipopt::Number*, const Ipopt::Number* lambda, Ipopt::Number obj,
                         const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    status_ = status;
    cost_ = obj;
    solution_.z = Eigen::Map<const Eigen::VectorXd>(x, n);
    solution_.z_lower = Eigen::Map<const Eigen::VectorXd>(z_L, n);
    solution_.z_upper = Eigen::Map<const Eigen::VectorXd>(z_U, n);
    solution_.lambda = Eigen::Map<const Eigen::VectorXd>(lambda, m);
  }

  Ipopt::SolverReturn status_ = Ipopt::INTERNAL_ERROR;
  bool stalled_ = false;           // the round was ended by stalled()
  bool deadline_ = false;          // the round was ended by the deadline
  bool warm_accepted_ = false;     // the warm start was acceptable: the round ended at iteration 0
  double last_violation_ = 1e300;  // IPOPT's primal infeasibility at the last iteration
  double cost_ = 0.0;
  int iterations_ = 0;
  WarmStart solution_;
  // The round's best feasible iterate (BestIterate), its point in best_z_.
  BestIterate best_;
  Eigen::VectorXd best_z_;
  FiniteDifferenceHessian* finite_difference_ = nullptr;  // with Hessian::finite_difference*

 private:
  // IPOPT's hessian_approximation=exact with the problem's Hessian (not L-BFGS).
  bool exact_interface() const {
    return settings_.hessian == Hessian::gauss_newton ||
           settings_.hessian == Hessian::partitioned_quasi_newton ||
           settings_.hessian == Hessian::finite_difference ||
           settings_.hessian == Hessian::finite_difference_constraints;
  }

  MotionProblem& problem_;
  const Eigen::VectorXd& z0_;
  const WarmStart* warm_;
  const SolveSettings& settings_;
  int round_;
  Clock::time_point start_;
  double reference_cost_ = 0.0;  // the feasible cost of the last significant decrease
  int reference_iteration_ = -1;
  // The last evaluations of the cost (its point and value) and of the rows (point and values),
  // and the bounds the records are measured against (the round's: margins are fixed in it).
  Eigen::VectorXd f_x_, g_x_, g_;
  double f_value_ = 0.0;
  bool f_recorded_ = false, g_recorded_ = false;
  Eigen::VectorXd z_lower_, z_upper_, g_lower_, g_upper_;
};

void set_options(Ipopt::IpoptApplication& app, const SolveSettings& settings, bool warm) {
  Ipopt::OptionsList& o = *app.Options();
  o.SetIntegerValue("print_level", settings.print_level);
  o.SetStringValue("sb", "yes");  // no banner
  o.SetIntegerValue("max_iter", settings.max_iterations);
  o.SetNumericValue("tol", settings.tolerance);
  o.SetNumericValue("acceptable_tol", settings.acceptable_tolerance);
  o.SetIntegerValue("acceptable_iter", settings.acceptable_iterations);
  o.SetNumericValue("acceptable_constr_viol_tol", settings.acceptable_violation);
  o.SetNumericValue("constr_viol_tol", settings.acceptable_violation);
  o.SetStringValue("hessian_approximation",
                   settings.hessian == Hessian::limited_memory ? "limited-memory" : "exact");
  if (settings.linear_solver == LinearSolver::condensed) {
    // mcpc's solver, handed to IPOPT as its MA57 (condensed_kkt.hpp), whose interface passes a
    // multi-solve's right sides in one call; IPOPT's default scaling would be HSL's MC19.
    o.SetStringValue("linear_solver", "ma57");
    o.SetStringValue("linear_system_scaling", "none");
  } else {
    o.SetStringValue("linear_solver", "mumps");
  }
  // MUMPS's ordering: approximate minimum fill (AMF) factorised the walk's KKT systems in 60 %
  // of the time of MUMPS's automatic choice, and 25–42 % of SCOTCH's, PORD's and METIS's
  // (docs/planner.md).
  o.SetIntegerValue("mumps_pivot_order", 2);
  // The monotone barrier: the adaptive one's quality-function probes took about 70 % of IPOPT's
  // time per iteration on these problems (docs/planner.md).
  o.SetStringValue("mu_strategy", "monotone");
  // The cost (eq. 6.1, tens for these motions) against rows scaled to O(1): scaled down, its
  // dual infeasibility stops dominating IPOPT's error, which took 405 iterations instead of 244
  // for stand_both_feet (docs/planner.md).
  o.SetNumericValue("obj_scaling_factor", settings.objective_scaling);
  if (warm) {
    o.SetStringValue("warm_start_init_point", "yes");
    o.SetNumericValue("warm_start_bound_push", 1e-8);
    o.SetNumericValue("warm_start_bound_frac", 1e-8);
    o.SetNumericValue("warm_start_slack_bound_push", 1e-8);
    o.SetNumericValue("warm_start_slack_bound_frac", 1e-8);
    o.SetNumericValue("warm_start_mult_bound_push", 1e-8);
    o.SetNumericValue("mu_init", 1e-6);
  }
  for (const auto& [name, value] : settings.options) {
    if (const auto* s = std::get_if<std::string>(&value))
      o.SetStringValue(name, *s);
    else if (const auto* i = std::get_if<int>(&value))
      o.SetIntegerValue(name, *i);
    else
      o.SetNumericValue(name, std::get<double>(value));
  }
}

// The variables IPOPT keeps (it removes those with equal bounds): the first block of its KKT
// systems.
int free_variables(MotionProblem& problem) {
  const int m = problem.constraint_count(), n = problem.variable_count();
  Eigen::VectorXd zl(n), zu(n), gl(m), gu(m);
  problem.bounds(zl.data(), zu.data(), gl.data(), gu.data());
  return static_cast<int>((zl.array() != zu.array()).count());
}

}  // namespace

std::vector<Violation> worst_rows(MotionProblem& problem, const Eigen::VectorXd& z) {
  const int m = problem.constraint_count(), n = problem.variable_count();
  Eigen::VectorXd g(m), zl(n), zu(n), gl(m), gu(m);
  std::vector<Violation> out;
  if (!problem.constraints(z.data(), g.data())) return out;
  problem.bounds(zl.data(), zu.data(), gl.data(), gu.data());
  std::map<std::pair<std::string, int>, Violation> by_family;
  for (int r = 0; r < m; ++r) {
    const double amount = std::max(g(r) - gu(r), gl(r) - g(r));
    if (amount <= kFeasibleViolation) continue;
    const ConstraintInfo info = problem.describe(r);
    Violation& v = by_family[{info.family, info.phase}];
    if (amount > v.amount) v = {info, amount};
  }
  for (const auto& entry : by_family) out.push_back(entry.second);
  std::sort(out.begin(), out.end(),
            [](const Violation& a, const Violation& b) { return a.amount > b.amount; });
  return out;
}

struct SolverSession::Impl {
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app;  // initialised
  kkt::AnalysisCache kkt;
  int solves = 0;
};

SolverSession::SolverSession() : impl_(std::make_unique<Impl>()) {}
SolverSession::~SolverSession() = default;
int SolverSession::solves() const {
  return impl_->solves;
}
int SolverSession::kkt_analyses() const {
  return impl_->kkt.analyses();
}
int SolverSession::kkt_reused() const {
  return impl_->kkt.reused();
}

SolveResult solve(MotionProblem& problem, const Eigen::VectorXd& z0, const SolveSettings& settings,
                  const WarmStart* warm, SolverSession* session) {
  for (const auto& option : settings.options)
    if (option.first == "hessian_approximation")
      throw std::invalid_argument(
          "IPOPT option hessian_approximation: the Hessian is SolveSettings::hessian (a "
          "scenario's `hessian`, mcpc plan --hessian)");
    else if (option.first == "linear_solver" || option.first == "linear_system_scaling")
      throw std::invalid_argument("IPOPT option " + option.first +
                                  ": the KKT systems' solver is SolveSettings::linear_solver "
                                  "(mcpc plan --linear-solver)");
  configure_linear_algebra_once();
  kkt::register_with_ipopt();
  const Clock::time_point start = Clock::now();
  SolveResult result;
  problem.reset_times();
  const bool taylor = problem.options().discretisation == Discretisation::taylor;
  // Margins at the starting point, capped: measured where the contacts may not hold yet, they
  // could otherwise exceed the limits' ranges.
  const Eigen::VectorXd& first = warm && warm->valid() ? warm->z : z0;
  // update_margins throws where the contact distribution is singular: a failed solve, not an
  // exception out of solve() (its promise).
  const auto margins = [&](const Eigen::VectorXd& z, bool cap, double& moved) {
    try {
      moved = problem.update_margins(z.data(), cap);
      return true;
    } catch (const std::exception& e) {
      result.success = false;
      result.status = std::string("Margins_Not_Evaluable: ") + e.what();
      return false;
    }
  };
  double ignored = 0.0;
  if (taylor && settings.measure_start_margins && !margins(first, true, ignored)) {
    result.seconds = std::chrono::duration<double>(Clock::now() - start).count();
    return result;
  }
  WarmStart current;
  if (warm && warm->valid()) current = *warm;
  SolveSettings effective = settings;  // its linear solver becomes MUMPS after a fallback
  // One application for every round (and, with a session, for every solve): its options are
  // read again by each OptimizeTNLP.
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app;
  if (session) {
    ++session->impl_->solves;
    app = session->impl_->app;
  }
  if (IsNull(app)) {
    app = IpoptApplicationFactory();
    set_options(*app, effective, current.valid());
    if (app->Initialize() != Ipopt::Solve_Succeeded) {
      result.status = "Invalid_Option";
      result.seconds = std::chrono::duration<double>(Clock::now() - start).count();
      return result;
    }
    if (session) session->impl_->app = app;
  }
  kkt::AnalysisCache* analyses = session ? &session->impl_->kkt : nullptr;
  // The structure's colouring, once per solve (its rounds share it).
  std::unique_ptr<FiniteDifferenceHessian> finite_difference;
  if (settings.hessian == Hessian::finite_difference ||
      settings.hessian == Hessian::finite_difference_constraints) {
    finite_difference = std::make_unique<FiniteDifferenceHessian>(
        problem, settings.hessian == Hessian::finite_difference_constraints);
    if (settings.print_level > 0 || settings.progress)
      std::fprintf(stderr,
                   "mcpc: finite-difference Hessian: %d gradient evaluations per Hessian (%d "
                   "colours of %d dense variables)\n",
                   finite_difference->colours(), finite_difference->dense_colours(),
                   finite_difference->dense_variables());
  }
  for (int round = 0; round < std::max(1, settings.max_margin_rounds); ++round) {
    // A kept application's options set afresh: it must not carry a warm start's options into a
    // cold solve.
    if (session) app->Options()->clear();
    set_options(*app, effective, current.valid());
    Ipopt::SmartPtr<Adapter> adapter =
        new Adapter(problem, z0, current.valid() ? &current : nullptr, settings, round, start);
    adapter->finite_difference_ = finite_difference.get();
    bool unsupported = false;
    {
      const kkt::PrimalBlock primal(free_variables(problem), problem.threads(), analyses);
      app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(GetRawPtr(adapter)));
      unsupported = primal.unsupported_structure();
    }
    if (unsupported && effective.linear_solver == LinearSolver::condensed) {
      // The structure does not split as the condensed solver needs (its analysis refused it
      // before any step): the same round again with MUMPS, and the rest of the solve with it.
      std::fprintf(stderr,
                   "mcpc: the KKT structure does not split as the condensed solver needs; "
                   "solving with MUMPS instead\n");
      effective.linear_solver = LinearSolver::mumps;
      result.fell_back_to_mumps = true;
      result.iterations += adapter->iterations_;
      --round;
      continue;
    }
    result.iterations += adapter->iterations_;
    result.rounds = round + 1;
    const bool stalled = adapter->stalled_ && adapter->status_ == Ipopt::USER_REQUESTED_STOP;
    // IPOPT's line search found no acceptable step and its restoration phase, called at a point
    // that is almost feasible, could not reduce the infeasibility (or the step became too small):
    // the iterate it stopped at is kept when every row holds there, as a stalled one is.
    const bool stuck = (adapter->status_ == Ipopt::RESTORATION_FAILURE ||
                        adapter->status_ == Ipopt::STOP_AT_TINY_STEP) &&
                       adapter->last_violation_ <= settings.acceptable_violation;
    // IPOPT's infeasibility is in its own row scaling: a stalled point must meet ours as well.
    const bool deadline = adapter->deadline_ && adapter->status_ == Ipopt::USER_REQUESTED_STOP;
    // Stopped by the deadline or the iteration cap: the best feasible iterate recorded in the
    // round is returned instead of the last, when the last is infeasible or costs more (its
    // multipliers stay the last iterate's: a warm start's duals, close to it).
    const bool capped = adapter->status_ == Ipopt::MAXITER_EXCEEDED;
    result.best = adapter->best_;
    if ((deadline || capped) && adapter->best_.found && adapter->solution_.valid() &&
        adapter->solution_.z.size() == adapter->best_z_.size()) {
      const bool last_feasible = worst_rows(problem, adapter->solution_.z).empty();
      if (!last_feasible || adapter->best_.cost < adapter->cost_) {
        adapter->solution_.z = adapter->best_z_;
        adapter->cost_ = adapter->best_.cost;
        result.best.returned = true;
      }
    }
    const bool accepted = adapter->warm_accepted_ && adapter->status_ == Ipopt::USER_REQUESTED_STOP;
    const bool kept = (stalled || stuck || deadline || accepted) && adapter->solution_.valid() &&
                      worst_rows(problem, adapter->solution_.z).empty();
    result.deadline = deadline;
    result.status = deadline        ? (kept ? "Deadline_Feasible" : "Deadline_Infeasible")
                    : accepted      ? (kept ? "Warm_Start_Acceptable" : "Warm_Start_Infeasible")
                    : stalled       ? "Feasible_Cost_Stalled"
                    : stuck && kept ? "Feasible_No_Progress"
                                    : status_name(adapter->status_);
    result.cost = adapter->cost_;
    result.success = adapter->status_ == Ipopt::SUCCESS ||
                     adapter->status_ == Ipopt::STOP_AT_ACCEPTABLE_POINT || kept;
    if (adapter->solution_.valid()) {
      current = adapter->solution_;
      result.solution = current;
    }
    if (!result.success || !taylor || deadline) break;
    // Margins at the solution: settled when the solution satisfies the bounds they give.
    double moved = 0.0;
    if (!margins(current.z, false, moved)) break;
    if (settings.margin_round)
      settings.margin_round(round, moved, moved <= settings.margin_settle,
                            problem.margin_shortfalls(5));
    if (moved <= settings.margin_settle) break;
    if (round + 1 == std::max(1, settings.max_margin_rounds)) {
      result.success = false;
      result.status = "Margins_Did_Not_Settle";
    }
  }
  if (result.solution.valid()) {
    result.worst = worst_rows(problem, result.solution.z);
    result.violation = result.worst.empty() ? 0.0 : result.worst.front().amount;
  }
  result.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  result.times = problem.times();
  result.solver_seconds = result.seconds - result.times.intervals - result.times.rest;
  return result;
}

}  // namespace mcpc::planner

#include "mcpc/planner/initial_guess.hpp"

namespace mcpc::planner {

PlanningOutcome plan_scenario(const Scenario& scenario, const ProblemOptions& options,
                              SolveSettings settings) {
  const InitialGuess guess = quasi_static_guess(scenario);
  std::unique_ptr<MotionProblem> problem = MotionProblem::create(scenario, options);
  TrajectoryGuess start{guess.durations_s, guess.control_points, guess.placements};
  return solve_to_plan(*problem, scenario, problem->variables(start), std::move(settings));
}

PlanningOutcome solve_to_plan(MotionProblem& problem, const Scenario& scenario,
                              const Eigen::VectorXd& z0, SolveSettings settings,
                              const WarmStart* warm, SolverSession* session) {
  settings.options.insert(settings.options.begin(), scenario.solver_options.begin(),
                          scenario.solver_options.end());
  if (!settings.hessian) settings.hessian = scenario.hessian;
  return planning_outcome(problem, z0, solve(problem, z0, settings, warm, session));
}

PlanningOutcome planning_outcome(MotionProblem& problem, const Eigen::VectorXd& z0,
                                 SolveResult result) {
  PlanningOutcome outcome;
  outcome.variables = problem.variable_count();
  outcome.constraints = problem.constraint_count();
  outcome.nonzeros = problem.jacobian_nonzeros();
  outcome.result = std::move(result);
  const Eigen::VectorXd& z = outcome.result.solution.valid() ? outcome.result.solution.z : z0;
  outcome.plan = problem.plan(z.data());
  try {
    outcome.cost = problem.cost_breakdown(z.data());
  } catch (const std::runtime_error&) {
    // A failed solve may stop where the dynamics are singular: no breakdown, zeros.
  }
  SolverReport& report = outcome.plan.solver;
  report.status = outcome.result.status;
  report.success = outcome.result.success;
  report.iterations = outcome.result.iterations;
  report.seconds = outcome.result.seconds;
  report.variables = outcome.variables;
  report.constraints = outcome.constraints;
  report.cost = outcome.result.cost;
  report.constraint_violation = outcome.result.violation;
  report.margin_rounds = outcome.result.rounds;
  report.interval_seconds = outcome.result.times.intervals;
  report.nlp_seconds = outcome.result.times.rest;
  report.solver_seconds = outcome.result.solver_seconds;
  return outcome;
}

}  // namespace mcpc::planner
