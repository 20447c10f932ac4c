// The interior-point solver's loop over its phases (ipm_work.hpp lists them, one file each) and
// IpmSolver: the cache of the prepared pattern, the arrow presolve around the solve, the phase
// timings of the result.
#include "scv/sdp/ipm_solver.hpp"

#include "ipm_work.hpp"
#include "scv/sdp/arrow_compression.hpp"
#include "scv/sdp/ipm_validation.hpp"

#include <chrono>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>

namespace scv::sdp {

const char* toString(SolverStatus s) {
  switch (s) {
    case SolverStatus::kOptimal:
      return "optimal";
    case SolverStatus::kInfeasible:
      return "infeasible";
    case SolverStatus::kUnbounded:
      return "unbounded";
    case SolverStatus::kMaxIterations:
      return "max_iter";
    case SolverStatus::kNumericalError:
      return "numerical_error";
    case SolverStatus::kTimeBudgetExceeded:
      return "time_budget_exceeded";
    case SolverStatus::kNearOptimal:
      return "near_optimal";
  }
  return "unknown";
}

double PhaseTimings::total() const {
  return prepare + start + factorize + residuals + termination + schur + schur_factorize + predictor + corrector +
         step_lengths + update + finish;
}

PhaseTimings& PhaseTimings::operator+=(const PhaseTimings& o) {
  for (auto f :
       {&PhaseTimings::prepare, &PhaseTimings::start, &PhaseTimings::factorize, &PhaseTimings::residuals,
        &PhaseTimings::termination, &PhaseTimings::schur, &PhaseTimings::schur_factorize, &PhaseTimings::predictor,
        &PhaseTimings::corrector, &PhaseTimings::step_lengths, &PhaseTimings::update, &PhaseTimings::finish})
    this->*f += o.*f;
  iterations += o.iterations;
  solves += o.solves;
  return *this;
}

namespace {

using ipm::Clock;
using ipm::IpmWork;
using ipm::Prepared;
using T = PhaseTimings;

// One solve of the prepared problem (F_0 and c loaded) from warm (or the cold start). The phases
// in the order of the iteration; W.clock closes each (its timings go to W.timings).
SolverResult solveDirect(const Prepared& P, IpmWork& W, const WarmStart* warm, const SolverOptions& o,
                         Clock::time_point t0) {
  SolverResult res;
  ipm::startPoint(P, W, warm);
  W.clock.close(&T::start);
  res.status = SolverStatus::kMaxIterations;
  int iter = 0;
  for (;; ++iter) {
    const bool factored = ipm::factorize(P, W);
    W.clock.close(&T::factorize);
    if (!factored) {
      res.status = SolverStatus::kNumericalError;
      break;
    }
    ipm::residuals(P, W, o, iter, res);
    W.clock.close(&T::residuals);
    const bool stop = ipm::terminate(P, W, o, iter, t0, res);
    W.clock.close(&T::termination);
    if (stop) break;
    ipm::formSchur(P, W);
    W.clock.close(&T::schur);
    const bool h_ok = ipm::factorSchur(P, W);
    W.clock.close(&T::schur_factorize);
    if (!h_ok) {
      res.status = SolverStatus::kNumericalError;
      break;
    }
    ipm::predictorRhs(P, W);
    ipm::solveDirection(P, W);
    W.clock.close(&T::predictor);
    ipm::stepLengths(P, W, o);
    W.clock.close(&T::step_lengths);
    ipm::correctorRhs(P, W, o);
    ipm::solveDirection(P, W);
    W.clock.close(&T::corrector);
    ipm::stepLengths(P, W, o);
    W.clock.close(&T::step_lengths);
    const bool stepped = ipm::update(P, W, o);
    W.clock.close(&T::update);
    if (!stepped) {
      res.status = SolverStatus::kNumericalError;
      break;
    }
  }
  res.iterations = iter;
  ipm::finishResult(P, W, o, res);
  res.solve_time_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  return res;
}

}  // namespace

struct IpmSolver::Cache {
  bool valid = false;
  bool compress = false;                                     // options().compress_arrows when it was prepared
  SolverOptions::Lanes lanes = SolverOptions::Lanes::kAuto;  // options().lanes when it was prepared
  std::vector<int> block_sizes;                              // the input's pattern: block sizes and F_1..F_m
  std::vector<std::vector<SdpEntry>> F;                      // (F[0] is not kept)
  ArrowCompression arrow;                                    // compress: the presolve of the input
  Prepared prepared;                                         // of the problem solveDirect sees
  IpmWork work;                                              // sized for `prepared`
  int preparations = 0;

