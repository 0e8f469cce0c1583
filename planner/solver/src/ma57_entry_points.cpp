// IPOPT's MA57 entry points over the condensed KKT solver (ma57_entry_points.hpp): the argument
// unpacking, the INFO fields and the registry of the solvers of one IPOPT solve.
#include "mcpc/planner/ma57_entry_points.hpp"

#include "mcpc/planner/condensed_kkt.hpp"

#include <coin/HSLLoader.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <utility>
#include <vector>

namespace mcpc::planner::kkt {
namespace {

constexpr int kMaxRefinementSteps = 5;
// A residual ratio at this level is as small as the residual's own rounding allows for a system
// of moderate scale (IPOPT itself accepts residual_ratio_max, 1e-10).
constexpr double kRefinedResidualRatio = 4.0 * std::numeric_limits<double>::epsilon();

// One analysed structure: its solver and what MA57CD needs to refine the solves.
struct Solver {
  std::unique_ptr<CondensedSystem> system;
  int dimension = 0;
  std::vector<int> rows, cols;                           // the analysed triplets, 0-based
  double first_tolerance = -1.0, last_tolerance = -1.0;  // CNTL(1) at MA57BD: first, latest
  // Set once CNTL(1) rose above that of the solver's first factorisation (IPOPT's request for
  // a more accurate factorisation): the last factorised values are then kept, and every solve
  // is refined against them.
  bool refine = false;
  std::vector<double> values;
  std::vector<double> b, previous, residual, ratio, ratio_new;  // the refinement's workspace
};

// The solvers of one IPOPT solve on this thread.
struct Registry {
  int primal = 0, threads = 1;
  unsigned generation = 0;
  std::vector<Solver> solvers;
  bool unsupported = false;  // an analysis found a structure that does not split
  QualityRequests quality;
  AnalysisCache::Impl* cache = nullptr;  // where the analysed systems go at the end, if anywhere
};

}  // namespace

// A kept system and the structure it analysed.
struct AnalysisCache::Impl {
  struct Entry {
    int dimension = 0, primal = 0, threads = 1;
    std::vector<int> rows, cols;  // 0-based triplets
    std::unique_ptr<CondensedSystem> system;
  };
  int capacity = 4;
  std::vector<Entry> entries;  // oldest first
  int analyses = 0, reused = 0;

