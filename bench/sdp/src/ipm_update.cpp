// Phase "update": the step x += ap dx, Z += ap dZ, Y += ad dY with the step fraction of the
// distances to the boundary, and the stall count of vanishing steps.
#include <algorithm>
#include <cstdio>

#include "ipm_work.hpp"

namespace scv::sdp::ipm {

bool update(const Prepared& P, IpmWork& W, const SolverOptions& o) {
  double& ap = W.ap;
  double& ad = W.ad;
  {
    // Long steps mean the iterate is well centred: go closer to the boundary (as SDPT3 does).
    const double frac = o.max_step_fraction > o.step_fraction
                            ? std::clamp(0.9 + 0.09 * std::min(ap, ad), o.step_fraction, o.max_step_fraction)
                            : o.step_fraction;
    ap = std::min(1.0, frac * ap);
    ad = std::min(1.0, frac * ad);
  }
  if (!W.dx.allFinite()) return false;
  if (o.verbose) std::fprintf(stderr, "      step primal %.3f dual %.3f sigma %.3f\n", ap, ad, W.sigma);
  W.x += ap * W.dx;
  for (size_t q = 0; q < P.groups.size(); ++q) {
    GroupWork& w = W.g[q];
    double *z = w.Z.data(), *y = w.Y.data();
    const double *dz = w.dZ.data(), *dy = w.dY.data();
    for (size_t i = 0, e = P.groups[q].flatSize(); i < e; ++i) {
      z[i] += ap * dz[i];
      y[i] += ad * dy[i];
    }
  }
  W.stalled = (ap < 1e-6 && ad < 1e-6) ? W.stalled + 1 : 0;
  return W.stalled < 3;
}

}  // namespace scv::sdp::ipm
