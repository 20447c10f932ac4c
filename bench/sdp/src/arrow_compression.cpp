#include "scv/sdp/arrow_compression.hpp"

#include <cmath>
#include <map>

namespace scv::sdp {

using Eigen::MatrixXd;

ArrowCompression ArrowCompression::build(const SdpProblem& p) {
  ArrowCompression out;
  out.reduced = p;
  const int nb = p.numBlocks();
  const int m = p.numVariables();
  // Pattern check per block: F_0 only on row 0 and -1 on the tail diagonal (Z's tail = +I), the
  // variables only on row 0 (entries are stored with row <= col).
  std::vector<char> candidate(nb, 0);
  std::vector<int> tail_count(nb, 0);
  for (int b = 0; b < nb; ++b) candidate[b] = p.block_sizes[b] >= 3;
  for (const SdpEntry& e : p.F[0]) {
    if (!candidate[e.block] || e.row == 0) continue;
    if (e.row == e.col && e.value == -1.0) ++tail_count[e.block];
    else candidate[e.block] = 0;
  }
  for (int i = 1; i <= m; ++i)
    for (const SdpEntry& e : p.F[i])
      if (e.row != 0) candidate[e.block] = 0;
  for (int b = 0; b < nb; ++b) {
    if (!candidate[b] || tail_count[b] != p.block_sizes[b] - 1) continue;
    const int n = p.block_sizes[b];
    // Columns of W: the constant of w (= -F_0(0, 1:)) and each touching variable's coefficients.
    // The constant goes last: the leading columns of Q then span the variables' coefficients
    // alone, which for the controller do not change from step to step, so that a warm start
    // from the previous step's checkpoint (expanded with its T, reduced with this one) keeps
    // most of its information.
    std::map<int, int> column_of;  // matrix index i (0 = constant) -> column
    for (int step = 1; step <= m + 1; ++step) {
      const int i = step % (m + 1);
      for (const SdpEntry& e : p.F[i])
        if (e.block == b && e.row == 0 && e.col > 0 && e.value != 0.0) {
          column_of.emplace(i, static_cast<int>(column_of.size()));
          break;
        }
    }
    const int k = static_cast<int>(column_of.size());
    if (k + 1 >= n) continue;
    MatrixXd W = MatrixXd::Zero(n - 1, k);
    for (const auto& [i, col] : column_of)
      for (const SdpEntry& e : p.F[i])
        if (e.block == b && e.row == 0 && e.col > 0) W(e.col - 1, col) = (i == 0 ? -e.value : e.value);
    const Eigen::HouseholderQR<MatrixXd> qr(W);
    const MatrixXd Q = qr.householderQ() * MatrixXd::Identity(n - 1, k);
    Compressed c;
    c.block = b;
    c.original_n = n;
    c.T = MatrixXd::Zero(n, k + 1);
    c.T(0, 0) = 1.0;
    c.T.bottomRightCorner(n - 1, k) = Q;
    // Rewrite the block's entries in every F_i: (0, 0) unchanged, row 0 tail -> Q' w_i, tail -> I_k.
    for (int i = 0; i <= m; ++i) {
      std::vector<SdpEntry>& F = out.reduced.F[i];
      std::vector<SdpEntry> kept;
      kept.reserve(F.size());
      Eigen::VectorXd wi = Eigen::VectorXd::Zero(n - 1);
      bool touches = false;
      for (const SdpEntry& e : F) {
        if (e.block != b) {
          kept.push_back(e);
        } else if (e.row == 0 && e.col == 0) {
          kept.push_back(e);
        } else if (e.row == 0) {
          wi(e.col - 1) = e.value;
          touches = true;
        }  // tail diagonal of F_0: re-added below
      }
      if (touches) {
        const Eigen::VectorXd qw = Q.transpose() * wi;
        for (int l = 0; l < k; ++l)
          if (qw(l) != 0.0) kept.push_back({b, 0, l + 1, qw(l)});
      }
      if (i == 0)
        for (int l = 1; l <= k; ++l) kept.push_back({b, l, l, -1.0});
      F = std::move(kept);
    }
    out.reduced.block_sizes[b] = k + 1;
    out.blocks.push_back(std::move(c));
  }
  return out;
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

void ArrowCompression::reduce(std::vector<MatrixXd>& Z, std::vector<MatrixXd>& Y) const {
  for (const Compressed& c : blocks) {
    if (static_cast<int>(Z.size()) > c.block && Z[c.block].rows() == c.original_n)
      Z[c.block] = c.T.transpose() * Z[c.block] * c.T;
    if (static_cast<int>(Y.size()) > c.block && Y[c.block].rows() == c.original_n)
      Y[c.block] = c.T.transpose() * Y[c.block] * c.T;
  }
}

}  // namespace scv::sdp
