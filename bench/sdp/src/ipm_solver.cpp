#include "scv/sdp/ipm_solver.hpp"

#include "scv/sdp/arrow_compression.hpp"
#include "scv/sdp/ipm_validation.hpp"
#include "scv/sdp/small_dense.hpp"
#include "ipm_lanes.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iterator>
#include <limits>
#include <new>
#include <set>
#include <tuple>
#include <stdexcept>
#include <utility>

// Per-phase cycle counts of the iteration, for profiling (docs/performance.md "Dense kernels"):
// configure with -DSCV_IPM_PROFILE=ON (x86) and the process prints them at exit.
#if defined(SCV_IPM_PROFILE)
#include <x86intrin.h>
namespace {
struct PhaseTimes {
  unsigned long long t[12] = {};
  unsigned long long last = 0;
  long iterations = 0, solves = 0;
  ~PhaseTimes() {
    const char* names[] = {"factor",   "residuals", "schur",    "schur_chol", "pred_rhs", "pred_dir",
                           "pred_step", "corr_rhs", "corr_dir", "corr_step",  "update"};
    std::fprintf(stderr, "ipm phases over %ld iterations (TSC cycles per iteration):\n", iterations);
    for (int i = 0; i < 11; ++i) std::fprintf(stderr, "  %-10s %8.0f\n", names[i], double(t[i]) / iterations);
    std::fprintf(stderr, "  setup (warm start, restoration; per solve, %ld solves) %8.0f\n", solves,
                 double(t[11]) / std::max(solves, 1L));
  }
} g_phases;
// closes the phase that ran since the previous mark (k < 0: only restarts the clock)
inline void phase(int k) {
  const unsigned long long now = __rdtsc();
  if (k >= 0) g_phases.t[k] += now - g_phases.last;
  g_phases.last = now;
}
}  // namespace
#define SCV_IPM_PHASE(k) phase(k)
#define SCV_IPM_COUNT_ITERATION() (++g_phases.iterations)
#define SCV_IPM_COUNT_SOLVE() (++g_phases.solves)
#else
#define SCV_IPM_PHASE(k) ((void)0)
#define SCV_IPM_COUNT_ITERATION() ((void)0)
#define SCV_IPM_COUNT_SOLVE() ((void)0)
#endif

namespace scv::sdp {

const char* toString(SolverStatus s) {
  switch (s) {
    case SolverStatus::kOptimal: return "optimal";
    case SolverStatus::kInfeasible: return "infeasible";
    case SolverStatus::kUnbounded: return "unbounded";
    case SolverStatus::kMaxIterations: return "max_iter";
    case SolverStatus::kNumericalError: return "numerical_error";
    case SolverStatus::kTimeBudgetExceeded: return "time_budget_exceeded";
    case SolverStatus::kNearOptimal: return "near_optimal";
  }
  return "unknown";
}

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using Clock = std::chrono::steady_clock;

struct Ent {
  int r, c;
  double v;
};
// The part of one F_i that lies in one block.
struct VarBlock {
  int var;
  std::vector<Ent> ents;  // upper triangle
  std::vector<int> rows;  // distinct row indices of the full symmetric pattern
  std::vector<int> pos_r, pos_c;  // positions of each entry's row and column in `rows`
};
struct Block {
  int n;
  const dense::Kernels* k = nullptr;  // the dense kernels for size n
  MatrixXd F0;
  std::vector<VarBlock> vars;
};
// Storage of the iteration's matrices: 64-byte aligned (the lane kernels load 32-byte vectors).
template <class T>
struct AlignedAllocator {
  using value_type = T;
  AlignedAllocator() = default;
  template <class U>
  AlignedAllocator(const AlignedAllocator<U>&) {}
  T* allocate(size_t k) { return static_cast<T*>(::operator new(k * sizeof(T), std::align_val_t(64))); }
  void deallocate(T* q, size_t) { ::operator delete(q, std::align_val_t(64)); }
  template <class U>
  bool operator==(const AlignedAllocator<U>&) const { return true; }
  template <class U>
  bool operator!=(const AlignedAllocator<U>&) const { return false; }
};
using Buf = std::vector<double, AlignedAllocator<double>>;

// The unit the iteration works on: one block (L = 1), or four blocks of one size with one
// sparsity pattern up to zeros stored interleaved (L = 4, ipm_lanes.hpp). The pattern is the union
// of the members' (variables, rows, entries), each list in the order the one-block code uses, with
// one value per lane (0 where a member lacks the entry): the lane code then performs per lane the
// operations of its block alone, plus additions of exact zeros.
struct Group {
  int n = 0, L = 1;
  std::vector<int> blocks;  // lane -> block index (ascending)
  const dense::Kernels* k = nullptr;        // one-block kernels of size n
  const lanes::LaneKernels* lk = nullptr;   // L == 4
  lanes::SchurFn schur = nullptr;
  std::vector<int> var_index, rows_start, rows, ent_start, ent_r, ent_c, pos_r, pos_c, need_start, need, off1, off2,
      star_k;
  Buf ent_v, half_v;  // L values per entry (aligned: read as lane vectors)
  int max_rows = 1;
  std::vector<int> pair_h;  // per Schur pair (a, c >= a): the offset of H(var c, var a)
  // The operator by output element (applyOperatorGroup): per upper-triangle element (r <= c) with
  // entries, its offsets r + c n and c + r n and its entries (ascending variable order: the order
  // in which variable by variable the entries were added to it); per entry its variable.
  std::vector<int> op_start, op_off1, op_off2, op_ent, ent_x;
  Buf F0;                   // n x n x L, interleaved

