#include "scv/sdp/arrow_compression.hpp"

#include <cmath>

namespace scv::sdp {

using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

// Which blocks build() compresses, from the F_i's per-block summary (row0_variables) and F_0:
// F_0 only on row 0 and -1 on the whole tail diagonal (Z's tail = +I), and k + 1 < n with
// k = (variables touching row 0's tail) + (1 if F_0 does). has_constant[b]: F_0 touches it.
std::vector<char> compressedBlocks(const SdpProblem& p, const std::vector<int>& row0_variables,
                                   std::vector<char>& has_constant) {
  const int nb = p.numBlocks();
  std::vector<char> candidate(nb, 0);
  std::vector<int> tail_count(nb, 0);
  has_constant.assign(nb, 0);
  for (int b = 0; b < nb; ++b) candidate[b] = p.block_sizes[b] >= 3 && row0_variables[b] >= 0;
  for (const SdpEntry& e : p.F[0]) {
    if (!candidate[e.block]) continue;
    if (e.row == 0) {
      if (e.col > 0 && e.value != 0.0) has_constant[e.block] = 1;
    } else if (e.row == e.col && e.value == -1.0) {
      ++tail_count[e.block];
    } else {
      candidate[e.block] = 0;
    }
  }
  for (int b = 0; b < nb; ++b) {
    const int k = row0_variables[b] + (has_constant[b] ? 1 : 0);
    candidate[b] = candidate[b] && tail_count[b] == p.block_sizes[b] - 1 && k + 1 < p.block_sizes[b];
  }
  return candidate;
}

// T's last column and the reduced constant row Q' F_0(0, 1:)' of a compressed block with a
// constant: the Householder step of a QR of [W_var, w_c] on its last column w_c = -F_0(0, 1:)',
// after the variables' reflectors (what Eigen's HouseholderQR of the whole W computes; its sign
// convention keeps the column's orientation from step to step as the constant moves).
void setConstantColumn(ArrowCompression::Compressed& c, const std::vector<SdpEntry>& F0, VectorXd& reduced_row) {
  const int n = c.original_n, kv = c.k_var;
  VectorXd w0 = VectorXd::Zero(n - 1);
  for (const SdpEntry& e : F0)
    if (e.block == c.block && e.row == 0 && e.col > 0) w0(e.col - 1) = e.value;
  reduced_row.setZero(kv + (c.has_constant ? 1 : 0));
  if (!c.has_constant) {
    if (kv > 0) reduced_row = c.T.block(1, 1, n - 1, kv).transpose() * w0;
    return;
  }
  VectorXd y = -w0;
  if (kv > 0) y = VectorXd(c.variables_qr.householderQ().adjoint() * y);
  VectorXd essential(n - 2 - kv);
  double tau = 0.0, beta = 0.0;
  y.tail(n - 1 - kv).makeHouseholder(essential, tau, beta);
  VectorXd q = VectorXd::Zero(n - 1);
  q(kv) = 1.0 - tau;
  q.tail(n - 2 - kv) = -tau * essential;
  if (kv > 0) q = VectorXd(c.variables_qr.householderQ() * q);
  c.T.col(kv + 1).tail(n - 1) = q;
  // Q' F_0(0, 1:)' = -Q' w_c = -(y_head, beta)
  reduced_row.head(kv) = -y.head(kv);
  reduced_row(kv) = -beta;
}

// One matrix of the reduced problem: the compressed blocks' entries rewritten ((0, 0) kept, row 0's
// tail -> its reduced row, the tail -> I_k for F_0), the other blocks' entries as they are.
// reduced_rows[j]: the reduced row of blocks[j] (empty: the matrix does not touch its tail).
std::vector<SdpEntry> rewriteMatrix(const std::vector<SdpEntry>& F,
                                    const std::vector<ArrowCompression::Compressed>& blocks,
                                    const std::vector<VectorXd>& reduced_rows, bool constant) {
  std::vector<SdpEntry> out = F;
  for (size_t j = 0; j < blocks.size(); ++j) {
    const int b = blocks[j].block;
    std::vector<SdpEntry> kept;
    kept.reserve(out.size());
    for (const SdpEntry& e : out)
      if (e.block != b || (e.row == 0 && e.col == 0)) kept.push_back(e);  // row 0's tail and F_0's tail: re-added
    const VectorXd& qw = reduced_rows[j];
    for (int l = 0; l < qw.size(); ++l)
      if (qw(l) != 0.0) kept.push_back({b, 0, l + 1, qw(l)});
    if (constant) {
      const int k = static_cast<int>(blocks[j].T.cols()) - 1;
      for (int l = 1; l <= k; ++l) kept.push_back({b, l, l, -1.0});
    }
    out = std::move(kept);
  }
  return out;
}

}  // namespace

