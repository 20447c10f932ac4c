#include "scv/sdp/sdp_problem.hpp"

#include "scv/sdp/ipm_validation.hpp"

#include <cmath>
#include <set>
#include <stdexcept>
#include <tuple>

namespace scv::sdp {

int SdpProblem::totalDim() const {
  int n = 0;
  for (int b = 0; b < numBlocks(); ++b) n += blockDim(b);
  return n;
}

double estimatedSolveBytes(const std::vector<int>& block_sizes, long m) {
  constexpr double kMatricesPerBlock = 30.0;
  double entries = 0.0;
  for (int s : block_sizes) entries += s < 0 ? -static_cast<double>(s) : static_cast<double>(s) * s;
  return 8.0 * (kMatricesPerBlock * entries + 3.0 * static_cast<double>(m) * static_cast<double>(m));
}

namespace detail {

void validateShape(const SdpProblem& p) {
  const int m = p.numVariables();
  if (static_cast<int>(p.F.size()) != m + 1)
    throw std::invalid_argument("SDP: " + std::to_string(p.F.size()) + " matrices for " + std::to_string(m) +
                                " variables (need m + 1)");
  for (int b = 0; b < p.numBlocks(); ++b)
    if (p.block_sizes[b] == 0) throw std::invalid_argument("SDP: block " + std::to_string(b + 1) + " has size 0");
  for (int i = 0; i < m; ++i)
    if (!std::isfinite(p.c[i])) throw std::invalid_argument("SDP: c[" + std::to_string(i + 1) + "] is not finite");
}

void validateMatrix(const SdpProblem& p, int k) {
  std::set<std::tuple<int, int, int>> seen;
  for (const SdpEntry& e : p.F[k]) {
    // the message is only built for a bad entry (this runs on every entry of every solve's F_0)
    auto where = [&]() {
      return "SDP: F" + std::to_string(k) + " block " + std::to_string(e.block + 1) + " entry (" +
             std::to_string(e.row + 1) + "," + std::to_string(e.col + 1) + ")";
    };
    if (e.block < 0 || e.block >= p.numBlocks()) throw std::invalid_argument(where() + ": no such block");
    const int n = p.blockDim(e.block);
    if (e.row < 0 || e.col < 0 || e.row >= n || e.col >= n)
      throw std::invalid_argument(where() + ": outside the block of size " + std::to_string(n));
    if (e.row > e.col) throw std::invalid_argument(where() + ": below the diagonal");
    if (p.block_sizes[e.block] < 0 && e.row != e.col)
      throw std::invalid_argument(where() + ": off the diagonal of a diagonal block");
    if (!std::isfinite(e.value)) throw std::invalid_argument(where() + ": value is not finite");
    if (!seen.insert({e.block, e.row, e.col}).second) throw std::invalid_argument(where() + ": duplicated");
  }
}

}  // namespace detail

void SdpProblem::validate() const {
  detail::validateShape(*this);
  for (int k = 0; k <= numVariables(); ++k) detail::validateMatrix(*this, k);
}

std::vector<Eigen::MatrixXd> SdpProblem::matrix(int i) const {
  std::vector<Eigen::MatrixXd> blocks;
  for (int b = 0; b < numBlocks(); ++b) blocks.push_back(Eigen::MatrixXd::Zero(blockDim(b), blockDim(b)));
  for (const SdpEntry& e : F[i]) {
    blocks[e.block](e.row, e.col) += e.value;
    if (e.row != e.col) blocks[e.block](e.col, e.row) += e.value;
  }
  return blocks;
}

std::vector<Eigen::MatrixXd> SdpProblem::slack(const Eigen::VectorXd& x) const {
  std::vector<Eigen::MatrixXd> z = matrix(0);
  for (auto& blk : z) blk = -blk;
  for (int i = 1; i <= numVariables(); ++i) {
    for (const SdpEntry& e : F[i]) {
      z[e.block](e.row, e.col) += e.value * x[i - 1];
      if (e.row != e.col) z[e.block](e.col, e.row) += e.value * x[i - 1];
    }
  }
  return z;
}

double minEigenvalue(const std::vector<Eigen::MatrixXd>& blocks) {
  double lo = std::numeric_limits<double>::infinity();
  for (const auto& b : blocks) {
    if (b.rows() == 0) continue;
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(b, Eigen::EigenvaluesOnly);
    lo = std::min(lo, es.eigenvalues().minCoeff());
  }
  return lo;
}

double innerProduct(const std::vector<Eigen::MatrixXd>& a, const std::vector<Eigen::MatrixXd>& b) {
  double s = 0.0;
  for (size_t k = 0; k < a.size(); ++k) s += a[k].cwiseProduct(b[k]).sum();
  return s;
}

}  // namespace scv::sdp