  lanes::SchurPattern pattern() const {
    lanes::SchurPattern p;
    p.n = n;
    p.nv = static_cast<int>(var_index.size());
    p.lanes = L;
    p.rows_start = rows_start.data();
    p.rows = rows.data();
    p.ent_start = ent_start.data();
    p.ent_r = ent_r.data();
    p.ent_c = ent_c.data();
    p.pos_r = pos_r.data();
    p.pos_c = pos_c.data();
    p.ent_v = ent_v.data();
    p.need_start = need_start.data();
    p.need = need.data();
    p.off1 = off1.data();
    p.off2 = off2.data();
    p.half_v = half_v.data();
    p.star_k = star_k.data();
    return p;
  }
};

struct Prepared {
  int m = 0;
  int ntot = 0;
  std::vector<Block> blocks;
  std::vector<Group> groups;                 // every block in exactly one group
  std::vector<int> block_group, block_lane;  // block -> its group and lane
  std::vector<double> normFi;  // Frobenius norms of the F_i (the cold start's scaling)
  // The constant data, loaded per solve (setConstant).
  VectorXd c;
  double normF0 = 0.0, normC = 0.0;
};

// The union over the blocks `set` of variable v's rows and upper-triangle entries.
void unionPattern(const Prepared& P, const std::vector<int>& set, int v, std::set<int>& rows,
                  std::set<std::pair<int, int>>& ents) {
  for (int b : set)
    for (const VarBlock& vb : P.blocks[b].vars)
      if (vb.var == v) {
        rows.insert(vb.rows.begin(), vb.rows.end());
        for (const Ent& e : vb.ents) ents.insert({e.r, e.c});
      }
}

// SchurPattern::star_k of variable v over the blocks `set` (the union of their entries): k if
// every entry lies in row / column k and the union has at least 3 rows (with 1-2 rows the general
// form is as cheap), else -1.
int starIndex(const Prepared& P, const std::vector<int>& set, int v) {
  std::set<int> rows;
  std::set<std::pair<int, int>> ents;
  unionPattern(P, set, v, rows, ents);
  if (rows.size() < 3) return -1;
  for (int k : {ents.begin()->first, ents.begin()->second}) {
    bool all = true;
    for (const auto& [r, c] : ents) all = all && (r == k || c == k);
    if (all) return k;
  }
  return -1;
}

// The group of `members` (blocks of P, one size; their entries in increasing (row, col) per
// variable); `set` (members among them) decides the star variables.
Group makeGroup(const Prepared& P, const std::vector<int>& members, const std::vector<int>& set) {
  Group g;
  g.blocks = members;
  g.L = static_cast<int>(members.size());
  const int L = g.L;
  g.n = P.blocks[members[0]].n;
  g.k = P.blocks[members[0]].k;
  // union of the variables, then per variable the union of rows and of entries
  std::set<int> vars;
  for (int b : members)
    for (const VarBlock& vb : P.blocks[b].vars) vars.insert(vb.var);
  std::vector<std::vector<int>> later_rows;
  for (int v : vars) {
    std::set<int> rows;
    std::set<std::pair<int, int>> ents;
    unionPattern(P, members, v, rows, ents);
    const std::vector<int> rv(rows.begin(), rows.end());
    g.var_index.push_back(v);
    g.rows_start.push_back(static_cast<int>(g.rows.size()));
    g.rows.insert(g.rows.end(), rv.begin(), rv.end());
    g.max_rows = std::max(g.max_rows, static_cast<int>(rv.size()));
    g.ent_start.push_back(static_cast<int>(g.ent_r.size()));
    for (const auto& [r, c] : ents) {
      g.ent_r.push_back(r);
      g.ent_c.push_back(c);
      g.pos_r.push_back(static_cast<int>(std::lower_bound(rv.begin(), rv.end(), r) - rv.begin()));
      g.pos_c.push_back(static_cast<int>(std::lower_bound(rv.begin(), rv.end(), c) - rv.begin()));
      g.off1.push_back(r + c * g.n);
      g.off2.push_back(c + r * g.n);
      for (int l = 0; l < L; ++l) {
        double val = 0.0;
        for (const VarBlock& vb : P.blocks[members[l]].vars)
          if (vb.var == v)
            for (const Ent& e : vb.ents)
              if (e.r == r && e.c == c) val = e.v;
        g.ent_v.push_back(val);
        g.half_v.push_back(r == c ? 0.5 * val : val);
      }
    }
    later_rows.push_back(rv);
  }
  g.rows_start.push_back(static_cast<int>(g.rows.size()));
  g.ent_start.push_back(static_cast<int>(g.ent_r.size()));
  for (int v : vars) g.star_k.push_back(starIndex(P, set, v));
  // need[a]: the columns of G = Z^-1 F_a Y that the Schur complement reads, the union of the rows
  // of variables a, a+1, ...
  const int nv = static_cast<int>(g.var_index.size());
  std::vector<std::vector<int>> need(nv);
  std::vector<int> acc;
  for (int a = nv; a-- > 0;) {
    std::vector<int> u;
    std::set_union(acc.begin(), acc.end(), later_rows[a].begin(), later_rows[a].end(), std::back_inserter(u));
    acc = u;
    need[a] = std::move(u);
  }
  for (int a = 0; a < nv; ++a) {
    g.need_start.push_back(static_cast<int>(g.need.size()));
    g.need.insert(g.need.end(), need[a].begin(), need[a].end());
  }
  g.need_start.push_back(static_cast<int>(g.need.size()));
  for (int a = 0; a < nv; ++a)
    for (int c = a; c < nv; ++c) g.pair_h.push_back(g.var_index[a] * P.m + g.var_index[c]);
  {
    g.ent_x.assign(g.ent_r.size(), 0);
    std::vector<std::vector<int>> by_element(static_cast<size_t>(g.n) * g.n);
    for (int a = 0; a < nv; ++a)
      for (int e = g.ent_start[a]; e < g.ent_start[a + 1]; ++e) {
        g.ent_x[e] = g.var_index[a];
        by_element[g.off1[e]].push_back(e);
      }
    for (int c = 0; c < g.n; ++c)
      for (int r = 0; r <= c; ++r) {
        const std::vector<int>& list = by_element[r + c * g.n];
        if (list.empty()) continue;
        g.op_start.push_back(static_cast<int>(g.op_ent.size()));
        g.op_off1.push_back(r + c * g.n);
        g.op_off2.push_back(c + r * g.n);
        g.op_ent.insert(g.op_ent.end(), list.begin(), list.end());
      }
    g.op_start.push_back(static_cast<int>(g.op_ent.size()));
  }
  g.schur = lanes::scalarSchur(g.n);
  g.F0.assign(static_cast<size_t>(g.n) * g.n * L, 0.0);
  return g;
}

// Lane groups (SolverOptions::lanes): greedily, in block order, a block and the next three
// ungrouped blocks of its size whose patterns together are not much larger than each (the union's
// entries at most 1.5x the largest member's: the lanes do the union's work). Each block's entries
// must be in increasing (row, col) order per variable, the order of the union (LmiProblem and the
// arrow presolve produce them so); a block that is not stays alone. Everything else: groups of one.
// The sets of four are formed whatever the mode and decide the star variables (SchurPattern::star_k)
// on their union, so that a block computes the same with or without lanes.
void formGroups(Prepared& P, SolverOptions::Lanes mode) {
  const int nb = static_cast<int>(P.blocks.size());
  auto sortedEntries = [&](int b) {
    for (const VarBlock& vb : P.blocks[b].vars)
      for (size_t q = 1; q < vb.ents.size(); ++q)
        if (std::make_pair(vb.ents[q - 1].r, vb.ents[q - 1].c) >= std::make_pair(vb.ents[q].r, vb.ents[q].c))
          return false;
    return true;
  };
  auto entries = [&](const std::vector<int>& members) {
    std::set<std::tuple<int, int, int>> u;
    size_t largest = 0;
    for (int b : members) {
      size_t cnt = 0;
      for (const VarBlock& vb : P.blocks[b].vars)
        for (const Ent& e : vb.ents) {
          u.insert({vb.var, e.r, e.c});
          ++cnt;
        }
      largest = std::max(largest, cnt);
    }
    return std::make_pair(u.size(), largest);
  };
  const lanes::LaneKernels* (*kernels)(int) = nullptr;
  if (mode == SolverOptions::Lanes::kPortable) kernels = &lanes::portableKernels;
  if (mode == SolverOptions::Lanes::kAuto)
    kernels = lanes::avxKernels(1) != nullptr ? &lanes::avxKernels : &lanes::portableKernels;
  std::vector<int> assigned(nb, 0);
  P.block_group.assign(nb, -1);
  P.block_lane.assign(nb, 0);
  auto add = [&](const std::vector<int>& members, const std::vector<int>& set) {
    for (size_t l = 0; l < members.size(); ++l) {
      assigned[members[l]] = 1;
      P.block_group[members[l]] = static_cast<int>(P.groups.size());
      P.block_lane[members[l]] = static_cast<int>(l);
    }
    P.groups.push_back(makeGroup(P, members, set));
  };
  for (int b = 0; b < nb; ++b) {
    if (assigned[b]) continue;
    std::vector<int> set = {b};
    const int n = P.blocks[b].n;
    if (n <= dense::kMaxFixed && !P.blocks[b].vars.empty() && sortedEntries(b)) {
      for (int c = b + 1; c < nb && set.size() < static_cast<size_t>(lanes::kLanes); ++c) {
        if (assigned[c] || P.blocks[c].n != n || P.blocks[c].vars.empty() || !sortedEntries(c)) continue;
        std::vector<int> trial = set;
        trial.push_back(c);
        const auto [uni, largest] = entries(trial);
        if (2 * uni <= 3 * largest) set = trial;
      }
    }
    if (set.size() != static_cast<size_t>(lanes::kLanes)) set = {b};
    if (set.size() > 1 && kernels && kernels(n)) {
      add(set, set);
      P.groups.back().lk = kernels(n);
      P.groups.back().schur = P.groups.back().lk->schur;
    } else {
      for (int member : set) add({member}, set);
    }
  }
}

// The structure that depends on the F_i (i >= 1) and the block sizes only. p is validated.
Prepared preparePattern(const SdpProblem& p, SolverOptions::Lanes lanes_mode) {
  Prepared P;
  P.m = p.numVariables();
  P.ntot = p.totalDim();
  const int nb = p.numBlocks();
  P.blocks.resize(nb);
  for (int b = 0; b < nb; ++b) {
    P.blocks[b].n = p.blockDim(b);
    P.blocks[b].k = &dense::kernelsFor(P.blocks[b].n);
    P.blocks[b].F0 = MatrixXd::Zero(P.blocks[b].n, P.blocks[b].n);
  }
  std::vector<std::vector<Ent>> per_block(nb);
  for (int i = 1; i <= P.m; ++i) {
    for (auto& v : per_block) v.clear();
    for (const SdpEntry& e : p.F[i]) per_block[e.block].push_back({e.row, e.col, e.value});
    for (int b = 0; b < nb; ++b) {
      if (per_block[b].empty()) continue;
      VarBlock vb{i - 1, per_block[b], {}, {}, {}};
      for (const Ent& e : vb.ents) {
        vb.rows.push_back(e.r);
        vb.rows.push_back(e.c);
      }
      std::sort(vb.rows.begin(), vb.rows.end());
      vb.rows.erase(std::unique(vb.rows.begin(), vb.rows.end()), vb.rows.end());
      for (const Ent& e : vb.ents) {
        vb.pos_r.push_back(static_cast<int>(std::lower_bound(vb.rows.begin(), vb.rows.end(), e.r) - vb.rows.begin()));
        vb.pos_c.push_back(static_cast<int>(std::lower_bound(vb.rows.begin(), vb.rows.end(), e.c) - vb.rows.begin()));
      }
      P.blocks[b].vars.push_back(std::move(vb));
    }
  }
  P.normFi.assign(P.m, 0.0);
  for (const Block& B : P.blocks)
    for (const VarBlock& vb : B.vars)
      for (const Ent& e : vb.ents) P.normFi[vb.var] += (e.r == e.c ? 1.0 : 2.0) * e.v * e.v;
  for (double& v : P.normFi) v = std::sqrt(v);
  formGroups(P, lanes_mode);
  return P;
}

// F_0 and c of p (validated, with P's pattern) into P.
void setConstant(Prepared& P, const SdpProblem& p) {
  for (Block& B : P.blocks) B.F0.setZero();
  for (const SdpEntry& e : p.F[0]) {
    P.blocks[e.block].F0(e.row, e.col) = e.value;
    P.blocks[e.block].F0(e.col, e.row) = e.value;
  }
  for (Group& g : P.groups) {
    const int nn = g.n * g.n;
    for (int l = 0; l < g.L; ++l) {
      const double* f = P.blocks[g.blocks[l]].F0.data();
      for (int q = 0; q < nn; ++q) g.F0[static_cast<size_t>(q) * g.L + l] = f[q];
    }
  }
  P.c = p.c;
  double f0 = 0.0;
  for (const Block& b : P.blocks) f0 += b.F0.squaredNorm();
  P.normF0 = std::sqrt(f0);
  P.normC = P.c.norm();
}

// One group's matrices in the iteration (n x n x L each, interleaved as Group::F0).
struct GroupWork {
  Buf Z, Y, AX, Rp, AdX, dZ, dY, S, Zinv, dZa, dYa, P1, LZ, UZ, LY, UY, probe, best_Z, best_Y, Tt, G;
  Buf stage, adj;  // Schur pair sums and adjoint sums, L per pair / variable
};

// The workspaces of the iteration, sized once per prepared pattern (Workspace::resize): the loop
// allocates nothing. The iterate lives in the groups (GroupWork).
struct Workspace {
  std::vector<GroupWork> g;
  // a binding lane's matrices copied out for the one-block step length (U, X, dX, scratch)
  std::vector<double> lane_U, lane_X, lane_dX, lane_work;
  std::vector<unsigned> probed;  // per group: lanes found inside at the scan's probe
  std::vector<char> probed_valid;
  std::vector<double> probed_at;  // the limit of that probe
  std::vector<double> block_val;  // per block: one reduction's value (summed in block order)
  VectorXd best_x;
  MatrixXd H, Hreg, LH, UH;  // the Schur complement, its regularised copy, its Cholesky factors
  VectorXd rd, rhs, dx, fy, r;

