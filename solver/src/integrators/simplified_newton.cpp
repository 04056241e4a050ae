// SIMPLIFIED_NEWTON: eq. (15)-(18). M = I (x) H + h A (x) J with H = [df/dxdot,
// df/dz] and J = [df/dx, 0] of the first stage of the first step (reused over
// the Ns steps). With inv(A) = V Lambda inv(V) (real block-diagonal form,
// computed at setup), M y = r becomes
//   (Lambda/h (x) H + I (x) J) y^ = ((Lambda inv(V) / h) (x) I) r,  y = (V (x) I) y^,
// i.e. one real nk x nk system (gamma/h H + J) per real eigenvalue and one
// complex nk x nk system ((alpha + i beta)/h H + J) per complex pair.
// The same transformed solves give K~ (12a) and K~^w (12b).
#include <vector>

#include "collocation_integrator.hpp"
#include "small_kernels.hpp"

namespace liftmpc::detail {
namespace {

class SimplifiedNewtonIntegrator final : public LiftedIntegrator {
 public:
  SimplifiedNewtonIntegrator(const Model& m, const IntegratorSettings& s, double Ts,
                             CollocationTableau t, SimplifiedNewtonTransform tr)
      : LiftedIntegrator(m, s, Ts, std::move(t)), tr_(std::move(tr)) {
    blocked_ = true;
    T_ = tr_.Lambda * tr_.Vinv / h_;
    V_ = tr_.V;
    int nr = 0, nc = 0;
    for (const auto& b : tr_.blocks) (b.complex ? nc : nr)++;
    // Padded storage (small_kernels.hpp): ld nkp, rows nk..nkp-1 zero.
    const Eigen::Index sq = static_cast<Eigen::Index>(nkp_) * nk_;
    Rinv_.assign(static_cast<std::size_t>(nr), Vec::Zero(sq));
    Cr_.assign(static_cast<std::size_t>(nc), Vec::Zero(sq));
    Ci_.assign(static_cast<std::size_t>(nc), Vec::Zero(sq));
    piv_.assign(static_cast<std::size_t>(nk_), 0);
    colr_.setZero(nkp_);
    coli_.setZero(nkp_);
    const Eigen::Index blk = static_cast<Eigen::Index>(nkp_) * (1 + nw_);
    rhat_.setZero(S_ * blk);
    y_.setZero(S_ * blk);
    enable_lanes();
    if (lanes_) {
      const std::size_t b = static_cast<std::size_t>(bl_ / 8);
      rhatl_.assign(static_cast<std::size_t>(S_) * b, Lane8{});
      yl_.assign(static_cast<std::size_t>(S_) * b, Lane8{});
    }
  }

 protected:
  int jacobian_stages_step1() const override { return 1; }  // H(0), Fx(0)

  // R = a H(0) + [Fx(0) 0] (a != 0) or a H(0) (add_fx false), padded.
  void assemble(double a, bool add_fx, double* R) const {
    const double* H0 = jac_.data();
    const double* Fx0 = jac_.data() + static_cast<std::ptrdiff_t>(nk_) * nk_;
    for (int c = 0; c < nk_; ++c) {
      double* rc = R + static_cast<std::ptrdiff_t>(c) * nkp_;
      const double* hc = H0 + static_cast<std::ptrdiff_t>(c) * nk_;
      if (add_fx && c < nx_) {
        const double* fc = Fx0 + static_cast<std::ptrdiff_t>(c) * nk_;
        for (int i = 0; i < nk_; ++i) rc[i] = a * hc[i] + fc[i];
      } else {
        for (int i = 0; i < nk_; ++i) rc[i] = a * hc[i];
      }
      for (int i = nk_; i < nkp_; ++i) rc[i] = 0.0;
    }
  }

  bool factorize_approx() override {
    // Real eigenvalue gamma: inverse of gamma/h H + J. Pair alpha +- i beta:
    // inverse of (alpha + i beta)/h H + J in complex arithmetic (eq. 18 and the
    // complex form of Hairer & Wanner), split real / imaginary storage. Both by
    // Gauss-Jordan (pivots as LU with partial pivoting): applying an explicit
    // inverse is a matrix product, much faster than Eigen's triangular solves
    // at these sizes (and the Gauss-Jordan inverse is cheaper than LU + solve(I)).
    int ir = 0, ic = 0;
    for (const auto& b : tr_.blocks) {
      if (b.complex) {
        double* R = Cr_[ic].data();
        double* I = Ci_[ic].data();
        assemble(b.alpha / h_, true, R);
        assemble(b.beta / h_, false, I);
        const bool ok =
            mr_ <= 4 ? kern::gauss_jordan_complex_padded(mr_, nk_, R, I, nkp_, piv_.data())
                     : gauss_jordan_inverse_complex(nk_, R, I, nkp_, piv_.data(), colr_.data(),
                                                    coli_.data());
        if (!ok) return false;
        ++ic;
      } else {
        double* R = Rinv_[ir].data();
        assemble(b.alpha / h_, true, R);
        const bool ok = mr_ <= 4 ? kern::gauss_jordan_padded(mr_, nk_, R, nkp_, piv_.data())
                                 : gauss_jordan_inverse(nk_, R, nkp_, piv_.data(), colr_.data());
        if (!ok) return false;
        ++ir;
      }
    }
    return true;
  }

