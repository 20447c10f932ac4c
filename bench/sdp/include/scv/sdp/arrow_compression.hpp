#pragma once
// Exact presolve for "identity-tail arrow" blocks (used inside IpmSolver, see SolverOptions::
// compress_arrows). A dense block of the form
//   B(x) = [ a(x), w(x)' ; w(x), I_{n-1} ]        (a, w affine in x; only row/column 0 varies)
// is >= 0 iff a(x) >= |w(x)|^2 (the paper's eq. 27 is such a block: a second-order cone written as
// an LMI). If w(x) = W [x_S; 1] lives in a subspace of dimension k < n - 1 (W has one column per
// variable touching the block plus the constant), let Q (n-1 x k, orthonormal) span range(W) and
// T = blkdiag(1, Q). Then |w|^2 = |Q'w|^2 and
//   B(x) >= 0   <=>   T' B(x) T = [ a(x), (Q'w(x))' ; Q'w(x), I_k ] >= 0,
// a (k+1)-block with the same variables: same feasible set, same optimum, no tolerance involved
// (Q is a thin QR basis of W, not a rank truncation). The dual maps back by congruence: with
// F_i' = T' F_i T, Y = T Y' T' gives F_i . Y = F_i' . Y' for every i (including F_0), Y >= 0, and
// Z . Y = Z' . Y' for Z = T Z' T' + (I - T T') (the slack's constant tail on the complement).
#include <Eigen/Dense>
#include <vector>

#include "scv/sdp/sdp_problem.hpp"

namespace scv::sdp {

struct ArrowCompression {
  struct Compressed {
    int block = 0;       // block index (the same in both problems: blocks are only made smaller)
    int original_n = 0;  // n
    Eigen::MatrixXd T;   // n x (k + 1), orthonormal columns, T(0, 0) = 1
    // The variables' part of the basis: the Householder QR of their columns of W (n-1 x k_var).
    // Q's first k_var columns are its Q (they depend on the F_i only); the constant's column,
    // if w has one (has_constant), is the last: the next Householder step applied to the constant
    // (updateConstant recomputes only that column).
    Eigen::HouseholderQR<Eigen::MatrixXd> variables_qr;
    int k_var = 0;
    bool has_constant = false;
  };
  SdpProblem reduced;              // the problem with the compressed blocks
  std::vector<Compressed> blocks;  // empty: nothing to compress (reduced == the input)

  // Detects the blocks and builds the reduced problem. Blocks are compressed only when k + 1 < n.
  // In a compressed block the variables' reduced coefficients Q' w_i have no entry on the
  // constant's column: w_i lies in the span of the variables' columns, to which it is orthogonal.
  static ArrowCompression build(const SdpProblem& p);
  // For p with the F_i (i >= 1) and block sizes of the problem this was built from (the caller
  // checks that): recomputes T's constant column and reduced.F[0] from p's F_0 (reduced.c too),
  // exactly as build(p) would (same code), and returns true; returns false and changes nothing
  // if p's F_0 changes which blocks are compressed or whether w has a constant (then use build).
  bool updateConstant(const SdpProblem& p);

  // Per block of the input: the number of variables with a nonzero coefficient on row 0's tail
  // if every F_i (i >= 1) lies on row 0 of the block, else -1 (never compressed). With F_0's
  // pattern this decides which blocks are compressed (updateConstant uses it).
  std::vector<int> row0_variables;

  // Original-space Z and Y from the reduced problem's (other blocks copied). complement_y: the
  // value put on Y's complement I - T T' (0: Y = T Y' T', an exact dual of the same objective;
  // > 0: a strictly positive definite Y whose F_i . Y, i >= 1, are unchanged and whose F_0 . Y
  // is lower by complement_y * (n - 1 - k): used for interior points such as checkpoints).
  void expand(std::vector<Eigen::MatrixXd>& Z, std::vector<Eigen::MatrixXd>& Y, double complement_y) const;
  // Reduced-space Z' = T' Z T, Y' = T' Y T (the inverse of expand) for warm starts given in the
  // original space; blocks that do not have the original size are left as they are.
  void reduce(std::vector<Eigen::MatrixXd>& Z, std::vector<Eigen::MatrixXd>& Y) const;
  // Whether reduce would change M: some compressed block of M has its original size.
  bool hasOriginalBlocks(const std::vector<Eigen::MatrixXd>& M) const;
};

}  // namespace scv::sdp
