// The condensed KKT solver's MA57 entry points (ma57_entry_points.hpp), called as IPOPT's
// Ma57TSolverInterface calls them: through IPOPT's own loader functions (libipopt's ma57id_,
// ma57ad_, ma57bd_, ma57cd_, ma57ed_, which forward to what LSL_setMA57 registered), with IPOPT's
// array sizes, 1-based lower-triangle triplets, the analysis once and the factorisation and
// solves repeated, on small KKT systems whose answers are known.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "mcpc/planner/ma57_entry_points.hpp"

// IPOPT's loader (coin/HSLLoader.h gives only the pointer types): these call the registered
// entry points.
extern "C" {
void ma57id_(double* cntl, int* icntl);
void ma57ad_(int* n, int* ne, const int* irn, const int* jcn, int* lkeep, int* keep, int* iwork,
             int* icntl, int* info, double* rinfo);
void ma57bd_(int* n, int* ne, double* a, double* fact, int* lfact, int* ifact, int* lifact,
             int* lkeep, int* keep, int* iwork, int* icntl, double* cntl, int* info, double* rinfo);
void ma57cd_(int* job, int* n, double* fact, int* lfact, int* ifact, int* lifact, int* nrhs,
             double* rhs, int* lrhs, double* work, int* lwork, int* iwork, int* icntl, int* info);
void ma57ed_(int* n, int* ic, int* keep, double* fact, int* lfact, double* newfac, int* lnew,
             int* ifact, int* lifact, int* newifc, int* linew, int* info);
}

namespace mcpc::planner::kkt {
namespace {

// A symmetric matrix: dense, and as IPOPT hands it over (1-based, lower triangle, row ≥ column).
struct Kkt {
  Eigen::MatrixXd dense;
  std::vector<int> irn, jcn;
  std::vector<double> a;

  explicit Kkt(const Eigen::MatrixXd& m) : dense(m) {
    for (int j = 0; j < m.cols(); ++j)
      for (int i = j; i < m.rows(); ++i)
        if (m(i, j) != 0.0 || i == j) {  // IPOPT's structure holds every diagonal entry
          irn.push_back(i + 1);
          jcn.push_back(j + 1);
          a.push_back(m(i, j));
        }
  }
  int n() const { return static_cast<int>(dense.rows()); }
  int negative_eigenvalues() const {
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(dense);
    return static_cast<int>((eigen.eigenvalues().array() < 0.0).count());
  }
};

// IPOPT's side of one linear solver: Ma57TSolverInterface's arrays and calls, in its order.
struct Ma57Caller {
  double cntl[5];
  int icntl[20];
  int info[40];
  double rinfo[20];
  int n = 0, ne = 0, lkeep = 0, lfact = 0, lifact = 0;
  std::vector<int> keep, iwork, ifact;
  std::vector<double> fact;