  void solve_approx() override {
    const int m = 1 + nw_;
    const std::ptrdiff_t blk = static_cast<std::ptrdiff_t>(nkp_) * m;
    // r^ = ((Lambda inv(V) / h) (x) I) r (eq. 17): one pass over the stage blocks.
    kern::stage_transform(mr_, S_, m, T_.data(), rhsb_.data(), nk_,
                          static_cast<std::ptrdiff_t>(nk_) * m, rhat_.data(), nkp_, blk);
    int ir = 0, ic = 0;
    for (const auto& b : tr_.blocks) {
      const std::ptrdiff_t o = b.index * blk;
      if (b.complex) {
        // y_i + i y_i+1 = (Cr + i Ci)(r^_i + i r^_i+1)
        const double* rr = rhat_.data() + o;
        const double* ri = rhat_.data() + o + blk;
        double* yr = y_.data() + o;
        double* yi = y_.data() + o + blk;
        const double* Cr = Cr_[ic].data();
        const double* Ci = Ci_[ic].data();
        kern::gemm(kern::SET, mr_, nk_, m, Cr, nkp_, rr, nkp_, yr, nkp_);
        kern::gemm(kern::SUB, mr_, nk_, m, Ci, nkp_, ri, nkp_, yr, nkp_);
        kern::gemm(kern::SET, mr_, nk_, m, Cr, nkp_, ri, nkp_, yi, nkp_);
        kern::gemm(kern::ADD, mr_, nk_, m, Ci, nkp_, rr, nkp_, yi, nkp_);
        ++ic;
      } else {
        kern::gemm(kern::SET, mr_, nk_, m, Rinv_[ir++].data(), nkp_, rhat_.data() + o, nkp_,
                   y_.data() + o, nkp_);
      }
    }
    // y = (V (x) I) y^
    kern::stage_transform(mr_, S_, m, V_.data(), y_.data(), nkp_, blk, solb_.data(), nkp_, blk);
  }

  void solve_approx_lanes() override {
    // The same steps as solve_approx() on the lane layout (collocation_integrator.hpp):
    // stage block i is C chunks of nk vectors (chunk stride xs = 8 nk, block stride bl).
    const int C = C_, nv = C * nk_;
    const std::ptrdiff_t bl = bl_, xs = static_cast<std::ptrdiff_t>(nk_) * 8;
    double* rh = lanes(rhatl_);
    double* y = lanes(yl_);
    kern::stage_transform(1, S_, nv, T_.data(), lanes(rl_), 8, bl, rh, 8, bl);
    int ir = 0, ic = 0;
    for (const auto& b : tr_.blocks) {
      const std::ptrdiff_t o = b.index * bl;
      if (b.complex) {
        const double* Cr = Cr_[ic].data();
        const double* Ci = Ci_[ic].data();
        kern::gemm_lanes(kern::SET, nk_, nk_, C, Cr, nkp_, rh + o, xs, y + o, xs);
        kern::gemm_lanes(kern::SUB, nk_, nk_, C, Ci, nkp_, rh + o + bl, xs, y + o, xs);
        kern::gemm_lanes(kern::SET, nk_, nk_, C, Cr, nkp_, rh + o + bl, xs, y + o + bl, xs);
        kern::gemm_lanes(kern::ADD, nk_, nk_, C, Ci, nkp_, rh + o, xs, y + o + bl, xs);
        ++ic;
      } else {
        kern::gemm_lanes(kern::SET, nk_, nk_, C, Rinv_[ir++].data(), nkp_, rh + o, xs, y + o, xs);
      }
    }
    kern::stage_transform(1, S_, nv, V_.data(), y, 8, bl, lanes(soll_), 8, bl);
  }

 private:
  SimplifiedNewtonTransform tr_;
  Mat T_;  ///< Lambda inv(V) / h
  Mat V_;  ///< V
  std::vector<Vec> Rinv_;       ///< (gamma/h H + J)^-1 per real eigenvalue, padded
  std::vector<Vec> Cr_, Ci_;    ///< ((alpha + i beta)/h H + J)^-1 per complex pair, padded
  std::vector<int> piv_;
  Vec colr_, coli_;
  Vec rhat_, y_;  ///< S padded nkp x (1 + nw) blocks
  LaneBuf rhatl_, yl_;  ///< the lane layout's r^ and y^ (S stage blocks)
};

}  // namespace

std::unique_ptr<Integrator> make_simplified_newton(const Model& m, const IntegratorSettings& s,
                                                   double Ts, CollocationTableau t,
                                                   std::string* error) {
  SimplifiedNewtonTransform tr;
  if (!simplified_newton_transform(t.A, &tr, error)) return nullptr;
  return std::make_unique<SimplifiedNewtonIntegrator>(m, s, Ts, std::move(t), std::move(tr));
}

}  // namespace liftmpc::detail
