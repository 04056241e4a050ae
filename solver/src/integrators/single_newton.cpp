// SINGLE_NEWTON: eq. (19)-(20). M = I (x) H + h A~ (x) J with A~ the Single
// Newton approximation of A (inv(A~) = gamma W (I - E) inv(W), coefficients of
// Gonzalez-Pinto et al. 1995 / 2001, see collocation.cpp), H and J of the first
// stage of the first step, reused over the Ns steps. With g = gamma / h:
//   (g H + J) y^_i = r^_i + g H sum_{l<i} E_il y^_l,   r^ = (g (I - E) inv(W) (x) I) r,
//   y = (W (x) I) y^,
// i.e. one LU of the nk x nk matrix g H + J and S sequential solves.
// S = 1: A~ = A (1x1), so the scheme is the exact Newton matrix of step 1.
#include <vector>

#include "collocation_integrator.hpp"
#include "small_kernels.hpp"

namespace liftmpc::detail {
namespace {

class SingleNewtonIntegrator final : public LiftedIntegrator {
 public:
  SingleNewtonIntegrator(const Model& m, const IntegratorSettings& s, double Ts,
                         CollocationTableau t, SingleNewtonTableau sn)
      : LiftedIntegrator(m, s, Ts, std::move(t)), sn_(std::move(sn)) {
    blocked_ = true;
    g_ = sn_.gamma / h_;
    P_ = g_ * (Mat::Identity(S_, S_) - sn_.E) * sn_.Winv;
    W_ = sn_.W;
    // Padded storage (small_kernels.hpp): ld nkp, rows nk..nkp-1 zero.
    Minv_.setZero(static_cast<Eigen::Index>(nkp_) * nk_);
    MinvFx_.setZero(static_cast<Eigen::Index>(nkp_) * nx_);
    piv_.assign(static_cast<std::size_t>(nk_), 0);
    col_.setZero(nkp_);
    const Eigen::Index blk = static_cast<Eigen::Index>(nkp_) * (1 + nw_);
    rhat_.setZero(S_ * blk);
    y_.setZero(S_ * blk);
    acc_.setZero(blk);
    enable_lanes();
    if (lanes_) {
      const std::size_t b = static_cast<std::size_t>(bl_ / 8);
      rhatl_.assign(static_cast<std::size_t>(S_) * b, Lane8{});
      yl_.assign(static_cast<std::size_t>(S_) * b, Lane8{});
      accl_.assign(b, Lane8{});
    }
  }

 protected:
  int jacobian_stages_step1() const override { return 1; }  // H(0), Fx(0)

  bool factorize_approx() override {
    // The explicit inverse of g H + J (nk x nk) by Gauss-Jordan (same pivots
    // as LU with partial pivoting): applying it is one matrix product per
    // stage, much faster than triangular solves with 1 + nw right-hand sides.
    double* M = Minv_.data();
    const double* H0 = jac_.data();                                      // H(0), ld nk
    const double* Fx0 = jac_.data() + static_cast<std::ptrdiff_t>(nk_) * nk_;  // Fx(0), ld nk
    for (int c = 0; c < nk_; ++c) {
      double* mc = M + static_cast<std::ptrdiff_t>(c) * nkp_;
      const double* hc = H0 + static_cast<std::ptrdiff_t>(c) * nk_;
      if (c < nx_) {
        const double* fc = Fx0 + static_cast<std::ptrdiff_t>(c) * nk_;
        for (int i = 0; i < nk_; ++i) mc[i] = g_ * hc[i] + fc[i];
      } else {
        for (int i = 0; i < nk_; ++i) mc[i] = g_ * hc[i];
      }
      for (int i = nk_; i < nkp_; ++i) mc[i] = 0.0;
    }
    const bool ok = mr_ <= 4 ? kern::gauss_jordan_padded(mr_, nk_, M, nkp_, piv_.data())
                             : gauss_jordan_inverse(nk_, M, nkp_, piv_.data(), col_.data());
    if (!ok) return false;
    // The E coupling needs M^-1 g H = M^-1 (M - J) = I - [M^-1 Fx, 0]: only nx columns.
    kern::gemm(kern::SET, mr_, nk_, nx_, M, nkp_, Fx0, nk_, MinvFx_.data(), nkp_);
    return true;
  }