  void resize(const Prepared& P) {
    const size_t nb = P.blocks.size();
    g.resize(P.groups.size());
    size_t nmax = 1;
    for (size_t q = 0; q < P.groups.size(); ++q) {
      const Group& G = P.groups[q];
      GroupWork& w = g[q];
      const size_t sz = static_cast<size_t>(G.n) * G.n * G.L;
      for (Buf* v : {&w.Z, &w.Y, &w.AX, &w.Rp, &w.AdX, &w.dZ, &w.dY, &w.S, &w.Zinv, &w.dZa, &w.dYa, &w.P1, &w.LZ,
                     &w.UZ, &w.LY, &w.UY, &w.probe, &w.best_Z, &w.best_Y, &w.G})
        v->assign(sz, 0.0);
      w.Tt.assign(static_cast<size_t>(G.n) * G.max_rows * G.L, 0.0);
      w.stage.assign(G.pair_h.size() * G.L, 0.0);
      w.adj.assign(G.var_index.size() * G.L, 0.0);
      nmax = std::max(nmax, static_cast<size_t>(G.n));
    }
    for (auto* v : {&lane_U, &lane_X, &lane_dX, &lane_work}) v->assign(nmax * nmax, 0.0);
    probed.assign(P.groups.size(), 0u);
    probed_valid.assign(P.groups.size(), 0);
    probed_at.assign(P.groups.size(), 0.0);
    block_val.assign(nb, 0.0);
    H.setZero(P.m, P.m);
    Hreg.setZero(P.m, P.m);
    LH.setZero(P.m, P.m);
    UH.setZero(P.m, P.m);
    for (auto* v : {&rd, &rhs, &dx, &fy, &r, &best_x}) v->setZero(P.m);
  }
};

// The sum of elem(0) ... elem(s - 1) in the order of Eigen 3.4's vectorised reduction with
// 2-double packets (SSE2: the baseline build's `M.squaredNorm()`, `A.cwiseProduct(B).sum()`):
// two packet accumulators over groups of four, combined, then the odd tail. Written out so that the
// lanes reproduce the one-block code's sums exactly (and independently of Eigen's build flags).
// L interleaved sequences at once (lane l: elem(L k + l)) into out[0 .. L), the same order per lane.
template <int L, class F>
inline void eigenOrderSum(int s, F elem, double* out) {
  double p0[L], p1[L], q0[L], q1[L];
  if (s < 2) {
    for (int l = 0; l < L; ++l) out[l] = s == 1 ? elem(l) : 0.0;
    return;
  }
  const int end2 = (s / 4) * 4, end = (s / 2) * 2;
  for (int l = 0; l < L; ++l) {
    p0[l] = elem(l);
    p1[l] = elem(L + l);
  }
  if (end > 2) {
    for (int l = 0; l < L; ++l) {
      q0[l] = elem(2 * L + l);
      q1[l] = elem(3 * L + l);
    }
    for (int i = 4; i < end2; i += 4)
      for (int l = 0; l < L; ++l) {
        p0[l] += elem(i * L + l);
        p1[l] += elem((i + 1) * L + l);
        q0[l] += elem((i + 2) * L + l);
        q1[l] += elem((i + 3) * L + l);
      }
    for (int l = 0; l < L; ++l) {
      p0[l] += q0[l];
      p1[l] += q1[l];
    }
    if (end > end2)
      for (int l = 0; l < L; ++l) {
        p0[l] += elem(end2 * L + l);
        p1[l] += elem((end2 + 1) * L + l);
      }
  }
  for (int l = 0; l < L; ++l) {
    out[l] = p0[l] + p1[l];
    for (int i = end; i < s; ++i) out[l] += elem(i * L + l);
  }
}

// Per block of group g: W.block_val[block] = eigenOrderSum over the block's n^2 elements of f(q),
// q the element's index in the interleaved arrays.
template <class F>
inline void blockSums(const Group& g, Workspace& W, F f) {
  double v[lanes::kLanes];
  if (g.L == 1) eigenOrderSum<1>(g.n * g.n, f, v);
  else eigenOrderSum<lanes::kLanes>(g.n * g.n, f, v);
  for (int l = 0; l < g.L; ++l) W.block_val[g.blocks[l]] = v[l];
}

// The sum of W.block_val in block order (the one-block loop's accumulation order).
inline double sumInBlockOrder(const Workspace& W) {
  double t = 0.0;
  for (double v : W.block_val) t += v;
  return t;
}

// M = (M + M') / 2 per lane (as symmetrize below, on the interleaved storage)
template <int L>
inline void symmetrizeLanes(int n, double* __restrict M) {
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < j; ++i) {
      double* __restrict u = M + (static_cast<size_t>(j) * n + i) * L;  // (i, j) and (j, i): disjoint
      double* __restrict v = M + (static_cast<size_t>(i) * n + j) * L;
      for (int l = 0; l < L; ++l) u[l] = v[l] = 0.5 * (u[l] + v[l]);
    }
}
inline void symmetrizeGroup(const Group& g, double* M) {
  if (g.L == 1) symmetrizeLanes<1>(g.n, M);
  else symmetrizeLanes<lanes::kLanes>(g.n, M);
}

