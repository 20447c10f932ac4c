#pragma once
// A semidefinite program in SDPA's convention, independent of any solver:
//   primal:  min c'x   s.t.  Z(x) = sum_i F_i x_i - F_0  >= 0   (block diagonal)
//   dual:    max F_0 . Y  s.t.  F_i . Y = c_i,  Y >= 0
// The duality gap c'x - F_0.Y equals Z.Y >= 0. Matrices are stored as sparse symmetric entries
// (upper triangle only, row <= col): an entry (r, c, v) with r < c sets both F(r, c) and F(c, r).
#include <Eigen/Dense>
#include <string>
#include <vector>

namespace scv::sdp {

struct SdpEntry {
  int block = 0;  // 0-based block index
  int row = 0;    // 0-based, row <= col
  int col = 0;
  double value = 0.0;
};

struct SdpProblem {
  // > 0: dense symmetric block of that size; < 0: diagonal block of size |n| (SDPA's LP blocks).
  std::vector<int> block_sizes;
  Eigen::VectorXd c;                     // objective, size m
  std::vector<std::vector<SdpEntry>> F;  // F[0] = F_0 (constant), F[i] for variable i-1 (size m+1)

  int numVariables() const { return static_cast<int>(c.size()); }
  int numBlocks() const { return static_cast<int>(block_sizes.size()); }
  int blockDim(int b) const { return block_sizes[b] < 0 ? -block_sizes[b] : block_sizes[b]; }
  int totalDim() const;

  // Throws std::invalid_argument naming the matrix and the entry if an entry is out of its block,
  // below the diagonal, off the diagonal of a diagonal block, duplicated or not finite.
  void validate() const;

  // The dense blocks of F_i (i = 0 for F_0).
  std::vector<Eigen::MatrixXd> matrix(int i) const;
  // The dense blocks of Z(x) = sum_i F_i x_i - F_0 (i = 1..m).
  std::vector<Eigen::MatrixXd> slack(const Eigen::VectorXd& x) const;
};

// The memory IpmSolver needs for a problem of these block sizes and m variables, in bytes: about
// 30 matrices the size of each block (iterates, factors, inverses, directions, right-hand sides,
// the best point; measured peak RSS 71 MB at n = 500 and 241 MB at n = 1000 for one dense block)
// and three m x m matrices for the Schur complement. The data (the F_i's entries) come on top.
double estimatedSolveBytes(const std::vector<int>& block_sizes, long m);

// Smallest eigenvalue over all blocks of a block-diagonal matrix (SelfAdjointEigenSolver per block).
double minEigenvalue(const std::vector<Eigen::MatrixXd>& blocks);
// sum_b A_b . B_b (trace inner product).
double innerProduct(const std::vector<Eigen::MatrixXd>& a, const std::vector<Eigen::MatrixXd>& b);

}  // namespace scv::sdp