  // MA57ID, IPOPT's settings on top (its pivot tolerance ma57_pivtol into CNTL(1)), and MA57AD.
  void analyse(const Kkt& k, double pivot_tolerance = 1e-8) {
    ma57id_(cntl, icntl);
    icntl[0] = icntl[1] = 0;  // IPOPT: no error or warning streams
    icntl[3] = 1;
    icntl[4] = 0;
    icntl[5] = 5;  // its ma57_pivot_order
    icntl[6] = 1;  // pivoting strategy
    cntl[0] = pivot_tolerance;
    n = k.n();
    ne = static_cast<int>(k.a.size());
    lkeep = 5 * n + ne + std::max(n, ne) + 42;
    keep.assign(static_cast<std::size_t>(lkeep), 0);
    iwork.assign(static_cast<std::size_t>(5 * n), 0);
    ma57ad_(&n, &ne, k.irn.data(), k.jcn.data(), &lkeep, keep.data(), iwork.data(), icntl, info,
            rinfo);
    // IPOPT allocates the factors from INFO(9) and INFO(10) times ma57_pre_alloc (1.05).
    lfact = std::max(1, static_cast<int>(info[8] * 1.05));
    lifact = std::max(1, static_cast<int>(info[9] * 1.05));
    fact.assign(static_cast<std::size_t>(lfact), 0.0);
    ifact.assign(static_cast<std::size_t>(lifact), 0);
  }
  // MA57BD on a copy of the values (IPOPT passes its own array, which MA57 must not need later).
  void factorise(const Kkt& k, double pivot_tolerance = 1e-8) {
    std::vector<double> values = k.a;
    cntl[0] = pivot_tolerance;
    ma57bd_(&n, &ne, values.data(), fact.data(), &lfact, ifact.data(), &lifact, &lkeep, keep.data(),
            iwork.data(), icntl, cntl, info, rinfo);
  }
  // MA57CD for nrhs right sides (leading dimension lrhs) in place; INFO(1) returned.
  int solve(std::vector<double>& rhs, int nrhs, int lrhs, int job = 1) {
    int lwork = n * nrhs;
    std::vector<double> work(static_cast<std::size_t>(lwork));
    ma57cd_(&job, &n, fact.data(), &lfact, ifact.data(), &lifact, &nrhs, rhs.data(), &lrhs,
            work.data(), &lwork, iwork.data(), icntl, info);
    return info[0];
  }
};

// IPOPT's KKT for two variables (W = diag(w0, w1)) and one inequality row x0 + x1 − s with its
// slack (Σs = 1) and multiplier (δ_d = 0): indices x0, x1, s, y.
Eigen::MatrixXd two_variables_one_row(double w0, double w1) {
  Eigen::MatrixXd m(4, 4);
  m << w0, 0, 0, 1,  //
      0, w1, 0, 1,   //
      0, 0, 1, -1,   //
      1, 1, -1, 0;
  return m;
}

// A larger one: `primal` variables, rows over neighbouring variables with slack pairs whose
// barrier terms spread over orders of magnitude, and two equality rows with lone multipliers.
Eigen::MatrixXd ipopt_shaped(int primal, int rows, unsigned seed, int decades = 5) {
  std::mt19937 random(seed);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0), positive(0.5, 2.0);
  const int n = primal + 2 * rows + 2;
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < primal; ++i) m(i, i) = positive(random) + 1.0;
  for (int r = 0; r < rows; ++r) {
    const int s = primal + 2 * r, y = s + 1;
    m(s, s) = positive(random) * std::pow(10.0, r % decades - decades / 2);
    m(s, y) = m(y, s) = -1.0;
    for (int c = r % (primal - 2); c < r % (primal - 2) + 3; ++c)
      m(y, c) = m(c, y) = uniform(random);
  }
  for (int e = 0; e < 2; ++e) {
    const int y = primal + 2 * rows + e;
    m(y, e) = m(e, y) = 1.0;
    m(y, primal - 1 - e) = m(primal - 1 - e, y) = -0.5;
  }
  return m;
}

class Ma57EntryPoints : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { register_with_ipopt(); }
};

TEST_F(Ma57EntryPoints, AnalysisFactorisationAndSolveGiveTheKnownSolution) {
  const PrimalBlock block(2);
  const Kkt k(two_variables_one_row(2.0, 3.0));
  Ma57Caller ipopt;
  ipopt.analyse(k);
  ASSERT_EQ(ipopt.info[0], 0);
  EXPECT_GE(ipopt.info[9], 2);  // room for the handle in IFACT
  ipopt.factorise(k);
  ASSERT_EQ(ipopt.info[0], 0);
  EXPECT_EQ(ipopt.info[23], 1);  // INFO(24): one negative eigenvalue, as IPOPT expects (one row)
  EXPECT_EQ(ipopt.info[24], 4);  // INFO(25): full rank
  const Eigen::Vector4d known(1.0, -2.0, 0.5, 3.0);
  const Eigen::Vector4d b = k.dense * known;
  std::vector<double> rhs(b.data(), b.data() + 4);
  ASSERT_EQ(ipopt.solve(rhs, 1, 4), 0);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(rhs[i], known[i], 1e-14) << i;
}

