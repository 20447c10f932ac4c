// Phase "Schur complement": H_ij = tr(F_i Z^-1 F_j Y), formed group by group by the Schur kernels
// (ipm_lanes.hpp) into the groups' pair sums and added to H block by block in block order (the
// order in which one block at a time adds them); then its Cholesky factorisation, regularised when
// linearly dependent F_i make H singular.
#include <vector>

#include "ipm_work.hpp"

namespace scv::sdp::ipm {

void formSchur(const Prepared& P, IpmWork& W) {
  const int m = P.m;
  const int nb = static_cast<int>(P.blocks.size());
  const int ng = static_cast<int>(P.groups.size());
  MatrixXd& H = W.H;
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
}

bool factorSchur(const Prepared& P, IpmWork& W) {
  const int m = P.m;
  const MatrixXd& H = W.H;
  const dense::Kernels& kH = dense::kernelsFor(m);
  bool h_ok = kH.cholesky(H.data(), W.LH.data(), W.UH.data(), m);
  // Linearly dependent F_i make H singular: regularise its diagonal, increasingly, before giving up.
  const double hdiag = H.diagonal().cwiseAbs().maxCoeff();
  for (double reg = 1e-14; !h_ok && reg <= 1e-6; reg *= 100.0) {
    W.Hreg = H;
    W.Hreg.diagonal().array() += reg * hdiag;
    h_ok = kH.cholesky(W.Hreg.data(), W.LH.data(), W.UH.data(), m);
  }
  return h_ok;
}

}  // namespace scv::sdp::ipm
