// Phase "problem pattern and preparation": the structure of the F_i (i >= 1) per block, the lane
// groups (ipm_lanes.hpp) and the workspace's sizes, built once per pattern (IpmSolver's cache);
// F_0 and c loaded per solve.
#include <algorithm>
#include <cmath>
#include <iterator>
#include <set>
#include <tuple>
#include <utility>

#include "ipm_work.hpp"

namespace scv::sdp::ipm {

lanes::SchurPattern Group::pattern() const {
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

namespace {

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

}  // namespace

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

void IpmWork::resize(const Prepared& P) {
  const size_t nb = P.blocks.size();
  g.resize(P.groups.size());
  size_t nmax = 1;
  for (size_t q = 0; q < P.groups.size(); ++q) {
    const Group& G = P.groups[q];
    GroupWork& w = g[q];
    const size_t sz = G.flatSize();
    for (Buf* v : {&w.Z,   &w.Y,  &w.AX, &w.Rp, &w.AdX, &w.dZ, &w.dY,    &w.S,      &w.Zinv,   &w.dZa,
                   &w.dYa, &w.P1, &w.LZ, &w.UZ, &w.LY,  &w.UY, &w.probe, &w.best_Z, &w.best_Y, &w.G})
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

}  // namespace scv::sdp::ipm
