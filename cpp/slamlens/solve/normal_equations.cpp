#include "slamlens/solve/normal_equations.hpp"

#include <algorithm>
#include <limits>
#include <string>
#include <typeinfo>

#include "slamlens/solve/checked_cholesky.hpp"
#include "slamlens/solve/errors.hpp"
#include "slamlens/solve/small_blocks.hpp"

namespace slamlens::solve {

namespace {
using ConstMap = Eigen::Map<const Eigen::MatrixXd>;

// The middle three of nine columns: a NavState's velocity, which no camera sees.
constexpr int kVelocityColumn = 3;
constexpr int kVelocityWidth = 3;
}  // namespace

NormalEquations::ColumnSpans NormalEquations::nonzero_columns(const double* J, int rows, int columns) {
  if (columns == 9) {
    bool zero = true;
    for (int i = kVelocityColumn * rows; i < (kVelocityColumn + kVelocityWidth) * rows && zero; ++i) zero = J[i] == 0.0;
    if (zero) return {{0, kVelocityColumn + kVelocityWidth}, {kVelocityColumn, 9 - kVelocityColumn - kVelocityWidth}, 2};
  }
  return {{0, 0}, {columns, 0}, 1};
}

void NormalEquations::reset(const cost::Problem& problem, const Ordering& o, bool dense) {
  dense_ = dense;
  damping_.resize(0);
  n_ = o.reduced_size;
  n_blocks_ = static_cast<int>(o.reduced.size());
  b_.setZero(n_);
  if (dense_) {
    H_.setZero(n_, n_);
  } else {
    H_.resize(0, 0);
    blocks_.reset(o.reduced_offset, o.reduced_dim);
  }
  const std::size_t L = o.landmarks.size();
  H_ll_.assign(L, Mat3::Zero());
  H_ll_inv_.resize(L);
  b_l_.assign(L, Vec3::Zero());
  couplings_.resize(L);
  for (auto& c : couplings_) c.clear();
  int pool = 0;
  for (std::size_t i = 0; i < o.residuals.size(); ++i) {
    const cost::Residual& r = o.residual(problem, i);
    for (cost::VariableId a : r.variables) {
      const int sa = o.find(a);
      if (sa >= 0 || sa == Ordering::kNoColumn) continue;
      const int l = -sa - 1;
      for (cost::VariableId b : r.variables) {
        const int sb = o.find(b);
        if (sb < 0 || sb == Ordering::kNoColumn) continue;
        bool known = false;
        for (const Coupling& c : couplings_[l]) known = known || c.reduced_index == sb;
        if (!known) {
          couplings_[l].push_back({sb, pool});
          pool += 3 * o.reduced_dim[sb];
        }
      }
    }
  }
  pool_.assign(pool, 0.0);
  if (!dense_) declare_sparse_pattern(problem, o);
}

// The blocks the residuals and the landmark Schur complement will touch: pairs of reduced variables sharing a
// residual, and pairs coupled to the same eliminated landmark.
void NormalEquations::declare_sparse_pattern(const cost::Problem& problem, const Ordering& o) {
  std::vector<int> slots;
  for (std::size_t i = 0; i < o.residuals.size(); ++i) {
    slots.clear();
    for (cost::VariableId v : o.residual(problem, i).variables) {
      const int s = o.find(v);
      if (s >= 0 && s != Ordering::kNoColumn) slots.push_back(s);
    }
    for (std::size_t a = 0; a < slots.size(); ++a) {
      for (std::size_t c = a + 1; c < slots.size(); ++c) blocks_.declare(slots[a], slots[c]);
    }
  }
  for (const auto& couplings : couplings_) {
    for (std::size_t a = 0; a < couplings.size(); ++a) {
      for (std::size_t c = a + 1; c < couplings.size(); ++c) {
        blocks_.declare(couplings[a].reduced_index, couplings[c].reduced_index);
      }
    }
  }
  blocks_.finalize_pattern();
}

double* NormalEquations::coupling(int landmark, int reduced_index) {
  for (const Coupling& c : couplings_[landmark]) {
    if (c.reduced_index == reduced_index) return pool_.data() + c.pool_offset;
  }
  return nullptr;  // unreachable when reset() saw the same residuals
}

void NormalEquations::add_reduced_block(int i, int j, const Eigen::Ref<const Eigen::MatrixXd>& block,
                                        const Ordering& o) {
  // Upper triangle only: (i, j) with i <= j in reduced order.
  if (dense_) {
    H_.block(o.reduced_offset[i], o.reduced_offset[j], block.rows(), block.cols()) += block;
    return;
  }
  Eigen::Map<Eigen::MatrixXd>(blocks_.block(i, j), block.rows(), block.cols()) += block;
}

void NormalEquations::add(const cost::Residual& residual, const cost::ResidualLinearizer& lin, const Ordering& o) {
  const int m = lin.dim();
  const std::size_t n = residual.variables.size();
  block_of_.resize(n);
  spans_.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    block_of_[k] = o.find(residual.variables[k]);
    const int d = cost::tangent_dim(residual.block->variable_kind(static_cast<int>(k)));
    spans_[k] = nonzero_columns(lin.jacobian(static_cast<int>(k)), m, d);
  }
  // Only the blocks' columns that can be nonzero are multiplied (a camera's NavState Jacobian: 4 of the 9 x 9
  // products' 3 x 3 parts); each entry computed is the same sum as before, the others would add exact zeros.
  auto add_product = [&](double* dst, int ld, std::size_t a, std::size_t c, const double* Ja, const double* Jc) {
    const ColumnSpans &sa = spans_[a], &sc = spans_[c];
    for (int p = 0; p < sa.count; ++p) {
      for (int q = 0; q < sc.count; ++q) {
        small_blocks::add_AtB(dst + sc.start[q] * ld + sa.start[p], ld, Ja + sa.start[p] * m, sa.width[p],
                              Jc + sc.start[q] * m, sc.width[q], m);
      }
    }
  };
  const Eigen::Map<const Eigen::VectorXd> r(lin.residual(), m);
  for (std::size_t a = 0; a < n; ++a) {
    const int sa = block_of_[a];
    if (sa == Ordering::kNoColumn) continue;
    const int da = cost::tangent_dim(residual.block->variable_kind(static_cast<int>(a)));
    const double* Ja_data = lin.jacobian(static_cast<int>(a));
    const ConstMap Ja(Ja_data, m, da);
    if (sa < 0) {
      const int l = -sa - 1;
      small_blocks::add_AtB(H_ll_[l].data(), 3, Ja_data, 3, Ja_data, 3, m);
      b_l_[l].noalias() += Ja.transpose() * r;
      continue;
    }
    b_.segment(o.reduced_offset[sa], da).noalias() += Ja.transpose() * r;
    for (std::size_t c = 0; c < n; ++c) {
      const int sc = block_of_[c];
      if (sc == Ordering::kNoColumn) continue;
      const double* Jc_data = lin.jacobian(static_cast<int>(c));
      // Small blocks, sizes fixed at compile time (small_blocks.hpp).
      if (sc < 0) {
        add_product(coupling(-sc - 1, sa), da, a, c, Ja_data, Jc_data);
      } else if (sa <= sc) {
        if (dense_) {
          add_product(H_.data() + o.reduced_offset[sc] * n_ + o.reduced_offset[sa], n_, a, c, Ja_data, Jc_data);
        } else {
          add_product(blocks_.block(sa, sc), da, a, c, Ja_data, Jc_data);
        }
      }
    }
  }
}