// The dense kernels on a group's storage: the one-block kernels (L = 1) or the lane kernels.
inline bool groupCholesky(const Group& g, const double* A, double* Lf, double* U) {
  return g.L == 1 ? g.k->cholesky(A, Lf, U, g.n) : g.lk->cholesky(A, Lf, U);
}
// Bit l set iff lane l of A + t B is positive definite (allLanes(g): all of them).
inline unsigned groupPositiveDefinite(const Group& g, const double* A, const double* B, double t, double* work) {
  return g.L == 1 ? (g.k->positiveDefinite(A, B, t, work, g.n) ? 1u : 0u) : g.lk->positiveDefinite(A, B, t, work);
}
inline unsigned allLanes(const Group& g) { return (1u << g.L) - 1; }
inline void groupRightSolve(const Group& g, const double* Lf, const double* U, double* T) {
  if (g.L == 1) g.k->rightSolve(Lf, U, T, g.n);
  else g.lk->rightSolve(Lf, U, T);
}
// C = A B, or C += A B with add
inline void groupMultiply(const Group& g, const double* A, const double* B, double* C, bool add) {
  if (g.L == 1) (add ? g.k->multiplyAdd : g.k->multiply)(A, B, C, g.n);
  else (add ? g.lk->multiplyAdd : g.lk->multiply)(A, B, C);
}

inline void setIdentityGroup(const Group& g, double* M) {
  const int n = g.n, L = g.L;
  std::fill(M, M + static_cast<size_t>(n) * n * L, 0.0);
  for (int i = 0; i < n; ++i)
    for (int l = 0; l < L; ++l) M[(static_cast<size_t>(i) * n + i) * L + l] = 1.0;
}

// Group storage <-> one matrix per block.
void loadGroups(const Prepared& P, const std::vector<MatrixXd>& M, Buf GroupWork::*dst, Workspace& W) {
  for (size_t q = 0; q < P.groups.size(); ++q) {
    const Group& g = P.groups[q];
    double* out = (W.g[q].*dst).data();
    const int nn = g.n * g.n;
    for (int l = 0; l < g.L; ++l) {
      const double* m = M[g.blocks[l]].data();
      for (int k = 0; k < nn; ++k) out[static_cast<size_t>(k) * g.L + l] = m[k];
    }
  }
}
void storeGroups(const Prepared& P, const Workspace& W, Buf GroupWork::*src, std::vector<MatrixXd>& M) {
  M.resize(P.blocks.size());
  for (size_t q = 0; q < P.groups.size(); ++q) {
    const Group& g = P.groups[q];
    const double* in = (W.g[q].*src).data();
    const int nn = g.n * g.n;
    for (int l = 0; l < g.L; ++l) {
      MatrixXd& m = M[g.blocks[l]];
      m.resize(g.n, g.n);
      for (int k = 0; k < nn; ++k) m.data()[k] = in[static_cast<size_t>(k) * g.L + l];
    }
  }
}

