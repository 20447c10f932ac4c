// The lane kernels (ipm_lanes.hpp), included inside an anonymous namespace by
// ipm_lanes_portable.cpp (baseline instruction set) and ipm_lanes_avx.cpp (-mavx): internal linkage,
// so the two builds never share a symbol (an inline function of one build chosen by the linker for
// the other would run AVX code on a CPU without it). Only compiler builtins and intrinsics here, no
// library headers, for the same reason (std::integer_sequence below is used only at compile time).
//
// Every function is the one-block kernel of small_dense.cpp (or schurBlock of ipm_solver.cpp) with
// `double` replaced by V, a vector of kLanes doubles: the same operations in the same order per lane
// (GCC's generic vectors; no FMA is enabled in either build, so a * b + c rounds twice, as in the
// scalar code).

typedef double V __attribute__((vector_size(32), may_alias));
typedef long VMask __attribute__((vector_size(32)));
typedef double V2 __attribute__((vector_size(16)));

inline V splat(double x) { return V{x, x, x, x}; }

inline V vsqrt(V x) {
#if defined(__AVX__)
  return (V)_mm256_sqrt_pd((__m256d)x);
#elif defined(__SSE2__)
  V2 lo = {x[0], x[1]}, hi = {x[2], x[3]};
  lo = (V2)_mm_sqrt_pd((__m128d)lo);
  hi = (V2)_mm_sqrt_pd((__m128d)hi);
  return V{lo[0], lo[1], hi[0], hi[1]};
#else
  return V{__builtin_sqrt(x[0]), __builtin_sqrt(x[1]), __builtin_sqrt(x[2]), __builtin_sqrt(x[3])};
#endif
}

inline unsigned maskBits(VMask m) { return (m[0] ? 1u : 0u) | (m[1] ? 2u : 0u) | (m[2] ? 4u : 0u) | (m[3] ? 8u : 0u); }

// choleskyFixed of small_dense.cpp per lane. kAll: stop (false) at the first column where a lane
// fails; otherwise run on (a failed lane's later columns become NaN and fail too) and return the
// lanes that passed.
template <int n, bool kAll>
inline unsigned laneCholesky(const V* __restrict A, V* __restrict L) {
  VMask ok = {-1, -1, -1, -1};
  for (int j = 0; j < n; ++j) {
    V acc[n];
    const V* aj = A + j * n;
    for (int r = 0; r < n; ++r) acc[r] = aj[r];
    for (int k = 0; k < j; ++k) {
      const V* lk = L + k * n;
      const V l = lk[j];
      for (int r = 0; r < n; ++r) acc[r] -= lk[r] * l;
    }
    const V d = acc[j];
    ok &= (d > V{});  // also NaN
    const unsigned bits = maskBits(ok);
    if (kAll ? bits != 15u : bits == 0u) return kAll ? 0u : bits;
    const V s = vsqrt(d), inv = splat(1.0) / s;
    V* lj = L + j * n;
    for (int r = 0; r < n; ++r) lj[r] = r < j ? V{} : acc[r] * inv;
    lj[j] = s;
  }
  return maskBits(ok);
}

template <int n>
bool cholesky(const double* A_, double* L_, double* U_) {
  const V* A = reinterpret_cast<const V*>(A_);
  V* L = reinterpret_cast<V*>(L_);
  V* U = reinterpret_cast<V*>(U_);
  if (laneCholesky<n, true>(A, L) != 15u) return false;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) U[i + j * n] = L[j + i * n];
  return true;
}

template <int n>
unsigned positiveDefinite(const double* A_, const double* B_, double t, double* w_) {
  const V* A = reinterpret_cast<const V*>(A_);
  const V* B = reinterpret_cast<const V*>(B_);
  V S[n * n];
  const V tv = splat(t);
  for (int i = 0; i < n * n; ++i) S[i] = A[i] + tv * B[i];
  return laneCholesky<n, false>(S, reinterpret_cast<V*>(w_));
}

