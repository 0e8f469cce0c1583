// IPOPT's MA57 entry points over the condensed KKT solver (ma57_entry_points.hpp): the argument
// unpacking, the INFO fields and the registry of the solvers of one IPOPT solve.
#include "mcpc/planner/ma57_entry_points.hpp"

#include "mcpc/planner/condensed_kkt.hpp"

#include <coin/HSLLoader.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <utility>
#include <vector>

namespace mcpc::planner::kkt {
namespace {

// The solvers of one IPOPT solve on this thread.
struct Registry {
  int primal = 0, threads = 1;
  unsigned generation = 0;
  std::vector<std::unique_ptr<CondensedSystem>> systems;
  bool unsupported = false;  // an analysis found a structure that does not split
};
thread_local Registry* current = nullptr;
unsigned generations = 0;
std::mutex generation_mutex;

// KEEP and IFACT carry (index, generation) of the solver they belong to.
CondensedSystem* lookup(const int* keep) {
  if (!current || keep[1] != static_cast<int>(current->generation) || keep[0] < 0 ||
      keep[0] >= static_cast<int>(current->systems.size()))
    return nullptr;
  return current->systems[keep[0]].get();
}

void report(const char* what) {
  std::fprintf(stderr, "mcpc: condensed KKT solver: %s\n", what);
}

// MA57's calling convention as IPOPT's Ma57TSolverInterface uses it: MA57AD analyses (the
// handle goes into KEEP), MA57BD factorises (the handle into IFACT; INFO(1) 0, or 4 when
// singular; INFO(24) the negative eigenvalues), MA57CD solves NRHS right sides at once.
extern "C" void condensed_ma57id(double* cntl, int* icntl) {
  std::fill(icntl, icntl + 20, 0);
  std::fill(cntl, cntl + 5, 0.0);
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
  std::vector<int> rows(irn, irn + *ne), cols(jcn, jcn + *ne);
  for (int k = 0; k < *ne; ++k) {
    --rows[k];
    --cols[k];
  }
  auto system = std::make_unique<CondensedSystem>(current->threads);
  if (system->analyse(*n, std::min(current->primal, *n), rows, cols) !=
      CondensedSystem::Status::ok) {
    report("the KKT matrix does not split into the primal block and small components");
    current->unsupported = true;
    info[0] = -1;
    return;
  }
  keep[0] = static_cast<int>(current->systems.size());
  keep[1] = static_cast<int>(current->generation);
  current->systems.push_back(std::move(system));
  info[8] = 1;  // INFO(9), INFO(10): the real and integer factor space IPOPT should allocate
  info[9] = 2;  // (the integer space carries the handle to the solves)
}

extern "C" void condensed_ma57bd(int* n, int*, double* a, double*, int*, int* ifact, int* lifact,
                                 int*, int* keep, int*, int*, double*, int* info, double* rinfo) {
  std::fill(info, info + 40, 0);
  std::fill(rinfo, rinfo + 20, 0.0);
  CondensedSystem* system = lookup(keep);
  if (!system || *lifact < 2) {
    info[0] = -1;
    return;
  }
  ifact[0] = keep[0];
  ifact[1] = keep[1];
  const CondensedSystem::Status status = system->factorise(a);
  info[0] = status == CondensedSystem::Status::ok ? 0 : 4;  // 4: singular, as MA57 says it
  info[23] = system->negative_eigenvalues();
  info[24] = status == CondensedSystem::Status::ok ? *n : 0;  // the rank, when it is full
}

extern "C" void condensed_ma57cd(int* job, int* n, double*, int*, int* ifact, int*, int* nrhs,
                                 double* rhs, int* lrhs, double*, int*, int*, int*, int* info) {
  std::fill(info, info + 40, 0);
  CondensedSystem* system = lookup(ifact);
  if (!system || *job != 1 || *lrhs < *n) {  // job 1: A x = b, the only one IPOPT asks for
    for (int r = 0; r < *nrhs; ++r)
      std::fill(rhs + static_cast<long>(r) * *lrhs, rhs + static_cast<long>(r) * *lrhs + *n,
                std::nan(""));  // IPOPT then reports an invalid number
    info[0] = -1;
    return;
  }
  system->solve(rhs, *nrhs, *lrhs);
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

PrimalBlock::PrimalBlock(int primal, int threads) {
  if (current) throw std::logic_error("kkt::PrimalBlock: one per thread at a time");
  current = new Registry;
  current->primal = primal;
  current->threads = std::max(1, threads);
  std::lock_guard<std::mutex> lock(generation_mutex);
  current->generation = ++generations;
}

bool PrimalBlock::unsupported_structure() const {
  return current && current->unsupported;
}

PrimalBlock::~PrimalBlock() {
  delete current;
  current = nullptr;
}

}  // namespace mcpc::planner::kkt