// applyOperator on the groups: (W.g[q].*out) = sum_i F_i x_i, per lane. Element by element: the
// entries that fall on it summed in a register, in ascending variable order (the order in which
// adding the variables' entries one variable at a time sums them; a scatter of read-modify-writes
// into memory is latency-bound where several variables share an element). Each entry adds
// h = val x_i at (r, c) and at (c, r), which on the diagonal (val halved) adds h twice. A variable
// with x_i = 0 adds +-0, which changes no sum (a sum of these terms is never -0).
template <int L>
void applyOperatorGroup(const Group& g, const VectorXd& x, double* __restrict o) {
  std::fill(o, o + static_cast<size_t>(g.n) * g.n * L, 0.0);
  const double* __restrict hv = g.half_v.data();
  const int ne = static_cast<int>(g.op_off1.size());
  for (int p = 0; p < ne; ++p) {
    double acc[L];
    for (int l = 0; l < L; ++l) acc[l] = 0.0;
    const bool diagonal = g.op_off1[p] == g.op_off2[p];
    for (int k = g.op_start[p]; k < g.op_start[p + 1]; ++k) {
      const int e = g.op_ent[k];
      const double xi = x[g.ent_x[e]];
      const double* v = hv + static_cast<size_t>(e) * L;
      for (int l = 0; l < L; ++l) {
        const double h = v[l] * xi;
        acc[l] += h;
        if (diagonal) acc[l] += h;
      }
    }
    double* o1 = o + static_cast<size_t>(g.op_off1[p]) * L;
    double* o2 = o + static_cast<size_t>(g.op_off2[p]) * L;
    for (int l = 0; l < L; ++l) o1[l] = o2[l] = acc[l];
  }
}
void applyOperatorGroups(const Prepared& P, const VectorXd& x, Workspace& W, Buf GroupWork::*out) {
  for (size_t q = 0; q < P.groups.size(); ++q) {
    const Group& g = P.groups[q];
    if (g.L == 1) applyOperatorGroup<1>(g, x, (W.g[q].*out).data());
    else applyOperatorGroup<lanes::kLanes>(g, x, (W.g[q].*out).data());
  }
}

// applyAdjoint on the groups: out_i = sum over blocks (in block order) of F_i . S.
template <int L>
void adjointGroup(const Group& g, const double* __restrict sb, double* __restrict adj) {
  const int nv = static_cast<int>(g.var_index.size());
  const double* __restrict hv = g.half_v.data();
  for (int a = 0; a < nv; ++a) {
    double sum[L];
    for (int l = 0; l < L; ++l) sum[l] = 0.0;
    for (int e = g.ent_start[a]; e < g.ent_start[a + 1]; ++e) {
      const double* s1 = sb + static_cast<size_t>(g.off1[e]) * L;
      const double* s2 = sb + static_cast<size_t>(g.off2[e]) * L;
      const double* v = hv + static_cast<size_t>(e) * L;
      for (int l = 0; l < L; ++l) sum[l] += v[l] * (s1[l] + s2[l]);
    }
    for (int l = 0; l < L; ++l) adj[static_cast<size_t>(a) * L + l] = sum[l];
  }
}
void applyAdjointGroups(const Prepared& P, Workspace& W, Buf GroupWork::*src, VectorXd& out) {
  for (size_t q = 0; q < P.groups.size(); ++q) {
    const Group& g = P.groups[q];
    GroupWork& w = W.g[q];
    if (g.L == 1) adjointGroup<1>(g, (w.*src).data(), w.adj.data());
    else adjointGroup<lanes::kLanes>(g, (w.*src).data(), w.adj.data());
  }
  out.setZero(P.m);
  const int nb = static_cast<int>(P.blocks.size());
  for (int b = 0; b < nb; ++b) {
    const Group& g = P.groups[P.block_group[b]];
    const GroupWork& w = W.g[P.block_group[b]];
    const int l = P.block_lane[b], L = g.L;
    const int nv = static_cast<int>(g.var_index.size());
    for (int a = 0; a < nv; ++a) out[g.var_index[a]] += w.adj[static_cast<size_t>(a) * L + l];
  }
}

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
void restoreFeasibility(const Prepared& P, Workspace& W, const VectorXd& d, double margin, VectorXd& x,
                        std::vector<MatrixXd>& Z) {
  const int ng = static_cast<int>(P.groups.size());
  auto flat = [&](int q) { return static_cast<size_t>(P.groups[q].n) * P.groups[q].n * P.groups[q].L; };
  applyOperatorGroups(P, x, W, &GroupWork::AX);
  applyOperatorGroups(P, d, W, &GroupWork::AdX);
  loadGroups(P, Z, &GroupWork::Z, W);
  for (int q = 0; q < ng; ++q) {
    GroupWork& w = W.g[q];
    const double *ax = w.AX.data(), *f0 = P.groups[q].F0.data(), *z = w.Z.data();
    for (size_t i = 0, e = flat(q); i < e; ++i) w.S[i] = ax[i] - f0[i] - margin * z[i];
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
    for (size_t i = 0, e = flat(q); i < e; ++i) w.Z[i] = ax[i] - f0[i];
  }
  storeGroups(P, W, &GroupWork::Z, Z);
}