// A solver session's cache (AnalysisCache): the systems analysed under one PrimalBlock are kept
// when it ends, and the next solve's analysis of the same structure takes one instead of
// analysing; another structure (or another primal block) is analysed anew. The answers are the
// same as a fresh solver's.
TEST_F(Ma57EntryPoints, AnAnalysisCacheAnswersTheSameStructureInTheNextSolve) {
  // Solves k x = k·known under a PrimalBlock of `primal` (with `kept`, if any); returns x.
  const auto solve_once = [](const Kkt& k, int primal, AnalysisCache* kept) {
    const Eigen::VectorXd known = Eigen::VectorXd::LinSpaced(k.n(), -1.0, 2.0);
    const Eigen::VectorXd b = k.dense * known;
    const PrimalBlock block(primal, 1, kept);
    Ma57Caller ipopt;
    ipopt.analyse(k);
    EXPECT_EQ(ipopt.info[0], 0);
    ipopt.factorise(k);
    EXPECT_EQ(ipopt.info[0], 0);
    std::vector<double> rhs(b.data(), b.data() + k.n());
    EXPECT_EQ(ipopt.solve(rhs, 1, k.n()), 0);
    const Eigen::VectorXd x = Eigen::Map<const Eigen::VectorXd>(rhs.data(), k.n());
    EXPECT_LT((x - known).lpNorm<Eigen::Infinity>(), 1e-9);
    return x;
  };
  const Kkt k(ipopt_shaped(8, 12, 3)), other(ipopt_shaped(6, 9, 4));
  AnalysisCache cache;
  const Eigen::VectorXd fresh = solve_once(k, 8, nullptr);
  EXPECT_EQ(solve_once(k, 8, &cache), fresh);
  EXPECT_EQ(cache.analyses(), 1);
  EXPECT_EQ(cache.reused(), 0);
  EXPECT_EQ(solve_once(k, 8, &cache), fresh);  // the kept analysis: the same answer
  EXPECT_EQ(cache.analyses(), 2);
  EXPECT_EQ(cache.reused(), 1);
  static_cast<void>(solve_once(other, 6, &cache));  // another structure: analysed
  EXPECT_EQ(cache.analyses(), 3);
  EXPECT_EQ(cache.reused(), 1);
  EXPECT_EQ(solve_once(k, 8, &cache), fresh);  // both kept
  EXPECT_EQ(cache.reused(), 2);
}

// IPOPT's multi-solve (its limited-memory Hessian's columns): all right sides in one call, the
// r-th at r·LRHS; entries past N in each column are not touched. The factorisation is repeated
// with new values under the same analysis, as at every IPOPT iteration.
TEST_F(Ma57EntryPoints, SeveralRightSidesAreSolvedInOneCallAfterEachFactorisation) {
  const Eigen::MatrixXd m = ipopt_shaped(8, 12, 3);
  const int primal = 8, n = static_cast<int>(m.rows()), nrhs = 5, lrhs = n + 3;
  const PrimalBlock block(primal);
  Ma57Caller ipopt;
  ipopt.analyse(Kkt(m));
  ASSERT_EQ(ipopt.info[0], 0);
  for (const double shift : {0.0, 0.5, 3.0}) {
    SCOPED_TRACE(shift);
    Eigen::MatrixXd shifted = m;
    shifted.topLeftCorner(primal, primal).diagonal().array() += shift;
    const Kkt k(shifted);
    ipopt.factorise(k);
    ASSERT_EQ(ipopt.info[0], 0);
    EXPECT_EQ(ipopt.info[23], k.negative_eigenvalues());
    const Eigen::MatrixXd known = Eigen::MatrixXd::Random(n, nrhs);
    const Eigen::MatrixXd b = k.dense * known;
    std::vector<double> rhs(static_cast<std::size_t>(lrhs * nrhs), 7.0);
    for (int r = 0; r < nrhs; ++r)
      for (int i = 0; i < n; ++i) rhs[r * lrhs + i] = b(i, r);
    ASSERT_EQ(ipopt.solve(rhs, nrhs, lrhs), 0);
    for (int r = 0; r < nrhs; ++r) {
      const Eigen::Map<const Eigen::VectorXd> x(rhs.data() + r * lrhs, n);
      EXPECT_LT((x - known.col(r)).norm(), 1e-10 * known.col(r).norm()) << r;
      for (int i = n; i < lrhs; ++i) EXPECT_EQ(rhs[r * lrhs + i], 7.0) << r;
    }
  }
}

// A singular KKT matrix: INFO(1) = 4, MA57's "rank deficient", which IPOPT answers by
// perturbing the system. Here a slack pair [Σs −1; −1 −δ] with Σs δ + 1 = 0 (δ = −1), and a
// variables' block that is zero with no row to hold it.
TEST_F(Ma57EntryPoints, ASingularMatrixIsReportedAsMa57Does) {
  const PrimalBlock block(2);
  Eigen::MatrixXd pair = two_variables_one_row(2.0, 3.0);
  pair(3, 3) = 1.0;  // −δ_d = 1: the pair's determinant 1·1 − 1 = 0
  Eigen::MatrixXd empty = two_variables_one_row(0.0, 0.0);
  empty.row(3).setZero();
  empty.col(3).setZero();
  empty(2, 2) = 1.0;
  for (const Eigen::MatrixXd& m : {pair, empty}) {
    const Kkt k(m);
    Ma57Caller ipopt;
    ipopt.analyse(k);
    ASSERT_EQ(ipopt.info[0], 0);
    ipopt.factorise(k);
    EXPECT_EQ(ipopt.info[0], 4);
    EXPECT_EQ(ipopt.info[24], 0);  // no rank claimed
  }
}

