// mcpc's own solver for IPOPT's KKT systems (the `condensed` linear solver).
//
// IPOPT factorises, at every iteration, the augmented system of the barrier problem over the
// primal variables x, the inequality rows' slacks s and the multipliers y_c, y_d of the equality
// and inequality rows:
//
//     [ W + Σx    0    J_cᵀ   J_dᵀ ]
//     [   0      Σs     0     −I   ]
//     [  J_c      0   −δ_c     0   ]
//     [  J_d     −I     0    −δ_d  ]
//
// The motion problem has ~1,000 variables and ~25,000 inequality rows, each row over the few
// dozen locals of one interval. A general sparse solver (MUMPS) sees a 50,000-dimensional system;
// this one eliminates every slack with its multiplier (a 2×2 block, always invertible, inertia
// +1 −1) and factorises the Schur complement on x and the equality multipliers, with
// W + Σx + Σ_rows σ_r a_r a_rᵀ on x, by LAPACK on tiles of its envelope: for the walk a 1,055×1,055
// matrix (1,001 free variables, 54 equality rows) instead of MUMPS's multifrontal tree.
//
// Generally: the first `primal` indices (the TNLP's free variables, which IPOPT orders first) and
// every other index coupled to none but those (an equality row's multiplier) are kept; the others
// fall into small connected components (a slack and its multiplier; in IPOPT's restoration phase
// also the p, n relaxation variables of a row) that are eliminated block by block. The inertia
// (IPOPT needs the number of negative eigenvalues) is the components' plus the Schur complement's,
// by Sylvester's law.
//
// IPOPT 3.11 takes an external solver only through its HSL loader, so the solver is handed to
// IPOPT as HSL's MA57 entry points: ma57_entry_points.hpp.
#pragma once

#include <memory>
#include <utility>
#include <vector>

#include "mcpc/planner/ma57_entry_points.hpp"

namespace mcpc::planner::detail {
class ThreadPool;
}

namespace mcpc::planner::kkt {

// The solver itself, also usable directly (tests): a symmetric matrix in triplets (0-based, each
// off-diagonal entry once, in either triangle; duplicates are summed).
//
// On several threads, the components' blocks, the groups' updates of the Schur complement and
// the groups' products in the solves are shared out group by group; whatever several groups add
// into one place is summed afterwards in group order, so the results are the same bits on any
// number of threads. A group whose components' right sides are all zero (IPOPT's solves for the
// columns of its limited-memory Hessian) adds nothing and is skipped.
class CondensedSystem {
 public:
  enum class Status { ok, singular, unsupported };

  explicit CondensedSystem(int threads = 1);
  ~CondensedSystem();
  CondensedSystem(const CondensedSystem&) = delete;
  CondensedSystem& operator=(const CondensedSystem&) = delete;

  // Structure: keeps [0, primal) and what couples only to it; the rest in components of at most
  // `max_block` indices, or Status::unsupported.
  // The primal block is factorised by tiles of `tile` indices, skipping those outside its
  // envelope.
  Status analyse(int dimension, int primal, const std::vector<int>& rows,
                 const std::vector<int>& cols, int max_block = 8, int tile = 64);
  // Values in the order of the analysed triplets. Fills negative_eigenvalues.
  Status factorise(const double* values);
  // Solves in place with the last factorisation: nrhs right sides, the r-th at rhs + r·ld (ld 0:
  // the dimension). Several right sides share each pass over the couplings.
  void solve(double* rhs, int nrhs = 1, long ld = 0);

  int negative_eigenvalues() const { return negative_; }
  int kept() const { return kept_; }  // the dimension of the dense Schur complement
  int components() const { return static_cast<int>(block_offset_.size()) - 1; }
  int groups() const { return static_cast<int>(neighbour_offset_.size()) - 1; }

