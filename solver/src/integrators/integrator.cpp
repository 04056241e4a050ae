// Integrator::create (validation and dispatch), memory, lifting, Table 1, and
// the shared collocation machinery (stage evaluation, exact Newton matrix,
// the lifted Newton-type step of Algorithm 2).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstddef>
#include <cstring>
#include <utility>

#include "collocation_integrator.hpp"
#include "small_kernels.hpp"

namespace liftmpc {

std::unique_ptr<Integrator> Integrator::create(const Model& model, const IntegratorSettings& s,
                                               double Ts, std::string* error) {
  auto fail = [&](std::string msg) -> std::unique_ptr<Integrator> {
    if (error) *error = std::move(msg);
    return nullptr;
  };
  const SchemeInfo* scheme = scheme_info(s.scheme);
  if (scheme == nullptr)
    return fail("integrator.scheme: unknown scheme " + std::to_string(static_cast<int32_t>(s.scheme)) +
                " (known: " + enum_values_text<IntegratorScheme>() + ")");
  if (!std::isfinite(Ts) || !(Ts > 0.0)) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%g", Ts);
    return fail(std::string("Ts: must be finite and > 0, got ") + buf);
  }
  auto out_of = [](const char* field, int v, int hi) {
    return std::string(field) + ": must be in 1.." + std::to_string(hi) + ", got " + std::to_string(v);
  };
  if (s.stages < 1 || s.stages > OcpLimits::kMaxStages)
    return fail(out_of("integrator.stages", s.stages, OcpLimits::kMaxStages));
  if (s.steps < 1 || s.steps > OcpLimits::kMaxSteps)
    return fail(out_of("integrator.steps", s.steps, OcpLimits::kMaxSteps));
  if (s.newton_iterations < 1 || s.newton_iterations > OcpLimits::kMaxNewtonIterations)
    return fail(out_of("integrator.newton_iterations", s.newton_iterations, OcpLimits::kMaxNewtonIterations));
  if (!scheme->supports(s.stages))
    return fail(std::string("integrator.stages: ") + scheme->enumerator + " supports S = " + stages_text(*scheme) +
                "; got " + std::to_string(s.stages));
  if (model.nx() <= 0) return fail("model: nx must be > 0, got " + std::to_string(model.nx()));
  if (model.nz() < 0 || model.nu() < 0) return fail("model: negative dimension");
  CollocationTableau tab;
  std::string err;
  if (!gauss_legendre_tableau(s.stages, &tab, &err)) return fail(err);
  std::unique_ptr<Integrator> p;
  switch (s.scheme) {  // one case per line of the scheme table
#define LIFTMPC_SCHEME_CASE(e, value, name, factory, ...) \
  case IntegratorScheme::e: p = detail::make_##factory(model, s, Ts, std::move(tab), &err); break;
    LIFTMPC_INTEGRATOR_SCHEMES(LIFTMPC_SCHEME_CASE)
#undef LIFTMPC_SCHEME_CASE
  }
  if (!p) return fail(err.empty() ? std::string("integrator.scheme: unknown scheme") : err);
  return p;
}

IntervalMemory Integrator::make_memory() const {
  IntervalMemory m;
  m.K = Eigen::VectorXd::Zero(n_collocation());
  m.Kw = Eigen::MatrixXd::Zero(n_collocation(), nw());
  m.initialized = false;
  return m;
}

void Integrator::lift(IntervalMemory& mem, const double* dx, const double* du) const {
  const SchemeInfo* scheme = scheme_info(settings_.scheme);
  if (scheme == nullptr || !scheme->lifted || !mem.initialized) return;
  const int n = n_collocation(), nx_ = nx(), nu_ = nu();
  if (mem.K.size() != n || mem.Kw.rows() != n || mem.Kw.cols() != nx_ + nu_) return;
  if (!detail::all_finite(dx, nx_) || (nu_ > 0 && !detail::all_finite(du, nu_))) return;
  mem.K.noalias() += mem.Kw.leftCols(nx_) * Eigen::Map<const Eigen::VectorXd>(dx, nx_);
  if (nu_ > 0)
    mem.K.noalias() += mem.Kw.rightCols(nu_) * Eigen::Map<const Eigen::VectorXd>(du, nu_);
}

double Integrator::table1_flops() const {
  const double S = settings_.stages, Ns = settings_.steps, L = settings_.newton_iterations;
  const double nk = model_.nk(), nw_ = nw(), n = S * nk;
  switch (settings_.scheme) {
    case IntegratorScheme::STANDARD:
      return (1 + Ns) * 2.0 / 3.0 * n * n * n + Ns * 2 * n * n * (nw_ + L);
    case IntegratorScheme::EXACT_LIFTED:
      return Ns * 2.0 / 3.0 * n * n * n + Ns * 2 * n * n * (nw_ + 1);
    case IntegratorScheme::INEXACT_REUSE:
      return 2.0 / 3.0 * n * n * n + Ns * 2 * n * n * (nw_ + 1);
    case IntegratorScheme::SIMPLIFIED_NEWTON: {
      const double m = (settings_.stages % 2 == 0) ? 4 * S : 4 * S - 2;
      return m / 3.0 * nk * nk * nk + Ns * m * nk * nk * (nw_ + 1);
    }
    case IntegratorScheme::SINGLE_NEWTON:
      return 2.0 / 3.0 * nk * nk * nk + Ns * 2 * S * nk * nk * (nw_ + 1);
  }
  return 0.0;
}

