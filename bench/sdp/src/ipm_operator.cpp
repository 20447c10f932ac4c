// The operator F(x) = sum_i F_i x_i and its adjoint F*(S)_i = F_i . S on the groups' storage, and
// the conversions between the groups' interleaved storage and one matrix per block. Shared by the
// phases (start, residuals, direction).
#include <algorithm>

#include "ipm_work.hpp"

namespace scv::sdp::ipm {

// Group storage <-> one matrix per block.
void loadGroups(const Prepared& P, const std::vector<MatrixXd>& M, Buf GroupWork::*dst, IpmWork& W) {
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
void storeGroups(const Prepared& P, const IpmWork& W, Buf GroupWork::*src, std::vector<MatrixXd>& M) {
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

namespace {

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
}  // namespace

void applyOperatorGroups(const Prepared& P, const VectorXd& x, IpmWork& W, Buf GroupWork::*out) {
  for (size_t q = 0; q < P.groups.size(); ++q) {
    const Group& g = P.groups[q];
    if (g.L == 1)
      applyOperatorGroup<1>(g, x, (W.g[q].*out).data());
    else
      applyOperatorGroup<lanes::kLanes>(g, x, (W.g[q].*out).data());
  }
}

namespace {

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
}  // namespace

void applyAdjointGroups(const Prepared& P, IpmWork& W, Buf GroupWork::*src, VectorXd& out) {
  for (size_t q = 0; q < P.groups.size(); ++q) {
    const Group& g = P.groups[q];
    GroupWork& w = W.g[q];
    if (g.L == 1)
      adjointGroup<1>(g, (w.*src).data(), w.adj.data());
    else
      adjointGroup<lanes::kLanes>(g, (w.*src).data(), w.adj.data());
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

}  // namespace scv::sdp::ipm
