#pragma once
// Products of the small blocks the normal equations are built from (tangent sizes 3, 6, 9), with those sizes
// fixed at compile time: Eigen then unrolls the d_a x d_c output instead of looping over runtime sizes (the
// profile of the fixed-lag smoother had NormalEquations::add and the landmark Schur complement at ~20 % of a
// frame with runtime-sized blocks). Other sizes take the runtime-sized path. All matrices are column-major;
// `ld` is the leading dimension (column stride) of the destination.
namespace slamlens::solve::small_blocks {

// dst (da x dc) += A^T B, with A m x da and B m x dc contiguous (a residual's Jacobian blocks).
void add_AtB(double* dst, int ld, const double* A, int da, const double* B, int dc, int m);

// dst (da x db) -= A B^T, with A da x 3 and B db x 3 contiguous (a landmark's couplings, 3 columns).
void sub_ABt3(double* dst, int ld, const double* A, int da, const double* B, int db);

}  // namespace slamlens::solve::small_blocks