// rightSolveLtFixed then rightSolveLFixed (T <- T (L L')^-1).
template <int n>
void rightSolve(const double* L_, const double* U_, double* T_) {
  const V* L = reinterpret_cast<const V*>(L_);
  const V* U = reinterpret_cast<const V*>(U_);
  V* T = reinterpret_cast<V*>(T_);
  for (int j = 0; j < n; ++j) {
    const V* uj = U + j * n;
    V acc[n];
    V* tj = T + j * n;
    for (int r = 0; r < n; ++r) acc[r] = tj[r];
    for (int k = 0; k < j; ++k) {
      const V* vk = T + k * n;
      const V l = uj[k];
      for (int r = 0; r < n; ++r) acc[r] -= vk[r] * l;
    }
    const V inv = splat(1.0) / uj[j];
    for (int r = 0; r < n; ++r) tj[r] = acc[r] * inv;
  }
  for (int k = n - 1; k >= 0; --k) {
    const V* lk = L + k * n;
    V acc[n];
    V* tk = T + k * n;
    for (int r = 0; r < n; ++r) acc[r] = tk[r];
    for (int i = k + 1; i < n; ++i) {
      const V* wi = T + i * n;
      const V l = lk[i];
      for (int r = 0; r < n; ++r) acc[r] -= wi[r] * l;
    }
    const V inv = splat(1.0) / lk[k];
    for (int r = 0; r < n; ++r) tk[r] = acc[r] * inv;
  }
}

template <int n, bool kAdd>
void multiply(const double* A_, const double* B_, double* C_) {
  const V* __restrict A = reinterpret_cast<const V*>(A_);
  const V* __restrict B = reinterpret_cast<const V*>(B_);
  V* __restrict C = reinterpret_cast<V*>(C_);
  for (int j = 0; j < n; ++j) {
    V* c = C + j * n;
    const V* b = B + j * n;
    if (!kAdd)
      for (int i = 0; i < n; ++i) c[i] = V{};
    for (int k = 0; k < n; ++k) {
      const V* a = A + k * n;
      const V bk = b[k];
      for (int i = 0; i < n; ++i) c[i] += a[i] * bk;
    }
  }
}

// The columns `need` of G = Z^-1 F_a Y for a star variable a (SchurPattern::star_k = k >= 0), in
// rank-two form: G(:, j) = Z^-1(:, k) (Y w)_j + (Z^-1 w) Y(k, j). Tt: scratch of 2 n.
template <int NC, class T>
inline void starColumns(const SchurPattern& p, int a, int k, int n_, const T* __restrict Zinv, const T* __restrict Y,
                        const T* __restrict half_v, T* __restrict Tt, T* __restrict G) {
  const int n = NC > 0 ? NC : n_;
  T* __restrict yw = Tt;
  T* __restrict ziw = Tt + n;
  for (int i = 0; i < n; ++i) yw[i] = ziw[i] = T{};
  for (int q = p.ent_start[a]; q < p.ent_start[a + 1]; ++q) {
    const long j = p.ent_r[q] == k ? p.ent_c[q] : p.ent_r[q];
    const T w = half_v[q];
    const T* yj = Y + j * n;
    const T* zj = Zinv + j * n;
    for (int i = 0; i < n; ++i) yw[i] += w * yj[i];
    for (int i = 0; i < n; ++i) ziw[i] += w * zj[i];
  }
  const T* zk = Zinv + static_cast<long>(k) * n;
  for (int s = p.need_start[a]; s < p.need_start[a + 1]; ++s) {
    const int j = p.need[s];
    T* gj = G + static_cast<long>(j) * n;
    const T ywj = yw[j], ykj = Y[k + static_cast<long>(j) * n];
    for (int i = 0; i < n; ++i) gj[i] = zk[i] * ywj + ziw[i] * ykj;
  }
}

// The columns `need` of G = Z^-1 F_a Y for any variable a: Tt = (F_a Y)' on the variable's rows,
// then G(:, j) = sum over those rows of Tt(j, row) Z^-1(:, row). Tt: scratch of n rows.
template <int NC, class T>
inline void variableColumns(const SchurPattern& p, int a, int n_, const T* __restrict Zinv, const T* __restrict Y,
                            const T* __restrict ent_v, T* __restrict Tt, T* __restrict G) {
  const int n = NC > 0 ? NC : n_;
  const int* rows = p.rows + p.rows_start[a];
  const int nr = p.rows_start[a + 1] - p.rows_start[a];
  for (long i = 0; i < static_cast<long>(n) * nr; ++i) Tt[i] = T{};
  for (int q = p.ent_start[a]; q < p.ent_start[a + 1]; ++q) {
    const T v = ent_v[q];
    T* tr = Tt + static_cast<long>(p.pos_r[q]) * n;
    const T* yc = Y + static_cast<long>(p.ent_c[q]) * n;
    for (int i = 0; i < n; ++i) tr[i] += v * yc[i];
    if (p.ent_r[q] != p.ent_c[q]) {
      T* tc = Tt + static_cast<long>(p.pos_c[q]) * n;
      const T* yr = Y + static_cast<long>(p.ent_r[q]) * n;
      for (int i = 0; i < n; ++i) tc[i] += v * yr[i];
    }
  }
  for (int s = p.need_start[a]; s < p.need_start[a + 1]; ++s) {  // the other columns are not read
    const int j = p.need[s];
    T* gj = G + static_cast<long>(j) * n;
    const T* z0 = Zinv + static_cast<long>(rows[0]) * n;
    const T t0 = Tt[j];
    for (int i = 0; i < n; ++i) gj[i] = t0 * z0[i];
    for (int k = 1; k < nr; ++k) {
      const T* zk = Zinv + static_cast<long>(rows[k]) * n;
      const T tk = Tt[j + static_cast<long>(k) * n];
      for (int i = 0; i < n; ++i) gj[i] += tk * zk[i];
    }
  }
}

