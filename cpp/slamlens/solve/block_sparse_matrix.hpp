#pragma once
// The upper block triangle of a symmetric matrix stored as dense blocks (i <= j) for a fixed block pattern, the
// sparse reduced system of batch-sized problems: blocks are summed in place (no triplet per scalar, no sort), and
// the upper-triangular CSC matrix a sparse Cholesky reads is written from them in one pass, in a pattern that stays
// the same while the block pattern does (so the symbolic analysis can be reused).
#include <cstdint>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>
#include <Eigen/SparseCore>

namespace slamlens::solve {

class BlockSparseMatrix {
 public:
  // Block sizes and offsets (scalar rows); clears the pattern. Diagonal blocks always exist.
  void reset(const std::vector<int>& offsets, const std::vector<int>& dims);
  // Declares block (i, j) (either order); call before finalize_pattern().
  void declare(int i, int j);
  // Allocates the declared blocks, zeroed.
  void finalize_pattern();
  // Block (i, j), i <= j, declared: d_i x d_j column-major; nullptr if it was not declared.
  double* block(int i, int j);
  const double* block(int i, int j) const;
  int dim(int i) const { return dims_[i]; }
  int offset(int i) const { return offsets_[i]; }
  int size() const { return size_; }
  // The upper triangle (diagonal blocks: their upper triangle) as a compressed column-major matrix.
  void to_sparse_upper(Eigen::SparseMatrix<double>& S) const;

 private:
  std::int64_t key(int i, int j) const { return static_cast<std::int64_t>(i) * static_cast<std::int64_t>(nb_) + j; }
  int nb_ = 0, size_ = 0;
  std::vector<int> offsets_, dims_;
  std::unordered_map<std::int64_t, int> offset_of_;  // key(i, j) -> offset into pool_
  std::vector<std::vector<std::pair<int, int>>> columns_;  // per block column j: (i, pool offset), sorted by i
  std::vector<double> pool_;
};

}  // namespace slamlens::solve
