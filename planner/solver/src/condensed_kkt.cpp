#include "mcpc/planner/condensed_kkt.hpp"

#include "mcpc/planner/thread_pool.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <numeric>
#include <stdexcept>
#include <string>
#include <utility>

extern "C" {
void dpotrf_(const char* uplo, const int* n, double* a, const int* lda, int* info);
void dpotrs_(const char* uplo, const int* n, const int* nrhs, const double* a, const int* lda,
             double* b, const int* ldb, int* info);
void dsytrf_(const char* uplo, const int* n, double* a, const int* lda, int* ipiv, double* work,
             const int* lwork, int* info);
void dgemm_(const char* ta, const char* tb, const int* m, const int* n, const int* k,
            const double* alpha, const double* a, const int* lda, const double* b, const int* ldb,
            const double* beta, double* c, const int* ldc);
void dgemv_(const char* t, const int* m, const int* n, const double* alpha, const double* a,
            const int* lda, const double* x, const int* incx, const double* beta, double* y,
            const int* incy);
void dtrsm_(const char* side, const char* uplo, const char* ta, const char* diag, const int* m,
            const int* n, const double* alpha, const double* a, const int* lda, double* b,
            const int* ldb);
void dtrsv_(const char* uplo, const char* ta, const char* diag, const int* n, const double* a,
            const int* lda, double* x, const int* incx);
void dsyrk_(const char* uplo, const char* t, const int* n, const int* k, const double* alpha,
            const double* a, const int* lda, const double* beta, double* c, const int* ldc);
void dsytrs_(const char* uplo, const int* n, const int* nrhs, const double* a, const int* lda,
             const int* ipiv, double* b, const int* ldb, int* info);
}