namespace detail {

CollocationIntegrator::CollocationIntegrator(const Model& model, const IntegratorSettings& s,
                                             double Ts, CollocationTableau tab)
    : Integrator(model, s, Ts), tab_(std::move(tab)) {
  S_ = s.stages;
  Ns_ = s.steps;
  nx_ = model.nx();
  nz_ = model.nz();
  nu_ = model.nu();
  nk_ = model.nk();
  nw_ = nx_ + nu_;
  n_ = S_ * nk_;
  nc_ = nk_ + nx_ + nu_;
  nkp_ = kern::pad8(nk_);
  mr_ = nkp_ / 8;
  h_ = Ts / Ns_;
  hA_ = h_ * tab_.A;
  hb_ = h_ * tab_.b;
  ws_ = model.make_workspace();
  jac_raw_.setZero(nk_, model.n_jac_cols());
  jac_.setZero(nk_, S_ * nc_);
  f_.setZero(n_);
  xs_.setZero(nx_);
  D_.setZero(static_cast<Eigen::Index>(S_) * nkp_, n_);
  Dlu_.setZero(n_, n_);
  lu_ = Eigen::PartialPivLU<Mat>(n_);
  Dinv_.assign(static_cast<std::size_t>(S_), Vec::Zero(static_cast<Eigen::Index>(nkp_) * nk_));
  Xp_.setZero(static_cast<Eigen::Index>(S_) * nkp_ * (1 + nw_));
  Yp_.setZero(static_cast<Eigen::Index>(S_) * nkp_ * (1 + nw_));
  Lp_.setZero(static_cast<Eigen::Index>(S_) * S_ * nkp_ * nk_);
  Fp_.setZero(static_cast<Eigen::Index>(nkp_) * nx_);
  piv_.assign(static_cast<std::size_t>(nk_), 0);
  col_.setZero(nk_);
  col2_.setZero(nk_);
  xprev_.setZero(nx_);
  Xw_.setZero(nx_, nw_);
  rhs_.setZero(n_, 1 + nw_);
  sol_.setZero(n_, 1 + nw_);
}

IntegratorResult CollocationIntegrator::check_inputs(const double* x, const double* u,
                                                     const double*& p, const IntervalMemory& mem,
                                                     bool needs_kw) const {
  IntegratorResult r;
  const Eigen::Index nK = static_cast<Eigen::Index>(Ns_) * n_;
  if (mem.K.size() != nK || (needs_kw && (mem.Kw.rows() != nK || mem.Kw.cols() != nw_))) {
    r.status = IntegratorStatus::BAD_MEMORY;
    r.message = "mem: not sized for this integrator (use make_memory())";
    return r;
  }
  if (x == nullptr || !all_finite(x, nx_)) {
    r.status = IntegratorStatus::NON_FINITE_INPUT;
    r.message = x == nullptr ? "x: null pointer" : "x: non-finite value";
    return r;
  }
  if (nu_ > 0 && (u == nullptr || !all_finite(u, nu_))) {
    r.status = IntegratorStatus::NON_FINITE_INPUT;
    r.message = u == nullptr ? "u: null pointer" : "u: non-finite value";
    return r;
  }
  if (p == nullptr) p = model_.parameters().data();
  if (model_.np() > 0 && !all_finite(p, model_.np())) {
    r.status = IntegratorStatus::NON_FINITE_INPUT;
    r.message = "p: non-finite value";
    return r;
  }
  return r;
}

namespace {
inline bool pivot_range_ok(double mx, double mn) { return mx > 0.0 && mn > 1e-13 * mx; }
}  // namespace

bool gauss_jordan_inverse(int n, double* A, int lda, int* piv, double* col) {
  double mx = 0.0, mn = INFINITY;
  for (int k = 0; k < n; ++k) {
    double* __restrict ck = A + static_cast<std::ptrdiff_t>(k) * lda;
    int p = k;
    double best = std::abs(ck[k]);
    for (int i = k + 1; i < n; ++i)
      if (std::abs(ck[i]) > best) best = std::abs(ck[i]), p = i;
    if (!std::isfinite(best) || best == 0.0) return false;
    mx = std::max(mx, best);
    mn = std::min(mn, best);
    piv[k] = p;
    if (p != k)
      for (int j = 0; j < n; ++j) std::swap(A[k + static_cast<std::ptrdiff_t>(j) * lda],
                                            A[p + static_cast<std::ptrdiff_t>(j) * lda]);
    const double d = 1.0 / ck[k];
    double* __restrict c = col;
    for (int i = 0; i < n; ++i) c[i] = ck[i];
    c[k] = 0.0;
    for (int j = 0; j < n; ++j) {
      if (j == k) continue;
      double* __restrict cj = A + static_cast<std::ptrdiff_t>(j) * lda;
      const double a = cj[k] * d;
      for (int i = 0; i < n; ++i) cj[i] -= c[i] * a;
      cj[k] = a;
    }
    for (int i = 0; i < n; ++i) ck[i] = -c[i] * d;
    ck[k] = d;
  }
  // Undo the row interchanges as column interchanges of the inverse, in reverse.
  for (int k = n - 1; k >= 0; --k)
    if (piv[k] != k)
      for (int i = 0; i < n; ++i) std::swap(A[i + static_cast<std::ptrdiff_t>(k) * lda],
                                            A[i + static_cast<std::ptrdiff_t>(piv[k]) * lda]);
  return n == 0 || pivot_range_ok(mx, mn);
}

bool gauss_jordan_inverse_complex(int n, double* Ar, double* Ai, int lda, int* piv, double* colr,
                                  double* coli) {
  double mx = 0.0, mn = INFINITY;
  for (int k = 0; k < n; ++k) {
    const std::ptrdiff_t ok = static_cast<std::ptrdiff_t>(k) * lda;
    double* __restrict ckr = Ar + ok;
    double* __restrict cki = Ai + ok;
    int p = k;
    double best = std::hypot(ckr[k], cki[k]);
    for (int i = k + 1; i < n; ++i) {
      const double a = std::hypot(ckr[i], cki[i]);
      if (a > best) best = a, p = i;
    }
    if (!std::isfinite(best) || best == 0.0) return false;
    mx = std::max(mx, best);
    mn = std::min(mn, best);
    piv[k] = p;
    if (p != k)
      for (int j = 0; j < n; ++j) {
        const std::ptrdiff_t o = static_cast<std::ptrdiff_t>(j) * lda;
        std::swap(Ar[k + o], Ar[p + o]);
        std::swap(Ai[k + o], Ai[p + o]);
      }
    // d = 1 / (pr + i pi)
    const double pr = ckr[k], pi = cki[k], q = pr * pr + pi * pi;
    const double dr = pr / q, di = -pi / q;
    double* __restrict cr = colr;
    double* __restrict ci = coli;
    for (int i = 0; i < n; ++i) cr[i] = ckr[i], ci[i] = cki[i];
    cr[k] = ci[k] = 0.0;
    for (int j = 0; j < n; ++j) {
      if (j == k) continue;
      const std::ptrdiff_t o = static_cast<std::ptrdiff_t>(j) * lda;
      double* __restrict cjr = Ar + o;
      double* __restrict cji = Ai + o;
      const double ar = cjr[k] * dr - cji[k] * di, ai = cjr[k] * di + cji[k] * dr;
      for (int i = 0; i < n; ++i) {
        cjr[i] -= cr[i] * ar - ci[i] * ai;
        cji[i] -= cr[i] * ai + ci[i] * ar;
      }
      cjr[k] = ar;
      cji[k] = ai;
    }
    for (int i = 0; i < n; ++i) {
      ckr[i] = -(cr[i] * dr - ci[i] * di);
      cki[i] = -(cr[i] * di + ci[i] * dr);
    }
    ckr[k] = dr;
    cki[k] = di;
  }
  for (int k = n - 1; k >= 0; --k)
    if (piv[k] != k)
      for (int i = 0; i < n; ++i) {
        std::swap(Ar[i + static_cast<std::ptrdiff_t>(k) * lda],
                  Ar[i + static_cast<std::ptrdiff_t>(piv[k]) * lda]);
        std::swap(Ai[i + static_cast<std::ptrdiff_t>(k) * lda],
                  Ai[i + static_cast<std::ptrdiff_t>(piv[k]) * lda]);
      }
  return n == 0 || pivot_range_ok(mx, mn);
}

void CollocationIntegrator::stage_state(const double* xprev, const double* Kj, int r) {
  xs_ = MapC(xprev, nx_);
  for (int s = 0; s < S_; ++s) xs_.noalias() += hA_(r, s) * MapC(Kj + s * nk_, nx_);
}

void CollocationIntegrator::eval_stage(const double* Kj, int r, const double* u, const double* p,
                                       bool with_jac) {
  const double* kr = Kj + r * nk_;
  double* fr = f_.data() + r * nk_;
  if (!with_jac) {
    model_.residual(kr, xs_.data(), kr + nx_, u, p, fr);
    return;
  }
  model_.residual_jacobian(kr, xs_.data(), kr + nx_, u, p, fr, jac_raw_.data(), *ws_);
  // [xdot | x | z | u] -> [xdot | z | x | u]
  auto Jr = jac_.middleCols(r * nc_, nc_);
  Jr.leftCols(nx_) = jac_raw_.leftCols(nx_);
  if (nz_ > 0) Jr.middleCols(nx_, nz_) = jac_raw_.middleCols(2 * nx_, nz_);
  Jr.middleCols(nk_, nx_) = jac_raw_.middleCols(nx_, nx_);
  if (nu_ > 0) Jr.rightCols(nu_) = jac_raw_.rightCols(nu_);
}

void CollocationIntegrator::eval_stages(const double* xprev, const double* Kj, const double* u,
                                        const double* p, bool with_jac) {
  for (int r = 0; r < S_; ++r) {
    stage_state(xprev, Kj, r);
    eval_stage(Kj, r, u, p, with_jac);
  }
}

void CollocationIntegrator::assemble_exact(double* D, std::ptrdiff_t ld, int rb) {
  // Block (r, s) = delta_rs H_r + h a_rs [Fx_r 0], at rows r rb.. and columns
  // s nk.., written column by column (plain loops over the nk rows: the Eigen
  // block expressions were ~9 % of EXACT_LIFTED's time at nk = 21).
  for (int r = 0; r < S_; ++r) {
    const double* Hr = jac_.data() + static_cast<std::ptrdiff_t>(r) * nc_ * nk_;
    const double* Fxr = Hr + static_cast<std::ptrdiff_t>(nk_) * nk_;
    for (int s = 0; s < S_; ++s) {
      double* B = D + static_cast<std::ptrdiff_t>(s) * nk_ * ld + static_cast<std::ptrdiff_t>(r) * rb;
      const double a = hA_(r, s);
      for (int c = 0; c < nk_; ++c) {
        double* __restrict col = B + c * ld;
        const double* h = Hr + static_cast<std::ptrdiff_t>(c) * nk_;
        const double* fx = Fxr + static_cast<std::ptrdiff_t>(c) * nk_;
        if (c < nx_) {
          if (r == s)
            for (int i = 0; i < nk_; ++i) col[i] = h[i] + a * fx[i];
          else
            for (int i = 0; i < nk_; ++i) col[i] = a * fx[i];
        } else if (r == s) {
          for (int i = 0; i < nk_; ++i) col[i] = h[i];
        } else {
          for (int i = 0; i < nk_; ++i) col[i] = 0.0;
        }
      }
    }
  }
}

void CollocationIntegrator::assemble_exact() { assemble_exact(D_.data(), D_.rows(), nkp_); }

bool CollocationIntegrator::factorize_exact() {
  // Right-looking block LU without pivoting across the stage blocks: for the
  // collocation matrix (eq. 14) the diagonal blocks H_r + h a_rr [Fx_r 0] and
  // their Schur complements are the well-conditioned ones (I (x) H as h -> 0).
  // D_ is block-padded (block row r starts at row r nkp, small_kernels.hpp), so
  // every block operation is a register-blocked kernel on whole vectors.
  use_lu_ = false;
  const std::ptrdiff_t ld = D_.rows();
  auto blk = [&](int i, int k) {
    return D_.data() + static_cast<std::ptrdiff_t>(k) * nk_ * ld + static_cast<std::ptrdiff_t>(i) * nkp_;
  };
  bool ok = true;
  for (int k = 0; k < S_ && ok; ++k) {
    double* Dk = Dinv_[k].data();
    const double* Bkk = blk(k, k);
    for (int c = 0; c < nk_; ++c)
      std::memcpy(Dk + static_cast<std::ptrdiff_t>(c) * nkp_, Bkk + c * ld, sizeof(double) * nkp_);
    ok = mr_ <= 4 ? kern::gauss_jordan_padded(mr_, nk_, Dk, nkp_, piv_.data())
                  : gauss_jordan_inverse(nk_, Dk, nkp_, piv_.data(), col_.data());
    if (!ok) break;
    for (int i = k + 1; i < S_; ++i) {
      // L_ik = D_ik inv(D_kk), into its own block of Lp_ (not in place: no copy back).
      double* Lik = Lblk(i, k);
      kern::gemm(kern::SET, mr_, nk_, nk_, blk(i, k), ld, Dk, nkp_, Lik, nkp_);
      for (int j = k + 1; j < S_; ++j)
        kern::gemm(kern::SUB, mr_, nk_, nk_, Lik, nkp_, blk(k, j), ld, blk(i, j), ld);
    }
  }
  if (ok) return true;
  assemble_exact(Dlu_.data(), n_, nk_);
  use_lu_ = true;
  lu_.compute(Dlu_);
  return pivots_ok(lu_);
}

void CollocationIntegrator::solve_exact(const double* b, int ldb, double* x, int ldx, int m) {
  using CMapS = Eigen::Map<const Mat, 0, Eigen::OuterStride<>>;
  using MapS = Eigen::Map<Mat, 0, Eigen::OuterStride<>>;
  if (use_lu_) {
    MapS X(x, n_, m, Eigen::OuterStride<>(ldx));
    X = lu_.solve(CMapS(b, n_, m, Eigen::OuterStride<>(ldb)));
    return;
  }
  const std::ptrdiff_t ldp = static_cast<std::ptrdiff_t>(S_) * nkp_;
  double* Xp = Xp_.data();
  for (int c = 0; c < m; ++c)
    for (int r = 0; r < S_; ++r)
      std::memcpy(Xp + c * ldp + static_cast<std::ptrdiff_t>(r) * nkp_,
                  b + static_cast<std::ptrdiff_t>(c) * ldb + static_cast<std::ptrdiff_t>(r) * nk_,
                  sizeof(double) * nk_);
  solve_exact_padded(m);
  const double* Yp = Yp_.data();
  for (int c = 0; c < m; ++c)
    for (int r = 0; r < S_; ++r)
      std::memcpy(x + static_cast<std::ptrdiff_t>(c) * ldx + static_cast<std::ptrdiff_t>(r) * nk_,
                  Yp + c * ldp + static_cast<std::ptrdiff_t>(r) * nkp_, sizeof(double) * nk_);
}

void CollocationIntegrator::solve_exact_padded(int m) {
  const std::ptrdiff_t ldp = static_cast<std::ptrdiff_t>(S_) * nkp_;
  double* Xp = Xp_.data();
  double* Yp = Yp_.data();
  if (use_lu_) {  // the fallback LU works on the unpadded layout
    for (int c = 0; c < m; ++c)
      for (int r = 0; r < S_; ++r)
        std::memcpy(rhs_.data() + static_cast<std::ptrdiff_t>(c) * n_ + static_cast<std::ptrdiff_t>(r) * nk_,
                    Xp + c * ldp + static_cast<std::ptrdiff_t>(r) * nkp_, sizeof(double) * nk_);
    solve_exact(rhs_.data(), n_, sol_.data(), n_, m);  // the LU branch
    for (int c = 0; c < m; ++c)
      for (int r = 0; r < S_; ++r)
        std::memcpy(Yp + c * ldp + static_cast<std::ptrdiff_t>(r) * nkp_,
                    sol_.data() + static_cast<std::ptrdiff_t>(c) * n_ + static_cast<std::ptrdiff_t>(r) * nk_,
                    sizeof(double) * nk_);
    return;
  }
  const std::ptrdiff_t ld = D_.rows();
  auto blk = [&](int i, int k) {
    return D_.data() + static_cast<std::ptrdiff_t>(k) * nk_ * ld + static_cast<std::ptrdiff_t>(i) * nkp_;
  };
  auto xb = [&](int i) { return Xp + static_cast<std::ptrdiff_t>(i) * nkp_; };
  auto yb = [&](int i) { return Yp + static_cast<std::ptrdiff_t>(i) * nkp_; };
  // Forward: X_i -= L_ik X_k (unit block lower triangle), in place in Xp.
  for (int k = 0; k < S_; ++k)
    for (int i = k + 1; i < S_; ++i) kern::gemm(kern::SUB, mr_, nk_, m, Lblk(i, k), nkp_, xb(k), ldp, xb(i), ldp);
  // Backward: Y_k = inv(U_kk) (X_k - sum_{j>k} U_kj Y_j), the products into Yp (no copy back).
  for (int k = S_ - 1; k >= 0; --k) {
    for (int j = k + 1; j < S_; ++j) kern::gemm(kern::SUB, mr_, nk_, m, blk(k, j), ld, yb(j), ldp, xb(k), ldp);
    kern::gemm(kern::SET, mr_, nk_, m, Dinv_[k].data(), nkp_, xb(k), ldp, yb(k), ldp);
  }
}

namespace {
// Column loops over nx or nk rows (18 / 21 for the delta robot: not whole vectors).
// Rows go 8 at a time; for n % 8 != 0 the last vector is the one ending at row n,
// overlapping the one before it. In the in-place updates its inputs are loaded
// before anything is stored, so the overlapping rows get the same value twice.
using kern::load;
using kern::splat;
using kern::store;
using kern::v8d;

// out_r = xw + sum_s a(r, s) kw_s over rows [0, nx) for every stage r < S (a: S x S
// column-major, kw_s = kw + s nk, out_r = out + r ob): each source vector is loaded
// once for all S stages. nx >= 8.
template <int S>
void stage_seeds_s(int nx, const double* a, const double* __restrict kw, std::ptrdiff_t nk,
                   const double* __restrict xw, double* __restrict out, std::ptrdiff_t ob) {
  v8d c[S][S];
  for (int r = 0; r < S; ++r)
    for (int q = 0; q < S; ++q) c[r][q] = splat(a[r + q * S]);
  auto rows8 = [&](int i) {
    v8d k[S];
    for (int q = 0; q < S; ++q) k[q] = load(kw + q * nk + i);
    const v8d x = load(xw + i);
    for (int r = 0; r < S; ++r) {
      v8d v = x;
      for (int q = 0; q < S; ++q) v += c[r][q] * k[q];
      store(out + r * ob + i, v);
    }
  };
  int i = 0;
  for (; i + 8 <= nx; i += 8) rows8(i);
  if (i < nx) rows8(nx - 8);  // out of place: the overlap is harmless
}
void stage_seeds(int S, int nx, const double* a, const double* kw, std::ptrdiff_t nk,
                 const double* xw, double* out, std::ptrdiff_t ob) {
  if (nx >= 8) switch (S) {
      case 1: stage_seeds_s<1>(nx, a, kw, nk, xw, out, ob); return;
      case 2: stage_seeds_s<2>(nx, a, kw, nk, xw, out, ob); return;
      case 3: stage_seeds_s<3>(nx, a, kw, nk, xw, out, ob); return;
      case 4: stage_seeds_s<4>(nx, a, kw, nk, xw, out, ob); return;
      default: break;
    }
  for (int r = 0; r < S; ++r)
    for (int i = 0; i < nx; ++i) {
      double v = xw[i];
      for (int q = 0; q < S; ++q) v += a[r + q * S] * kw[q * nk + i];
      out[r * ob + i] = v;
    }
}
// kw -= y (set: kw = -y) over rows [0, n).
inline void update_column(int n, double* __restrict kw, const double* __restrict y, bool set) {
  if (n < 8) {
    if (set)
      for (int i = 0; i < n; ++i) kw[i] = -y[i];
    else
      for (int i = 0; i < n; ++i) kw[i] -= y[i];
    return;
  }
  const v8d kt = load(kw + n - 8), yt = load(y + n - 8);
  int i = 0;
  for (; i + 8 <= n; i += 8) store(kw + i, set ? -load(y + i) : load(kw + i) - load(y + i));
  if (i < n) store(kw + n - 8, set ? -yt : kt - yt);
}
// xw += sum_r hb_r kw_r over rows [0, nx) (kw_r = kw + r nk), r < S.
inline void accumulate_column(int S, int nx, const double* hb, const double* __restrict kw,
                              std::ptrdiff_t nk, double* __restrict xw) {
  if (nx < 8) {
    for (int r = 0; r < S; ++r)
      for (int i = 0; i < nx; ++i) xw[i] += hb[r] * kw[r * nk + i];
    return;
  }
  auto rows8 = [&](int i, v8d x) {
    for (int r = 0; r < S; ++r) x += splat(hb[r]) * load(kw + r * nk + i);
    store(xw + i, x);
  };
  const v8d xt = load(xw + nx - 8);
  int i = 0;
  for (; i + 8 <= nx; i += 8) rows8(i, load(xw + i));
  if (i < nx) rows8(nx - 8, xt);
}
}  // namespace

IntegratorResult LiftedIntegrator::integrate(const double* x, const double* u, const double* p,
                                             IntervalMemory& mem, double* phi, double* dphi_dw) {
  IntegratorResult res = check_inputs(x, u, p, mem, true);
  if (!res.ok()) return res;
  const bool first = !mem.initialized;
  if (lanes_ && !first) return integrate_lanes(x, u, p, mem, phi, dphi_dw);
  if (first) {
    mem.K.setZero();
    mem.Kw.setZero();
  }
  // First call: one exact lifted step (eq. 9) for every lifted scheme, so that
  // K^w starts exact at K = 0 instead of at 0 (documented in docs/integrators.md).
  const bool exact = exact_scheme() || first;
  xprev_ = MapC(x, nx_);
  dx_.setZero();
  Xw_.setZero();
  Xw_.leftCols(nx_).setIdentity();
  for (int j = 0; j < Ns_; ++j) {
    double* Kj = mem.K.data() + j * n_;
    const bool blk = blocked_ && !exact;
    const int njac = exact ? S_ : (j == 0 ? jacobian_stages_step1() : 0);
    if (!exact) {
      // X^w seeds of direction 1 + c for every stage r: X^w_{j-1}(:, c) + h sum_s a_rs k^w_s(:, c);
      // direction 0 is dx^{j-1}.
      const std::ptrdiff_t ldK = mem.Kw.rows(), bs = static_cast<std::ptrdiff_t>(nx_) * (1 + nw_);
      const double* Kw0 = mem.Kw.data() + static_cast<std::ptrdiff_t>(j) * n_;
      for (int c = 0; c < nw_; ++c)
        stage_seeds(S_, nx_, hA_.data(), Kw0 + c * ldK, nk_, Xw_.data() + c * nx_,
                    sxs_.data() + (1 + c) * nx_, bs);
      for (int r = 0; r < S_; ++r) std::memcpy(sxs_.data() + r * bs, dx_.data(), sizeof(double) * nx_);
    }
    for (int r = 0; r < S_; ++r) {
      stage_state(xprev_.data(), Kj, r);
      if (r < njac) eval_stage(Kj, r, u, p, true);
      // The exact step's right-hand side goes straight into the padded layout of solve_exact_padded.
      StageMap R = exact ? StageMap(Xp_.data() + static_cast<std::ptrdiff_t>(r) * nkp_, nk_, 1 + nw_,
                                    Eigen::OuterStride<>(static_cast<Eigen::Index>(S_) * nkp_))
                         : rhs_stage(blk, r);
      if (exact) {
        // [f_r + Fx_r dx | Fx_r X^w + [0 Fu_r]] (eq. 9), column by column into the padded layout.
        double* X = R.data();
        const std::ptrdiff_t ldp = R.outerStride();
        const double* fr = f_.data() + r * nk_;
        const double* Fxr = jac_.data() + static_cast<std::ptrdiff_t>(r * nc_ + nk_) * nk_;  // [Fx_r Fu_r], ld nk
        if (j > 0) {
          double* Fp = Fp_.data();  // Fx_r padded (rows nk..nkp-1 stay zero) for the small kernels
          for (int c = 0; c < nx_; ++c) std::memcpy(Fp + c * nkp_, Fxr + c * nk_, sizeof(double) * nk_);
          kern::gemm(kern::SET, mr_, nx_, 1, Fp, nkp_, dx_.data(), nx_, X, ldp);
          for (int i = 0; i < nk_; ++i) X[i] += fr[i];
          kern::gemm(kern::SET, mr_, nx_, nw_, Fp, nkp_, Xw_.data(), nx_, X + ldp, ldp);
          for (int c = nx_; c < nw_; ++c) {
            double* __restrict xc = X + (1 + c) * ldp;
            const double* __restrict fu = Fxr + c * nk_;
            for (int i = 0; i < nk_; ++i) xc[i] += fu[i];
          }
        } else {  // X^w = [I 0]: the columns are [Fx_r Fu_r]
          std::memcpy(X, fr, sizeof(double) * nk_);
          for (int c = 0; c < nw_; ++c) std::memcpy(X + (1 + c) * ldp, Fxr + c * nk_, sizeof(double) * nk_);
        }
        continue;
      }
      // Eq. (12a)/(12b): f_r + Fx_r dx^{j-1} and dG/dw + dG/dK K^w =
      // H_r K^w_r + Fx_r (X^w_{j-1} + h sum_s a_rs k^w_s) + Fu_r [0 I], as 1 + nw
      // forward directional derivatives of the model (no Jacobian, no product).
      // Seeds of direction 1 + c: k^w_r and Z^w_r (column c of K^w_j, stage r) and
      // X^w_{j-1}(:, c) + h sum_s a_rs k^w_s(:, c); plain loops over the columns.
      {
        // k^w_r and Z^w_r: copies of stage r's rows of K^w (the X^w seeds of all
        // stages are formed once per step, before the stage loop: sxs_).
        const std::ptrdiff_t ldK = mem.Kw.rows();
        const double* Kw0 = mem.Kw.data() + static_cast<std::ptrdiff_t>(j) * n_;
        double* __restrict skp = sk_.data() + nx_;
        double* __restrict szp = nz_ > 0 ? sz_.data() + nz_ : nullptr;
        for (int c = 0; c < nw_; ++c) {
          const double* kwr = Kw0 + c * ldK + r * nk_;
          std::memcpy(skp + c * nx_, kwr, sizeof(double) * nx_);
          if (nz_ > 0) std::memcpy(szp + c * nz_, kwr + nx_, sizeof(double) * nz_);
        }
      }
      double* sxr = sxs_.data() + static_cast<std::ptrdiff_t>(r) * nx_ * (1 + nw_);
      const double* kr = Kj + r * nk_;
      double* fr = f_.data() + r * nk_;
      double* df = blk ? R.data() : df_.data();
      model_.residual_directional(kr, xs_.data(), kr + nx_, u, p, 1 + nw_, sk_.data(),
                                  sxr, nz_ > 0 ? sz_.data() : nullptr,
                                  nu_ > 0 ? su_.data() : nullptr, fr, df, *ws_);
      if (!blk) R = df_;
      R.col(0) += f_.segment(r * nk_, nk_);
    }
    for (int r = 0; r < S_; ++r) xprev_.noalias() += hb_[r] * MapC(Kj + r * nk_, nx_);
    if (exact) {
      assemble_exact();
      if (!factorize_exact()) {
        mem.initialized = false;
        return {IntegratorStatus::SINGULAR_MATRIX, "collocation Newton matrix: zero pivot"};
      }
      solve_exact_padded(1 + nw_);
    } else {
      if (j == 0 && !factorize_approx()) {
        mem.initialized = false;
        return {IntegratorStatus::SINGULAR_MATRIX, "approximate Newton matrix: zero pivot"};
      }
      solve_approx();
    }
    {
      // K -= Y_0, K^w (exact: = -Y_w, inexact: -= Y_w), dx -= h b_r y_r, X^w += h b_r k^w_r.
      const std::ptrdiff_t ldK = mem.Kw.rows();
      double* Kw0 = mem.Kw.data() + static_cast<std::ptrdiff_t>(j) * n_;
      double* __restrict dx = dx_.data();
      double* __restrict xw = Xw_.data();
      const std::ptrdiff_t ldy = exact ? static_cast<std::ptrdiff_t>(S_) * nkp_ : sol_stage(blk, 0).outerStride();
      auto ystage = [&](int r) {
        return exact ? Yp_.data() + static_cast<std::ptrdiff_t>(r) * nkp_ : sol_stage(blk, r).data();
      };
      for (int r = 0; r < S_; ++r) {
        const double* __restrict y = ystage(r);
        const double hb = hb_[r];
        double* __restrict kr = Kj + r * nk_;
        for (int i = 0; i < nk_; ++i) kr[i] -= y[i];
        for (int i = 0; i < nx_; ++i) dx[i] -= hb * y[i];
      }
      for (int c = 0; c < nw_; ++c) {
        double* kw = Kw0 + c * ldK;
        for (int r = 0; r < S_; ++r)
          update_column(nk_, kw + r * nk_, ystage(r) + (1 + c) * ldy, exact);
        accumulate_column(S_, nx_, hb_.data(), kw, nk_, xw + c * nx_);
      }
    }
  }
  Eigen::Map<Vec>(phi, nx_) = xprev_ + dx_;
  Eigen::Map<Mat>(dphi_dw, nx_, nw_) = Xw_;
  if (!all_finite(phi, nx_) || !all_finite(dphi_dw, nx_ * nw_)) {
    mem.initialized = false;
    return {IntegratorStatus::NON_FINITE_RESULT, "integrator: non-finite result"};
  }
  mem.initialized = true;
  return res;
}

void LiftedIntegrator::enable_lanes() {
  if (!model_.has_directional_lanes() || nw_ <= 0) return;
  lanes_ = true;
  C_ = (1 + nw_ + 7) / 8;
  bl_ = static_cast<std::ptrdiff_t>(C_) * nk_ * 8;
  const std::size_t blocks = static_cast<std::size_t>(C_) * static_cast<std::size_t>(nk_);
  Kl_.assign(static_cast<std::size_t>(Ns_) * static_cast<std::size_t>(S_) * blocks, Lane8{});
  Xl_.assign(static_cast<std::size_t>(C_) * static_cast<std::size_t>(nx_), Lane8{});
  const int nc = model_.n_jac_cols();
  sl_.assign(static_cast<std::size_t>(C_) * static_cast<std::size_t>(nc), Lane8{});
  // The u seeds are constant: direction 1 + nx + i is u_i.
  for (int i = 0; i < nu_; ++i) {
    const int d = 1 + nx_ + i;
    sl_[static_cast<std::size_t>(d / 8) * static_cast<std::size_t>(nc) + static_cast<std::size_t>(2 * nx_ + nz_ + i)]
        .v[d % 8] = 1.0;
  }
  rl_.assign(static_cast<std::size_t>(S_) * blocks, Lane8{});
  soll_.assign(static_cast<std::size_t>(S_) * blocks, Lane8{});
}

IntegratorResult LiftedIntegrator::integrate_lanes(const double* x, const double* u, const double* p,
                                                   IntervalMemory& mem, double* phi, double* dphi_dw) {
  using kern::load;
  using kern::splat;
  using kern::store;
  using kern::v8d;
  const int C = C_, nc = model_.n_jac_cols();
  const std::ptrdiff_t bl = bl_, xk = static_cast<std::ptrdiff_t>(nk_) * 8, xx = static_cast<std::ptrdiff_t>(nx_) * 8,
                       xsd = static_cast<std::ptrdiff_t>(nc) * 8, ldK = mem.Kw.rows();
  double* Kl = lanes(Kl_);
  double* Xl = lanes(Xl_);
  double* sd = lanes(sl_);
  double* rl = lanes(rl_);
  const double* sol = lanes(soll_);
  // K^w of every step and stage into lanes (lane 0, direction 0, stays 0 in K^w).
  for (int b = 0; b < Ns_ * S_; ++b)
    kern::to_lanes(nk_, nw_, 1, C, mem.Kw.data() + static_cast<std::ptrdiff_t>(b) * nk_, ldK, Kl + b * bl, xk);
  // [dx^0 | X^w_0] = [0 | I 0].
  std::memset(Xl, 0, sizeof(double) * static_cast<std::size_t>(C * xx));
  for (int i = 0; i < nx_; ++i) Xl[((1 + i) / 8) * xx + 8 * i + (1 + i) % 8] = 1.0;
  xprev_ = MapC(x, nx_);
  for (int j = 0; j < Ns_; ++j) {
    double* Kj = mem.K.data() + j * n_;
    double* Klj = Kl + static_cast<std::ptrdiff_t>(j) * S_ * bl;
    const int njac = j == 0 ? jacobian_stages_step1() : 0;
    for (int r = 0; r < S_; ++r) {
      stage_state(xprev_.data(), Kj, r);
      if (r < njac) eval_stage(Kj, r, u, p, true);
      // Seeds of stage r (eq. 12b): xdot = k^w_r, x = [dx | X^w] + h sum_s a_rs k^w_s, z = Z^w_r;
      // direction 0 (lane 0) is (0, dx, 0, 0) since lane 0 of K^w is 0.
      const double* Kr = Klj + r * bl;
      for (int c = 0; c < C; ++c) {
        double* __restrict sc = sd + c * xsd;
        const double* kc = Kr + c * xk;
        const double* __restrict xc = Xl + c * xx;
        std::memcpy(sc, kc, sizeof(double) * 8 * static_cast<std::size_t>(nx_));
        for (int i = 0; i < nx_; ++i) {
          v8d v = load(xc + 8 * i);
          for (int q = 0; q < S_; ++q) v += splat(hA_(r, q)) * load(Klj + q * bl + c * xk + 8 * i);
          store(sc + 8 * (nx_ + i), v);
        }
        if (nz_ > 0) std::memcpy(sc + 16 * nx_, kc + 8 * nx_, sizeof(double) * 8 * static_cast<std::size_t>(nz_));
      }
      const double* kr = Kj + r * nk_;
      double* fr = f_.data() + r * nk_;
      double* R = rl + r * bl;
      model_.residual_directional_lanes(kr, xs_.data(), kr + nx_, u, p, C, sd, fr, R, *ws_);
      for (int i = 0; i < nk_; ++i) R[8 * i] += fr[i];
    }
    for (int r = 0; r < S_; ++r) xprev_.noalias() += hb_[r] * MapC(Kj + r * nk_, nx_);
    if (j == 0 && !factorize_approx()) {
      mem.initialized = false;
      return {IntegratorStatus::SINGULAR_MATRIX, "approximate Newton matrix: zero pivot"};
    }
    solve_approx_lanes();
    // [K | K^w] -= [y_0 | Y_w] (lane 0 of K^w becomes -y_0: K += it, [dx | X^w] += h b_r [-y_0 | k^w_r]).
    for (int r = 0; r < S_; ++r) {
      double* __restrict Kr = Klj + r * bl;
      const double* __restrict y = sol + r * bl;
      for (std::ptrdiff_t q = 0; q < bl; q += 8) store(Kr + q, load(Kr + q) - load(y + q));
      double* __restrict kr = Kj + r * nk_;
      for (int i = 0; i < nk_; ++i) kr[i] += Kr[8 * i];
    }
    for (int c = 0; c < C; ++c)
      for (int i = 0; i < nx_; ++i) {
        double* xc = Xl + c * xx + 8 * i;
        v8d v = load(xc);
        for (int r = 0; r < S_; ++r) v += splat(hb_[r]) * load(Klj + r * bl + c * xk + 8 * i);
        store(xc, v);
      }
    for (int r = 0; r < S_; ++r)
      for (int i = 0; i < nk_; ++i) Klj[r * bl + 8 * i] = 0.0;
  }
  for (int i = 0; i < nx_; ++i) phi[i] = xprev_[i] + Xl[8 * i];
  kern::from_lanes(nx_, nw_, 1, C, Xl, xx, dphi_dw, nx_);
  for (int b = 0; b < Ns_ * S_; ++b)
    kern::from_lanes(nk_, nw_, 1, C, Kl + b * bl, xk, mem.Kw.data() + static_cast<std::ptrdiff_t>(b) * nk_, ldK);
  if (!all_finite(phi, nx_) || !all_finite(dphi_dw, nx_ * nw_)) {
    mem.initialized = false;
    return {IntegratorStatus::NON_FINITE_RESULT, "integrator: non-finite result"};
  }
  mem.initialized = true;
  return {};
}

}  // namespace detail
}  // namespace liftmpc