// An indefinite variables' block: the factorisation succeeds, INFO(24) counts the true negative
// eigenvalues (2 for one row: IPOPT sees the wrong inertia and regularises W), and the solve is
// still the system's solution.
TEST_F(Ma57EntryPoints, AWrongInertiaIsCountedAndTheSolveStillHolds) {
  const PrimalBlock block(2);
  const Kkt k(two_variables_one_row(2.0, -3.0));
  ASSERT_EQ(k.negative_eigenvalues(), 2);
  Ma57Caller ipopt;
  ipopt.analyse(k);
  ipopt.factorise(k);
  ASSERT_EQ(ipopt.info[0], 0);
  EXPECT_EQ(ipopt.info[23], 2);
  const Eigen::Vector4d known(-1.0, 0.25, 2.0, 1.5);
  const Eigen::Vector4d b = k.dense * known;
  std::vector<double> rhs(b.data(), b.data() + 4);
  ASSERT_EQ(ipopt.solve(rhs, 1, 4), 0);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(rhs[i], known[i], 1e-13) << i;
}

// What IPOPT never asks for, or asks outside a PrimalBlock, is refused with INFO(1) < 0 (and a
// solve that cannot be done leaves NaN, which IPOPT reports as an invalid number).
TEST_F(Ma57EntryPoints, CallsItCannotServeAreRefused) {
  const Kkt k(two_variables_one_row(2.0, 3.0));
  {
    Ma57Caller outside;  // no PrimalBlock alive
    outside.analyse(k);
    EXPECT_EQ(outside.info[0], -1);
  }
  Ma57Caller stale;
  {
    const PrimalBlock block(2);
    stale.analyse(k);
    ASSERT_EQ(stale.info[0], 0);
    stale.factorise(k);
    ASSERT_EQ(stale.info[0], 0);
    std::vector<double> rhs(4, 1.0);
    EXPECT_EQ(stale.solve(rhs, 1, 4, 2), -1);  // JOB 2: not A x = b
    EXPECT_TRUE(std::isnan(rhs[0]));
    rhs.assign(4, 1.0);
    EXPECT_EQ(stale.solve(rhs, 1, 3), -1);  // LRHS < N
    int n = 4, ic = 0, lnew = 10, info[40] = {};
    ma57ed_(&n, &ic, stale.keep.data(), stale.fact.data(), &stale.lfact, nullptr, &lnew,
            stale.ifact.data(), &stale.lifact, nullptr, &lnew, info);
    EXPECT_EQ(info[0], -1);  // moving the factors: never requested, never done
  }
  {
    const PrimalBlock next(2);  // a new IPOPT solve: the old handles are not its solvers'
    stale.factorise(k);
    EXPECT_EQ(stale.info[0], -1);
    std::vector<double> rhs(4, 1.0);
    EXPECT_EQ(stale.solve(rhs, 1, 4), -1);
  }
}

// A structure that does not split (a variable past the primal block coupled to two rows'
// multipliers, which joins their components beyond the block size of 8 when there are many):
// MA57AD refuses it and the PrimalBlock says so, for solve() to fall back to MUMPS.
TEST_F(Ma57EntryPoints, AStructureThatDoesNotSplitIsRefusedAndReported) {
  const int primal = 2, rows = 6, n = primal + 1 + 2 * rows;
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(n, n);
  m(0, 0) = m(1, 1) = m(2, 2) = 1.0;  // index 2: a variable IPOPT kept beyond the free ones
  for (int r = 0; r < rows; ++r) {
    const int s = primal + 1 + 2 * r, y = s + 1;
    m(s, s) = 1.0;
    m(s, y) = m(y, s) = -1.0;
    m(y, 2) = m(2, y) = 1.0;
  }
  const PrimalBlock block(primal);
  EXPECT_FALSE(block.unsupported_structure());
  Ma57Caller ipopt;
  ipopt.analyse(Kkt(m));
  EXPECT_EQ(ipopt.info[0], -1);
  EXPECT_TRUE(block.unsupported_structure());
}

