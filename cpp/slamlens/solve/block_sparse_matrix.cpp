#include "slamlens/solve/block_sparse_matrix.hpp"

#include <algorithm>
#include <utility>

namespace slamlens::solve {

void BlockSparseMatrix::reset(const std::vector<int>& offsets, const std::vector<int>& dims) {
  offsets_ = offsets;
  dims_ = dims;
  nb_ = static_cast<int>(dims.size());
  size_ = nb_ ? offsets.back() + dims.back() : 0;
  offset_of_.clear();
  columns_.assign(nb_, {});
  for (int i = 0; i < nb_; ++i) declare(i, i);
}

void BlockSparseMatrix::declare(int i, int j) {
  if (i > j) std::swap(i, j);
  const auto inserted = offset_of_.emplace(key(i, j), -1);
  if (inserted.second) columns_[j].emplace_back(i, -1);
}

void BlockSparseMatrix::finalize_pattern() {
  int pool = 0;
  for (int j = 0; j < nb_; ++j) {
    auto& column = columns_[j];
    std::sort(column.begin(), column.end());
    for (auto& [i, offset] : column) {
      offset = pool;
      offset_of_[key(i, j)] = pool;
      pool += dims_[i] * dims_[j];
    }
  }
  pool_.assign(pool, 0.0);
}

double* BlockSparseMatrix::block(int i, int j) {
  const auto it = offset_of_.find(key(i, j));
  return it == offset_of_.end() ? nullptr : pool_.data() + it->second;
}

const double* BlockSparseMatrix::block(int i, int j) const {
  const auto it = offset_of_.find(key(i, j));
  return it == offset_of_.end() ? nullptr : pool_.data() + it->second;
}

void BlockSparseMatrix::to_sparse_upper(Eigen::SparseMatrix<double>& S) const {
  // Count: scalar column c of block column j holds all rows of the blocks above the diagonal and c + 1 rows of
  // the diagonal block.
  Eigen::Index nnz = 0;
  for (int j = 0; j < nb_; ++j) {
    int above = 0;
    for (const auto& [i, offset] : columns_[j]) above += i < j ? dims_[i] : 0;
    nnz += static_cast<Eigen::Index>(above) * dims_[j] + dims_[j] * (dims_[j] + 1) / 2;
  }
  S.resize(size_, size_);
  S.makeCompressed();
  S.resizeNonZeros(nnz);
  int* outer = S.outerIndexPtr();
  int* inner = S.innerIndexPtr();
  double* values = S.valuePtr();
  int at = 0;
  for (int j = 0; j < nb_; ++j) {
    for (int c = 0; c < dims_[j]; ++c) {
      outer[offsets_[j] + c] = at;
      for (const auto& [i, offset] : columns_[j]) {
        const double* B = pool_.data() + offset;  // d_i x d_j, column-major
        const int rows = i < j ? dims_[i] : c + 1;
        for (int r = 0; r < rows; ++r) {
          inner[at] = offsets_[i] + r;
          values[at] = B[c * dims_[i] + r];
          ++at;
        }
      }
    }
  }
  outer[size_] = at;
}

}  // namespace slamlens::solve