namespace mcpc::planner::kkt {
namespace {

constexpr int kMaxBlock = 8;
constexpr int kBatch = 16;  // right sides solved together (more are taken in batches)

int find_root(std::vector<int>& parent, int i) {
  while (parent[i] != i) {
    parent[i] = parent[parent[i]];
    i = parent[i];
  }
  return i;
}

// The inverse (column-major, into `inverse`) and the number of negative eigenvalues of a small
// symmetric block; false when it is singular.
//
// A 2×2 block in closed form: IPOPT's [Σs, −1; −1, −δ] has det = −(Σs δ + 1), without
// cancellation. Larger blocks (the restoration phase's: a multiplier with its slack and its p, n
// relaxations, each coupled only to the multiplier, diagonals from 1e-8 to 1e12) by LDLᵀ whose
// pivots are the members not coupled to the kept indices first, leaves first among them (fewest
// couplings left, then the largest diagonal): the slack and the relaxations, then the multiplier,
// whose pivot −δ − Σ 1/Σ sums terms of one sign, so the solves are accurate entry by entry however
// far apart the diagonals are. A pivot too small against its column is left to the eigenvalues (a
// 2×2 pivot would be needed).
bool invert_block(const double* block, int b, const char* coupled, double* inverse, double* factor,
                  int* pivot_order, bool& factored, int& negative) {
  factored = false;
  if (b == 2) {
    const double a = block[0], c = block[1], d = block[3];
    const double det = a * d - c * c;
    if (!(std::abs(det) > 0.0) || !std::isfinite(det)) return false;
    inverse[0] = d / det;
    inverse[1] = inverse[2] = -c / det;
    inverse[3] = a / det;
    negative = det < 0.0 ? 1 : (a < 0.0 ? 2 : 0);
    return true;
  }
  using Small = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxBlock, kMaxBlock>;
  const Small m = Eigen::Map<const Eigen::MatrixXd>(block, b, b);
  // LDLᵀ with diagonal pivoting, in place: after step k, column k below the pivot holds L.
  Small f = m;
  int order[kMaxBlock];
  for (int k = 0; k < b; ++k) order[k] = k;
  bool pivoted = true;
  for (int k = 0; k < b && pivoted; ++k) {
    // The pivot: a member not coupled to the kept indices before one that is, then the fewest
    // couplings left (a leaf of the block), then the largest diagonal.
    int best = -1, best_rank = 2 * kMaxBlock + 2;
    for (int i = k; i < b; ++i) {
      int rank = coupled[order[i]] ? kMaxBlock + 1 : 0;
      for (int j = k; j < b; ++j) rank += j != i && f(i, j) != 0.0;
      if (f(i, i) != 0.0 && (rank < best_rank ||
                             (rank == best_rank && std::abs(f(i, i)) > std::abs(f(best, best))))) {
        best = i;
        best_rank = rank;
      }
    }
    if (best < 0) {
      pivoted = false;
      break;
    }
    if (best != k) {
      f.row(k).swap(f.row(best));
      f.col(k).swap(f.col(best));
      std::swap(order[k], order[best]);
    }
    const double d = f(k, k);
    double column = 0.0;
    for (int i = k + 1; i < b; ++i) column = std::max(column, std::abs(f(i, k)));
    if (!std::isfinite(d) || !(std::abs(d) > 1e-12 * column) || d == 0.0) {
      pivoted = false;
      break;
    }
    for (int i = k + 1; i < b; ++i) f(i, k) /= d;
    for (int j = k + 1; j < b; ++j)  // both triangles: the next pivot's swaps need them
      for (int i = k + 1; i < b; ++i) f(i, j) -= f(i, k) * f(j, k) * d;
    for (int j = k + 1; j < b; ++j) f(k, j) = f(j, k);
  }
  if (pivoted) {
    factored = true;
    Eigen::Map<Eigen::MatrixXd>(factor, b, b) = f;
    std::copy(order, order + b, pivot_order);
    negative = 0;
    for (int k = 0; k < b; ++k)
      if (f(k, k) < 0.0) ++negative;
    // B⁻¹ = Pᵀ L⁻ᵀ D⁻¹ L⁻¹ P, column by column.
    Eigen::Map<Eigen::MatrixXd> out(inverse, b, b);
    for (int col = 0; col < b; ++col) {
      double x[kMaxBlock];
      for (int k = 0; k < b; ++k) x[k] = order[k] == col ? 1.0 : 0.0;
      for (int k = 0; k < b; ++k)
        for (int i = k + 1; i < b; ++i) x[i] -= f(i, k) * x[k];
      for (int k = 0; k < b; ++k) x[k] /= f(k, k);
      for (int k = b - 1; k >= 0; --k)
        for (int i = k + 1; i < b; ++i) x[k] -= f(i, k) * x[i];
      for (int k = 0; k < b; ++k) out(order[k], col) = x[k];
    }
    return true;
  }
  Eigen::SelfAdjointEigenSolver<Small> eigen(m);
  if (eigen.info() != Eigen::Success) return false;
  const auto& lambda = eigen.eigenvalues();
  const double largest = lambda.cwiseAbs().maxCoeff();
  negative = 0;
  for (int k = 0; k < b; ++k) {
    if (!(std::abs(lambda(k)) > 1e-14 * largest)) return false;
    if (lambda(k) < 0.0) ++negative;
  }
  const Small inv =
      eigen.eigenvectors() * lambda.cwiseInverse().asDiagonal() * eigen.eigenvectors().transpose();
  Eigen::Map<Eigen::MatrixXd>(inverse, b, b) = inv;
  return true;
}

// x := B⁻¹ x with invert_block's factors (P B Pᵀ = L D Lᵀ, L below the diagonal of `factor`).
void solve_factored(const double* factor, const int* order, int b, double* x) {
  double y[kMaxBlock];
  for (int k = 0; k < b; ++k) y[k] = x[order[k]];
  for (int k = 0; k < b; ++k)
    for (int i = k + 1; i < b; ++i) y[i] -= factor[i + k * b] * y[k];
  for (int k = 0; k < b; ++k) y[k] /= factor[k + k * b];
  for (int k = b - 1; k >= 0; --k)
    for (int i = k + 1; i < b; ++i) y[k] -= factor[i + k * b] * y[i];
  for (int k = 0; k < b; ++k) x[order[k]] = y[k];
}

}  // namespace

inline void CondensedSystem::solve_block(int c, double* x) const {
  const int b = member_offset_[c + 1] - member_offset_[c];
  if (factored_[c]) {
    solve_factored(factor_.data() + block_offset_[c], order_.data() + member_offset_[c], b, x);
    return;
  }
  const double* inv = inverse_.data() + block_offset_[c];
  double y[kMaxBlock];
  for (int p = 0; p < b; ++p) {
    double sum = 0.0;
    for (int q = 0; q < b; ++q) sum += inv[p + q * b] * x[q];
    y[p] = sum;
  }
  std::copy(y, y + b, x);
}

CondensedSystem::CondensedSystem(int threads)
    : pool_(std::make_unique<detail::ThreadPool>(threads)) {}

CondensedSystem::~CondensedSystem() = default;

// The primal block's order: the indices coupled to others far from them (a phase's duration, a
// placement held over several phases: reach more than twice the median) move to its end, the
// rest keep their order, so the Schur complement is a narrow envelope with a dense border.
void CondensedSystem::order_primal(std::vector<std::pair<int, int>>& links,
                                   const std::vector<int>& rows, const std::vector<int>& cols) {
  const int p = primal_;
  std::vector<int> reach(p, 0);
  for (std::size_t k = 0; k < links.size();) {
    std::size_t end = k;
    int low = p, high = -1;
    for (; end < links.size() && links[end].first == links[k].first; ++end)
      if (links[end].second < p) {
        low = std::min(low, links[end].second);
        high = std::max(high, links[end].second);
      }
    for (std::size_t e = k; e < end; ++e)
      if (const int a = links[e].second; a < p) reach[a] = std::max({reach[a], a - low, high - a});
    k = end;
  }
  for (std::size_t k = 0; k < rows.size(); ++k)
    if (rows[k] < p && cols[k] < p) {
      const int d = std::abs(rows[k] - cols[k]);
      reach[rows[k]] = std::max(reach[rows[k]], d);
      reach[cols[k]] = std::max(reach[cols[k]], d);
    }
  std::vector<int> sorted(reach);
  std::nth_element(sorted.begin(), sorted.begin() + p / 2, sorted.end());
  const int limit = std::max(2 * (p > 0 ? sorted[p / 2] : 0), tile_);
  std::vector<int> order;
  for (int a = 0; a < p; ++a)
    if (reach[a] <= limit) order.push_back(a);
  for (int a = 0; a < p; ++a)
    if (reach[a] > limit) order.push_back(a);
  for (int pos = 0; pos < p; ++pos) {
    position_[order[pos]] = pos;
    kept_index_[pos] = order[pos];
  }
  for (auto& link : links)
    if (link.second < p) link.second = position_[link.second];
  std::sort(links.begin(), links.end());
}

CondensedSystem::Status CondensedSystem::analyse(int dimension, int primal,
                                                 const std::vector<int>& rows,
                                                 const std::vector<int>& cols, int max_block,
                                                 int tile) {
  const std::size_t nz = rows.size();
  if (cols.size() != nz || primal < 0 || primal > dimension || max_block > kMaxBlock || tile < 1)
    return Status::unsupported;
  tile_ = tile;
  for (std::size_t k = 0; k < nz; ++k)
    if (rows[k] < 0 || rows[k] >= dimension || cols[k] < 0 || cols[k] >= dimension)
      return Status::unsupported;
  dimension_ = dimension;
  // Components of the indices past the primal block, joined by their entries among themselves.
  std::vector<int> parent(dimension);
  std::iota(parent.begin(), parent.end(), 0);
  for (std::size_t k = 0; k < nz; ++k) {
    const int i = rows[k], j = cols[k];
    if (i == j || i < primal || j < primal) continue;
    const int ri = find_root(parent, i), rj = find_root(parent, j);
    if (ri != rj) parent[std::max(ri, rj)] = std::min(ri, rj);
  }
  std::vector<int> size(dimension, 0);
  for (int i = primal; i < dimension; ++i) ++size[find_root(parent, i)];
  // Kept: the primal block, then the lone indices (a multiplier of an equality row).
  position_.assign(dimension, -1);
  kept_index_.clear();
  for (int i = 0; i < primal; ++i) {
    position_[i] = i;
    kept_index_.push_back(i);
  }
  primal_ = primal;
  for (int i = primal; i < dimension; ++i)
    if (size[find_root(parent, i)] == 1) {
      position_[i] = static_cast<int>(kept_index_.size());
      kept_index_.push_back(i);
    }
  kept_ = static_cast<int>(kept_index_.size());
  // Eliminated components, numbered by their smallest index.
  std::vector<int> component(dimension, -1), local(dimension, -1);
  member_offset_.assign(1, 0);
  member_.clear();
  for (int i = primal; i < dimension; ++i) {
    const int root = find_root(parent, i);
    if (size[root] == 1) continue;
    if (size[root] > max_block) return Status::unsupported;
    if (component[root] < 0) {
      component[root] = static_cast<int>(member_offset_.size()) - 1;
      member_offset_.push_back(member_offset_.back());
    }
    component[i] = component[root];
  }
  const int count = static_cast<int>(member_offset_.size()) - 1;
  std::vector<int> members_of(count, 0);
  for (int i = primal; i < dimension; ++i)
    if (component[i] >= 0) ++members_of[component[i]];
  for (int c = 0; c < count; ++c) member_offset_[c + 1] = member_offset_[c] + members_of[c];
  member_.assign(member_offset_.back(), 0);
  std::fill(members_of.begin(), members_of.end(), 0);
  for (int i = primal; i < dimension; ++i)
    if (const int c = component[i]; c >= 0) {
      local[i] = members_of[c]++;
      member_[member_offset_[c] + local[i]] = i;
    }
  block_offset_.assign(count + 1, 0);
  for (int c = 0; c < count; ++c) {
    const int b = member_offset_[c + 1] - member_offset_[c];
    block_offset_[c + 1] = block_offset_[c] + b * b;
  }
  member_component_.assign(member_.size(), 0);
  for (int c = 0; c < count; ++c)
    for (int k = member_offset_[c]; k < member_offset_[c + 1]; ++k) member_component_[k] = c;
  // Each component's kept neighbours (ascending) and its members coupled to them.
  std::vector<std::pair<int, int>> links;  // (component, kept position)
  std::vector<char> coupled(member_.size(), 0);
  for (std::size_t k = 0; k < nz; ++k)
    for (const auto& [e, r] : {std::pair{rows[k], cols[k]}, std::pair{cols[k], rows[k]}})
      if (component[e] >= 0 && position_[r] >= 0) {
        links.emplace_back(component[e], position_[r]);
        coupled[member_offset_[component[e]] + local[e]] = 1;
      }
  std::sort(links.begin(), links.end());
  links.erase(std::unique(links.begin(), links.end()), links.end());
  coupled_ = coupled;
  order_primal(links, rows, cols);
  // Groups of components with the same neighbours.
  std::map<std::vector<int>, int> group_of;
  std::vector<std::vector<int>> group_columns;
  std::vector<int> component_group(count, -1);
  for (std::size_t k = 0; k < links.size();) {
    const int c = links[k].first;
    std::vector<int> neighbours;
    for (; k < links.size() && links[k].first == c; ++k) neighbours.push_back(links[k].second);
    const auto [it, added] = group_of.emplace(std::move(neighbours), group_of.size());
    if (added) group_columns.emplace_back();
    component_group[c] = it->second;
    for (int m = member_offset_[c]; m < member_offset_[c + 1]; ++m)
      if (coupled[m]) group_columns[it->second].push_back(m);
  }
  const int group_count = static_cast<int>(group_of.size());
  std::vector<const std::vector<int>*> group_neighbours(group_count);
  for (const auto& [neighbours, g] : group_of) group_neighbours[g] = &neighbours;
  neighbour_offset_.assign(group_count + 1, 0);
  column_offset_.assign(group_count + 1, 0);
  coupling_offset_.assign(group_count + 1, 0);
  neighbour_.clear();
  column_member_.clear();
  std::vector<int> column_of(member_.size(), -1);  // per member slot: its column in its group
  std::size_t widest = 0, tallest = 0;
  for (int g = 0; g < group_count; ++g) {
    const std::vector<int>& neighbours = *group_neighbours[g];
    neighbour_.insert(neighbour_.end(), neighbours.begin(), neighbours.end());
    for (std::size_t j = 0; j < group_columns[g].size(); ++j)
      column_of[group_columns[g][j]] = static_cast<int>(j);
    column_member_.insert(column_member_.end(), group_columns[g].begin(), group_columns[g].end());
    const std::size_t rows_g = neighbours.size(), cols_g = group_columns[g].size();
    neighbour_offset_[g + 1] = static_cast<int>(neighbour_.size());
    column_offset_[g + 1] = static_cast<int>(column_member_.size());
    coupling_offset_[g + 1] = coupling_offset_[g] + static_cast<long>(rows_g * cols_g);
    widest = std::max(widest, rows_g * cols_g);
    tallest = std::max(tallest, rows_g);
  }
  // The tasks: each group's components, then those coupled to no kept index.
  const int tasks = group_count + 1;
  task_component_offset_.assign(tasks + 1, 0);
  for (int c = 0; c < count; ++c)
    ++task_component_offset_[(component_group[c] < 0 ? group_count : component_group[c]) + 1];
  std::partial_sum(task_component_offset_.begin(), task_component_offset_.end(),
                   task_component_offset_.begin());
  task_component_.assign(count, 0);
  {
    std::vector<int> next(task_component_offset_.begin(), task_component_offset_.end() - 1);
    for (int c = 0; c < count; ++c)
      task_component_[next[component_group[c] < 0 ? group_count : component_group[c]]++] = c;
  }
  task_negative_.assign(tasks, 0);
  task_singular_.assign(tasks, 0);
  product_offset_.assign(group_count + 1, 0);
  gathered_offset_.assign(group_count + 1, 0);
  widest_columns_ = 0;
  for (int g = 0; g < group_count; ++g) {
    const long rows_g = neighbour_offset_[g + 1] - neighbour_offset_[g];
    product_offset_[g + 1] = product_offset_[g] + rows_g * rows_g;
    gathered_offset_[g + 1] = gathered_offset_[g] + static_cast<int>(rows_g);
    widest_columns_ = std::max(widest_columns_, column_offset_[g + 1] - column_offset_[g]);
  }
  tallest_ = static_cast<int>(tallest);
  // Where each triplet's value goes.
  kind_.resize(nz);
  target_.resize(nz);
  second_.assign(nz, -1);
  const long kept = kept_;
  for (std::size_t k = 0; k < nz; ++k) {
    const int i = rows[k], j = cols[k];
    if (position_[i] >= 0 && position_[j] >= 0) {
      const long hi = std::max(position_[i], position_[j]),
                 lo = std::min(position_[i], position_[j]);
      kind_[k] = 0;
      target_[k] = hi + lo * kept;
    } else if (position_[i] < 0 && position_[j] < 0) {
      const int c = component[i];
      const int b = member_offset_[c + 1] - member_offset_[c];
      kind_[k] = 1;
      target_[k] = block_offset_[c] + local[i] + local[j] * b;
      if (i != j) second_[k] = block_offset_[c] + local[j] + local[i] * b;
    } else {
      const int e = position_[i] < 0 ? i : j, r = position_[i] < 0 ? j : i;
      const int g = component_group[component[e]];
      const int* first = neighbour_.data() + neighbour_offset_[g];
      const int* last = neighbour_.data() + neighbour_offset_[g + 1];
      const long row = std::lower_bound(first, last, position_[r]) - first;
      const long column = column_of[member_offset_[component[e]] + local[e]];
      kind_[k] = 2;
      target_[k] = coupling_offset_[g] + row + column * (last - first);
    }
  }
  // The first value into each place of block_ and coupling_ is assigned.
  {
    std::vector<char> in_block(block_offset_.back(), 0), in_coupling(coupling_offset_.back(), 0);
    for (std::size_t k = 0; k < nz; ++k) {
      if (kind_[k] == 0) continue;
      std::vector<char>& written = kind_[k] == 1 ? in_block : in_coupling;
      if (!written[target_[k]]) {
        written[target_[k]] = 1;
        kind_[k] |= 4;
      }
      if (second_[k] >= 0 && !written[second_[k]]) {
        written[second_[k]] = 1;
        kind_[k] |= 8;
      }
    }
  }
  // The primal block's envelope (the first column of each row), by tiles: fill stays inside.
  std::vector<int> lowest(primal, 0);
  for (int a = 0; a < primal; ++a) lowest[a] = a;
  for (int g = 0; g < group_count; ++g) {
    const int* first = neighbour_.data() + neighbour_offset_[g];
    const int* last = neighbour_.data() + neighbour_offset_[g + 1];
    for (const int* a = first; a != last && *a < primal; ++a)
      lowest[*a] = std::min(lowest[*a], *first);
  }
  for (std::size_t k = 0; k < nz; ++k) {
    const int a = position_[rows[k]], b = position_[cols[k]];
    if (a >= 0 && b >= 0 && a < primal && b < primal)
      lowest[std::max(a, b)] = std::min(lowest[std::max(a, b)], std::min(a, b));
  }
  const int tiles = (primal + tile_ - 1) / tile_;
  first_tile_.assign(tiles, 0);
  for (int t = 0; t < tiles; ++t) {
    int low = t * tile_;
    for (int a = t * tile_; a < std::min(primal, (t + 1) * tile_); ++a)
      low = std::min(low, lowest[a]);
    first_tile_[t] = low / tile_;
  }
  // What the Cholesky path reads of each primal column: from the diagonal to the end of the last
  // tile whose envelope reaches the column's tile (the border rows are zeroed apart).
  column_end_.assign(primal, 0);
  for (int j = 0; j < primal; ++j) {
    int last = j / tile_;
    for (int t = j / tile_; t < tiles; ++t)
      if (first_tile_[t] <= j / tile_) last = t;
    column_end_[j] = std::min(primal, (last + 1) * tile_);
  }
  block_.assign(block_offset_.back(), 0.0);
  inverse_.assign(block_offset_.back(), 0.0);
  factor_.assign(block_offset_.back(), 0.0);
  order_.assign(member_.size(), 0);
  factored_.assign(count, 0);
  coupling_.assign(coupling_offset_.back(), 0.0);
  schur_.assign(static_cast<std::size_t>(kept_) * kept_, 0.0);
  kept_rhs_.assign(static_cast<std::size_t>(kept_) * kBatch, 0.0);
  products_.assign(product_offset_.back(), 0.0);
  gathered_.assign(static_cast<std::size_t>(gathered_offset_.back()) * kBatch, 0.0);
  group_nonzero_.assign(group_count, 0);
  scratch_stride_ =
      std::max<long>(static_cast<long>(widest), (2L * widest_columns_ + tallest_) * kBatch) + 1;
  scratch_.assign(static_cast<std::size_t>(scratch_stride_) * pool_->size(), 0.0);
  pivots_.assign(kept_, 0);
  // Bunch–Kaufman's workspace, as LAPACK asks for it.
  int lwork = -1, info = 0;
  double query = 0.0;
  const int n = std::max(kept_, 1);
  dsytrf_("L", &n, schur_.data(), &n, pivots_.data(), &query, &lwork, &info);
  work_.assign(std::max<std::size_t>(static_cast<std::size_t>(query), kept_ + 1), 0.0);
  return Status::ok;
}

void CondensedSystem::assemble(const double* values, bool complement_only) {
  if (complement_only)
    std::fill(schur_.begin(), schur_.end(), 0.0);  // Bunch–Kaufman reads the whole triangle
  else
    zero_envelope();
  const std::size_t nz = kind_.size();
  for (std::size_t k = 0; k < nz; ++k) {
    const unsigned char kind = kind_[k];
    const double value = values[k];
    if ((kind & 3) == 0) {
      schur_[target_[k]] += value;
      continue;
    }
    if (complement_only) continue;
    double* into = (kind & 3) == 1 ? block_.data() : coupling_.data();
    into[target_[k]] = (kind & 4) ? value : into[target_[k]] + value;
    if (second_[k] >= 0) into[second_[k]] = (kind & 8) ? value : into[second_[k]] + value;
  }
}

void CondensedSystem::zero_envelope() {
  const long n = kept_;
  const int p = primal_;
  for (int j = 0; j < p; ++j) {
    double* column = schur_.data() + j * n;
    if (column_end_[j] == p) {
      std::fill(column + j, column + n, 0.0);
    } else {
      std::fill(column + j, column + column_end_[j], 0.0);
      std::fill(column + p, column + n, 0.0);
    }
  }
  for (long j = p; j < n; ++j)
    std::fill(schur_.data() + j * n + j, schur_.data() + (j + 1) * n, 0.0);
}

void CondensedSystem::factorise_task(int t, int worker) {
  int negative_sum = 0;
  bool singular = false;
  for (int k = task_component_offset_[t]; k < task_component_offset_[t + 1]; ++k) {
    const int c = task_component_[k];
    const int b = member_offset_[c + 1] - member_offset_[c];
    int negative = 0;
    bool factored = false;
    if (!invert_block(block_.data() + block_offset_[c], b, coupled_.data() + member_offset_[c],
                      inverse_.data() + block_offset_[c], factor_.data() + block_offset_[c],
                      order_.data() + member_offset_[c], factored, negative)) {
      singular = true;
      continue;
    }
    factored_[c] = factored;
    negative_sum += negative;
  }
  task_negative_[t] = negative_sum;
  task_singular_[t] = singular;
  if (singular || t == groups()) return;
  // The group's U B⁻¹ Uᵀ: V = U (−B⁻¹) over the coupled members, P = V Uᵀ.
  const int rows_g = neighbour_offset_[t + 1] - neighbour_offset_[t];
  const int cols_g = column_offset_[t + 1] - column_offset_[t];
  const int* columns = column_member_.data() + column_offset_[t];
  const double* u = coupling_.data() + coupling_offset_[t];
  double* v = scratch(worker);
  for (int j = 0; j < cols_g; ++j) {
    const int c = member_component_[columns[j]];
    const int b = member_offset_[c + 1] - member_offset_[c];
    const int p = columns[j] - member_offset_[c];
    const double* inv = inverse_.data() + block_offset_[c];
    double* vj = v + static_cast<long>(j) * rows_g;
    std::fill(vj, vj + rows_g, 0.0);
    // The component's coupled members are consecutive columns of the group.
    for (int i = j; i >= 0 && member_component_[columns[i]] == c; --i) {
      const double w = -inv[(columns[i] - member_offset_[c]) + p * b];
      const double* ui = u + static_cast<long>(i) * rows_g;
      for (int a = 0; a < rows_g; ++a) vj[a] += w * ui[a];
    }
    for (int i = j + 1; i < cols_g && member_component_[columns[i]] == c; ++i) {
      const double w = -inv[(columns[i] - member_offset_[c]) + p * b];
      const double* ui = u + static_cast<long>(i) * rows_g;
      for (int a = 0; a < rows_g; ++a) vj[a] += w * ui[a];
    }
  }
  const double one = 1.0, zero = 0.0;
  dgemm_("N", "T", &rows_g, &rows_g, &cols_g, &one, v, &rows_g, u, &rows_g, &zero,
         products_.data() + product_offset_[t], &rows_g);
}

void CondensedSystem::add_products() {
  const long kept = kept_;
  for (int g = 0; g < groups(); ++g) {
    const int rows_g = neighbour_offset_[g + 1] - neighbour_offset_[g];
    const int* nb = neighbour_.data() + neighbour_offset_[g];
    const double* product = products_.data() + product_offset_[g];
    for (int j = 0; j < rows_g; ++j) {
      double* column = schur_.data() + nb[j] * kept;
      const double* pj = product + static_cast<long>(j) * rows_g;
      for (int a = j; a < rows_g; ++a) column[nb[a]] += pj[a];
    }
  }
}

CondensedSystem::Status CondensedSystem::factorise(const double* values) {
  assemble(values, false);
  const int tasks = groups() + 1;
  pool_->run(tasks, [this](int t, int worker) { factorise_task(t, worker); });
  negative_ = 0;
  for (int t = 0; t < tasks; ++t) {
    if (task_singular_[t]) return Status::singular;
    negative_ += task_negative_[t];
  }
  add_products();
  cholesky_ = kept_ == 0 || factorise_cholesky();
  if (cholesky_) return Status::ok;
  // Otherwise the inertia from Bunch–Kaufman on the complement formed again (the Cholesky
  // overwrote it; the components' blocks, couplings and the groups' products stand).
  assemble(values, true);
  add_products();
  return factorise_bunch_kaufman();
}

// The inertia IPOPT wants, when it is there: the variables' block A positive definite and the
// lone multipliers' complement T = C − B A⁻¹ Bᵀ negative definite. Counts T's negatives.
bool CondensedSystem::factorise_cholesky() {
  const int n = kept_, p = primal_, m = n - p;
  const double one = 1.0, minus_one = -1.0;
  if (!tiled_cholesky()) return false;
  int info = 0;
  if (m > 0) {
    double* c = schur_.data() + p + static_cast<long>(p) * n;
    tiled_right_solve(schur_.data() + p, m);                                   // B L⁻ᵀ
    dsyrk_("L", "N", &m, &p, &one, schur_.data() + p, &n, &minus_one, c, &n);  // −T
    dpotrf_("L", &m, c, &n, &info);
  }
  if (info != 0) return false;
  negative_ += m;
  return true;
}

CondensedSystem::Status CondensedSystem::factorise_bunch_kaufman() {
  const long kept = kept_;
  const int n = kept_, lwork = static_cast<int>(work_.size());
  int info = 0;
  dsytrf_("L", &n, schur_.data(), &n, pivots_.data(), work_.data(), &lwork, &info);
  if (info != 0) return Status::singular;
  // The inertia of D: a 1×1 pivot counts by its sign, a 2×2 block by its determinant.
  for (int k = 0; k < n;) {
    const double a = schur_[k + k * kept];
    if (pivots_[k] > 0) {
      if (a < 0.0) ++negative_;
      k += 1;
    } else {
      const double b = schur_[k + 1 + k * kept], d = schur_[k + 1 + (k + 1) * kept];
      const double det = a * d - b * b;
      negative_ += det < 0.0 ? 1 : (a + d < 0.0 ? 2 : 0);
      k += 2;
    }
  }
  return Status::ok;
}

// Tile t's size, and the start of tile (i, j) of the primal block in schur_.
int CondensedSystem::tile_size(int t) const {
  return std::min(tile_, primal_ - t * tile_);
}
double* CondensedSystem::tile_at(int i, int j) {
  return schur_.data() + i * tile_ + static_cast<long>(j) * tile_ * kept_;
}

// The primal block's Cholesky factor by tiles of tile_ indices, in place (lower triangle):
// tile (I, J) is zero unless J ≥ first_tile_[I], and the factor keeps that envelope.
bool CondensedSystem::tiled_cholesky() {
  const int n = kept_, tiles = static_cast<int>(first_tile_.size());
  const double one = 1.0, minus_one = -1.0;
  for (int k = 0; k < tiles; ++k) {
    const int sk = tile_size(k);
    int info = 0;
    dpotrf_("L", &sk, tile_at(k, k), &n, &info);
    if (info != 0) return false;
    for (int i = k + 1; i < tiles; ++i)
      if (first_tile_[i] <= k) {
        const int si = tile_size(i);
        dtrsm_("R", "L", "T", "N", &si, &sk, &one, tile_at(k, k), &n, tile_at(i, k), &n);
      }
    for (int j = k + 1; j < tiles; ++j) {
      if (first_tile_[j] > k) continue;
      const int sj = tile_size(j);
      dsyrk_("L", "N", &sj, &sk, &minus_one, tile_at(j, k), &n, &one, tile_at(j, j), &n);
      for (int i = j + 1; i < tiles; ++i)
        if (first_tile_[i] <= k) {
          const int si = tile_size(i);
          dgemm_("N", "T", &si, &sj, &sk, &minus_one, tile_at(i, k), &n, tile_at(j, k), &n, &one,
                 tile_at(i, j), &n);
        }
    }
  }
  return true;
}

// Y := Y L⁻ᵀ for the m rows at y (leading dimension kept_), tile by tile.
void CondensedSystem::tiled_right_solve(double* y, int m) {
  const int n = kept_, tiles = static_cast<int>(first_tile_.size());
  const double one = 1.0, minus_one = -1.0;
  for (int k = 0; k < tiles; ++k) {
    const int sk = tile_size(k);
    double* yk = y + static_cast<long>(k) * tile_ * n;
    dtrsm_("R", "L", "T", "N", &m, &sk, &one, tile_at(k, k), &n, yk, &n);
    for (int i = k + 1; i < tiles; ++i)
      if (first_tile_[i] <= k) {
        const int si = tile_size(i);
        dgemm_("N", "T", &m, &si, &sk, &minus_one, yk, &n, tile_at(i, k), &n, &one,
               y + static_cast<long>(i) * tile_ * n, &n);
      }
  }
}

// X := L⁻¹ X and X := L⁻ᵀ X over the primal block for k right sides (leading dimension
// kept_), tile by tile.
void CondensedSystem::tiled_forward(double* x, int k) {
  const int n = kept_, tiles = static_cast<int>(first_tile_.size()), one_i = 1;
  const double one = 1.0, minus_one = -1.0;
  for (int t = 0; t < tiles; ++t) {
    const int st = tile_size(t);
    double* xt = x + t * tile_;
    if (k == 1)
      dtrsv_("L", "N", "N", &st, tile_at(t, t), &n, xt, &one_i);
    else
      dtrsm_("L", "L", "N", "N", &st, &k, &one, tile_at(t, t), &n, xt, &n);
    for (int i = t + 1; i < tiles; ++i)
      if (first_tile_[i] <= t) {
        const int si = tile_size(i);
        if (k == 1)
          dgemv_("N", &si, &st, &minus_one, tile_at(i, t), &n, xt, &one_i, &one, x + i * tile_,
                 &one_i);
        else
          dgemm_("N", "N", &si, &k, &st, &minus_one, tile_at(i, t), &n, xt, &n, &one, x + i * tile_,
                 &n);
      }
  }
}

void CondensedSystem::tiled_backward(double* x, int k) {
  const int n = kept_, tiles = static_cast<int>(first_tile_.size()), one_i = 1;
  const double one = 1.0, minus_one = -1.0;
  for (int t = tiles - 1; t >= 0; --t) {
    const int st = tile_size(t);
    double* xt = x + t * tile_;
    for (int i = t + 1; i < tiles; ++i)
      if (first_tile_[i] <= t) {
        const int si = tile_size(i);
        if (k == 1)
          dgemv_("T", &si, &st, &minus_one, tile_at(i, t), &n, x + i * tile_, &one_i, &one, xt,
                 &one_i);
        else
          dgemm_("T", "N", &st, &k, &si, &minus_one, tile_at(i, t), &n, x + i * tile_, &n, &one, xt,
                 &n);
      }
    if (k == 1)
      dtrsv_("L", "T", "N", &st, tile_at(t, t), &n, xt, &one_i);
    else
      dtrsm_("L", "L", "T", "N", &st, &k, &one, tile_at(t, t), &n, xt, &n);
  }
}

// Right side r of a batch of k: kept position i's value at i + r·kept_, group g's U y at
// gathered_offset_[g]·k + a + r·rows. A group's columns (its coupled members) are its
// components' coupled members in the order of task_component_.
void CondensedSystem::forward_task(int t, int worker, const double* rhs, int k, long ld) {
  const bool group = t < groups();
  const int cols_g = group ? column_offset_[t + 1] - column_offset_[t] : 0;
  double* y_columns = scratch(worker);  // y of the coupled members, cols_g × k
  bool nonzero = false;
  int column = 0;
  for (int q = task_component_offset_[t]; q < task_component_offset_[t + 1]; ++q) {
    const int c = task_component_[q];
    const int first = member_offset_[c], b = member_offset_[c + 1] - first;
    const int* members = member_.data() + first;
    const char* coupled = coupled_.data() + first;
    if (b == 2 && !factored_[c]) {  // a slack and its multiplier, in registers
      const double* inv = inverse_.data() + block_offset_[c];
      const int m0 = members[0], m1 = members[1];
      for (int r = 0; r < k; ++r) {
        const double b0 = rhs[r * ld + m0], b1 = rhs[r * ld + m1];
        const double y0 = inv[0] * b0 + inv[2] * b1, y1 = inv[1] * b0 + inv[3] * b1;
        int j = column + r * cols_g;
        if (coupled[0]) y_columns[j++] = y0;
        if (coupled[1]) y_columns[j] = y1;
        nonzero = nonzero || (coupled[0] && y0 != 0.0) || (coupled[1] && y1 != 0.0);
      }
      column += coupled[0] + coupled[1];
      continue;
    }
    for (int r = 0; r < k; ++r) {
      double y[kMaxBlock];
      for (int p = 0; p < b; ++p) y[p] = rhs[r * ld + members[p]];
      solve_block(c, y);
      for (int p = 0, j = column; p < b; ++p)
        if (coupled[p]) {
          y_columns[j++ + r * cols_g] = y[p];
          nonzero = nonzero || y[p] != 0.0;
        }
    }
    for (int p = 0; p < b; ++p) column += coupled[p];
  }
  if (!group) return;
  // U y, unless y is zero (IPOPT's solves for its limited-memory Hessian's columns have no right
  // side past the variables): the group then adds nothing.
  group_nonzero_[t] = nonzero;
  if (!nonzero) return;
  const int rows_g = neighbour_offset_[t + 1] - neighbour_offset_[t];
  const int one_i = 1;
  const double one = 1.0, zero = 0.0;
  const double* u = coupling_.data() + coupling_offset_[t];
  double* out = gathered_.data() + static_cast<long>(gathered_offset_[t]) * k;
  if (k == 1)
    dgemv_("N", &rows_g, &cols_g, &one, u, &rows_g, y_columns, &one_i, &zero, out, &one_i);
  else
    dgemm_("N", "N", &rows_g, &k, &cols_g, &one, u, &rows_g, y_columns, &cols_g, &zero, out,
           &rows_g);
}

// Reads b_E from rhs (the forward pass left the eliminated members' entries as they were).
void CondensedSystem::back_task(int t, int worker, double* rhs, int k, long ld) {
  const bool group = t < groups();
  const int cols_g = group ? column_offset_[t + 1] - column_offset_[t] : 0;
  double* product = scratch(worker);  // Uᵀ x_R of the coupled members, cols_g × k
  if (group) {
    const int rows_g = neighbour_offset_[t + 1] - neighbour_offset_[t];
    const int* nb = neighbour_.data() + neighbour_offset_[t];
    const long kept = kept_;
    double* x_r = product + static_cast<long>(widest_columns_) * k;
    for (int r = 0; r < k; ++r)
      for (int a = 0; a < rows_g; ++a) x_r[a + r * rows_g] = kept_rhs_[nb[a] + r * kept];
    const int one_i = 1;
    const double one = 1.0, zero = 0.0;
    const double* u = coupling_.data() + coupling_offset_[t];
    if (k == 1)
      dgemv_("T", &rows_g, &cols_g, &one, u, &rows_g, x_r, &one_i, &zero, product, &one_i);
    else
      dgemm_("T", "N", &cols_g, &k, &rows_g, &one, u, &rows_g, x_r, &rows_g, &zero, product,
             &cols_g);
  }
  int column = 0;
  for (int q = task_component_offset_[t]; q < task_component_offset_[t + 1]; ++q) {
    const int c = task_component_[q];
    const int first = member_offset_[c], b = member_offset_[c + 1] - first;
    const int* members = member_.data() + first;
    const char* coupled = coupled_.data() + first;
    if (b == 2 && !factored_[c]) {
      const double* inv = inverse_.data() + block_offset_[c];
      const int m0 = members[0], m1 = members[1];
      for (int r = 0; r < k; ++r) {
        double x0 = rhs[r * ld + m0], x1 = rhs[r * ld + m1];
        int j = column + r * cols_g;
        if (coupled[0]) x0 -= product[j++];
        if (coupled[1]) x1 -= product[j];
        rhs[r * ld + m0] = inv[0] * x0 + inv[2] * x1;
        rhs[r * ld + m1] = inv[1] * x0 + inv[3] * x1;
      }
      column += coupled[0] + coupled[1];
      continue;
    }
    for (int r = 0; r < k; ++r) {
      double x[kMaxBlock];
      for (int p = 0, j = column; p < b; ++p) {
        x[p] = rhs[r * ld + members[p]];
        if (coupled[p]) x[p] -= product[j++ + r * cols_g];
      }
      solve_block(c, x);
      for (int p = 0; p < b; ++p) rhs[r * ld + members[p]] = x[p];
    }
    for (int p = 0; p < b; ++p) column += coupled[p];
  }
}

// The Schur complement's solve for k right sides at x (leading dimension kept_): by the
// Cholesky factors (the single right side through the vector kernels) or Bunch–Kaufman's.
void CondensedSystem::solve_complement(double* x, int k) {
  const int n = kept_, one_i = 1;
  const double one = 1.0, minus_one = -1.0;
  int info = 0;
  if (n == 0) return;
  if (!cholesky_) {
    dsytrs_("L", &n, &k, schur_.data(), &n, pivots_.data(), x, &n, &info);
    return;
  }
  // A = L Lᵀ, Y = B L⁻ᵀ, −T = M Mᵀ: z = L⁻¹ r₁, x₂ = (M Mᵀ)⁻¹ (Y z − r₂), x₁ = L⁻ᵀ (z − Yᵀ x₂).
  const int p = primal_, m = n - p;
  double* r1 = x;
  double* r2 = x + p;
  const double* y_block = schur_.data() + p;
  tiled_forward(r1, k);
  if (m > 0) {
    if (k == 1) {
      dgemv_("N", &m, &p, &one, y_block, &n, r1, &one_i, &minus_one, r2, &one_i);
      dpotrs_("L", &m, &one_i, schur_.data() + p + static_cast<long>(p) * n, &n, r2, &m, &info);
      dgemv_("T", &m, &p, &minus_one, y_block, &n, r2, &one_i, &one, r1, &one_i);
    } else {
      dgemm_("N", "N", &m, &k, &p, &one, y_block, &n, r1, &n, &minus_one, r2, &n);
      dpotrs_("L", &m, &k, schur_.data() + p + static_cast<long>(p) * n, &n, r2, &n, &info);
      dgemm_("T", "N", &p, &k, &m, &minus_one, y_block, &n, r2, &n, &one, r1, &n);
    }
  }
  tiled_backward(r1, k);
}

void CondensedSystem::solve(double* rhs, int nrhs, long ld) {
  if (ld <= 0) ld = dimension_;
  for (int done = 0; done < nrhs; done += kBatch)
    solve_batch(rhs + done * ld, std::min(kBatch, nrhs - done), ld);
}

void CondensedSystem::solve_batch(double* rhs, int k, long ld) {
  const int n = kept_, tasks = groups() + 1;
  const long kept = kept_;
  for (int r = 0; r < k; ++r)
    for (int i = 0; i < n; ++i) kept_rhs_[i + r * kept] = rhs[r * ld + kept_index_[i]];
  // Forward: y = B⁻¹ b_E per component (b_E kept), then b_R −= U y, group by group in order.
  batch_rhs_ = rhs;
  batch_k_ = k;
  batch_ld_ = ld;
  pool_->run(tasks, [this](int t, int worker) {
    forward_task(t, worker, batch_rhs_, batch_k_, batch_ld_);
  });
  for (int g = 0; g < groups(); ++g) {
    if (!group_nonzero_[g]) continue;
    const int rows_g = neighbour_offset_[g + 1] - neighbour_offset_[g];
    const int* nb = neighbour_.data() + neighbour_offset_[g];
    const double* gathered = gathered_.data() + static_cast<long>(gathered_offset_[g]) * k;
    for (int r = 0; r < k; ++r)
      for (int a = 0; a < rows_g; ++a) kept_rhs_[nb[a] + r * kept] -= gathered[a + r * rows_g];
  }
  solve_complement(kept_rhs_.data(), k);
  for (int r = 0; r < k; ++r)
    for (int i = 0; i < n; ++i) rhs[r * ld + kept_index_[i]] = kept_rhs_[i + r * kept];
  // Back: t = Uᵀ x_R per coupled member, x_E = B⁻¹ (b_E − t).
  pool_->run(tasks,
             [this](int t, int worker) { back_task(t, worker, batch_rhs_, batch_k_, batch_ld_); });
}

}  // namespace mcpc::planner::kkt