double NormalEquations::accumulate(const cost::Problem& problem, const Ordering& o, cost::ResidualLinearizer& lin,
                                   std::vector<cost::ResidualId>* active, bool want_cost,
                                   std::vector<double>* robust_norms) {
  double cost = 0.0;
  if (active) active->clear();
  if (robust_norms) robust_norms->assign(o.residuals.size(), std::numeric_limits<double>::quiet_NaN());
  for (std::size_t i = 0; i < o.residuals.size(); ++i) {
    const cost::Residual& r = o.residual(problem, i);
    if (typeid(*r.block) == typeid(cost::LinearPriorResidual)) {
      cost += add_prior(problem, r, static_cast<const cost::LinearPriorResidual&>(*r.block), o, want_cost);
      if (active) active->push_back(r.id);
      if (robust_norms && r.loss.kind != cost::LossFunction::Kind::Trivial) (*robust_norms)[i] = problem.squared_norm(r.id);
      continue;
    }
    if (!lin.linearize(problem, r)) continue;
    cost += lin.cost();
    if (robust_norms && r.loss.kind != cost::LossFunction::Kind::Trivial) (*robust_norms)[i] = lin.squared_norm();
    add(r, lin, o);
    if (active) active->push_back(r.id);
  }
  return cost;
}

void NormalEquations::add_damping(double lambda, double min_diagonal) {
  // The amounts added are kept for model_decrease(): delta is laid out as [reduced..., landmarks (3 each)].
  damping_.resize(n_ + 3 * static_cast<int>(H_ll_.size()));
  auto damp = [&](double& h, int at) {
    damping_[at] = lambda * std::max(h, min_diagonal);
    h += damping_[at];
  };
  if (dense_) {
    for (int i = 0; i < n_; ++i) damp(H_(i, i), i);
  } else {
    for (int i = 0; i < n_blocks_; ++i) {
      const int d = blocks_.dim(i);
      Eigen::Map<Eigen::MatrixXd> B(blocks_.block(i, i), d, d);
      for (int k = 0; k < d; ++k) damp(B(k, k), blocks_.offset(i) + k);
    }
  }
  for (std::size_t l = 0; l < H_ll_.size(); ++l) {
    for (int i = 0; i < 3; ++i) damp(H_ll_[l](i, i), n_ + 3 * static_cast<int>(l) + i);
  }
}

