#include "slamlens/solve/small_blocks.hpp"

#include <type_traits>

#include <Eigen/Core>

namespace slamlens::solve::small_blocks {

namespace {

template <int N>
using Dim = std::integral_constant<int, N>;

// Calls f(Dim<d>) for the tangent sizes 3, 6 and 9, f(Dim<Eigen::Dynamic>) for any other d.
template <class F>
void with_dim(int d, F&& f) {
  switch (d) {
    case 3: f(Dim<3>{}); break;
    case 6: f(Dim<6>{}); break;
    case 9: f(Dim<9>{}); break;
    default: f(Dim<Eigen::Dynamic>{}); break;
  }
}

template <int Rows, int Cols>
using Dst = Eigen::Map<Eigen::Matrix<double, Rows, Cols>, 0, Eigen::OuterStride<>>;

template <int Da, int Dc>
void add_AtB_sized(double* dst, int ld, const double* A, int da, const double* B, int dc, int m) {
  const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Da>> Am(A, m, da);
  const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Dc>> Bm(B, m, dc);
  Dst<Da, Dc> D(dst, da, dc, Eigen::OuterStride<>(ld));
  D.noalias() += Am.transpose().lazyProduct(Bm);
}

template <int Da, int Db>
void sub_ABt3_sized(double* dst, int ld, const double* A, int da, const double* B, int db) {
  const Eigen::Map<const Eigen::Matrix<double, Da, 3>> Am(A, da, 3);
  const Eigen::Map<const Eigen::Matrix<double, Db, 3>> Bm(B, db, 3);
  Dst<Da, Db> D(dst, da, db, Eigen::OuterStride<>(ld));
  D.noalias() -= Am.lazyProduct(Bm.transpose());
}

}  // namespace

void add_AtB(double* dst, int ld, const double* A, int da, const double* B, int dc, int m) {
  with_dim(da, [&](auto a) {
    with_dim(dc, [&](auto c) { add_AtB_sized<decltype(a)::value, decltype(c)::value>(dst, ld, A, da, B, dc, m); });
  });
}

void sub_ABt3(double* dst, int ld, const double* A, int da, const double* B, int db) {
  with_dim(da, [&](auto a) {
    with_dim(db, [&](auto b) { sub_ABt3_sized<decltype(a)::value, decltype(b)::value>(dst, ld, A, da, B, db); });
  });
}

}  // namespace slamlens::solve::small_blocks