SolverResult solveDirect(const Prepared& P, Workspace& W, const WarmStart* warm, const SolverOptions& o,
                         Clock::time_point t0) {
  auto elapsedMs = [&]() { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); };
  SCV_IPM_PHASE(-1);
  SCV_IPM_COUNT_SOLVE();
  const int m = P.m;
  const int nb = static_cast<int>(P.blocks.size());

  SolverResult res;
  VectorXd x = VectorXd::Zero(m);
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
  const int ng = static_cast<int>(P.groups.size());
  loadGroups(P, Z, &GroupWork::Z, W);
  loadGroups(P, Y, &GroupWork::Y, W);
  SCV_IPM_PHASE(11);
  auto flat = [&](int q) { return static_cast<size_t>(P.groups[q].n) * P.groups[q].n * P.groups[q].L; };
  MatrixXd& H = W.H;
  VectorXd &rd = W.rd, &rhs = W.rhs, &dx = W.dx, &fy = W.fy;
  int stalled = 0;
  int first_z = 0, first_y = 0;  // the blocks that bound the last steps (stepLengths)
  // the best primal-feasible iterate (see below); its matrices in the workspace (no allocation)
  SolverResult best;
  double best_gap = std::numeric_limits<double>::infinity();
  int best_iter = -1;  // the iteration `best` is from
  res.status = SolverStatus::kMaxIterations;
  int iter = 0;
  for (;; ++iter) {
    SCV_IPM_PHASE(-1);
    SCV_IPM_COUNT_ITERATION();
    // Factorisations and residuals of the current iterate.
    bool ok = true;
    for (int q = 0; q < ng && ok; ++q) {
      const Group& g = P.groups[q];
      GroupWork& w = W.g[q];
      ok = groupCholesky(g, w.Z.data(), w.LZ.data(), w.UZ.data()) && groupCholesky(g, w.Y.data(), w.LY.data(), w.UY.data());
      if (ok) {
        setIdentityGroup(g, w.Zinv.data());
        groupRightSolve(g, w.LZ.data(), w.UZ.data(), w.Zinv.data());
      }
    }
    if (!ok) {
      res.status = SolverStatus::kNumericalError;
      break;
    }
    SCV_IPM_PHASE(0);
    applyOperatorGroups(P, x, W, &GroupWork::AX);
    for (int q = 0; q < ng; ++q) {
      GroupWork& w = W.g[q];
      const double *ax = w.AX.data(), *f0 = P.groups[q].F0.data(), *z = w.Z.data();
      double* rp = w.Rp.data();
      for (size_t i = 0, e = flat(q); i < e; ++i) rp[i] = ax[i] - f0[i] - z[i];
    }
    // three sums over the blocks, each in block order
    for (int q = 0; q < ng; ++q) blockSums(P.groups[q], W, [&](size_t i) { return W.g[q].Rp[i] * W.g[q].Rp[i]; });
    const double rp2 = sumInBlockOrder(W);
    for (int q = 0; q < ng; ++q)
      blockSums(P.groups[q], W, [&](size_t i) { return P.groups[q].F0[i] * W.g[q].Y[i]; });
    const double dobj = sumInBlockOrder(W);
    for (int q = 0; q < ng; ++q) blockSums(P.groups[q], W, [&](size_t i) { return W.g[q].Z[i] * W.g[q].Y[i]; });
    const double zy = sumInBlockOrder(W);
    applyAdjointGroups(P, W, &GroupWork::Y, fy);
    rd = P.c - fy;
    const double pobj = P.c.dot(x);
    const double mu = zy / n_total;
    res.primal_objective = pobj;
    res.dual_objective = dobj;
    res.primal_infeasibility = std::sqrt(rp2) / (1.0 + P.normF0);
    res.dual_infeasibility = rd.norm() / (1.0 + P.normC);
    res.relative_gap = std::max(std::fabs(pobj - dobj), zy) / (o.gap_offset + std::fabs(pobj) + std::fabs(dobj));
    res.iterations = iter;
    if (o.verbose)
      std::fprintf(stderr, "ipm %2d pobj %+.10e dobj %+.10e gap %.2e pinf %.2e dinf %.2e mu %.2e\n", iter, pobj,
                   dobj, res.relative_gap, res.primal_infeasibility, res.dual_infeasibility, mu);
    // Remember the best primal-feasible iterate: near the optimum of ill-conditioned problems
    // the dual residual can grow again, and a stall then returns this point (near_optimal).
    if (res.primal_infeasibility < o.feasibility_tolerance && res.dual_infeasibility < 1e-3 &&
        res.relative_gap < best_gap) {
      best_gap = res.relative_gap;
      best_iter = iter;
      best.primal_objective = res.primal_objective;
      best.dual_objective = res.dual_objective;
      best.primal_infeasibility = res.primal_infeasibility;
      best.dual_infeasibility = res.dual_infeasibility;
      best.relative_gap = res.relative_gap;
      W.best_x = x;
      for (int q = 0; q < ng; ++q) {
        W.g[q].best_Z = W.g[q].Z;
        W.g[q].best_Y = W.g[q].Y;
      }
    }
    if (o.checkpoint_gap > 0.0 && res.checkpoint.x.size() == 0 && res.relative_gap < o.checkpoint_gap &&
        res.primal_infeasibility < o.checkpoint_gap) {
      res.checkpoint.x = x;
      storeGroups(P, W, &GroupWork::Z, res.checkpoint.Z);
      storeGroups(P, W, &GroupWork::Y, res.checkpoint.Y);
      res.checkpoint.recentre = 0.0;
    }
    if (res.primal_infeasibility < o.feasibility_tolerance && res.dual_infeasibility < o.dual_feasibility_tolerance &&
        res.relative_gap < o.gap_tolerance) {
      res.status = SolverStatus::kOptimal;
      break;
    }
    // Infeasibility certificates: a dual ray (F(Y) ~ 0, F_0.Y > 0) or a primal ray.
    if (dobj > 0.0 && fy.norm() / dobj < 1e-8 && res.dual_infeasibility > o.feasibility_tolerance * 0.0 &&
        dobj > 1e6 * (1.0 + P.normC)) {
      res.status = SolverStatus::kInfeasible;
      break;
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
        break;
      }
    }
    // Stall: no better point for stall_iterations iterations after a usable one (near_optimal
    // below; the same point a later factorisation failure would return, found earlier), or at once
    // when the gap is 10x worse than that point's: the dual residual has blown up (on the
    // controller's problems it then grew on, it never recovered; docs/performance.md "IPM iterations").
    if (o.stall_iterations > 0 && best_gap < o.near_optimal_gap &&
        (iter - best_iter >= o.stall_iterations || (iter > best_iter && res.relative_gap > 10.0 * best_gap))) {
      res.status = SolverStatus::kNumericalError;
      break;
    }
    if (iter >= o.max_iterations) {
      res.status = SolverStatus::kMaxIterations;
      break;
    }
    if (o.time_budget_ms > 0.0 && elapsedMs() > o.time_budget_ms) {
      res.status = SolverStatus::kTimeBudgetExceeded;
      break;
    }

    // Schur complement H_ij = tr(F_i Z^-1 F_j Y), group by group into the groups' pair sums, then
    // added to H block by block in block order (the order in which one block at a time adds them).
    SCV_IPM_PHASE(1);
    for (int q = 0; q < ng; ++q) {
      const Group& g = P.groups[q];
      GroupWork& w = W.g[q];
      g.schur(g.pattern(), w.Zinv.data(), w.Y.data(), w.Tt.data(), w.G.data(), w.stage.data());
    }
    H.setZero();
    {
      double* h = H.data();
      for (int b = 0; b < nb; ++b) {
        const int q = P.block_group[b], l = P.block_lane[b], L = P.groups[q].L;
        const std::vector<int>& ph = P.groups[q].pair_h;
        const double* st = W.g[q].stage.data();
        if (L > 1 && l == 0 && P.groups[q].blocks.back() == b + L - 1) {
          // a group of consecutive blocks: its lanes one after the other per entry, in one pass
          for (size_t k = 0, e = ph.size(); k < e; ++k) {
            double v = h[ph[k]];
            for (int j = 0; j < L; ++j) v += st[k * L + j];
            h[ph[k]] = v;
          }
          b += L - 1;
          continue;
        }
        st += l;
        for (size_t k = 0, e = ph.size(); k < e; ++k) h[ph[k]] += st[k * L];
      }
    }
    // only one triangle was accumulated per pair (a <= c2 in block order, which follows variable order)
    for (int i = 0; i < m; ++i)
      for (int j = i + 1; j < m; ++j) {
        const double s = H(i, j) + H(j, i);
        H(i, j) = H(j, i) = s;
      }
    SCV_IPM_PHASE(2);
    const dense::Kernels& kH = dense::kernelsFor(m);
    bool h_ok = kH.cholesky(H.data(), W.LH.data(), W.UH.data(), m);
    // Linearly dependent F_i make H singular: regularise its diagonal, increasingly, before giving up.
    const double hdiag = H.diagonal().cwiseAbs().maxCoeff();
    for (double reg = 1e-14; !h_ok && reg <= 1e-6; reg *= 100.0) {
      W.Hreg = H;
      W.Hreg.diagonal().array() += reg * hdiag;
      h_ok = kH.cholesky(W.Hreg.data(), W.LH.data(), W.UH.data(), m);
    }
    if (!h_ok) {
      res.status = SolverStatus::kNumericalError;
      break;
    }

    // P1 = (Z^-1 M Y)' = (Y M) Z^-1 (M, Y, Z symmetric): right solves (small_dense.hpp); the
    // results are symmetrised, so the transpose does not matter. add: Y M is added to P1.
    auto yTimesSolve = [&](int q, const Buf& M, bool add) {
      const Group& g = P.groups[q];
      GroupWork& w = W.g[q];
      groupMultiply(g, w.Y.data(), M.data(), w.P1.data(), add);
      groupRightSolve(g, w.LZ.data(), w.UZ.data(), w.P1.data());
    };
    bool refine_h = true;  // cleared by the predictor's solve when its first refinement was not needed
    auto solveDirection = [&](Buf GroupWork::*Sm) {
      applyAdjointGroups(P, W, Sm, rhs);
      rhs -= rd;
      dx = rhs;
      dense::choleskySolveVector(W.LH.data(), W.UH.data(), dx.data(), m);
      // Two steps of iterative refinement: H is ill-conditioned near the optimum and the dual
      // residual F(Y) - c inherits the solve's error.
      // The second is skipped when the first corrected dx by less than 1e-8 relative: such
      // corrections are the rounding of the residual H dx itself (measured over the 1 m step:
      // most first and second corrections are 1e-9 ... 1e-11 relative, the second no smaller than
      // the first), the refinement is for the ill-conditioned H whose corrections are 1e-2 ... 1e-6.
      // The corrector's solve (the same H) refines only if the predictor's first correction was
      // larger than that.
      for (int ref = 0; ref < (refine_h ? 2 : 0); ++ref) {
        W.r = rhs;
        W.r.noalias() -= H * dx;
        dense::choleskySolveVector(W.LH.data(), W.UH.data(), W.r.data(), m);
        dx += W.r;
        if (W.r.lpNorm<Eigen::Infinity>() <= 1e-8 * dx.lpNorm<Eigen::Infinity>()) {
          if (ref == 0) refine_h = false;
          break;
        }
      }
      applyOperatorGroups(P, dx, W, &GroupWork::AdX);
      for (int q = 0; q < ng; ++q) {
        GroupWork& w = W.g[q];
        {
          const double *adx = w.AdX.data(), *rp = w.Rp.data();
          double* dz = w.dZ.data();
          for (size_t i = 0, e = flat(q); i < e; ++i) dz[i] = adx[i] + rp[i];
        }
        // dY = Sm - Z^-1 AdX Y. Z^-1 products are Cholesky solves, not products with the explicit
        // inverse: that is as fast at these sizes but less accurate on the ill-conditioned Z near
        // the optimum (measured: the loop's iterations p99 35-40 instead of 18-24; docs/performance.md).
        yTimesSolve(q, w.AdX, false);
        const double *sm = (w.*Sm).data(), *p1 = w.P1.data();
        double* dy = w.dY.data();
        for (size_t i = 0, e = flat(q); i < e; ++i) dy[i] = sm[i] - p1[i];
        symmetrizeGroup(P.groups[q], dy);
      }
    };
    const double max_needed = 1.0 / o.step_fraction;
    // Step lengths >= max_needed are all capped alike: they are reported as max_needed.
    // Called with the smallest step found so far in the other blocks as the limit, most blocks
    // cost one Cholesky factorisation and only binding ones an eigenvalue computation; the blocks
    // that bound the previous call's steps go first, so that usually only they do. A lane group is
    // probed once, all four lanes at the limit of its first block's turn; a lane inside there is
    // inside at every later, smaller limit too (the cone is convex), which is what its own probe
    // would find; the other lanes get the one-block computation at their turn.
    auto stepLengths = [&](double& ap, double& ad) {
      ap = ad = max_needed;
      auto scan = [&](Buf GroupWork::*X, Buf GroupWork::*dX, Buf GroupWork::*Lf, Buf GroupWork::*Uf, int& first) {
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
      };
      ap = scan(&GroupWork::Z, &GroupWork::dZ, &GroupWork::LZ, &GroupWork::UZ, first_z);
      ad = scan(&GroupWork::Y, &GroupWork::dY, &GroupWork::LY, &GroupWork::UY, first_y);
    };
    SCV_IPM_PHASE(3);
    // A primal residual at the rounding level (the warm start's restored point is feasible and
    // steps keep it so: Rp shrinks by 1 - ap per iteration) is left out of the right-hand sides'
    // Z^-1 Rp Y: it would change them at the rounding level only. dZ = F(dx) + Rp keeps it.
    const bool rp_negligible = res.primal_infeasibility < 1e-14;
    // Predictor (affine scaling, sigma = 0).
    for (int q = 0; q < ng; ++q) {
      GroupWork& w = W.g[q];
      const double* y = w.Y.data();
      double* sm = w.S.data();
      if (rp_negligible) {
        for (size_t i = 0, e = flat(q); i < e; ++i) sm[i] = -y[i];  // Y is exactly symmetric
        continue;
      }
      yTimesSolve(q, w.Rp, false);  // (Z^-1 Rp Y)', as in the direction
      const double* p1 = w.P1.data();
      for (size_t i = 0, e = flat(q); i < e; ++i) sm[i] = -y[i] - p1[i];
      symmetrizeGroup(P.groups[q], sm);
    }
    SCV_IPM_PHASE(4);
    solveDirection(&GroupWork::S);
    SCV_IPM_PHASE(5);
    double ap, ad;
    stepLengths(ap, ad);
    SCV_IPM_PHASE(6);
    ap = std::min(1.0, ap);
    ad = std::min(1.0, ad);
    for (int q = 0; q < ng; ++q) {
      const GroupWork& w = W.g[q];
      blockSums(P.groups[q], W, [&](size_t i) { return (w.Z[i] + ap * w.dZ[i]) * (w.Y[i] + ad * w.dY[i]); });
    }
    const double zy_aff = sumInBlockOrder(W);
    const double sigma = std::clamp(std::pow(std::max(zy_aff, 0.0) / zy, o.sigma_exponent), 0.0, 1.0);
    // Corrector with the second-order term.
    for (int q = 0; q < ng; ++q) {
      GroupWork& w = W.g[q];
      w.dZa.swap(w.dZ);  // the predictor's direction; dZ, dY are overwritten by the corrector
      w.dYa.swap(w.dY);
      // One solve of the sum, not Z^-1 Rp Y from the predictor plus a second solve: the same
      // in exact arithmetic, but the rounding differs and lmi-ordinary's tie-broken law at the
      // 1e-7 stop moved by 2.5e-3 relative with it (LmiTieBreak.LawIsIndependentOfTheSolverPath).
      const Group& g = P.groups[q];
      groupMultiply(g, w.dYa.data(), w.dZa.data(), w.P1.data(), false);  // transposed, as above
      if (rp_negligible) groupRightSolve(g, w.LZ.data(), w.UZ.data(), w.P1.data());
      else yTimesSolve(q, w.Rp, true);
      const double sm_mu = sigma * mu;
      const double *zi = w.Zinv.data(), *y = w.Y.data(), *p1 = w.P1.data();
      double* sm = w.S.data();
      for (size_t i = 0, e = flat(q); i < e; ++i) sm[i] = sm_mu * zi[i] - y[i] - p1[i];
      symmetrizeGroup(g, sm);
    }
    SCV_IPM_PHASE(7);
    solveDirection(&GroupWork::S);
    SCV_IPM_PHASE(8);
    stepLengths(ap, ad);
    SCV_IPM_PHASE(9);
    {
      // Long steps mean the iterate is well centred: go closer to the boundary (as SDPT3 does).
      const double frac = o.max_step_fraction > o.step_fraction
                              ? std::clamp(0.9 + 0.09 * std::min(ap, ad), o.step_fraction, o.max_step_fraction)
                              : o.step_fraction;
      ap = std::min(1.0, frac * ap);
      ad = std::min(1.0, frac * ad);
    }
    if (!dx.allFinite()) {
      res.status = SolverStatus::kNumericalError;
      break;
    }
    if (o.verbose) std::fprintf(stderr, "      step primal %.3f dual %.3f sigma %.3f\n", ap, ad, sigma);
    x += ap * dx;
    for (int q = 0; q < ng; ++q) {
      GroupWork& w = W.g[q];
      double *z = w.Z.data(), *y = w.Y.data();
      const double *dz = w.dZ.data(), *dy = w.dY.data();
      for (size_t i = 0, e = flat(q); i < e; ++i) {
        z[i] += ap * dz[i];
        y[i] += ad * dy[i];
      }
    }
    SCV_IPM_PHASE(10);
    stalled = (ap < 1e-6 && ad < 1e-6) ? stalled + 1 : 0;
    if (stalled >= 3) {
      res.status = SolverStatus::kNumericalError;
      break;
    }
  }
  res.iterations = iter;
  res.x = std::move(x);
  const bool near_optimal =
      (res.status == SolverStatus::kNumericalError || res.status == SolverStatus::kMaxIterations) &&
      best_gap < o.near_optimal_gap;
  if (near_optimal) {
    const int its = res.iterations;
    WarmStart cp = std::move(res.checkpoint);
    res = std::move(best);
    res.x = W.best_x;
    res.checkpoint = std::move(cp);
    res.iterations = its;
    res.status = SolverStatus::kNearOptimal;
  }
  if (o.result_matrices) {  // the returned point's matrices
    storeGroups(P, W, near_optimal ? &GroupWork::best_Z : &GroupWork::Z, res.Z);
    storeGroups(P, W, near_optimal ? &GroupWork::best_Y : &GroupWork::Y, res.Y);
  }
  res.solve_time_ms = elapsedMs();
  return res;
}

}  // namespace

