// Phase "start point and restoration": the cold start (CSDP's), a warm start (x; x, Z and Y
// recentred) and the warm start's feasibility restoration along WarmStart::ray, loaded into the
// groups' storage. Resets the solve's state in the workspace.
#include <algorithm>
#include <cmath>
#include <limits>

#include "ipm_work.hpp"

namespace scv::sdp::ipm {

namespace {

// M = (M + M') / 2 in place (the same rounding as the expression: each pair summed once).
inline void symmetrize(MatrixXd& M) {
  const Eigen::Index n = M.rows();
  for (Eigen::Index j = 0; j < n; ++j)
    for (Eigen::Index i = 0; i < j; ++i) M(i, j) = M(j, i) = 0.5 * (M(i, j) + M(j, i));
}

// WarmStart::ray: x <- x + a d with the smallest a >= 0 (to 5 %) at which Z(x + a d) - margin Z is
// positive definite on every block, and Z <- Z(x + a d). Every probe is one Cholesky per block
// (positiveDefinite of S + a D, S = Z(x) - margin Z, D = F(d); a lane group's four blocks in one
// lane probe, the same outcome); a feasible a is only ever narrowed from above, so the a used has
// passed its probe. If no a <= 1e6 passes, x and Z are left as they are. Works in the groups' AX,
// AdX, S, Z and probe (the iteration recomputes them).
void restoreFeasibility(const Prepared& P, IpmWork& W, const VectorXd& d, double margin, VectorXd& x,
                        std::vector<MatrixXd>& Z) {
  const int ng = static_cast<int>(P.groups.size());
  applyOperatorGroups(P, x, W, &GroupWork::AX);
  applyOperatorGroups(P, d, W, &GroupWork::AdX);
  loadGroups(P, Z, &GroupWork::Z, W);
  for (int q = 0; q < ng; ++q) {
    GroupWork& w = W.g[q];
    const double *ax = w.AX.data(), *f0 = P.groups[q].F0.data(), *z = w.Z.data(), *ad = w.AdX.data();
    const size_t e = P.groups[q].flatSize();
    // A block d does not move keeps its slack whatever a is: it needs to be strictly feasible,
    // not a margin over the warm Z (e.g. bound blocks in the moves alone, whose warm moves the
    // caller has replaced by an interior point).
    bool moved = false;
    for (size_t i = 0; i < e && !moved; ++i) moved = ad[i] != 0.0;
    const double mg = moved ? margin : 0.0;
    for (size_t i = 0; i < e; ++i) w.S[i] = ax[i] - f0[i] - mg * z[i];
  }
  auto inside = [&](double a) {
    for (int q = 0; q < ng; ++q) {
      const Group& g = P.groups[q];
      GroupWork& w = W.g[q];
      if (groupPositiveDefinite(g, w.S.data(), w.AdX.data(), a, w.probe.data()) != allLanes(g)) return false;
    }
    return true;
  };
  double a = 0.0;
  if (!inside(0.0)) {
    // bracket [lo, a]: lo fails, a passes (the cone is convex and D >= 0: every larger a passes too)
    double lo = 0.0;
    a = 1.0;
    while (!inside(a)) {
      lo = a;
      a *= 4.0;
      if (a > 1e6) return;
    }
    while (a - lo > 0.05 * a) {
      const double mid = 0.5 * (lo + a);
      (inside(mid) ? a : lo) = mid;
    }
  }
  x += a * d;
  applyOperatorGroups(P, x, W, &GroupWork::AX);
  for (int q = 0; q < ng; ++q) {
    GroupWork& w = W.g[q];
    const double *ax = w.AX.data(), *f0 = P.groups[q].F0.data();
    for (size_t i = 0, e = P.groups[q].flatSize(); i < e; ++i) w.Z[i] = ax[i] - f0[i];
  }
  storeGroups(P, W, &GroupWork::Z, Z);
}

}  // namespace

void startPoint(const Prepared& P, IpmWork& W, const WarmStart* warm) {
  const int m = P.m;
  const int nb = static_cast<int>(P.blocks.size());
  VectorXd& x = W.x;
  x.setZero(m);
  std::vector<MatrixXd> Z(nb), Y(nb);

  // Cold start as CSDP (initsoln): Y = 10 alpha I, Z = 10 beta I, x = 0, scaled by the data norms.
  double alpha = 0.0, maxFi = 0.0;
  for (int i = 0; i < m; ++i) {
    maxFi = std::max(maxFi, P.normFi[i]);
    alpha = std::max(alpha, (1.0 + std::fabs(P.c[i])) / (1.0 + P.normFi[i]));
  }
  const double n_total = static_cast<double>(P.ntot);
  alpha *= n_total;
  const double beta = (1.0 + std::max(maxFi, P.normF0)) / std::sqrt(n_total);
  for (int b = 0; b < nb; ++b) {
    Y[b] = 10.0 * alpha * MatrixXd::Identity(P.blocks[b].n, P.blocks[b].n);
    Z[b] = 10.0 * beta * MatrixXd::Identity(P.blocks[b].n, P.blocks[b].n);
  }
  if (warm && warm->x.size() == m && warm->x.allFinite()) {
    x = warm->x;
    const bool have_zy = static_cast<int>(warm->Z.size()) == nb && static_cast<int>(warm->Y.size()) == nb;
    std::vector<MatrixXd> AX;  // F(x), per block, computed for the first block that needs its slack
    for (int b = 0; b < nb; ++b) {
      const int n = P.blocks[b].n;
      if (have_zy && warm->Z[b].rows() == n && warm->Y[b].rows() == n) {
        const double zc = std::max(warm->Z[b].trace() / n, 1e-8), yc = std::max(warm->Y[b].trace() / n, 1e-8);
        Z[b] = warm->Z[b] + warm->recentre * zc * MatrixXd::Identity(n, n);
        Y[b] = warm->Y[b] + warm->recentre * yc * MatrixXd::Identity(n, n);
      } else {
        // Z from the slack of x, shifted so that its smallest eigenvalue is at least beta.
        if (AX.empty()) {
          applyOperatorGroups(P, x, W, &GroupWork::AX);
          storeGroups(P, W, &GroupWork::AX, AX);
        }
        MatrixXd sl = AX[b] - P.blocks[b].F0;
        const double lmin = Eigen::SelfAdjointEigenSolver<MatrixXd>(sl, Eigen::EigenvaluesOnly).eigenvalues()(0);
        Z[b] = sl + std::max(0.0, beta - lmin) * MatrixXd::Identity(n, n);
      }
    }
    if (have_zy && warm->ray.size() == m) restoreFeasibility(P, W, warm->ray, warm->ray_margin, x, Z);
  }

  // Y stays exactly symmetric from here on (its updates are symmetrised), which the Schur
  // formation relies on (Y.col(c) for Y.row(c)'). A no-op for the cold start and for checkpoints;
  // a caller's warm Y (e.g. an expanded T Y' T') can be asymmetric by rounding.
  for (int b = 0; b < nb; ++b) symmetrize(Y[b]);
  // The iteration runs on the groups' storage (one block, or four interleaved: ipm_lanes.hpp).
  loadGroups(P, Z, &GroupWork::Z, W);
  loadGroups(P, Y, &GroupWork::Y, W);

  W.n_total = n_total;
  W.stalled = 0;
  W.first_z = W.first_y = 0;
  W.best = SolverResult{};
  W.best_gap = std::numeric_limits<double>::infinity();
  W.best_iter = -1;
}

}  // namespace scv::sdp::ipm