double NormalEquations::model_decrease(const Eigen::VectorXd& delta) const {
  // c(x [+] d) ~ c + 2 b^T d + d^T H d with (H + Lambda) d = -b, Lambda the damping added: d^T H d = -b^T d -
  // d^T Lambda d, so the decrease the linear model predicts is -b^T d + d^T Lambda d.
  double decrease = -b_before_schur_.dot(delta.head(n_));
  for (std::size_t l = 0; l < b_l_.size(); ++l) decrease -= b_l_[l].dot(delta.segment<3>(n_ + 3 * static_cast<int>(l)));
  if (damping_.size() == delta.size()) decrease += (damping_.array() * delta.array().square()).sum();
  return decrease;
}

void NormalEquations::add_identity(const Ordering& o, const std::vector<cost::VariableId>& ids, double lambda) {
  for (cost::VariableId id : ids) {
    const int s = o.find(id);
    if (s == Ordering::kNoColumn) continue;
    if (s < 0) {
      H_ll_[-s - 1].diagonal().array() += lambda;
      continue;
    }
    const int d = o.reduced_dim[s];
    if (dense_) {
      H_.block(o.reduced_offset[s], o.reduced_offset[s], d, d).diagonal().array() += lambda;
    } else {
      Eigen::Map<Eigen::MatrixXd>(blocks_.block(s, s), d, d).diagonal().array() += lambda;
    }
  }
}

void NormalEquations::schur_eliminate_landmarks(const Ordering& o, double rank_tolerance) {
  b_before_schur_ = b_;
  for (std::size_t l = 0; l < o.landmarks.size(); ++l) {
    const Eigen::LLT<Mat3> llt(H_ll_[l]);
    bool ok = llt.info() == Eigen::Success;
    for (int i = 0; i < 3 && ok; ++i) {
      const double pivot = llt.matrixL()(i, i) * llt.matrixL()(i, i);
      ok = std::isfinite(pivot) && pivot > rank_tolerance * H_ll_[l](i, i);
    }
    if (!ok) throw RankDeficientError("landmark elimination (Schur complement)", {o.landmarks[l]});
    H_ll_inv_[l] = llt.solve(Mat3::Identity());
    const Mat3& Hinv = H_ll_inv_[l];
    const Vec3 Hinv_b = Hinv * b_l_[l];
    for (const Coupling& ca : couplings_[l]) {
      const int da = o.reduced_dim[ca.reduced_index];
      const ConstMap Wa(pool_.data() + ca.pool_offset, da, 3);
      b_.segment(o.reduced_offset[ca.reduced_index], da).noalias() -= Wa * Hinv_b;
      // Small blocks (<= 9 x 3): coefficient-based products; Eigen's runtime choice would take its GEMM kernel.
      const Eigen::Matrix<double, Eigen::Dynamic, 3, 0, cost::kMaxTangentDim, 3> WaHinv = Wa.lazyProduct(Hinv);
      for (const Coupling& cb : couplings_[l]) {
        if (ca.reduced_index > cb.reduced_index) continue;
        const int db = o.reduced_dim[cb.reduced_index];
        const double* Wb = pool_.data() + cb.pool_offset;
        if (dense_) {
          small_blocks::sub_ABt3(H_.data() + o.reduced_offset[cb.reduced_index] * n_ +
                                     o.reduced_offset[ca.reduced_index],
                                 n_, WaHinv.data(), da, Wb, db);
        } else {
          small_blocks::sub_ABt3(blocks_.block(ca.reduced_index, cb.reduced_index), da, WaHinv.data(), da, Wb, db);
        }
      }
    }
  }
}

void NormalEquations::factorize(const Ordering& o, double rank_tolerance, const std::string& context) {
  if (n_ == 0) return;
  const std::vector<cost::VariableId> owner = o.reduced_row_owner();
  if (dense_) {
    checked_llt(H_, owner, rank_tolerance, context + " (dense Cholesky)", llt_);
  } else {
    reduced_H_sparse();
    use_envelope_ = EnvelopeCholesky::entries(H_sparse_) <= kEnvelopeMaxEntries &&
                    EnvelopeCholesky::flops(H_sparse_) <= kEnvelopeMaxFlops && envelope_.compute(H_sparse_, rank_tolerance);
    // A failed pivot: the sparse LDLT names the undetermined variables (or, if its own test passes, solves).
    if (use_envelope_) return;
    const bool analyze = !same_pattern_as_analyzed();
    checked_ldlt(H_sparse_, owner, rank_tolerance, context + " (sparse LDLT)", ldlt_, analyze);
  }
}