  // Same block sizes and F_i (i >= 1), entry by entry, values bitwise.
  bool samePattern(const SdpProblem& p) const {
    if (p.block_sizes != block_sizes || p.F.size() != F.size()) return false;
    for (size_t i = 1; i < F.size(); ++i) {
      const std::vector<SdpEntry>& a = p.F[i];
      const std::vector<SdpEntry>& b = F[i];
      if (a.size() != b.size()) return false;
      for (size_t k = 0; k < a.size(); ++k)
        if (a[k].block != b[k].block || a[k].row != b[k].row || a[k].col != b[k].col ||
            std::memcmp(&a[k].value, &b[k].value, sizeof(double)) != 0)
          return false;
    }
    return true;
  }
};

IpmSolver::IpmSolver(SolverOptions options) : options_(options) {}
IpmSolver::~IpmSolver() = default;
IpmSolver::IpmSolver(const IpmSolver& other) : options_(other.options_) {}
IpmSolver& IpmSolver::operator=(const IpmSolver& other) {
  options_ = other.options_;
  cache_.reset();
  return *this;
}
IpmSolver::IpmSolver(IpmSolver&&) noexcept = default;
IpmSolver& IpmSolver::operator=(IpmSolver&&) noexcept = default;
int IpmSolver::preparations() const { return cache_ ? cache_->preparations : 0; }
int IpmSolver::laneGroups() const {
  if (!cache_ || !cache_->valid) return 0;
  int k = 0;
  for (const ipm::Group& g : cache_->prepared.groups) k += g.L > 1 ? 1 : 0;
  return k;
}
bool IpmSolver::avxLanesAvailable() { return lanes::avxKernels(1) != nullptr; }

SolverResult IpmSolver::solve(const SdpProblem& problem, const WarmStart* warm) const {
  const auto t0 = Clock::now();
  if (!cache_) cache_ = std::make_unique<Cache>();
  Cache& C = *cache_;
  IpmWork& W = C.work;
  W.timings = PhaseTimings{};
  W.clock.timings = &W.timings;
  W.clock.restart(t0);
  if (warm && warm->ray.size() > 0) {
    if (warm->ray.size() != problem.numVariables() || !warm->ray.allFinite())
      throw std::invalid_argument("IpmSolver::solve: WarmStart::ray must have one finite entry per variable (" +
                                  std::to_string(problem.numVariables()) + "), got " +
                                  std::to_string(warm->ray.size()) +
                                  (warm->ray.allFinite() ? "" : " with non-finite entries"));
    if (!(warm->ray_margin > 0.0 && warm->ray_margin <= 1.0))
      throw std::invalid_argument("IpmSolver::solve: WarmStart::ray_margin must be in (0, 1], got " +
                                  std::to_string(warm->ray_margin));
  }
  const bool compress = options_.compress_arrows;
  bool same = C.valid && C.compress == compress && C.lanes == options_.lanes && C.samePattern(problem);
  if (same) {
    // The F_i were validated with the cached pattern: what validate() would check is F_0 and c.
    detail::validateShape(problem);
    detail::validateMatrix(problem, 0);
  } else {
    problem.validate();
  }
  // F_0 can change which arrow blocks are compressed (or whether their w has a constant).
  if (same && compress && !C.arrow.updateConstant(problem)) same = false;
  if (!same) {
    C.valid = false;
    if (compress) C.arrow = ArrowCompression::build(problem);
    C.prepared = ipm::preparePattern(compress ? C.arrow.reduced : problem, options_.lanes);
    W.resize(C.prepared);
    C.block_sizes = problem.block_sizes;
    C.F.assign(problem.F.size(), {});
    for (size_t i = 1; i < problem.F.size(); ++i) C.F[i] = problem.F[i];
    C.compress = compress;
    C.lanes = options_.lanes;
    C.valid = true;
    ++C.preparations;
  }
  const bool reduced = compress && !C.arrow.blocks.empty();
  ipm::setConstant(C.prepared, reduced ? C.arrow.reduced : problem);
  const ArrowCompression& ac = C.arrow;
  // A warm start in the original blocks is reduced (a copy); one already in the reduced blocks
  // (the controller's checkpoints) is used as it is.
  WarmStart reduced_warm;
  const WarmStart* solve_warm = warm;
  if (reduced && warm && (ac.hasOriginalBlocks(warm->Z) || ac.hasOriginalBlocks(warm->Y))) {
    reduced_warm = *warm;
    ac.reduce(reduced_warm.Z, reduced_warm.Y);
    solve_warm = &reduced_warm;
  }
  W.clock.close(&T::prepare);
  SolverResult res = solveDirect(C.prepared, W, solve_warm, options_, t0);
  if (reduced) {
    // Back to the original blocks: the final Y exactly (T Y' T', same objective). The checkpoint
    // stays in the reduced blocks: the next, nearby problem (the controller's next step) has the
    // same reduced block sizes, its basis has the same leading columns (the variables'
    // coefficients) and its last column follows the constant's direction, so the reduced iterate
    // is the right correspondence; expanding it with this T and reducing with the next one mixed
    // that direction into the complement and made the warm solves stall (measured: N = 3 p99
    // iterations 37 instead of 21). A warm start whose Z/Y do not match the reduced sizes uses x only.
    if (options_.result_matrices) ac.expand(res.Z, res.Y, 0.0);
    res.solve_time_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  }
  W.clock.close(&T::finish);
  W.timings.iterations = res.iterations;
  W.timings.solves = 1;
  res.timings = W.timings;
  return res;
}

}  // namespace scv::sdp