  std::unique_ptr<CondensedSystem> take(int dimension, int primal, int threads,
                                        const std::vector<int>& rows,
                                        const std::vector<int>& cols) {
    for (auto it = entries.begin(); it != entries.end(); ++it)
      if (it->dimension == dimension && it->primal == primal && it->threads == threads &&
          it->rows == rows && it->cols == cols) {
        std::unique_ptr<CondensedSystem> system = std::move(it->system);
        entries.erase(it);
        return system;
      }
    return nullptr;
  }
  void keep(Entry entry) {
    if (capacity <= 0) return;
    if (static_cast<int>(entries.size()) >= capacity) entries.erase(entries.begin());
    entries.push_back(std::move(entry));
  }
};

AnalysisCache::AnalysisCache(int capacity) : impl_(std::make_unique<Impl>()) {
  impl_->capacity = capacity;
}
AnalysisCache::~AnalysisCache() = default;
int AnalysisCache::analyses() const {
  return impl_->analyses;
}
int AnalysisCache::reused() const {
  return impl_->reused;
}

namespace {
thread_local Registry* current = nullptr;
unsigned generations = 0;
std::mutex generation_mutex;

// KEEP and IFACT carry (index, generation) of the solver they belong to.
Solver* lookup(const int* keep) {
  if (!current || keep[1] != static_cast<int>(current->generation) || keep[0] < 0 ||
      keep[0] >= static_cast<int>(current->solvers.size()))
    return nullptr;
  return &current->solvers[static_cast<std::size_t>(keep[0])];
}

void report(const char* what) {
  std::fprintf(stderr, "mcpc: condensed KKT solver: %s\n", what);
}

// r = b − A x for k right sides (each of the dimension, contiguous in r and b; x at leading
// dimension ld) over the symmetric triplets, and per right side IPOPT's residual ratio
// ‖r‖∞ / (min(‖x‖∞, 1e6 ‖b‖∞) + ‖b‖∞) (0 for b = 0, x = 0), the measure its own refinement of
// the step's full system uses (IpPDFullSpaceSolver).
void residual_ratios(const Solver& s, const double* x, long ld, int k, double* r, double* ratio) {
  const long n = s.dimension;
  const std::size_t entries = s.rows.size();
  for (int c = 0; c < k; ++c) {
    const double* xc = x + c * ld;
    const double* bc = s.b.data() + c * n;
    double* rc = r + c * n;
    std::copy(bc, bc + n, rc);
    for (std::size_t e = 0; e < entries; ++e) {
      const int i = s.rows[e], j = s.cols[e];
      const double a = s.values[e];
      rc[i] -= a * xc[j];
      if (i != j) rc[j] -= a * xc[i];
    }
    double r_max = 0.0, x_max = 0.0, b_max = 0.0;
    for (long i = 0; i < n; ++i) {
      r_max = std::max(r_max, std::abs(rc[i]));
      x_max = std::max(x_max, std::abs(xc[i]));
      b_max = std::max(b_max, std::abs(bc[i]));
    }
    const double scale = std::min(x_max, 1e6 * b_max) + b_max;
    ratio[c] = scale > 0.0 ? r_max / scale : 0.0;
  }
}

// Iterative refinement of k solutions at x (leading dimension ld) of A x = b, b in s.b: each
// step solves A d = r with the same factors and adds d, a right side's correction kept only
// where its residual ratio fell; the steps end when every ratio is at rounding level, when a
// step no longer halves the largest, or after kMaxRefinementSteps. Returns the steps.
int refine(Solver& s, double* x, long ld, int k) {
  const long n = s.dimension;
  s.residual.resize(static_cast<std::size_t>(n * k));
  s.previous.resize(static_cast<std::size_t>(n * k));
  s.ratio.resize(static_cast<std::size_t>(k));
  s.ratio_new.resize(static_cast<std::size_t>(k));
  residual_ratios(s, x, ld, k, s.residual.data(), s.ratio.data());
  int steps = 0;
  while (steps < kMaxRefinementSteps) {
    const double worst = *std::max_element(s.ratio.begin(), s.ratio.end());
    if (!(worst > kRefinedResidualRatio)) break;  // also stops on a NaN
    for (int c = 0; c < k; ++c) std::copy(x + c * ld, x + c * ld + n, s.previous.data() + c * n);
    s.system->solve(s.residual.data(), k, n);
    for (int c = 0; c < k; ++c)
      for (long i = 0; i < n; ++i) x[c * ld + i] += s.residual[c * n + i];
    ++steps;
    residual_ratios(s, x, ld, k, s.residual.data(), s.ratio_new.data());
    double worst_new = 0.0;
    for (int c = 0; c < k; ++c) {
      if (!(s.ratio_new[c] < s.ratio[c])) {  // no better: this right side's previous solution
        std::copy(s.previous.data() + c * n, s.previous.data() + (c + 1) * n, x + c * ld);
        s.ratio_new[c] = s.ratio[c];
      }
      worst_new = std::max(worst_new, s.ratio_new[c]);
    }
    std::swap(s.ratio, s.ratio_new);
    if (!(worst_new < 0.5 * worst)) break;
  }
  return steps;
}

// MA57's calling convention as IPOPT's Ma57TSolverInterface uses it (ma57_entry_points.hpp).
extern "C" void condensed_ma57id(double* cntl, int* icntl) {
  std::fill(icntl, icntl + 20, 0);
  std::fill(cntl, cntl + 5, 0.0);
  cntl[0] = kDefaultPivotTolerance;
}

extern "C" void condensed_ma57ad(int* n, int* ne, const int* irn, const int* jcn, int* lkeep,
                                 int* keep, int*, int*, int* info, double* rinfo) {
  std::fill(info, info + 40, 0);
  std::fill(rinfo, rinfo + 20, 0.0);
  if (!current) {
    report("used outside mcpc::planner::solve() (IPOPT's linear_solver ma57 is mcpc's own)");
    info[0] = -1;
    return;
  }
  if (*lkeep < 2) {
    info[0] = -1;
    return;
  }
  Solver solver;
  solver.dimension = *n;
  solver.rows.assign(irn, irn + *ne);
  solver.cols.assign(jcn, jcn + *ne);
  for (int k = 0; k < *ne; ++k) {
    --solver.rows[static_cast<std::size_t>(k)];
    --solver.cols[static_cast<std::size_t>(k)];
  }
  const int primal = std::min(current->primal, *n);
  if (current->cache) {
    ++current->cache->analyses;
    solver.system = current->cache->take(*n, primal, current->threads, solver.rows, solver.cols);
    if (solver.system) ++current->cache->reused;
  }
  if (!solver.system) {
    solver.system = std::make_unique<CondensedSystem>(current->threads);
    if (solver.system->analyse(*n, primal, solver.rows, solver.cols) != CondensedSystem::Status::ok)
      solver.system.reset();
  }
  if (!solver.system) {
    report("the KKT matrix does not split into the primal block and small components");
    current->unsupported = true;
    info[0] = -1;
    return;
  }
  keep[0] = static_cast<int>(current->solvers.size());
  keep[1] = static_cast<int>(current->generation);
  current->solvers.push_back(std::move(solver));
  info[8] = 1;  // INFO(9), INFO(10): the real and integer factor space IPOPT should allocate
  info[9] = 2;  // (the integer space carries the handle to the solves)
}

// CNTL(1), MA57's pivot tolerance, has no pivots to act on here (the blocks and the Schur
// complement are factorised as condensed_kkt.hpp says); IPOPT raises it (IncreaseQuality, from
// ma57_pivtol towards ma57_pivtolmax) when its iterative refinement of a step failed, and then
// factorises the same matrix again. A rise is taken as that request: from then on the solver's
// solves are refined against the matrix (refine()).
extern "C" void condensed_ma57bd(int* n, int*, double* a, double*, int*, int* ifact, int* lifact,
                                 int*, int* keep, int*, int*, double* cntl, int* info,
                                 double* rinfo) {
  std::fill(info, info + 40, 0);
  std::fill(rinfo, rinfo + 20, 0.0);
  Solver* solver = lookup(keep);
  if (!solver || *lifact < 2) {
    info[0] = -1;
    return;
  }
  ifact[0] = keep[0];
  ifact[1] = keep[1];
  const double tolerance = cntl[0];
  if (solver->first_tolerance < 0.0) solver->first_tolerance = solver->last_tolerance = tolerance;
  if (tolerance > solver->last_tolerance) {
    QualityRequests& quality = current->quality;
    if (quality.requests == 0) {
      char what[200];
      std::snprintf(what, sizeof what,
                    "IPOPT asked for a more accurate factorisation (pivot tolerance %.3g): the "
                    "solves are refined against the matrix from now on",
                    tolerance);
      report(what);
    }
    ++quality.requests;
    quality.pivot_tolerance = std::max(quality.pivot_tolerance, tolerance);
    solver->last_tolerance = tolerance;
  }
  solver->refine = tolerance > solver->first_tolerance;
  const CondensedSystem::Status status = solver->system->factorise(a);
  info[0] = status == CondensedSystem::Status::ok ? 0 : 4;  // 4: singular, as MA57 says it
  info[23] = solver->system->negative_eigenvalues();
  info[24] = status == CondensedSystem::Status::ok ? *n : 0;  // the rank, when it is full
  if (solver->refine) solver->values.assign(a, a + solver->rows.size());  // the analysed entries
}

extern "C" void condensed_ma57cd(int* job, int* n, double*, int*, int* ifact, int*, int* nrhs,
                                 double* rhs, int* lrhs, double*, int*, int*, int*, int* info) {
  std::fill(info, info + 40, 0);
  Solver* solver = lookup(ifact);
  if (!solver || *job != 1 || *lrhs < *n || *nrhs < 1) {  // job 1: A x = b, IPOPT's only one
    for (int r = 0; r < *nrhs; ++r)
      std::fill(rhs + static_cast<long>(r) * *lrhs,
                rhs + static_cast<long>(r) * *lrhs + std::min(*n, *lrhs),
                std::nan(""));  // IPOPT then reports an invalid number
    info[0] = -1;
    return;
  }
  if (!solver->refine) {
    solver->system->solve(rhs, *nrhs, *lrhs);
    return;
  }
  const long dim = *n, ld = *lrhs;
  solver->b.resize(static_cast<std::size_t>(dim * *nrhs));
  for (int r = 0; r < *nrhs; ++r)
    std::copy(rhs + r * ld, rhs + r * ld + dim, solver->b.data() + r * dim);
  solver->system->solve(rhs, *nrhs, ld);
  const int steps = refine(*solver, rhs, ld, *nrhs);
  QualityRequests& quality = current->quality;
  ++quality.refined_solves;
  quality.refinement_steps += steps;
  for (const double ratio : solver->ratio)
    quality.worst_residual_ratio = std::max(quality.worst_residual_ratio, ratio);
}

// MA57ED moves the factors into larger arrays after MA57BD asked for more space, which this
// solver never does.
extern "C" void condensed_ma57ed(int*, int*, int*, double*, int*, double*, int*, int*, int*, int*,
                                 int*, int* info) {
  report("asked to move its factors (MA57ED), which it never requests");
  info[0] = -1;
}

}  // namespace

void register_with_ipopt() {
  static std::once_flag once;
  std::call_once(once, [] {
    LSL_setMA57(condensed_ma57ad, condensed_ma57bd, condensed_ma57cd, condensed_ma57ed,
                condensed_ma57id);
  });
}

PrimalBlock::PrimalBlock(int primal, int threads, AnalysisCache* cache) {
  if (current) throw std::logic_error("kkt::PrimalBlock: one per thread at a time");
  current = new Registry;
  current->primal = primal;
  current->threads = std::max(1, threads);
  current->cache = cache ? cache->impl_.get() : nullptr;
  std::lock_guard<std::mutex> lock(generation_mutex);
  current->generation = ++generations;
}

bool PrimalBlock::unsupported_structure() const {
  return current && current->unsupported;
}

QualityRequests PrimalBlock::quality_requests() const {
  return current ? current->quality : QualityRequests{};
}

PrimalBlock::~PrimalBlock() {
  if (current && current->cache)
    for (Solver& solver : current->solvers) {
      if (!solver.system) continue;
      AnalysisCache::Impl::Entry entry;
      entry.dimension = solver.dimension;
      entry.primal = std::min(current->primal, solver.dimension);
      entry.threads = current->threads;
      entry.rows = std::move(solver.rows);
      entry.cols = std::move(solver.cols);
      entry.system = std::move(solver.system);
      current->cache->keep(std::move(entry));
    }
  delete current;
  current = nullptr;
}

}  // namespace mcpc::planner::kkt