  void solve_approx() override {
    const int m = 1 + nw_;
    const std::ptrdiff_t blk = static_cast<std::ptrdiff_t>(nkp_) * m;
    // r^ = (g (I - E) inv(W) (x) I) r: one pass over the stage blocks (into padded r^).
    kern::stage_transform(mr_, S_, m, P_.data(), rhsb_.data(), nk_,
                          static_cast<std::ptrdiff_t>(nk_) * m, rhat_.data(), nkp_, blk);
    // y^_i = M^-1 r^_i + M^-1 g H sum_{l<i} E_il y^_l   (eq. 20, sequential)
    //      = M^-1 r^_i + acc_i - [M^-1 Fx 0] acc_i,      acc_i = sum_{l<i} E_il y^_l.
    kern::gemm(kern::SET, mr_, nk_, S_ * m, Minv_.data(), nkp_, rhat_.data(), nkp_, y_.data(), nkp_);
    for (int i = 1; i < S_; ++i) {
      double* __restrict yi = y_.data() + i * blk;
      double* __restrict acc = acc_.data();
      const double* y = y_.data();
      for (std::ptrdiff_t q = 0; q < blk; q += 8) {
        kern::v8d a = kern::splat(0.0);
        for (int l = 0; l < i; ++l) a += kern::splat(sn_.E(i, l)) * kern::load(y + l * blk + q);
        kern::store(acc + q, a);
        kern::store(yi + q, kern::load(yi + q) + a);
      }
      kern::gemm(kern::SUB, mr_, nx_, m, MinvFx_.data(), nkp_, acc, nkp_, yi, nkp_);
    }
    // y = (W (x) I) y^ (into the padded solb_).
    kern::stage_transform(mr_, S_, m, W_.data(), y_.data(), nkp_, blk, solb_.data(), nkp_, blk);
  }

  void solve_approx_lanes() override {
    // The same steps as solve_approx() on the lane layout: stage block i is C chunks of
    // nk vectors (chunk stride xs = 8 nk), so all S C chunks have the stride xs.
    const int C = C_, nv = C * nk_;
    const std::ptrdiff_t bl = bl_, xs = static_cast<std::ptrdiff_t>(nk_) * 8;
    double* rh = lanes(rhatl_);
    double* y = lanes(yl_);
    double* acc = lanes(accl_);
    kern::stage_transform(1, S_, nv, P_.data(), lanes(rl_), 8, bl, rh, 8, bl);
    kern::gemm_lanes(kern::SET, nk_, nk_, S_ * C, Minv_.data(), nkp_, rh, xs, y, xs);
    for (int i = 1; i < S_; ++i) {
      double* __restrict yi = y + i * bl;
      for (std::ptrdiff_t q = 0; q < bl; q += 8) {
        kern::v8d a = kern::splat(0.0);
        for (int l = 0; l < i; ++l) a += kern::splat(sn_.E(i, l)) * kern::load(y + l * bl + q);
        kern::store(acc + q, a);
        kern::store(yi + q, kern::load(yi + q) + a);
      }
      kern::gemm_lanes(kern::SUB, nk_, nx_, C, MinvFx_.data(), nkp_, acc, xs, yi, xs);
    }
    kern::stage_transform(1, S_, nv, W_.data(), y, 8, bl, lanes(soll_), 8, bl);
  }

 private:
  SingleNewtonTableau sn_;
  double g_ = 0.0;
  Mat P_;  ///< gamma/h (I - E) inv(W)
  Mat W_;  ///< W
  Vec Minv_;    ///< (g H + J)^-1, padded nkp x nk
  Vec MinvFx_;  ///< (g H + J)^-1 Fx, padded nkp x nx
  std::vector<int> piv_;
  Vec col_;
  Vec rhat_, y_;  ///< S padded nkp x (1 + nw) blocks
  Vec acc_;       ///< one padded block
  LaneBuf rhatl_, yl_, accl_;  ///< the lane layout's r^, y^ (S stage blocks) and acc (one block)
};

}  // namespace

std::unique_ptr<Integrator> make_single_newton(const Model& m, const IntegratorSettings& s,
                                               double Ts, CollocationTableau t,
                                               std::string* error) {
  SingleNewtonTableau sn;
  if (!single_newton_tableau(s.stages, &sn, error)) return nullptr;
  return std::make_unique<SingleNewtonIntegrator>(m, s, Ts, std::move(t), std::move(sn));
}

}  // namespace liftmpc::detail
