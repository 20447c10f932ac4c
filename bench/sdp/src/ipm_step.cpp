// Phase "step lengths": the largest steps along dZ and dY that keep Z and Y positive definite,
// capped at 1 / step_fraction.
#include <algorithm>
#include <vector>

#include "ipm_work.hpp"

namespace scv::sdp::ipm {

namespace {

// The step length along dX of the cone's boundary for X (X = Z or Y) over the blocks; first: the
// block to begin with, then the one that bound the step.
// Step lengths >= max_needed are all capped alike: they are reported as max_needed.
// Called with the smallest step found so far in the other blocks as the limit, most blocks
// cost one Cholesky factorisation and only binding ones an eigenvalue computation; the blocks
// that bound the previous call's steps go first, so that usually only they do. A lane group is
// probed once, all four lanes at the limit of its first block's turn; a lane inside there is
// inside at every later, smaller limit too (the cone is convex), which is what its own probe
// would find; the other lanes get the one-block computation at their turn.
double scanBlocks(const Prepared& P, IpmWork& W, double max_needed, Buf GroupWork::*X, Buf GroupWork::*dX,
                  Buf GroupWork::*Lf, Buf GroupWork::*Uf, int& first) {
  const int nb = static_cast<int>(P.blocks.size());
  double a = max_needed;
  int binding = first;
  std::fill(W.probed_valid.begin(), W.probed_valid.end(), 0);
  for (int k = 0; k < nb; ++k) {
    const int b = (first + k) % nb;
    const int q = P.block_group[b];
    const Group& g = P.groups[q];
    GroupWork& w = W.g[q];
    const int n = g.n;
    double s;
    if (g.L == 1) {
      s = g.k->stepToBoundary((w.*Lf).data(), (w.*Uf).data(), (w.*X).data(), (w.*dX).data(), a, w.probe.data(), n);
    } else {
      if (!W.probed_valid[q]) {
        W.probed[q] = g.lk->positiveDefinite((w.*X).data(), (w.*dX).data(), a, w.probe.data());
        W.probed_valid[q] = 1;
        W.probed_at[q] = a;
      }
      const int l = P.block_lane[b], L = g.L;
      if (W.probed[q] >> l & 1u) continue;
      // The lane's matrices copied out for the one-block kernels, only those they read:
      // stepToBoundary is the probe (X, dX), then stepFromOutside (U, dX: at compile-time
      // sizes, which lane groups have, it does not read L, so none is passed).
      auto copyOut = [&](Buf GroupWork::*src, std::vector<double>& dst) {
        const double* v = (w.*src).data();
        for (int i = 0; i < n * n; ++i) dst[i] = v[static_cast<size_t>(i) * L + l];
      };
      copyOut(dX, W.lane_dX);
      // at the lane probe's own limit the one-block probe would fail exactly as the lane did
      bool inside = false;
      if (W.probed_at[q] != a) {
        copyOut(X, W.lane_X);
        inside = g.k->positiveDefinite(W.lane_X.data(), W.lane_dX.data(), a, W.lane_work.data(), n);
      }
      if (inside) {
        s = a;
      } else {
        copyOut(Uf, W.lane_U);
        s = g.k->stepFromOutside(nullptr, W.lane_U.data(), W.lane_dX.data(), a, n);
      }
    }
    if (s < a) {
      a = s;
      binding = b;
    }
  }
  first = binding;
  return a;
}

}  // namespace

void stepLengths(const Prepared& P, IpmWork& W, const SolverOptions& o) {
  const double max_needed = 1.0 / o.step_fraction;
  W.ap = scanBlocks(P, W, max_needed, &GroupWork::Z, &GroupWork::dZ, &GroupWork::LZ, &GroupWork::UZ, W.first_z);
  W.ad = scanBlocks(P, W, max_needed, &GroupWork::Y, &GroupWork::dY, &GroupWork::LY, &GroupWork::UY, W.first_y);
}

}  // namespace scv::sdp::ipm