Eigen::MatrixXd NormalEquations::reduced_inverse_block(const std::vector<int>& columns) const {
  if (!dense_ && use_envelope_) return envelope_.inverse_block(columns);
  const Eigen::Index k = static_cast<Eigen::Index>(columns.size());
  if (dense_ && k > 0) {
    // H = U^T U: Sigma = E^T H^{-1} E = Y^T Y with Y = U^{-T} E, whose rows above the first column asked for
    // vanish (forward substitution), so only U's trailing block from there takes part (the newest state's
    // columns come last: a 15 x 15 solve instead of two n x n ones).
    const Eigen::Index top = *std::min_element(columns.begin(), columns.end());
    Eigen::MatrixXd Y = Eigen::MatrixXd::Zero(n_ - top, k);
    for (Eigen::Index j = 0; j < k; ++j) Y(columns[j] - top, j) = 1.0;
    llt_.matrixLLT().bottomRightCorner(n_ - top, n_ - top).triangularView<Eigen::Upper>().transpose().solveInPlace(Y);
    const Eigen::MatrixXd Sigma = Y.transpose() * Y;
    return 0.5 * (Sigma + Sigma.transpose());
  }
  Eigen::MatrixXd E = Eigen::MatrixXd::Zero(n_, k);
  for (Eigen::Index j = 0; j < k; ++j) E(columns[j], j) = 1.0;
  const Eigen::MatrixXd X = dense_ ? Eigen::MatrixXd(llt_.solve(E)) : Eigen::MatrixXd(ldlt_.solve(E));
  Eigen::MatrixXd Sigma(k, k);
  for (Eigen::Index i = 0; i < k; ++i) Sigma.row(i) = X.row(columns[i]);
  return 0.5 * (Sigma + Sigma.transpose());
}

void NormalEquations::solve(const Ordering& o, double rank_tolerance, Eigen::VectorXd& delta) {
  delta.resize(o.total_size());
  if (n_ > 0) {
    factorize(o, rank_tolerance, "Gauss-Newton reduced system");
    if (dense_) {
      delta.head(n_) = -llt_.solve(b_);
    } else if (use_envelope_) {
      delta.head(n_) = -envelope_.solve(b_);
    } else {
      delta.head(n_) = -ldlt_.solve(b_);
    }
  }
  // Back-substitution: d_l = -H_ll^{-1} (b_l + sum_i H_li d_i).
  for (std::size_t l = 0; l < o.landmarks.size(); ++l) {
    Vec3 rhs = b_l_[l];
    for (const Coupling& c : couplings_[l]) {
      const int d = o.reduced_dim[c.reduced_index];
      const ConstMap W(pool_.data() + c.pool_offset, d, 3);
      rhs.noalias() += W.transpose() * delta.segment(o.reduced_offset[c.reduced_index], d);
    }
    delta.segment<3>(n_ + 3 * static_cast<int>(l)) = -H_ll_inv_[l] * rhs;
  }
}

bool NormalEquations::same_pattern_as_analyzed() {
  H_sparse_.makeCompressed();
  const int n_outer = static_cast<int>(H_sparse_.outerSize()) + 1;
  const int nnz = static_cast<int>(H_sparse_.nonZeros());
  const bool same = static_cast<int>(analyzed_outer_.size()) == n_outer &&
                    static_cast<int>(analyzed_inner_.size()) == nnz &&
                    std::equal(analyzed_outer_.begin(), analyzed_outer_.end(), H_sparse_.outerIndexPtr()) &&
                    std::equal(analyzed_inner_.begin(), analyzed_inner_.end(), H_sparse_.innerIndexPtr());
  if (!same) {
    analyzed_outer_.assign(H_sparse_.outerIndexPtr(), H_sparse_.outerIndexPtr() + n_outer);
    analyzed_inner_.assign(H_sparse_.innerIndexPtr(), H_sparse_.innerIndexPtr() + nnz);
  }
  return same;
}

const Eigen::SparseMatrix<double>& NormalEquations::reduced_H_sparse() {
  blocks_.to_sparse_upper(H_sparse_);
  return H_sparse_;
}

Eigen::MatrixXd NormalEquations::reduced_H_full() const {
  if (dense_) return H_.selfadjointView<Eigen::Upper>();
  Eigen::SparseMatrix<double> S;
  blocks_.to_sparse_upper(S);
  return Eigen::MatrixXd(S).selfadjointView<Eigen::Upper>();
}

}  // namespace slamlens::solve
