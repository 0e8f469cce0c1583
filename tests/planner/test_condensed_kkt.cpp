// mcpc's KKT solver (planner/solver, condensed_kkt.hpp) against Eigen's dense LU and eigenvalues
// on systems shaped as IPOPT builds them: the primal block, each inequality row's slack and
// multiplier, lone equality multipliers, and the restoration phase's four-index components.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <Eigen/Eigenvalues>

#include <random>
#include <vector>

#include "mcpc/planner/condensed_kkt.hpp"

namespace mcpc::planner::kkt {
namespace {

// A symmetric matrix as triplets (one triangle, chosen at random per entry, and some entries
// split into two duplicates) and as a dense matrix.
struct System {
  int dimension = 0;
  std::vector<int> rows, cols;
  std::vector<double> values;
  Eigen::MatrixXd dense;
  std::mt19937 random{7};

  explicit System(int n) : dimension(n), dense(Eigen::MatrixXd::Zero(n, n)) {}
  int add_index() {
    dense.conservativeResize(dimension + 1, dimension + 1);
    dense.row(dimension).setZero();
    dense.col(dimension).setZero();
    return dimension++;
  }
  void add(int i, int j, double v) {
    dense(i, j) += v;
    if (i != j) dense(j, i) += v;
    if (random() % 2) std::swap(i, j);
    if (random() % 4 == 0) {  // a duplicate: summed
      rows.push_back(i);
      cols.push_back(j);
      values.push_back(0.25 * v);
      v *= 0.75;
    }
    rows.push_back(i);
    cols.push_back(j);
    values.push_back(v);
  }
  int negative_eigenvalues() const {
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(dense);
    return static_cast<int>((eigen.eigenvalues().array() < 0.0).count());
  }
};

// IPOPT's barrier KKT: W + Σx on n variables, `inequalities` rows over a few columns each (rows
// in groups sharing their columns), each with its slack (Σs, −1) and multiplier (−δ_d), and
// `equalities` rows with a lone multiplier (−δ_c, here 0).
System ipopt_shaped(int n, int inequalities, int equalities, double w_shift, unsigned seed,
                    bool restoration = false) {
  System s(n);
  s.random.seed(seed);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0), positive(0.1, 10.0);
  for (int i = 0; i < n; ++i) s.add(i, i, positive(s.random) + w_shift);
  for (int i = 0; i + 1 < n; i += 3) s.add(i + 1, i, 0.1 * uniform(s.random));
  auto row = [&](int multiplier, const std::vector<int>& columns) {
    for (const int c : columns) s.add(multiplier, c, uniform(s.random));
    if (restoration) {  // the row's p and n relaxation variables
      const int p = s.add_index(), q = s.add_index();
      s.add(p, p, positive(s.random));
      s.add(q, q, positive(s.random));
      s.add(multiplier, p, -1.0);
      s.add(multiplier, q, 1.0);
    }
  };
  for (int r = 0; r < inequalities; ++r) {
    std::vector<int> columns;
    const int start = (r / 4) % (n - 4);  // four rows per set of columns
    for (int k = 0; k < 4; ++k) columns.push_back(start + k);
    const int slack = s.add_index(), multiplier = s.add_index();
    s.add(slack, slack, positive(s.random) * (r % 7 == 0 ? 1e6 : 1.0));
    s.add(slack, multiplier, -1.0);
    s.add(multiplier, multiplier, r % 3 == 0 ? -1e-8 : 0.0);
    row(multiplier, columns);
  }
  for (int r = 0; r < equalities; ++r) {
    const int multiplier = s.add_index();
    if (!restoration) s.add(multiplier, multiplier, 0.0);  // −δ_c, present and zero
    row(multiplier, {(3 * r) % n, (3 * r + 5) % n});
  }
  return s;
}

// Solves with the condensed system and checks the solution and the inertia; on two and three
// threads, the same bits as on one.
void expect_solves(const System& s, int primal, int expected_kept, int tile = 64) {
  std::vector<Eigen::VectorXd> rhs, one_thread;
  for (int trial = 0; trial < 2; ++trial) rhs.push_back(Eigen::VectorXd::Random(s.dimension));
  for (const int threads : {1, 2, 3}) {
    SCOPED_TRACE(threads);
    CondensedSystem solver(threads);
    ASSERT_EQ(solver.analyse(s.dimension, primal, s.rows, s.cols, 8, tile),
              CondensedSystem::Status::ok);
    EXPECT_EQ(solver.kept(), expected_kept);
    ASSERT_EQ(solver.factorise(s.values.data()), CondensedSystem::Status::ok);
    EXPECT_EQ(solver.negative_eigenvalues(), s.negative_eigenvalues());
    for (std::size_t trial = 0; trial < rhs.size(); ++trial) {
      const Eigen::VectorXd& b = rhs[trial];
      Eigen::VectorXd x = b;
      solver.solve(x.data());
      const Eigen::VectorXd reference = s.dense.fullPivLu().solve(b);
      EXPECT_LT((x - reference).norm(), 1e-8 * reference.norm());
      EXPECT_LT((s.dense * x - b).norm(), 1e-8 * (s.dense.norm() * x.norm() + b.norm()));
      if (threads == 1)
        one_thread.push_back(x);
      else
        EXPECT_TRUE(x == one_thread[trial])
            << "differs from one thread by " << (x - one_thread[trial]).cwiseAbs().maxCoeff();
    }
  }
}

TEST(CondensedKkt, InequalityRowsAreEliminatedAndTheSchurComplementIsCholeskyFactorised) {
  const System s = ipopt_shaped(24, 60, 0, 0.0, 1);
  expect_solves(s, 24, 24);
}

TEST(CondensedKkt, LoneEqualityMultipliersAreKeptAndTheInertiaCountsThem) {
  const System s = ipopt_shaped(24, 60, 6, 0.0, 2);
  expect_solves(s, 24, 30);
  EXPECT_EQ(s.negative_eigenvalues(), 66);  // one per row: the inertia IPOPT asks for
}

TEST(CondensedKkt, AnIndefinitePrimalBlockFallsBackFromCholeskyWithItsInertia) {
  // W shifted down: the Schur complement has negative eigenvalues, as when IPOPT must perturb.
  const System s = ipopt_shaped(24, 10, 0, -6.0, 3);
  ASSERT_GT(s.negative_eigenvalues(), 10);
  expect_solves(s, 24, 24);
}

TEST(CondensedKkt, TheRestorationPhasesComponentsOfFourIndicesAreEliminated) {
  const System s = ipopt_shaped(20, 30, 4, 0.0, 4, true);
  // Equality rows now form components with their p and n: nothing but the primal block is kept.
  expect_solves(s, 20, 20);
}

TEST(CondensedKkt, RestorationComponentsWithBarrierTermsFarApartAreEliminatedAccurately) {
  // A row's slack near its bound (Σs 1e12) and relaxations far from theirs (1e-8) beside ones
  // near (1e8): the block's eigenvalues span 20 orders of magnitude.
  System s(6);
  for (int i = 0; i < 6; ++i) s.add(i, i, 1.0 + i);
  const double slack[] = {1e12, 1e-6, 3.0, 1e9};
  const double relax[][2] = {{1e-8, 1e8}, {1e8, 1e-8}, {1e-8, 1e-8}, {2.0, 1e10}};
  for (int r = 0; r < 4; ++r) {
    const int sl = s.add_index(), y = s.add_index(), p = s.add_index(), q = s.add_index();
    s.add(sl, sl, slack[r]);
    s.add(sl, y, -1.0);
    s.add(y, y, r == 2 ? -1e-9 : 0.0);
    s.add(p, p, relax[r][0]);
    s.add(q, q, relax[r][1]);
    s.add(y, p, -1.0);
    s.add(y, q, 1.0);
    s.add(y, r, 0.5);
    s.add(y, r + 2, -0.25);
  }
  CondensedSystem solver;
  ASSERT_EQ(solver.analyse(s.dimension, 6, s.rows, s.cols), CondensedSystem::Status::ok);
  ASSERT_EQ(solver.factorise(s.values.data()), CondensedSystem::Status::ok);
  EXPECT_EQ(solver.negative_eigenvalues(), 4);  // one per row
  const Eigen::VectorXd b = Eigen::VectorXd::Random(s.dimension);
  Eigen::VectorXd x = b;
  solver.solve(x.data());
  // Entry by entry, the residual against the magnitudes that meet in each row: within 1e-9 (a
  // relaxation's x = (b + x_y)/Σ with Σ = 1e-8 cancels; a dense LU with full pivoting left
  // residuals of 0.7 against a scale of 0.9 on the same system).
  const Eigen::VectorXd residual = s.dense * x - b;
  const Eigen::VectorXd scale = s.dense.cwiseAbs() * x.cwiseAbs() + b.cwiseAbs();
  for (int i = 0; i < s.dimension; ++i)
    EXPECT_LT(std::abs(residual(i)), 1e-9 * scale(i)) << "row " << i;
}

TEST(CondensedKkt, TheVariablesBlockIsFactorisedByTilesInsideItsEnvelope) {
  // 64 variables, rows over 4 consecutive columns (a band), two rows over variables far apart
  // (to the end of the order: a border), lone equality multipliers; tiles of 8 and of 5 (the
  // last tile short), the whole block as one tile.
  System s = ipopt_shaped(64, 200, 5, 0.0, 6);
  for (const auto& [a, b] : {std::pair{3, 60}, std::pair{10, 50}}) {
    const int slack = s.add_index(), multiplier = s.add_index();
    s.add(slack, slack, 2.0);
    s.add(slack, multiplier, -1.0);
    s.add(multiplier, a, 0.7);
    s.add(multiplier, b, -0.3);
  }
  for (const int tile : {8, 5, 64}) {
    SCOPED_TRACE(tile);
    expect_solves(s, 64, 69, tile);
  }
  // Indefinite: Cholesky fails in some tile, Bunch–Kaufman counts.
  const System indefinite = ipopt_shaped(64, 40, 3, -6.0, 7);
  expect_solves(indefinite, 64, 67, 8);
}

TEST(CondensedKkt, SeveralRightSidesAreSolvedTogether) {
  // 19 right sides (a batch of 16, then 3) at a leading dimension past the system's, some with
  // nothing past the variables (as IPOPT's limited-memory columns: the rows' groups are skipped),
  // on one and two threads, against dense LU and against one right side at a time.
  const System s = ipopt_shaped(40, 120, 4, 0.0, 8);
  const int count = 19;
  const long ld = s.dimension + 3;
  Eigen::MatrixXd b = Eigen::MatrixXd::Random(ld, count);
  for (int r = 0; r < count; r += 3) b.col(r).tail(ld - 40).setZero();
  for (const int threads : {1, 2}) {
    SCOPED_TRACE(threads);
    CondensedSystem solver(threads);
    ASSERT_EQ(solver.analyse(s.dimension, 40, s.rows, s.cols), CondensedSystem::Status::ok);
    ASSERT_EQ(solver.factorise(s.values.data()), CondensedSystem::Status::ok);
    Eigen::MatrixXd x = b;
    solver.solve(x.data(), count, ld);
    for (int r = 0; r < count; ++r) {
      SCOPED_TRACE(r);
      const Eigen::VectorXd rhs = b.col(r).head(s.dimension);
      const Eigen::VectorXd reference = s.dense.fullPivLu().solve(rhs);
      EXPECT_LT((x.col(r).head(s.dimension) - reference).norm(), 1e-8 * reference.norm());
      EXPECT_TRUE(x.col(r).tail(3) == b.col(r).tail(3));  // past the dimension: untouched
      Eigen::VectorXd single = rhs;
      solver.solve(single.data());
      // Not the same bits: the batch's products are dgemm's, the single's dgemv's (the system's
      // Σs of 1e6 beside 1e-1 amplify their rounding to ~1e-11).
      EXPECT_LT((x.col(r).head(s.dimension) - single).norm(), 1e-9 * single.norm());
    }
  }
}

TEST(CondensedKkt, AnyPrimalSplitGivesTheSameSolution) {
  // Keeping none joins everything into one component, too large; keeping the variables and the
  // first two rows' slacks and multipliers (indices 12–15) solves the same.
  const System s = ipopt_shaped(12, 8, 2, 0.0, 5);
  CondensedSystem solver;
  EXPECT_EQ(solver.analyse(s.dimension, 0, s.rows, s.cols), CondensedSystem::Status::unsupported);
  expect_solves(s, 16, 16 + 2);  // and the two equality multipliers
}

TEST(CondensedKkt, ASingularComponentIsReported) {
  System s(2);
  s.add(0, 0, 1.0);
  s.add(1, 1, 1.0);
  const int a = s.add_index(), b = s.add_index();
  s.add(a, a, 1.0);
  s.add(a, b, 1.0);
  s.add(b, b, 1.0);  // det 0
  s.add(b, 0, 1.0);
  CondensedSystem solver;
  ASSERT_EQ(solver.analyse(s.dimension, 2, s.rows, s.cols), CondensedSystem::Status::ok);
  EXPECT_EQ(solver.factorise(s.values.data()), CondensedSystem::Status::singular);
}

TEST(CondensedKkt, ASingularSchurComplementIsReported) {
  System s(2);
  s.add(0, 0, 0.0);
  s.add(1, 1, 0.0);
  const int y = s.add_index();
  s.add(y, y, 0.0);
  s.add(y, 0, 1.0);
  CondensedSystem solver;
  ASSERT_EQ(solver.analyse(s.dimension, 2, s.rows, s.cols), CondensedSystem::Status::ok);
  EXPECT_EQ(solver.factorise(s.values.data()), CondensedSystem::Status::singular);
}

TEST(CondensedKkt, BadStructureIsRefused) {
  CondensedSystem solver;
  EXPECT_EQ(solver.analyse(3, 1, {0, 5}, {0, 1}), CondensedSystem::Status::unsupported);
  EXPECT_EQ(solver.analyse(3, 4, {0}, {0}), CondensedSystem::Status::unsupported);
  // A chain of 10 indices past the primal block: one component larger than the limit.
  std::vector<int> rows, cols;
  for (int i = 1; i < 10; ++i) {
    rows.push_back(i + 1);
    cols.push_back(i);
  }
  EXPECT_EQ(solver.analyse(11, 1, rows, cols), CondensedSystem::Status::unsupported);
}

}  // namespace
}  // namespace mcpc::planner::kkt