// IPOPT's residual ratio of x as a solution of m x = b, computed densely.
double residual_ratio(const Eigen::MatrixXd& m, const Eigen::VectorXd& x,
                      const Eigen::VectorXd& b) {
  const double b_max = b.lpNorm<Eigen::Infinity>();
  return (b - m * x).lpNorm<Eigen::Infinity>() /
         (std::min(x.lpNorm<Eigen::Infinity>(), 1e6 * b_max) + b_max);
}

// IPOPT's request for a more accurate factorisation (ma57_entry_points.hpp): after a
// factorisation at ma57_pivtol (1e-8), IPOPT factorises the same matrix again at 1e-6 and solves
// again. From then on the solves are refined: on a system whose slacks' barrier terms span 18
// decades, the refined solution's backward error is at rounding level and no larger than the
// unrefined one's. A new solver (IPOPT's restoration phase has its own) starts unrefined.
TEST_F(Ma57EntryPoints, ARaisedPivotToleranceIsAnsweredByIterativeRefinement) {
  const int primal = 10;
  const Eigen::MatrixXd m = ipopt_shaped(primal, 40, 11, 19);
  const int n = static_cast<int>(m.rows());
  const Kkt k(m);
  const PrimalBlock block(primal);
  Ma57Caller ipopt;
  ipopt.analyse(k);
  ASSERT_EQ(ipopt.info[0], 0);
  const Eigen::VectorXd b = Eigen::VectorXd::Random(n);
  auto solve = [&] {
    std::vector<double> rhs(b.data(), b.data() + n);
    EXPECT_EQ(ipopt.solve(rhs, 1, n), 0);
    return Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(rhs.data(), n));
  };
  ipopt.factorise(k, 1e-8);
  ASSERT_EQ(ipopt.info[0], 0);
  const double plain = residual_ratio(m, solve(), b);
  EXPECT_EQ(block.quality_requests().requests, 0);
  EXPECT_EQ(block.quality_requests().refined_solves, 0);

  ipopt.factorise(k, 1e-6);  // IncreaseQuality: 1e-8^0.75
  ASSERT_EQ(ipopt.info[0], 0);
  const double refined = residual_ratio(m, solve(), b);
  const QualityRequests quality = block.quality_requests();
  EXPECT_EQ(quality.requests, 1);
  EXPECT_EQ(quality.pivot_tolerance, 1e-6);
  EXPECT_EQ(quality.refined_solves, 1);
  std::printf("residual ratio: unrefined %.3g, refined %.3g in %d steps\n", plain, refined,
              quality.refinement_steps);
  EXPECT_GT(plain, 1e-14);  // the system is hard enough for refinement to matter
  EXPECT_GE(quality.refinement_steps, 1);
  EXPECT_LE(refined, plain);
  EXPECT_LE(refined, 1e-15);
  EXPECT_NEAR(quality.worst_residual_ratio, refined, 0.5 * refined + 1e-17);

  // The next iteration's factorisation at the raised tolerance: no new request, still refined,
  // here for several right sides at once, each refined on its own.
  ipopt.factorise(k, 1e-6);
  const int nrhs = 3;
  const Eigen::MatrixXd bs = Eigen::MatrixXd::Random(n, nrhs);
  std::vector<double> rhs(bs.data(), bs.data() + n * nrhs);
  ASSERT_EQ(ipopt.solve(rhs, nrhs, n), 0);
  EXPECT_EQ(block.quality_requests().requests, 1);
  EXPECT_EQ(block.quality_requests().refined_solves, 2);
  for (int r = 0; r < nrhs; ++r)
    EXPECT_LE(
        residual_ratio(m, Eigen::Map<const Eigen::VectorXd>(rhs.data() + r * n, n), bs.col(r)),
        1e-15)
        << r;

  // A new linear solver (a new analysis) starts at ma57_pivtol again, unrefined.
  Ma57Caller restoration;
  restoration.analyse(k);
  restoration.factorise(k, 1e-8);
  std::vector<double> again(b.data(), b.data() + n);
  ASSERT_EQ(restoration.solve(again, 1, n), 0);
  EXPECT_EQ(block.quality_requests().refined_solves, 2);
  EXPECT_EQ(residual_ratio(m, Eigen::Map<const Eigen::VectorXd>(again.data(), n), b), plain);
}

}  // namespace
}  // namespace mcpc::planner::kkt