// schurBlock of ipm_solver.cpp on the flattened pattern, T = double (one block) or V (four lanes),
// NC the block size (0: runtime). The pair sums go to `stage` in the pair order a, c >= a.
template <int NC, class T>
void schur(const SchurPattern& p, const double* Zinv_, const double* Y_, double* Tt_, double* G_, double* stage_) {
  const int n = NC > 0 ? NC : p.n;
  const T* __restrict Zinv = reinterpret_cast<const T*>(Zinv_);
  const T* __restrict Y = reinterpret_cast<const T*>(Y_);
  T* __restrict Tt = reinterpret_cast<T*>(Tt_);
  T* __restrict G = reinterpret_cast<T*>(G_);
  T* __restrict stage = reinterpret_cast<T*>(stage_);
  const T* __restrict ent_v = reinterpret_cast<const T*>(p.ent_v);
  const T* __restrict half_v = reinterpret_cast<const T*>(p.half_v);
  const int nv = p.nv;
  long pair = 0;
  for (int a = 0; a < nv; ++a) {
    if (const int k = p.star_k[a]; k >= 0)
      starColumns<NC, T>(p, a, k, n, Zinv, Y, half_v, Tt, G);
    else
      variableColumns<NC, T>(p, a, n, Zinv, Y, ent_v, Tt, G);
    // one sum per later variable (a chain of read-modify-writes of H per entry is latency-bound)
    for (int c = a; c < nv; ++c) {
      T sum = T{};
      for (int e = p.ent_start[c]; e < p.ent_start[c + 1]; ++e) sum += half_v[e] * (G[p.off1[e]] + G[p.off2[e]]);
      stage[pair++] = sum;
    }
  }
}

template <int n>
constexpr LaneKernels makeLane() {
  return LaneKernels{&cholesky<n>,        &positiveDefinite<n>, &rightSolve<n>,
                     &multiply<n, false>, &multiply<n, true>,   &schur<n, V>};
}

constexpr LaneKernels kLaneTable[] = {makeLane<1>(),  makeLane<2>(),  makeLane<3>(),  makeLane<4>(),  makeLane<5>(),
                                      makeLane<6>(),  makeLane<7>(),  makeLane<8>(),  makeLane<9>(),  makeLane<10>(),
                                      makeLane<11>(), makeLane<12>(), makeLane<13>(), makeLane<14>(), makeLane<15>(),
                                      makeLane<16>(), makeLane<17>(), makeLane<18>(), makeLane<19>(), makeLane<20>(),
                                      makeLane<21>(), makeLane<22>(), makeLane<23>(), makeLane<24>()};
static_assert(sizeof(kLaneTable) / sizeof(kLaneTable[0]) == dense::kMaxFixed);

inline const LaneKernels* laneKernelsFor(int n) {
  return n >= 1 && n <= dense::kMaxFixed ? &kLaneTable[n - 1] : nullptr;
}

// The one-block Schur contribution for each compile-time size (index 0: runtime size). A plain
// array, not std::array: its operator[] would be an inline function shared with the other build.
struct ScalarSchurTable {
  SchurFn fn[dense::kMaxFixed + 1];
};
template <int... I>
constexpr ScalarSchurTable scalarSchurTable(std::integer_sequence<int, I...>) {
  return ScalarSchurTable{{&schur<0, double>, &schur<I + 1, double>...}};
}
constexpr ScalarSchurTable kScalarSchur = scalarSchurTable(std::make_integer_sequence<int, dense::kMaxFixed>{});
inline SchurFn scalarSchurFor(int n) {
  return n >= 1 && n <= dense::kMaxFixed ? kScalarSchur.fn[n] : kScalarSchur.fn[0];
}
