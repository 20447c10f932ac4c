#pragma once
// Dense kernels for the IPM's small blocks (n <= ~16): Cholesky factorisation, triangular solves
// and products on column-major n x n arrays. The online LMI problems have 13 blocks of sizes
// 8-14; at these sizes Eigen's dynamic-size routines spend most of their time in dispatch,
// blocking and packing rather than in arithmetic (measured: docs/performance.md, "Dense
// kernels"). These are the textbook algorithms written as contiguous axpy loops (no reductions,
// so the compiler vectorises them without reordering sums), instantiated for each n up to
// kMaxFixed with the size known at compile time, and a runtime-size version above it.
//
// Storage: an n x n matrix is n*n doubles, column-major, leading dimension n (the layout of an
// Eigen::MatrixXd of that size). A Cholesky factor is kept twice: L (lower, col-major) and
// U = L' (upper, col-major), so that both triangular solves run down contiguous columns.
namespace scv::sdp::dense {

constexpr int kMaxFixed =
    24;  // the online problems' blocks: <= 14 at N = 3, <= 18 at N = 8; the rate form's decrease blocks 24

struct Kernels {
  // A -> L with L L' = A, from A's lower triangle, into L (lower; the strict upper part is zeroed)
  // and U = L'. False if A is not numerically positive definite (a pivot <= 0 or NaN); L and U are
  // then unspecified.
  bool (*cholesky)(const double* A, double* L, double* U, int n);
  // True iff A + t B (lower triangles) is numerically positive definite; work: n*n doubles.
  bool (*positiveDefinite)(const double* A, const double* B, double t, double* work, int n);
  // Solves from the right (T: n x n): T <- T L'^-1, and T <- T (L L')^-1 = T A^-1. The solver
  // needs A^-1 M for products M whose transpose it can form directly (M' = Y X for M = X Y with
  // X, Y symmetric) and only uses the symmetric part of the result, or (A^-1 M)' itself:
  // right solves run as axpys of whole columns, which vectorise; left solves column by column
  // are chains of short dependent updates (measured 2x slower at n = 10-14).
  void (*rightSolveLt)(const double* L, const double* U, double* T, int n);
  void (*rightSolve)(const double* L, const double* U, double* T, int n);
  // C = A B, and C += A B (A, B, C: n x n; C distinct from A and B)
  void (*multiply)(const double* A, const double* B, double* C, int n);
  void (*multiplyAdd)(const double* A, const double* B, double* C, int n);
  // The largest alpha <= limit with X + alpha dX >= 0, for X > 0 with Cholesky factor (L, U) and
  // symmetric dX: `limit` if X + limit dX is positive definite (one factorisation: the cone is
  // convex, so every shorter step is inside too), else -1 / lambda_min(L^-1 dX L^-T), with
  // lambda_min a lower bound to 1e-7 relative. work: n*n doubles.
  double (*stepToBoundary)(const double* L, const double* U, const double* X, const double* dX, double limit,
                           double* work, int n);
  // stepToBoundary for a caller that knows X + limit dX is not positive definite (its own probe of
  // the same data failed): the same result without the probe.
  double (*stepFromOutside)(const double* L, const double* U, const double* dX, double limit, int n);
};

// The kernels for size n (n >= 1): compile-time-size ones for n <= kMaxFixed. On x86-64 CPUs with
// AVX the Eigen-free ones (all but the runtime size's step lengths) are the same source compiled
// with -mavx (no FMA): bitwise the same results as baselineKernelsFor(n), faster.
const Kernels& kernelsFor(int n);
const Kernels& baselineKernelsFor(int n);

// x <- (L L')^-1 x for a vector x (any n), with the factors of Kernels::cholesky (the AVX build
// where the CPU has it, as kernelsFor); the baseline build's, bitwise the same result.
void choleskySolveVector(const double* L, const double* U, double* x, int n);
void baselineCholeskySolveVector(const double* L, const double* U, double* x, int n);

}  // namespace scv::sdp::dense
