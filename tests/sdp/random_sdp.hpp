#pragma once
// Random strictly primal and dual feasible SDPs, built independently of the solvers:
// pick x0, a positive definite Z0 and Y0, random sparse symmetric F_i, then
//   F_0 = sum_i F_i x0_i - Z0   (x0 strictly feasible)   and   c_i = F_i . Y0   (Y0 strictly feasible),
// so that an optimum exists and is attained on both sides.
#include <Eigen/Dense>
#include <random>

#include "scv/sdp/sdp_problem.hpp"

namespace scv::sdp::testgen {

inline SdpProblem randomFeasibleSdp(unsigned seed, int m, const std::vector<int>& sizes, double density = 0.3) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> unif(0.0, 1.0);
  SdpProblem p;
  p.block_sizes = sizes;
  p.F.assign(m + 1, {});
  Eigen::VectorXd x0(m);
  for (int i = 0; i < m; ++i) x0[i] = gauss(rng);
  std::vector<Eigen::MatrixXd> Z0, Y0, F0;
  for (int n : sizes) {
    const int d = std::abs(n);
    auto randomPd = [&]() {
      Eigen::MatrixXd A(d, d);
      for (int r = 0; r < d; ++r)
        for (int c = 0; c < d; ++c) A(r, c) = n < 0 && r != c ? 0.0 : gauss(rng);
      Eigen::MatrixXd M = A * A.transpose() + 0.5 * Eigen::MatrixXd::Identity(d, d);
      if (n < 0) M = Eigen::MatrixXd(M.diagonal().asDiagonal());
      return M;
    };
    Z0.push_back(randomPd());
    Y0.push_back(randomPd());
    F0.push_back(-Z0.back());
  }
  p.c = Eigen::VectorXd::Zero(m);
  for (int i = 0; i < m; ++i) {
    bool any = false;
    while (!any) {
      for (size_t b = 0; b < sizes.size(); ++b) {
        const int d = std::abs(sizes[b]);
        for (int r = 0; r < d; ++r)
          for (int c = r; c < d; ++c) {
            if (sizes[b] < 0 && r != c) continue;
            if (unif(rng) > density) continue;
            const double v = gauss(rng);
            p.F[i + 1].push_back({static_cast<int>(b), r, c, v});
            F0[b](r, c) += v * x0[i];
            if (r != c) F0[b](c, r) += v * x0[i];
            p.c[i] += (r == c ? 1.0 : 2.0) * v * Y0[b](r, c);
            any = true;
          }
      }
    }
  }
  for (size_t b = 0; b < sizes.size(); ++b) {
    const int d = std::abs(sizes[b]);
    for (int r = 0; r < d; ++r)
      for (int c = r; c < d; ++c)
        if (F0[b](r, c) != 0.0 && (sizes[b] > 0 || r == c)) p.F[0].push_back({static_cast<int>(b), r, c, F0[b](r, c)});
  }
  return p;
}

}  // namespace scv::sdp::testgen
