// Phase "termination": at each iterate, the best primal-feasible point so far (what a stall
// returns as near_optimal) and the checkpoint (the next solve's warm start) are recorded, then the
// stopping rules are applied: optimal, infeasibility certificates, stall, iteration and time
// limits. finishResult makes the returned result from the last or the best iterate.
#include <chrono>
#include <cmath>
#include <utility>
#include <vector>

#include "ipm_work.hpp"

namespace scv::sdp::ipm {

bool terminate(const Prepared& P, IpmWork& W, const SolverOptions& o, int iter, Clock::time_point t0,
               SolverResult& res) {
  const int ng = static_cast<int>(P.groups.size());
  const double pobj = W.pobj, dobj = W.dobj;
  // Remember the best primal-feasible iterate: near the optimum of ill-conditioned problems
  // the dual residual can grow again, and a stall then returns this point (near_optimal).
  if (res.primal_infeasibility < o.feasibility_tolerance && res.dual_infeasibility < 1e-3 &&
      res.relative_gap < W.best_gap) {
    W.best_gap = res.relative_gap;
    W.best_iter = iter;
    W.best.primal_objective = res.primal_objective;
    W.best.dual_objective = res.dual_objective;
    W.best.primal_infeasibility = res.primal_infeasibility;
    W.best.dual_infeasibility = res.dual_infeasibility;
    W.best.relative_gap = res.relative_gap;
    W.best_x = W.x;
    for (int q = 0; q < ng; ++q) {
      W.g[q].best_Z = W.g[q].Z;
      W.g[q].best_Y = W.g[q].Y;
    }
  }
  if (o.checkpoint_gap > 0.0 && res.checkpoint.x.size() == 0 && res.relative_gap < o.checkpoint_gap &&
      res.primal_infeasibility < o.checkpoint_gap) {
    res.checkpoint.x = W.x;
    storeGroups(P, W, &GroupWork::Z, res.checkpoint.Z);
    storeGroups(P, W, &GroupWork::Y, res.checkpoint.Y);
    res.checkpoint.recentre = 0.0;
  }
  if (res.primal_infeasibility < o.feasibility_tolerance && res.dual_infeasibility < o.dual_feasibility_tolerance &&
      res.relative_gap < o.gap_tolerance) {
    res.status = SolverStatus::kOptimal;
    return true;
  }
  // Infeasibility certificates: a dual ray (F(Y) ~ 0, F_0.Y > 0) or a primal ray.
  if (dobj > 0.0 && W.fy.norm() / dobj < 1e-8 && res.dual_infeasibility > o.feasibility_tolerance * 0.0 &&
      dobj > 1e6 * (1.0 + P.normC)) {
    res.status = SolverStatus::kInfeasible;
    return true;
  }
  if (pobj < 0.0) {
    for (int q = 0; q < ng; ++q)
      blockSums(P.groups[q], W, [&](size_t i) {
        const double v = P.groups[q].F0[i] + W.g[q].Rp[i];
        return v * v;
      });
    const double r = sumInBlockOrder(W);
    if (std::sqrt(r) / -pobj < 1e-8 && -pobj > 1e6 * (1.0 + P.normF0)) {
      res.status = SolverStatus::kUnbounded;
      return true;
    }
  }
  // Stall: no better point for stall_iterations iterations after a usable one (near_optimal
  // below; the same point a later factorisation failure would return, found earlier), or at once
  // when the gap is 10x worse than that point's: the dual residual has blown up (on the
  // controller's problems it then grew on, it never recovered; docs/performance.md "IPM iterations").
  if (o.stall_iterations > 0 && W.best_gap < o.near_optimal_gap &&
      (iter - W.best_iter >= o.stall_iterations || (iter > W.best_iter && res.relative_gap > 10.0 * W.best_gap))) {
    res.status = SolverStatus::kNumericalError;
    return true;
  }
  if (iter >= o.max_iterations) {
    res.status = SolverStatus::kMaxIterations;
    return true;
  }
  if (o.time_budget_ms > 0.0 &&
      std::chrono::duration<double, std::milli>(Clock::now() - t0).count() > o.time_budget_ms) {
    res.status = SolverStatus::kTimeBudgetExceeded;
    return true;
  }
  return false;
}

}  // namespace scv::sdp::ipm

namespace scv::sdp {

std::vector<UnmetTolerance> unmetTolerances(const SolverResult& r, const SolverOptions& o) {
  // kOptimal's rule in terminate (there without allocation): each measure strictly below its tolerance
  const UnmetTolerance rule[] = {{"gap", r.relative_gap, o.gap_tolerance},
                                 {"primal_infeasibility", r.primal_infeasibility, o.feasibility_tolerance},
                                 {"dual_infeasibility", r.dual_infeasibility, o.dual_feasibility_tolerance}};
  std::vector<UnmetTolerance> missed;
  for (const UnmetTolerance& t : rule)
    if (!(t.value < t.tolerance)) missed.push_back(t);
  return missed;
}

}  // namespace scv::sdp

namespace scv::sdp::ipm {

void finishResult(const Prepared& P, IpmWork& W, const SolverOptions& o, SolverResult& res) {
  res.x = W.x;
  const bool near_optimal =
      (res.status == SolverStatus::kNumericalError || res.status == SolverStatus::kMaxIterations) &&
      W.best_gap < o.near_optimal_gap;
  if (near_optimal) {
    const int its = res.iterations;
    WarmStart cp = std::move(res.checkpoint);
    res = std::move(W.best);
    res.x = W.best_x;
    res.checkpoint = std::move(cp);
    res.iterations = its;
    res.status = SolverStatus::kNearOptimal;
  }
  if (o.result_matrices) {  // the returned point's matrices
    storeGroups(P, W, near_optimal ? &GroupWork::best_Z : &GroupWork::Z, res.Z);
    storeGroups(P, W, near_optimal ? &GroupWork::best_Y : &GroupWork::Y, res.Y);
  }
}

}  // namespace scv::sdp::ipm