ArrowCompression ArrowCompression::build(const SdpProblem& p) {
  ArrowCompression out;
  out.reduced = p;
  const int nb = p.numBlocks();
  const int m = p.numVariables();
  // The F_i's part of the pattern check: every F_i (i >= 1) only on row 0 (entries have row <= col).
  out.row0_variables.assign(nb, 0);
  std::vector<int> last_var(nb, 0);
  for (int i = 1; i <= m; ++i)
    for (const SdpEntry& e : p.F[i]) {
      if (e.row != 0)
        out.row0_variables[e.block] = -1;
      else if (e.col > 0 && e.value != 0.0 && out.row0_variables[e.block] >= 0 && last_var[e.block] != i) {
        ++out.row0_variables[e.block];
        last_var[e.block] = i;
      }
    }
  std::vector<char> has_constant;
  const std::vector<char> compress = compressedBlocks(p, out.row0_variables, has_constant);
  for (int b = 0; b < nb; ++b) {
    if (!compress[b]) continue;
    const int n = p.block_sizes[b];
    // Columns of W: each touching variable's coefficients (in variable order), then the constant
    // of w (-F_0(0, 1:)'). The constant goes last: the leading columns of Q then span the
    // variables' coefficients alone, which for the controller do not change from step to step,
    // so that the previous step's reduced checkpoint corresponds to this step's reduced problem.
    Compressed c;
    c.block = b;
    c.original_n = n;
    c.k_var = out.row0_variables[b];
    c.has_constant = has_constant[b] != 0;
    MatrixXd W = MatrixXd::Zero(n - 1, c.k_var);
    int col = -1;
    for (int i = 1; i <= m; ++i) {
      bool touches = false;
      for (const SdpEntry& e : p.F[i])
        if (e.block == b && e.row == 0 && e.col > 0 && e.value != 0.0) touches = true;
      if (!touches) continue;
      ++col;
      for (const SdpEntry& e : p.F[i])
        if (e.block == b && e.row == 0 && e.col > 0) W(e.col - 1, col) = e.value;
    }
    const int k = c.k_var + (c.has_constant ? 1 : 0);
    c.T = MatrixXd::Zero(n, k + 1);
    c.T(0, 0) = 1.0;
    if (c.k_var > 0) {
      c.variables_qr.compute(W);
      c.T.block(1, 1, n - 1, c.k_var) = c.variables_qr.householderQ() * MatrixXd::Identity(n - 1, c.k_var);
    }
    out.blocks.push_back(std::move(c));
  }
  if (out.blocks.empty()) return out;
  // The variables' reduced rows Q_var' w_i: once (they do not depend on F_0).
  std::vector<VectorXd> rows(out.blocks.size());
  for (int i = 1; i <= m; ++i) {
    for (size_t j = 0; j < out.blocks.size(); ++j) {
      const Compressed& c = out.blocks[j];
      VectorXd wi = VectorXd::Zero(c.original_n - 1);
      bool touches = false;
      for (const SdpEntry& e : p.F[i])
        if (e.block == c.block && e.row == 0 && e.col > 0) {
          wi(e.col - 1) = e.value;
          touches = true;
        }
      rows[j] =
          touches && c.k_var > 0 ? VectorXd(c.T.block(1, 1, c.original_n - 1, c.k_var).transpose() * wi) : VectorXd();
    }
    out.reduced.F[i] = rewriteMatrix(p.F[i], out.blocks, rows, false);
  }
  for (Compressed& c : out.blocks) out.reduced.block_sizes[c.block] = static_cast<int>(c.T.cols());
  out.updateConstant(p);  // true: the blocks were chosen from this F_0
  return out;
}

bool ArrowCompression::updateConstant(const SdpProblem& p) {
  std::vector<char> has_constant;
  const std::vector<char> compress = compressedBlocks(p, row0_variables, has_constant);
  size_t j = 0;
  for (int b = 0; b < p.numBlocks(); ++b) {
    if (!compress[b]) {
      if (j < blocks.size() && blocks[j].block == b) return false;
      continue;
    }
    if (j >= blocks.size() || blocks[j].block != b || blocks[j].has_constant != (has_constant[b] != 0)) return false;
    ++j;
  }
  if (j != blocks.size()) return false;
  std::vector<VectorXd> rows(blocks.size());
  for (size_t i = 0; i < blocks.size(); ++i) setConstantColumn(blocks[i], p.F[0], rows[i]);
  reduced.F[0] = rewriteMatrix(p.F[0], blocks, rows, true);
  reduced.c = p.c;
  return true;
}

void ArrowCompression::expand(std::vector<MatrixXd>& Z, std::vector<MatrixXd>& Y, double complement_y) const {
  for (const Compressed& c : blocks) {
    const int n = c.original_n;
    const MatrixXd complement = MatrixXd::Identity(n, n) - c.T * c.T.transpose();
    if (static_cast<int>(Z.size()) > c.block) Z[c.block] = c.T * Z[c.block] * c.T.transpose() + complement;
    if (static_cast<int>(Y.size()) > c.block)
      Y[c.block] = c.T * Y[c.block] * c.T.transpose() + complement_y * complement;
  }
}

namespace {
bool originalSize(const std::vector<MatrixXd>& M, const ArrowCompression::Compressed& c) {
  return static_cast<int>(M.size()) > c.block && M[c.block].rows() == c.original_n;
}
}  // namespace

void ArrowCompression::reduce(std::vector<MatrixXd>& Z, std::vector<MatrixXd>& Y) const {
  for (const Compressed& c : blocks) {
    if (originalSize(Z, c)) Z[c.block] = c.T.transpose() * Z[c.block] * c.T;
    if (originalSize(Y, c)) Y[c.block] = c.T.transpose() * Y[c.block] * c.T;
  }
}

bool ArrowCompression::hasOriginalBlocks(const std::vector<MatrixXd>& M) const {
  for (const Compressed& c : blocks)
    if (originalSize(M, c)) return true;
  return false;
}

}  // namespace scv::sdp