 private:
  // Scatters the values into their places (complement_only: into the Schur complement only).
  void assemble(const double* values, bool complement_only);
  void zero_envelope();  // zeroes what the Cholesky path reads of the Schur complement
  // Task t of groups() + 1: inverts the blocks of group t's components (the last task: the
  // components coupled to no kept index) and forms the group's product U B⁻¹ Uᵀ.
  void factorise_task(int t, int worker);
  void add_products();                            // S −= U B⁻¹ Uᵀ, group by group in order
  void solve_batch(double* rhs, int k, long ld);  // k ≤ kBatch right sides
  // y = B⁻¹ b per component of task t, then the group's U y.
  void forward_task(int t, int worker, const double* rhs, int k, long ld);
  // The group's t = Uᵀ x_R, then x_E = B⁻¹ (b_E − t) per component of task t.
  void back_task(int t, int worker, double* rhs, int k, long ld);
  void solve_complement(double* x, int k);
  double* scratch(int worker) { return scratch_.data() + worker * scratch_stride_; }
  bool factorise_cholesky();
  Status factorise_bunch_kaufman();
  // x := B⁻¹ x for component c's members (the solves take an unfactored 2×2 in registers).
  void solve_block(int c, double* x) const;
  void order_primal(std::vector<std::pair<int, int>>& links, const std::vector<int>& rows,
                    const std::vector<int>& cols);
  int tile_size(int t) const;
  double* tile_at(int i, int j);
  bool tiled_cholesky();
  void tiled_right_solve(double* y, int m);
  void tiled_forward(double* x, int k);
  void tiled_backward(double* x, int k);

  std::unique_ptr<detail::ThreadPool> pool_;
  int dimension_ = 0, primal_ = 0, kept_ = 0, negative_ = 0, tile_ = 64;
  std::vector<int> first_tile_;  // per tile row of the primal block: its first nonzero tile
  // The last factorisation: Cholesky of the variables' block and of the negated complement of the
  // lone multipliers (else Bunch–Kaufman of the whole).
  bool cholesky_ = false;
  std::vector<int> position_;    // per index: its position in the kept block, or −1
  std::vector<int> kept_index_;  // per kept position: the index
  // Components: members [member_offset_[c], member_offset_[c+1]) of member_, their blocks
  // (b×b, column-major) at block_offset_[c] of block_, their inverses in inverse_ and, for
  // blocks larger than 2×2 that pivot on their diagonal, the LDLᵀ factors in factor_ with the
  // pivot order in order_ (factored_[c]): the solves use those, more accurate than the inverse
  // when the barrier terms of one block lie orders of magnitude apart.
  std::vector<int> member_offset_, member_, block_offset_, order_;
  std::vector<double> block_, inverse_, factor_;
  std::vector<char> factored_, coupled_;  // coupled_: per member slot, coupled to a kept index
  // Groups: the components coupled to the same kept positions neighbour_[neighbour_offset_[g],
  // …) (ascending). Column j of a group is one member coupled to them, column_member_[
  // column_offset_[g] + j] (its slot in member_); the couplings, neighbours × columns,
  // column-major, at coupling_offset_[g] of coupling_.
  std::vector<int> neighbour_offset_, neighbour_, column_offset_, column_member_;
  std::vector<long> coupling_offset_;
  std::vector<double> coupling_;
  std::vector<int> member_component_;  // per member slot: its component
  // Per task (a group, then the uncoupled components): its components task_component_[
  // task_component_offset_[t], …), and what the last factorisation found in them.
  std::vector<int> task_component_offset_, task_component_, task_negative_;
  std::vector<char> task_singular_;
  // Per group: its product U B⁻¹ Uᵀ (rows × rows) at product_offset_[g] of products_, its U y of
  // the current batch of k at gathered_offset_[g]·k of gathered_ (group_nonzero_[g]: y ≠ 0).
  std::vector<long> product_offset_;
  std::vector<int> gathered_offset_;
  std::vector<double> products_, gathered_;
  std::vector<char> group_nonzero_;
  // Where each triplet's value goes: into schur_ (dense, column-major lower triangle), block_ or
  // coupling_ (kind & 3: 0, 1, 2), a second place for off-diagonal block entries; the first
  // value into a place of block_ or coupling_ is assigned (kind & 4 for target_, & 8 for
  // second_), the others added, so those two need no zeroing.
  std::vector<unsigned char> kind_;
  std::vector<long> target_, second_;
  // Per column j of the primal block, the rows of its envelope's tiles: [j, column_end_[j]).
  std::vector<int> column_end_;
  // kept_rhs_: the kept positions' right sides of a batch (kept × kBatch).
  std::vector<double> schur_, work_, kept_rhs_, scratch_;
  // Per worker, scratch_stride_ doubles: the widest group's V (factorising), or a batch's y or
  // Uᵀ x_R over a group's columns and its x_R (solving).
  long scratch_stride_ = 0;
  int widest_columns_ = 0, tallest_ = 0;
  double* batch_rhs_ = nullptr;  // the batch being solved, for the tasks
  int batch_k_ = 1;
  long batch_ld_ = 0;
  std::vector<int> pivots_;
};

}  // namespace mcpc::planner::kkt
