// The condensed KKT solver (condensed_kkt.hpp) as IPOPT's `ma57`.
//
// IPOPT 3.11 takes an external solver only through its HSL loader, so the solver is handed to
// IPOPT as HSL's MA57 entry points (LSL_setMA57) and selected with `linear_solver ma57`: IPOPT's
// MA57 interface passes all right sides of a multi-solve (its limited-memory Hessian's columns,
// up to 2 × limited_memory_max_history of them at every iteration) in one call, its MA27
// interface one by one. It is not HSL's MA57 and shares no code with it: only MA57's calling
// convention (arrays, ICNTL, CNTL, INFO fields) is followed, as IPOPT's Ma57TSolverInterface
// uses it:
//
//   MA57ID(CNTL, ICNTL)             the controls' defaults;
//   MA57AD(N, NE, IRN, JCN, LKEEP, KEEP, IWORK, ICNTL, INFO, RINFO)
//                                   the analysis of the structure (1-based triplets, one triangle);
//                                   INFO(1) 0, or −1 for a structure that does not split into the
//                                   primal block and small components (or no PrimalBlock alive);
//                                   INFO(9), INFO(10) the factor space IPOPT is to allocate;
//   MA57BD(N, NE, A, FACT, LFACT, IFACT, LIFACT, LKEEP, KEEP, IWORK, ICNTL, CNTL, INFO, RINFO)
//                                   the factorisation of the values A; INFO(1) 0, or 4 for a
//                                   singular matrix (INFO(25) its rank is then not claimed: 0);
//                                   INFO(24) the number of negative eigenvalues (IPOPT compares it
//                                   with the number of rows: a wrong inertia is its call);
//   MA57CD(JOB, N, FACT, LFACT, IFACT, LIFACT, NRHS, RHS, LRHS, WORK, LWORK, IWORK, ICNTL, INFO)
//                                   NRHS right sides at RHS (leading dimension LRHS) solved in
//                                   place; only JOB 1 (A x = b), the one IPOPT asks for;
//   MA57ED                          (moving the factors to larger arrays) never needed: INFO(1) −1.
//
// IPOPT's requests for a more accurate factorisation. When IPOPT's iterative refinement of a
// step fails, it asks its linear solver to improve (Ma57TSolverInterface::IncreaseQuality): the
// pivot tolerance ma57_pivtol (1e-8) is raised to min(ma57_pivtolmax, tol^0.75) (1e-6, 3.2e-5,
// then ma57_pivtolmax 1e-4: at most three times per linear solver) and the same matrix is
// factorised again with CNTL(1) at the new tolerance; once the tolerance is at its maximum the
// request is declined and IPOPT treats the system as singular (it perturbs it). The condensed
// solver has no threshold pivoting for CNTL(1) to tune, so a CNTL(1) above that of a solver's
// first factorisation is answered otherwise: from that factorisation on, each of its MA57CD
// solves is refined against the matrix (x += A⁻¹ (b − A x) with the same factors, a right side's
// correction kept only where its residual ratio ‖b − A x‖∞ / (min(‖x‖∞, 1e6 ‖b‖∞) + ‖b‖∞), the
// measure of IPOPT's own refinement, fell; until that is at rounding level (4 ε), a step no
// longer halves it, or after 5 steps).
//
// The entry points have no handle argument: each analysis stores its solver's index and a
// generation in KEEP and IFACT, and the solvers live in a registry of the calling thread, kept
// while a PrimalBlock is alive (one per IPOPT solve), so concurrent solves on different threads
// share nothing.
#pragma once

#include <memory>

namespace mcpc::planner::kkt {

// CNTL(1) as MA57ID sets it: IPOPT's ma57_pivtol default.
constexpr double kDefaultPivotTolerance = 1e-8;

// IPOPT's requests for a more accurate factorisation under one PrimalBlock, and their answer.
struct QualityRequests {
  int requests = 0;                   // factorisations with CNTL(1) above the solver's previous one
  double pivot_tolerance = 0.0;       // the largest CNTL(1) requested
  int refined_solves = 0;             // MA57CD calls refined since
  int refinement_steps = 0;           // their refinement steps, all right sides together
  double worst_residual_ratio = 0.0;  // the largest residual ratio they ended with
};

// Makes the condensed solver IPOPT's `ma57` (once per process): IPOPT's loader functions
// ma57ad_ … ma57id_ (libipopt) call the entry points of ma57_entry_points.cpp from then on.
void register_with_ipopt();

// Analysed condensed systems kept between IPOPT solves of one problem (a SolverSession's, in
// ipopt_solver.hpp): an analysis of a structure met before — the same dimension, primal block,
// triplets and threads — takes the kept system (its analysis, its threads, its workspaces) and
// only factorises anew. At most `capacity` systems are kept, the oldest given up first.
class AnalysisCache {
 public:
  explicit AnalysisCache(int capacity = 4);
  ~AnalysisCache();
  AnalysisCache(const AnalysisCache&) = delete;
  AnalysisCache& operator=(const AnalysisCache&) = delete;
  int analyses() const;  // structures analysed under a PrimalBlock using this cache
  int reused() const;    // analyses answered by a kept system
  struct Impl;

 private:
  friend class PrimalBlock;
  std::unique_ptr<Impl> impl_;
};

// While alive, IPOPT's KKT systems factorised on this thread keep their first `primal` indices
// (the free variables) and are solved on `threads` threads. Ends the solvers created under it,
// or, with a cache, leaves their systems to it for the next solve of the same structure.
class PrimalBlock {
 public:
  explicit PrimalBlock(int primal, int threads = 1, AnalysisCache* cache = nullptr);
  ~PrimalBlock();
  PrimalBlock(const PrimalBlock&) = delete;
  PrimalBlock& operator=(const PrimalBlock&) = delete;
  // Whether an analysis under it found a KKT structure that does not split into the primal block
  // and small components (the solve then failed; solve() repeats the round with MUMPS).
  bool unsupported_structure() const;
  // IPOPT's requests for a more accurate factorisation so far (zeros when there were none).
  QualityRequests quality_requests() const;
};

}  // namespace mcpc::planner::kkt