struct IpmSolver::Cache {
  bool valid = false;
  bool compress = false;                    // options().compress_arrows when it was prepared
  SolverOptions::Lanes lanes = SolverOptions::Lanes::kAuto;  // options().lanes when it was prepared
  std::vector<int> block_sizes;             // the input's pattern: block sizes and F_1..F_m
  std::vector<std::vector<SdpEntry>> F;     // (F[0] is not kept)
  ArrowCompression arrow;                   // compress: the presolve of the input
  Prepared prepared;                        // of the problem solveDirect sees
  Workspace work;                           // sized for `prepared`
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
  for (const Group& g : cache_->prepared.groups) k += g.L > 1 ? 1 : 0;
  return k;
}
bool IpmSolver::avxLanesAvailable() { return lanes::avxKernels(1) != nullptr; }

SolverResult IpmSolver::solve(const SdpProblem& problem, const WarmStart* warm) const {
  const auto t0 = Clock::now();
  if (!cache_) cache_ = std::make_unique<Cache>();
  Cache& C = *cache_;
  if (warm && warm->ray.size() > 0) {
    if (warm->ray.size() != problem.numVariables() || !warm->ray.allFinite())
      throw std::invalid_argument("IpmSolver::solve: WarmStart::ray must have one finite entry per variable (" +
                                  std::to_string(problem.numVariables()) + "), got " +
                                  std::to_string(warm->ray.size()) + (warm->ray.allFinite() ? "" : " with non-finite entries"));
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
    C.prepared = preparePattern(compress ? C.arrow.reduced : problem, options_.lanes);
    C.work.resize(C.prepared);
    C.block_sizes = problem.block_sizes;
    C.F.assign(problem.F.size(), {});
    for (size_t i = 1; i < problem.F.size(); ++i) C.F[i] = problem.F[i];
    C.compress = compress;
    C.lanes = options_.lanes;
    C.valid = true;
    ++C.preparations;
  }
  const bool reduced = compress && !C.arrow.blocks.empty();
  setConstant(C.prepared, reduced ? C.arrow.reduced : problem);
  if (!reduced) return solveDirect(C.prepared, C.work, warm, options_, t0);
  const ArrowCompression& ac = C.arrow;
  // A warm start in the original blocks is reduced (a copy); one already in the reduced blocks
  // (the controller's checkpoints) is used as it is.
  WarmStart reduced_warm;
  const WarmStart* solve_warm = warm;
  if (warm && (ac.hasOriginalBlocks(warm->Z) || ac.hasOriginalBlocks(warm->Y))) {
    reduced_warm = *warm;
    ac.reduce(reduced_warm.Z, reduced_warm.Y);
    solve_warm = &reduced_warm;
  }
  SolverResult res = solveDirect(C.prepared, C.work, solve_warm, options_, t0);
  // Back to the original blocks: the final Y exactly (T Y' T', same objective). The checkpoint
  // stays in the reduced blocks: the next, nearby problem (the controller's next step) has the
  // same reduced block sizes, its basis has the same leading columns (the variables'
  // coefficients) and its last column follows the constant's direction, so the reduced iterate
  // is the right correspondence; expanding it with this T and reducing with the next one mixed
  // that direction into the complement and made the warm solves stall (measured: N = 3 p99
  // iterations 37 instead of 21). A warm start whose Z/Y do not match the reduced sizes uses x only.
  if (options_.result_matrices) ac.expand(res.Z, res.Y, 0.0);
  res.solve_time_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  return res;
}

}  // namespace scv::sdp
