// The marginalization prior's square root on a semidefinite information (solve/pivoted_cholesky.hpp): the factor
// reproduces the pivoted matrix, the rank is the matrix's, the pivots never grow (diagonal pivoting picks the
// largest remaining one), and an indefinite matrix is refused.
#include <doctest/doctest.h>

#include <random>

#include <Eigen/Core>

#include "slamlens/solve/pivoted_cholesky.hpp"

namespace {

Eigen::MatrixXd random_semidefinite(int n, int rank, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal;
  Eigen::MatrixXd J(rank, n);
  for (int i = 0; i < rank; ++i) {
    for (int j = 0; j < n; ++j) J(i, j) = normal(rng) * (1.0 + j % 7);  // rows of different scales
  }
  return J.transpose() * J;
}

Eigen::MatrixXd pivoted(const Eigen::MatrixXd& H, const std::vector<int>& perm) {
  Eigen::MatrixXd P(H.rows(), H.cols());
  for (Eigen::Index i = 0; i < H.rows(); ++i) {
    for (Eigen::Index j = 0; j < H.cols(); ++j) P(i, j) = H(perm[i], perm[j]);
  }
  return P;
}

}  // namespace

TEST_CASE("pivoted Cholesky reproduces a semidefinite matrix with its rank") {
  for (int rank : {1, 17, 40, 60}) {
    const Eigen::MatrixXd H = random_semidefinite(60, rank, 7u + static_cast<unsigned>(rank));
    slamlens::solve::PivotedCholesky pc;
    REQUIRE(slamlens::solve::pivoted_cholesky(H, 1e-12, 1e-9, pc));
    CHECK(pc.rank == rank);
    REQUIRE(pc.R.rows() == rank);
    const Eigen::MatrixXd P = pivoted(H, pc.perm);
    CHECK((pc.R.transpose() * pc.R - P).cwiseAbs().maxCoeff() <= 1e-10 * H.diagonal().maxCoeff());
    for (int k = 0; k < rank; ++k) {
      CHECK(pc.R.row(k).head(k).isZero(0.0));  // upper trapezoidal
      if (k > 0) CHECK(pc.R(k, k) <= pc.R(k - 1, k - 1) * (1.0 + 1e-12));
    }
  }
}

TEST_CASE("pivoted Cholesky refuses an indefinite matrix") {
  Eigen::MatrixXd H = random_semidefinite(20, 20, 3u);
  H(5, 5) = -H.diagonal().maxCoeff();
  slamlens::solve::PivotedCholesky pc;
  CHECK_FALSE(slamlens::solve::pivoted_cholesky(H, 1e-12, 1e-9, pc));
  CHECK(pc.remainder < 0.0);
}
