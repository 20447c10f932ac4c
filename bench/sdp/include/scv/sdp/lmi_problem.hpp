#pragma once
// Building LMIs that are affine in scalar decision variables, independent of any solver:
//   LmiProblem p;
//   auto Q = p.addSymmetricMatrix(4, "Q");        // 10 scalar variables, Q.expr() is 4x4
//   auto Y = p.addMatrix(2, 4, "Y1");
//   int lambda = p.addScalar("lambda");
//   LmiBlock& b = p.addLmi(8, "decrease");        // b(x) >= 0
//   b.setSub(0, 0, Q.expr());  b.setSub(4, 0, A * Q.expr() + B * Y.expr());  ...
//   p.addObjective(AffineExpr::variable(lambda));
//   SdpProblem sdp = p.toSdp();                    // SDPA form for any solver
// An LmiBlock is symmetric: setting (r, c) also sets (c, r). Placing a rectangular sub-matrix
// below the diagonal places its transpose above it.
#include <Eigen/Dense>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "scv/sdp/sdp_problem.hpp"

namespace scv::sdp {

// constant + sum_k coefficient_k * x[var_k]
struct AffineExpr {
  double constant = 0.0;
  std::vector<std::pair<int, double>> terms;  // (variable index, coefficient); may repeat

  AffineExpr() = default;
  AffineExpr(double c) : constant(c) {}  // NOLINT: constants convert implicitly
  static AffineExpr variable(int index, double coefficient = 1.0);

  AffineExpr& operator+=(const AffineExpr& o);
  AffineExpr& operator-=(const AffineExpr& o);
  AffineExpr& operator*=(double s);
  double evaluate(const Eigen::VectorXd& x) const;
  bool isConstant() const { return terms.empty(); }
};
AffineExpr operator+(AffineExpr a, const AffineExpr& b);
AffineExpr operator-(AffineExpr a, const AffineExpr& b);
AffineExpr operator*(double s, AffineExpr a);

// A dense matrix of affine expressions; products with constant Eigen matrices skip zero entries.
class AffineMatrix {
 public:
  AffineMatrix() = default;
  AffineMatrix(int rows, int cols);
  AffineMatrix(const Eigen::MatrixXd& constant);  // NOLINT: constants convert implicitly
  int rows() const { return rows_; }
  int cols() const { return cols_; }
  AffineExpr& operator()(int r, int c) { return data_[static_cast<size_t>(r) * cols_ + c]; }
  const AffineExpr& operator()(int r, int c) const { return data_[static_cast<size_t>(r) * cols_ + c]; }
  AffineMatrix transpose() const;
  AffineMatrix block(int r0, int c0, int rows, int cols) const;
  Eigen::MatrixXd evaluate(const Eigen::VectorXd& x) const;

  AffineMatrix& operator+=(const AffineMatrix& o);
  AffineMatrix& operator-=(const AffineMatrix& o);

 private:
  int rows_ = 0, cols_ = 0;
  std::vector<AffineExpr> data_;
};
AffineMatrix operator+(AffineMatrix a, const AffineMatrix& b);
AffineMatrix operator-(AffineMatrix a, const AffineMatrix& b);
AffineMatrix operator*(const Eigen::MatrixXd& m, const AffineMatrix& a);
AffineMatrix operator*(const AffineMatrix& a, const Eigen::MatrixXd& m);
AffineMatrix operator*(double s, const AffineMatrix& a);

// A symmetric n x n matrix unknown: n (n + 1) / 2 consecutive scalar variables (upper triangle, row-major).
struct SymMatrixVar {
  int n = 0;
  int first = 0;  // index of the (0, 0) variable
  int index(int r, int c) const;
  AffineMatrix expr() const;
  Eigen::MatrixXd value(const Eigen::VectorXd& x) const;
};

// A general rows x cols matrix unknown: rows * cols consecutive scalar variables (row-major).
struct MatrixVar {
  int rows = 0, cols = 0;
  int first = 0;
  int index(int r, int c) const { return first + r * cols + c; }
  AffineMatrix expr() const;
  Eigen::MatrixXd value(const Eigen::VectorXd& x) const;
};

class LmiBlock {
 public:
  LmiBlock(int size, std::string name) : size_(size), name_(std::move(name)) {}
  int size() const { return size_; }
  const std::string& name() const { return name_; }
  // Sets entry (r, c) and, by symmetry, (c, r). Throws std::out_of_range naming the block.
  void set(int r, int c, const AffineExpr& e);
  // Places m with its (0, 0) at (r0, c0). On the diagonal (r0 == c0) m must be square and is
  // taken as symmetric (its upper triangle is used); off the diagonal its transpose is implied.
  void setSub(int r0, int c0, const AffineMatrix& m);
  void setIdentity(int r0, int n, const AffineExpr& scale = AffineExpr(1.0));
  const std::map<std::pair<int, int>, AffineExpr>& entries() const { return entries_; }
  Eigen::MatrixXd evaluate(const Eigen::VectorXd& x) const;

 private:
  int size_;
  std::string name_;
  std::map<std::pair<int, int>, AffineExpr> entries_;  // upper triangle, (row, col) with row <= col
};

class LmiProblem {
 public:
  int addScalar(const std::string& name);
  SymMatrixVar addSymmetricMatrix(int n, const std::string& name);
  MatrixVar addMatrix(int rows, int cols, const std::string& name);
  AffineExpr scalar(int index) const { return AffineExpr::variable(index); }

  // Adds e's coefficients to the objective c (its constant is kept as objectiveOffset()).
  void addObjective(const AffineExpr& e);
  // The new block must satisfy block(x) >= 0. The reference stays valid until the next addLmi.
  LmiBlock& addLmi(int size, const std::string& name);

  int numVariables() const { return static_cast<int>(names_.size()); }
  const std::string& variableName(int i) const { return names_[i]; }
  const std::vector<LmiBlock>& blocks() const { return blocks_; }
  double objectiveOffset() const { return objective_offset_; }
  double objective(const Eigen::VectorXd& x) const;

  // SDPA form: one dense block per LMI, F_i = coefficient of x_i, F_0 = -constant part.
  SdpProblem toSdp() const;

 private:
  std::vector<std::string> names_;
  std::vector<double> c_;
  double objective_offset_ = 0.0;
  std::vector<LmiBlock> blocks_;
};

// An SDP whose data are parameters: an LmiProblem's last variables stand for data (e.g. the known
// states of an online problem), so F_0 is affine in them and the structure is built once:
//   ParametricSdp ps(lp.toSdp(), m);   // variables 0..m-1 decided, m.. the parameters theta
//   SdpProblem p = ps.build(theta);    // F_0 = F_0 - sum_s theta_s F_{m+s}, the m decided ones kept
class ParametricSdp {
 public:
  ParametricSdp() = default;
  ParametricSdp(SdpProblem tmpl, int num_decided);
  SdpProblem build(const Eigen::VectorXd& theta) const;
  int numDecided() const { return m_dec_; }
  int numParameters() const { return m_par_; }
  const std::vector<int>& blockSizes() const { return tmpl_.block_sizes; }

 private:
  SdpProblem tmpl_;
  int m_dec_ = 0, m_par_ = 0;
  // F_0 = base - sum_s theta_s * coeff at each position of the union pattern
  std::vector<SdpEntry> f0_pattern_;
  struct ParamCoef {
    int position, param;
    double value;
  };
  std::vector<ParamCoef> f0_coefs_;
};

}  // namespace scv::sdp
