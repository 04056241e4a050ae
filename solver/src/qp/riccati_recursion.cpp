// The Riccati recursion shared by the two stage-wise QP solvers (riccati_recursion.hpp).
#include "riccati_recursion.hpp"

#include <cstdint>
#include <cstdio>
#include <new>

#include "../integrators/small_kernels.hpp"
#include "qp_internal.hpp"

namespace liftmpc::qp_detail {

using Eigen::MatrixXd;
using Eigen::VectorXd;
namespace kern = detail::kern;

namespace {
/// x <- M_uu^{-1} x with M_uu = L L' (nu x nu, L lower).
inline void chol_solve_small(const RiccatiStage::MatMap& L, double* x, int nu) {
  for (int r = 0; r < nu; ++r) {
    double v = x[r];
    for (int q = 0; q < r; ++q) v -= L(r, q) * x[q];
    x[r] = v / L(r, r);
  }
  for (int r = nu - 1; r >= 0; --r) {
    double v = x[r];
    for (int q = r + 1; q < nu; ++q) v -= L(q, r) * x[q];
    x[r] = v / L(r, r);
  }
}
}  // namespace

namespace {
inline std::size_t up8(std::size_t n) { return (n + 7) & ~static_cast<std::size_t>(7); }

/// y[i] (+)= sum_j At(j, i) x[j] over the ld rows of column i (i < nout): the product
/// with the transpose of the padded At (rows past the real ones zero), x padded to ld.
inline void gemv_t(const double* At, int ld, int nout, const double* x, double* y, bool add) {
  const int m = ld / 8;
  for (int i = 0; i < nout; ++i) {
    const double* c = At + static_cast<std::ptrdiff_t>(i) * ld;
    kern::v8d acc = kern::load(c) * kern::load(x);
    for (int q = 1; q < m; ++q) acc += kern::load(c + 8 * q) * kern::load(x + 8 * q);
    const double v = ((acc[0] + acc[1]) + (acc[2] + acc[3])) + ((acc[4] + acc[5]) + (acc[6] + acc[7]));
    y[i] = add ? y[i] + v : v;
  }
}
}  // namespace

std::size_t RiccatiRecursion::stage_doubles(const OcpQpDims& d, int k) const {
  const std::size_t nx = static_cast<std::size_t>(nx_), nu = static_cast<std::size_t>(nu_);
  const std::size_t n = k == d.N ? nx : nx + nu;
  const std::size_t bat = k < d.N ? static_cast<std::size_t>(ldw_) * nx : 0;
  return up8(bat) + up8(static_cast<std::size_t>(ldx_) * nx) + 2 * up8(nx * nu) + up8(nu * nu) + up8(nx) + up8(nu) +
         up8(n) + up8(nx);
}

double* RiccatiRecursion::arena_begin(std::size_t total) {
  arena_.assign(total + 8, 0.0);
  auto a = reinterpret_cast<std::uintptr_t>(arena_.data());
  return arena_.data() + ((64 - a % 64) % 64) / sizeof(double);
}

void RiccatiRecursion::init_stage(RiccatiStage& s, const OcpQpDims& d, int k, double* b) {
  using MatMap = RiccatiStage::MatMap;
  using VecMap = RiccatiStage::VecMap;
  const int nx = nx_, nu = nu_, nw = nx + nu;
  const bool last = k == d.N;
  s.n = last ? nx : nw;
  s.nb = static_cast<int>(d.idxb[k].size());
  s.ng = d.ng[k];
  s.nc = s.nb + s.ng;
  // Stage k's block in the order of the sweeps' reads: [A B]', P, K', M_xu, L, p, kff, gt, re.
  auto take = [&b](std::size_t count) {
    double* p = b;
    b += up8(count);
    return p;
  };
  const std::size_t ux = static_cast<std::size_t>(nx), uu = static_cast<std::size_t>(nu);
  new (&s.BAt) MatMap(take(last ? 0 : static_cast<std::size_t>(ldw_) * ux), ldw_, last ? 0 : nx);
  new (&s.P) MatMap(take(static_cast<std::size_t>(ldx_) * ux), ldx_, nx);
  new (&s.Kt) MatMap(take(ux * uu), nx, nu);
  new (&s.Mxu) MatMap(take(ux * uu), nx, nu);
  new (&s.L) MatMap(take(uu * uu), nu, nu);
  new (&s.p) VecMap(take(ux), nx);
  new (&s.kff) VecMap(take(uu), nu);
  new (&s.gt) VecMap(take(static_cast<std::size_t>(s.n)), s.n);
  new (&s.re) VecMap(take(ux), nx);
}

void RiccatiRecursion::init_scratch() {
  const int nx = nx_, nu = nu_, nw = nx + nu;
  wPBA_.setZero(ldx_, nw);
  wW_.setZero(ldw_, nw);
  wM_.setZero(nw, nw);
  wVt_.setZero(nx, nu);
  wtp_.setZero(ldx_);
  wmp_.setZero(ldw_);
  wxp_.setZero(ldx_);
  wpp_.setZero(ldx_);
  wwp_.setZero(ldw_);
  dx_.setZero(nx);
}

void RiccatiRecursion::load_dynamics(RiccatiStage& s, const OcpQpMatrix& BA) const {
  s.BAt.topRows(nx_ + nu_) = BA.transpose();
}

const double* RiccatiRecursion::dynamics_transpose_times(const RiccatiStage& s, const VectorXd& pi) {
  kern::gemm(kern::SET, ldw_ / 8, nx_, 1, s.BAt.data(), ldw_, pi.data(), nx_, wmp_.data(), ldw_);
  return wmp_.data();
}

void RiccatiRecursion::dynamics_residual(RiccatiStage& s, const VectorXd& b, const VectorXd& w,
                                         const VectorXd& w_next) {
  // [A B] w by the transpose of the padded [A B]' (w padded into wwp_, padding zero).
  wwp_.head(nx_ + nu_) = w;
  gemv_t(s.BAt.data(), ldw_, nx_, wwp_.data(), s.re.data(), false);
  s.re += b - w_next.head(nx_);
}

MatrixXd& RiccatiRecursion::stage_hessian(const RiccatiStage& s, const RiccatiStage& s1, const OcpQpMatrix& BA,
                                          const OcpQpMatrix& H) {
  const int nx = nx_, nw = nx_ + nu_;
  // W = [A B]' P_{k+1} [A B] (two register-blocked products), M = H + W.
  kern::gemm(kern::SET, ldx_ / 8, nx, nw, s1.P.data(), ldx_, BA.data(), nx, wPBA_.data(), ldx_);
  kern::gemm(kern::SET, ldw_ / 8, nx, nw, s.BAt.data(), ldw_, wPBA_.data(), ldx_, wW_.data(), ldw_);
  wM_ = H + wW_.topRows(nw);
  return wM_;
}

bool RiccatiRecursion::factor_stage(RiccatiStage& s, int k, bool with_P, char* message, std::size_t size) {
  const int nx = nx_, nu = nu_;
  s.L = wM_.bottomRightCorner(nu, nu);
  s.Mxu = wM_.topRightCorner(nx, nu);
  if (nu > 0 && !cholesky_in_place(s.L, 0.0)) {
    std::snprintf(message, size, "stage %d: the Riccati block R + B'PB is not positive definite", k);
    return false;
  }
  // Vt = (L^{-1} M_ux)' and Kt = K' = -(L^{-T} L^{-1} M_ux)', column by
  // column (contiguous columns of length nx; M_ux' = M_xu by symmetry).
  for (int r = 0; r < nu; ++r) {
    double* v = wVt_.col(r).data();
    const double* mxu = wM_.col(nx + r).data();
    for (int i = 0; i < nx; ++i) v[i] = mxu[i];
    for (int q = 0; q < r; ++q) {
      const double l = s.L(r, q);
      const double* vq = wVt_.col(q).data();
      for (int i = 0; i < nx; ++i) v[i] -= l * vq[i];
    }
    const double d = 1.0 / s.L(r, r);
    for (int i = 0; i < nx; ++i) v[i] *= d;
  }
  for (int r = nu - 1; r >= 0; --r) {
    double* kt = s.Kt.col(r).data();
    const double* v = wVt_.col(r).data();
    for (int i = 0; i < nx; ++i) kt[i] = -v[i];
    for (int q = r + 1; q < nu; ++q) {
      const double l = s.L(q, r);
      const double* kq = s.Kt.col(q).data();
      for (int i = 0; i < nx; ++i) kt[i] -= l * kq[i];
    }
    const double d = 1.0 / s.L(r, r);
    for (int i = 0; i < nx; ++i) kt[i] *= d;
  }
  if (with_P) {
    // P_k = M_xx - M_xu M_uu^{-1} M_ux = M_xx - Vt Vt'.
    for (int j = 0; j < nx; ++j) {
      double* pc = s.P.col(j).data();
      const double* mc = wM_.col(j).data();
      for (int i = 0; i < nx; ++i) pc[i] = mc[i];
      for (int r = 0; r < nu; ++r) {
        const double vj = wVt_(j, r);
        const double* vr = wVt_.col(r).data();
        for (int i = 0; i < nx; ++i) pc[i] -= vj * vr[i];
      }
    }
  }
  return true;
}

void RiccatiRecursion::backward_stage(RiccatiStage& s, const RiccatiStage& s1, bool with_p) {
  // p_k = m_x + S' k_k with m = gt + BA' (P_{k+1} e_k + p_{k+1}).
  const int nx = nx_, nu = nu_, nw = nx + nu;
  wtp_.head(nx) = s1.p;
  kern::gemm(kern::ADD, ldx_ / 8, nx, 1, s1.P.data(), ldx_, s.re.data(), nx, wtp_.data(), ldx_);
  wmp_.head(nw) = s.gt;
  kern::gemm(kern::ADD, ldw_ / 8, nx, 1, s.BAt.data(), ldw_, wtp_.data(), ldx_, wmp_.data(), ldw_);
  for (int r = 0; r < nu; ++r) s.kff[r] = -wmp_[nx + r];
  if (nu > 0) chol_solve_small(s.L, s.kff.data(), nu);
  if (with_p) {
    s.p = wmp_.head(nx);
    for (int r = 0; r < nu; ++r) s.p += s.kff[r] * s.Mxu.col(r);
  }
}

void RiccatiRecursion::forward_stage(const RiccatiStage& s, const RiccatiStage& s1, bool homogeneous,
                                     VectorXd& w, VectorXd* pi) {
  const int nx = nx_, nu = nu_, nw = nx + nu;
  w.head(nx) = dx_;
  for (int r = 0; r < nu; ++r) w[nx + r] = (homogeneous ? 0.0 : s.kff[r]) + s.Kt.col(r).dot(dx_);
  // dx_{k+1} = [A B] w + re by the transpose of the padded [A B]' (w padded into wwp_).
  wwp_.head(nw) = w;
  gemv_t(s.BAt.data(), ldw_, nx, wwp_.data(), dx_.data(), false);
  if (!homogeneous) dx_ += s.re;
  if (!pi) return;
  if (homogeneous) {
    homogeneous_pi(s1, dx_.data(), *pi);
    return;
  }
  wpp_.head(nx) = s1.p;
  kern::gemm(kern::ADD, ldx_ / 8, nx, 1, s1.P.data(), ldx_, dx_.data(), nx, wpp_.data(), ldx_);
  *pi = wpp_.head(nx);
}

void RiccatiRecursion::homogeneous_pi(const RiccatiStage& s1, const double* dx1, VectorXd& pi) {
  kern::gemm(kern::SET, ldx_ / 8, nx_, 1, s1.P.data(), ldx_, dx1, nx_, wpp_.data(), ldx_);
  pi = wpp_.head(nx_);
}

}  // namespace liftmpc::qp_detail
