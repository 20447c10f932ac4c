// Phase "residuals": the current iterate's factorisations (Cholesky of Z and Y, Z^-1 from Z's
// factor) and its residuals: Rp = F(x) - F_0 - Z, rd = c - F*(Y), the objectives c'x and F_0.Y, the
// relative gap and mu = Z.Y / n.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "ipm_work.hpp"

namespace scv::sdp::ipm {

bool factorize(const Prepared& P, IpmWork& W) {
  bool ok = true;
  for (size_t q = 0; q < P.groups.size() && ok; ++q) {
    const Group& g = P.groups[q];
    GroupWork& w = W.g[q];
    ok = groupCholesky(g, w.Z.data(), w.LZ.data(), w.UZ.data()) &&
         groupCholesky(g, w.Y.data(), w.LY.data(), w.UY.data());
    if (ok) {
      setIdentityGroup(g, w.Zinv.data());
      groupRightSolve(g, w.LZ.data(), w.UZ.data(), w.Zinv.data());
    }
  }
  return ok;
}

void residuals(const Prepared& P, IpmWork& W, const SolverOptions& o, int iter, SolverResult& res) {
  const int ng = static_cast<int>(P.groups.size());
  applyOperatorGroups(P, W.x, W, &GroupWork::AX);
  for (int q = 0; q < ng; ++q) {
    GroupWork& w = W.g[q];
    const double *ax = w.AX.data(), *f0 = P.groups[q].F0.data(), *z = w.Z.data();
    double* rp = w.Rp.data();
    for (size_t i = 0, e = P.groups[q].flatSize(); i < e; ++i) rp[i] = ax[i] - f0[i] - z[i];
  }
  // three sums over the blocks, each in block order
  for (int q = 0; q < ng; ++q) blockSums(P.groups[q], W, [&](size_t i) { return W.g[q].Rp[i] * W.g[q].Rp[i]; });
  const double rp2 = sumInBlockOrder(W);
  for (int q = 0; q < ng; ++q) blockSums(P.groups[q], W, [&](size_t i) { return P.groups[q].F0[i] * W.g[q].Y[i]; });
  const double dobj = W.dobj = sumInBlockOrder(W);
  for (int q = 0; q < ng; ++q) blockSums(P.groups[q], W, [&](size_t i) { return W.g[q].Z[i] * W.g[q].Y[i]; });
  const double zy = W.zy = sumInBlockOrder(W);
  applyAdjointGroups(P, W, &GroupWork::Y, W.fy);
  W.rd = P.c - W.fy;
  const double pobj = W.pobj = P.c.dot(W.x);
  W.mu = zy / W.n_total;
  res.primal_objective = pobj;
  res.dual_objective = dobj;
  res.primal_infeasibility = std::sqrt(rp2) / (1.0 + P.normF0);
  res.dual_infeasibility = W.rd.norm() / (1.0 + P.normC);
  res.relative_gap = std::max(std::fabs(pobj - dobj), zy) / (o.gap_offset + std::fabs(pobj) + std::fabs(dobj));
  res.iterations = iter;
  // A primal residual at the rounding level (the warm start's restored point is feasible and
  // steps keep it so: Rp shrinks by 1 - ap per iteration) is left out of the right-hand sides'
  // Z^-1 Rp Y: it would change them at the rounding level only. dZ = F(dx) + Rp keeps it.
  W.rp_negligible = res.primal_infeasibility < 1e-14;
  if (o.verbose)
    std::fprintf(stderr, "ipm %2d pobj %+.10e dobj %+.10e gap %.2e pinf %.2e dinf %.2e mu %.2e\n", iter, pobj, dobj,
                 res.relative_gap, res.primal_infeasibility, res.dual_infeasibility, W.mu);
}

}  // namespace scv::sdp::ipm
