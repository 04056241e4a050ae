// Private: register-blocked kernels for the integrators' small dense matrices.
//
// The Newton-type matrices of the collocation schemes are nk x nk with nk ~ 10..30
// (21 for the delta robot, 18 for the chain with 4 masses) and the right-hand sides
// have 1 + nw ~ 20..30 columns. At these sizes Eigen's dynamic-size products pack
// both operands and its element-wise expressions peel and tail every 21-element
// column; both cost more than the arithmetic. These kernels work on "padded"
// column-major storage instead: every column has ld = pad8(rows) >= rows entries,
// a multiple of 8, so that a column is mr = ld / 8 whole vectors of 8 doubles
// (one AVX-512 register each; GCC's vector extension splits them into two AVX2 or
// four SSE2 registers on other targets, so the code is portable). Rows past the
// real ones are padding: the kernels compute them like any other row and callers
// never read them as results (where a kernel reads an unpadded operand with a
// whole-vector load, the buffer has 8 doubles of slack at its end).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <type_traits>

// Without AVX-512 (LIFTMPC_PORTABLE, the fit tool's generic x86-64 build) GCC notes that
// passing 64-byte vectors by value has a different ABI; these helpers are inline and
// internal, so the note does not apply.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"

namespace liftmpc::detail::kern {

using Idx = std::ptrdiff_t;
typedef double v8d __attribute__((vector_size(64)));

inline constexpr int pad8(int n) { return (n + 7) & ~7; }

inline v8d load(const double* p) {
  v8d v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline void store(double* p, v8d v) { std::memcpy(p, &v, sizeof v); }
inline v8d splat(double a) { return v8d{a, a, a, a, a, a, a, a}; }

/// Product modes of gemm: C = A B, C += A B, C -= A B.
enum Op { SET = 0, ADD = 1, SUB = 2 };

/// Keeps v in a register: without it GCC folds the loads of A into the FMAs of
/// gemm_mr<3> (memory operands, NB loads of every vector of A per k instead of one),
/// which made that kernel load-bound: 24 x 18 x 24 took 286 ns against 193 ns with
/// A in registers (aligned operands; 500 / 190 ns with unaligned ones), one run.
template <class V>
__attribute__((always_inline)) inline void in_register(V& v) {
#if defined(__AVX512F__)
  asm("" : "+v"(v));
#else
  (void)v;
#endif
}

/// Columns j .. j + NB - 1 of C op= A B (gemm_mr's register block).
template <int MR, int OP, int NB>
__attribute__((always_inline)) inline void gemm_block(int j, int K, const double* __restrict A, Idx lda,
                                                      const double* __restrict B, Idx ldb, double* __restrict C,
                                                      Idx ldc) {
  v8d c[NB][MR];
  for (int q = 0; q < NB; ++q)
    for (int m = 0; m < MR; ++m) c[q][m] = splat(0.0);
  for (int k = 0; k < K; ++k) {
    v8d a[MR];
    for (int m = 0; m < MR; ++m) {
      a[m] = load(A + k * lda + 8 * m);
      if constexpr (NB > 1) in_register(a[m]);
    }
    for (int q = 0; q < NB; ++q) {
      const v8d b = splat(B[(j + q) * ldb + k]);
      for (int m = 0; m < MR; ++m) c[q][m] += a[m] * b;
    }
  }
  for (int q = 0; q < NB; ++q)
    for (int m = 0; m < MR; ++m) {
      double* p = C + (j + q) * ldc + 8 * m;
      if constexpr (OP == SET) store(p, c[q][m]);
      else if constexpr (OP == ADD) store(p, load(p) + c[q][m]);
      else store(p, load(p) - c[q][m]);
    }
}

/// C (8 MR x n, ldc) op= A (8 MR x K, lda) B (K x n, ldb); only K rows of each
/// column of B are read, so B may be unpadded (ldb = K) or padded. The columns go
/// NB at a time and the last n % NB in one narrower block (not one by one: a single
/// column is MR dependent FMA chains, latency-bound).
template <int MR, int OP>
void gemm_mr(int K, int n, const double* __restrict A, Idx lda, const double* __restrict B, Idx ldb,
             double* __restrict C, Idx ldc) {
  constexpr int NB = MR <= 2 ? 6 : 4;  // columns per register block
  int j = 0;
  for (; j + NB <= n; j += NB) gemm_block<MR, OP, NB>(j, K, A, lda, B, ldb, C, ldc);
  switch (n - j) {
    case 5: if constexpr (NB > 5) gemm_block<MR, OP, 5>(j, K, A, lda, B, ldb, C, ldc); break;
    case 4: if constexpr (NB > 4) gemm_block<MR, OP, 4>(j, K, A, lda, B, ldb, C, ldc); break;
    case 3: gemm_block<MR, OP, 3>(j, K, A, lda, B, ldb, C, ldc); break;
    case 2: gemm_block<MR, OP, 2>(j, K, A, lda, B, ldb, C, ldc); break;
    case 1: gemm_block<MR, OP, 1>(j, K, A, lda, B, ldb, C, ldc); break;
    default: break;
  }
}

/// Scalar fallback for mr > 4 (nk > 32): same contract.
inline void gemm_generic(int op, int rows, int K, int n, const double* A, Idx lda, const double* B,
                         Idx ldb, double* C, Idx ldc) {
  for (int j = 0; j < n; ++j) {
    double* c = C + j * ldc;
    if (op == SET)
      for (int i = 0; i < rows; ++i) c[i] = 0.0;
    const double sgn = op == SUB ? -1.0 : 1.0;
    for (int k = 0; k < K; ++k) {
      const double b = sgn * B[j * ldb + k];
      const double* a = A + k * lda;
      for (int i = 0; i < rows; ++i) c[i] += a[i] * b;
    }
  }
}

/// C (8 mr x n) op= A (8 mr x K) B (K x n); mr = padded rows / 8.
inline void gemm(int op, int mr, int K, int n, const double* A, Idx lda, const double* B, Idx ldb,
                 double* C, Idx ldc) {
#define LIFTMPC_GEMM_CASE(M)                                                     \
  case M:                                                                        \
    if (op == SET) gemm_mr<M, SET>(K, n, A, lda, B, ldb, C, ldc);               \
    else if (op == ADD) gemm_mr<M, ADD>(K, n, A, lda, B, ldb, C, ldc);          \
    else gemm_mr<M, SUB>(K, n, A, lda, B, ldb, C, ldc);                         \
    return;
  switch (mr) {
    LIFTMPC_GEMM_CASE(1)
    LIFTMPC_GEMM_CASE(2)
    LIFTMPC_GEMM_CASE(3)
    LIFTMPC_GEMM_CASE(4)
    default: gemm_generic(op, 8 * mr, K, n, A, lda, B, ldb, C, ldc);
  }
#undef LIFTMPC_GEMM_CASE
}

/// Stage transformation (T (x) I): for i < S, Y_i = sum_j T(i, j) X_j, where X_j
/// is the nk x m block j of X (column stride ldx, block stride bx) and Y_i is
/// padded (8 mr rows, column stride ldy, block stride by). T is S x S column-major.
/// Reads 8 mr rows of every column of X (callers give X 8 doubles of slack).
template <int MR>
void stage_transform_mr(int S, int m, const double* T, const double* __restrict X, Idx ldx, Idx bx,
                        double* __restrict Y, Idx ldy, Idx by) {
  for (int c = 0; c < m; ++c) {
    v8d x[8][MR];  // S <= 8
    for (int j = 0; j < S; ++j)
      for (int q = 0; q < MR; ++q) x[j][q] = load(X + j * bx + c * ldx + 8 * q);
    for (int i = 0; i < S; ++i) {
      v8d y[MR];
      for (int q = 0; q < MR; ++q) y[q] = splat(0.0);
      for (int j = 0; j < S; ++j) {
        const v8d t = splat(T[i + j * S]);
        for (int q = 0; q < MR; ++q) y[q] += t * x[j][q];
      }
      for (int q = 0; q < MR; ++q) store(Y + i * by + c * ldy + 8 * q, y[q]);
    }
  }
}

inline void stage_transform(int mr, int S, int m, const double* T, const double* X, Idx ldx, Idx bx,
                            double* Y, Idx ldy, Idx by) {
  if (S <= 8) {
    switch (mr) {
      case 1: stage_transform_mr<1>(S, m, T, X, ldx, bx, Y, ldy, by); return;
      case 2: stage_transform_mr<2>(S, m, T, X, ldx, bx, Y, ldy, by); return;
      case 3: stage_transform_mr<3>(S, m, T, X, ldx, bx, Y, ldy, by); return;
      case 4: stage_transform_mr<4>(S, m, T, X, ldx, bx, Y, ldy, by); return;
      default: break;
    }
  }
  const int rows = 8 * mr;
  for (int c = 0; c < m; ++c)
    for (int i = 0; i < S; ++i) {
      double* y = Y + i * by + c * ldy;
      for (int r = 0; r < rows; ++r) y[r] = 0.0;
      for (int j = 0; j < S; ++j) {
        const double t = T[i + j * S];
        const double* x = X + j * bx + c * ldx;
        for (int r = 0; r < rows; ++r) y[r] += t * x[r];
      }
    }
}

/// In-place inverse of the n x n matrix A stored padded (lda = 8 mr >= n, rows
/// n..lda-1 of every column zero on entry and on exit) by Gauss-Jordan elimination
/// with row partial pivoting, the same pivots as LU with partial pivoting. piv: n
/// ints of scratch. Returns false (A destroyed) on a zero or
/// non-finite pivot, or when min |pivot| <= 1e-13 max |pivot| (as pivots_ok).
template <int MR>
bool gauss_jordan_padded_mr(int n, double* __restrict A, Idx lda, int* piv) {
  double mx = 0.0, mn = INFINITY;
  for (int k = 0; k < n; ++k) {
    double* ck = A + k * lda;
    int p = k;
    double best = std::abs(ck[k]);
    for (int i = k + 1; i < n; ++i)
      if (std::abs(ck[i]) > best) best = std::abs(ck[i]), p = i;
    if (!std::isfinite(best) || best == 0.0) return false;
    mx = std::max(mx, best);
    mn = std::min(mn, best);
    piv[k] = p;
    if (p != k)
      for (int j = 0; j < n; ++j) std::swap(A[k + j * lda], A[p + j * lda]);
    const double d = 1.0 / ck[k];
    ck[k] = 0.0;  // c = column k with its pivot entry zeroed
    v8d c[MR];
    for (int q = 0; q < MR; ++q) c[q] = load(ck + 8 * q);
    for (int j = 0; j < n; ++j) {
      if (j == k) continue;
      double* cj = A + j * lda;
      const double a = cj[k] * d;
      const v8d av = splat(a);
      for (int q = 0; q < MR; ++q) store(cj + 8 * q, load(cj + 8 * q) - c[q] * av);
      cj[k] = a;
    }
    const v8d md = splat(-d);
    for (int q = 0; q < MR; ++q) store(ck + 8 * q, c[q] * md);
    ck[k] = d;
  }
  for (int k = n - 1; k >= 0; --k)
    if (piv[k] != k) {
      double* a = A + k * lda;
      double* b = A + piv[k] * lda;
      for (int q = 0; q < MR; ++q) {
        const v8d t = load(a + 8 * q);
        store(a + 8 * q, load(b + 8 * q));
        store(b + 8 * q, t);
      }
    }
  return n == 0 || (mx > 0.0 && mn > 1e-13 * mx);
}

/// gauss_jordan_padded_mr for mr = lda / 8 in 1..4 only (callers use the generic
/// gauss_jordan_inverse for larger matrices).
inline bool gauss_jordan_padded(int mr, int n, double* A, Idx lda, int* piv) {
  switch (mr) {
    case 1: return gauss_jordan_padded_mr<1>(n, A, lda, piv);
    case 2: return gauss_jordan_padded_mr<2>(n, A, lda, piv);
    case 3: return gauss_jordan_padded_mr<3>(n, A, lda, piv);
    case 4: return gauss_jordan_padded_mr<4>(n, A, lda, piv);
    default: return false;
  }
}

/// The same for the complex matrix Ar + i Ai (split storage, both padded with
/// lda = 8 MR). Pivots by the largest |a_ik|^2 (the same choice as by |a_ik|).
template <int MR>
bool gauss_jordan_complex_padded_mr(int n, double* __restrict Ar, double* __restrict Ai, Idx lda,
                                    int* piv) {
  double mx = 0.0, mn = INFINITY;
  for (int k = 0; k < n; ++k) {
    double* ckr = Ar + k * lda;
    double* cki = Ai + k * lda;
    int p = k;
    double best = ckr[k] * ckr[k] + cki[k] * cki[k];
    for (int i = k + 1; i < n; ++i) {
      const double a = ckr[i] * ckr[i] + cki[i] * cki[i];
      if (a > best) best = a, p = i;
    }
    if (!std::isfinite(best) || best == 0.0) return false;
    const double ab = std::sqrt(best);
    mx = std::max(mx, ab);
    mn = std::min(mn, ab);
    piv[k] = p;
    if (p != k)
      for (int j = 0; j < n; ++j) {
        std::swap(Ar[k + j * lda], Ar[p + j * lda]);
        std::swap(Ai[k + j * lda], Ai[p + j * lda]);
      }
    // d = 1 / (pr + i pi)
    const double pr = ckr[k], pi = cki[k], q = pr * pr + pi * pi;
    const double dr = pr / q, di = -pi / q;
    ckr[k] = 0.0;
    cki[k] = 0.0;
    v8d cr[MR], ci[MR];
    for (int m = 0; m < MR; ++m) cr[m] = load(ckr + 8 * m), ci[m] = load(cki + 8 * m);
    for (int j = 0; j < n; ++j) {
      if (j == k) continue;
      double* cjr = Ar + j * lda;
      double* cji = Ai + j * lda;
      const double ar = cjr[k] * dr - cji[k] * di, ai = cjr[k] * di + cji[k] * dr;
      const v8d var = splat(ar), vai = splat(ai);
      for (int m = 0; m < MR; ++m) {
        store(cjr + 8 * m, load(cjr + 8 * m) - (cr[m] * var - ci[m] * vai));
        store(cji + 8 * m, load(cji + 8 * m) - (cr[m] * vai + ci[m] * var));
      }
      cjr[k] = ar;
      cji[k] = ai;
    }
    const v8d vdr = splat(dr), vdi = splat(di);
    for (int m = 0; m < MR; ++m) {
      store(ckr + 8 * m, -(cr[m] * vdr - ci[m] * vdi));
      store(cki + 8 * m, -(cr[m] * vdi + ci[m] * vdr));
    }
    ckr[k] = dr;
    cki[k] = di;
  }
  for (int k = n - 1; k >= 0; --k)
    if (piv[k] != k)
      for (double* A : {Ar, Ai}) {
        double* a = A + k * lda;
        double* b = A + piv[k] * lda;
        for (int m = 0; m < MR; ++m) {
          const v8d t = load(a + 8 * m);
          store(a + 8 * m, load(b + 8 * m));
          store(b + 8 * m, t);
        }
      }
  return n == 0 || (mx > 0.0 && mn > 1e-13 * mx);
}

/// gauss_jordan_complex_padded_mr for mr = lda / 8 in 1..4 only.
inline bool gauss_jordan_complex_padded(int mr, int n, double* Ar, double* Ai, Idx lda, int* piv) {
  switch (mr) {
    case 1: return gauss_jordan_complex_padded_mr<1>(n, Ar, Ai, lda, piv);
    case 2: return gauss_jordan_complex_padded_mr<2>(n, Ar, Ai, lda, piv);
    case 3: return gauss_jordan_complex_padded_mr<3>(n, Ar, Ai, lda, piv);
    case 4: return gauss_jordan_complex_padded_mr<4>(n, Ar, Ai, lda, piv);
    default: return false;
  }
}

// ---------------------------------------------------------------------------
// Lane layout (the lifted integrators' right-hand sides with the model's
// hand-written tangent, Model::residual_directional_lanes): a matrix of R rows
// and 8 C directions ("lanes") is stored as C chunks of R vectors, the vector of
// row i and chunk c at X + c xs + 8 i (xs >= 8 R: the chunk stride) holding
// directions 8 c .. 8 c + 7 of row i.

typedef long long v8i __attribute__((vector_size(64)));
#if defined(__clang__)
#define LIFTMPC_KERN_SHUFFLE8(a, b, i0, i1, i2, i3, i4, i5, i6, i7) \
  __builtin_shufflevector(a, b, i0, i1, i2, i3, i4, i5, i6, i7)
#else
#define LIFTMPC_KERN_SHUFFLE8(a, b, i0, i1, i2, i3, i4, i5, i6, i7) \
  __builtin_shuffle(a, b, v8i{i0, i1, i2, i3, i4, i5, i6, i7})
#endif
/// In place: r[j][i] -> r[i][j] (three rounds of two-input shuffles).
__attribute__((always_inline)) inline void transpose8x8(v8d* r) {
  v8d s[8], t[8];
  for (int k = 0; k < 8; k += 2) {
    s[k] = LIFTMPC_KERN_SHUFFLE8(r[k], r[k + 1], 0, 8, 2, 10, 4, 12, 6, 14);
    s[k + 1] = LIFTMPC_KERN_SHUFFLE8(r[k], r[k + 1], 1, 9, 3, 11, 5, 13, 7, 15);
  }
  for (int k : {0, 1, 4, 5}) {
    t[k] = LIFTMPC_KERN_SHUFFLE8(s[k], s[k + 2], 0, 1, 8, 9, 4, 5, 12, 13);
    t[k + 2] = LIFTMPC_KERN_SHUFFLE8(s[k], s[k + 2], 2, 3, 10, 11, 6, 7, 14, 15);
  }
  for (int k = 0; k < 4; ++k) {
    r[k] = LIFTMPC_KERN_SHUFFLE8(t[k], t[k + 4], 0, 1, 2, 3, 8, 9, 10, 11);
    r[k + 4] = LIFTMPC_KERN_SHUFFLE8(t[k], t[k + 4], 4, 5, 6, 7, 12, 13, 14, 15);
  }
}
#undef LIFTMPC_KERN_SHUFFLE8

/// Column-major A (R rows, ncols columns, lda) into the lane layout with C chunks:
/// lane d = column d - off (0 <= d - off < ncols), the other lanes 0.
inline void to_lanes(int R, int ncols, int off, int C, const double* A, Idx lda, double* X, Idx xs) {
  if (R < 8) {
    for (int c = 0; c < C; ++c)
      for (int i = 0; i < R; ++i)
        for (int l = 0; l < 8; ++l) {
          const int col = 8 * c + l - off;
          X[c * xs + 8 * i + l] = col >= 0 && col < ncols ? A[col * lda + i] : 0.0;
        }
    return;
  }
  for (int c = 0; c < C; ++c) {
    auto block = [&](int i0) __attribute__((always_inline)) {
      v8d r[8];
      for (int l = 0; l < 8; ++l) {
        const int col = 8 * c + l - off;
        r[l] = col >= 0 && col < ncols ? load(A + col * lda + i0) : splat(0.0);
      }
      transpose8x8(r);
      for (int q = 0; q < 8; ++q) store(X + c * xs + 8 * (i0 + q), r[q]);
    };
    int i0 = 0;
    for (; i0 + 8 <= R; i0 += 8) block(i0);
    if (i0 < R) block(R - 8);  // out of place: the overlap writes the same values twice
  }
}

/// The inverse of to_lanes for the valid columns (lanes outside them are not read).
inline void from_lanes(int R, int ncols, int off, int C, const double* X, Idx xs, double* A, Idx lda) {
  if (R < 8) {
    for (int c = 0; c < C; ++c)
      for (int i = 0; i < R; ++i)
        for (int l = 0; l < 8; ++l) {
          const int col = 8 * c + l - off;
          if (col >= 0 && col < ncols) A[col * lda + i] = X[c * xs + 8 * i + l];
        }
    return;
  }
  for (int c = 0; c < C; ++c) {
    auto block = [&](int i0) __attribute__((always_inline)) {
      v8d r[8];
      for (int q = 0; q < 8; ++q) r[q] = load(X + c * xs + 8 * (i0 + q));
      transpose8x8(r);
      for (int l = 0; l < 8; ++l) {
        const int col = 8 * c + l - off;
        if (col >= 0 && col < ncols) store(A + col * lda + i0, r[l]);
      }
    };
    int i0 = 0;
    for (; i0 + 8 <= R; i0 += 8) block(i0);
    if (i0 < R) block(R - 8);
  }
}

/// RB rows (from i0) of Y op= A B in the lane layout, NC chunks: Y (R x 8 NC) vectors at
/// Y + c ys + 8 i, B (K x 8 NC) at B + c bs + 8 k, A column-major (A(i, k) = A[k lda + i]).
template <int RB, int NC, int OP>
__attribute__((always_inline)) inline void gemm_lanes_block(int i0, int K, const double* __restrict A, Idx lda,
                                                            const double* __restrict B, Idx bs,
                                                            double* __restrict Y, Idx ys) {
  v8d acc[RB][NC];
  for (int q = 0; q < RB; ++q)
    for (int c = 0; c < NC; ++c) acc[q][c] = splat(0.0);
  for (int k = 0; k < K; ++k) {
    v8d b[NC];
    for (int c = 0; c < NC; ++c) b[c] = load(B + c * bs + 8 * k);
    const double* a = A + k * lda + i0;
    for (int q = 0; q < RB; ++q) {
      const v8d av = splat(a[q]);
      for (int c = 0; c < NC; ++c) acc[q][c] += av * b[c];
    }
  }
  for (int q = 0; q < RB; ++q)
    for (int c = 0; c < NC; ++c) {
      double* p = Y + c * ys + 8 * (i0 + q);
      if constexpr (OP == SET) store(p, acc[q][c]);
      else if constexpr (OP == ADD) store(p, load(p) + acc[q][c]);
      else store(p, load(p) - acc[q][c]);
    }
}

template <int NC, int OP>
void gemm_lanes_nc(int R, int K, const double* A, Idx lda, const double* B, Idx bs, double* Y, Idx ys) {
  int i = 0;
  for (; i + 8 <= R; i += 8) gemm_lanes_block<8, NC, OP>(i, K, A, lda, B, bs, Y, ys);
  if (i + 4 <= R) gemm_lanes_block<4, NC, OP>(i, K, A, lda, B, bs, Y, ys), i += 4;
  if (i + 2 <= R) gemm_lanes_block<2, NC, OP>(i, K, A, lda, B, bs, Y, ys), i += 2;
  if (i < R) gemm_lanes_block<1, NC, OP>(i, K, A, lda, B, bs, Y, ys);
}

/// Y (R x 8 nchunk lanes) op= A (R x K) B (K x 8 nchunk lanes), chunks in groups of 3.
inline void gemm_lanes(int op, int R, int K, int nchunk, const double* A, Idx lda, const double* B, Idx bs,
                       double* Y, Idx ys) {
  auto run = [&](auto nc, int c0) {
    constexpr int NC = decltype(nc)::value;
    const double* Bc = B + c0 * bs;
    double* Yc = Y + c0 * ys;
    if (op == SET) gemm_lanes_nc<NC, SET>(R, K, A, lda, Bc, bs, Yc, ys);
    else if (op == ADD) gemm_lanes_nc<NC, ADD>(R, K, A, lda, Bc, bs, Yc, ys);
    else gemm_lanes_nc<NC, SUB>(R, K, A, lda, Bc, bs, Yc, ys);
  };
  int c = 0;
  for (; c + 3 <= nchunk; c += 3) run(std::integral_constant<int, 3>{}, c);
  if (c + 2 <= nchunk) run(std::integral_constant<int, 2>{}, c), c += 2;
  if (c < nchunk) run(std::integral_constant<int, 1>{}, c);
}

}  // namespace liftmpc::detail::kern

#pragma GCC diagnostic pop
