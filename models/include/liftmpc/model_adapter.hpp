// ModelAdapter<Functor, Stride>: a templated model functor (see liftmpc/model.hpp)
// as the runtime interface `Model`, with derivatives by ceres::Jet (forward mode,
// header-only ceres/jet.h; Ceres itself is not linked).
//
// Include this only where a compiled model is registered (models/src/registry.cpp)
// or tested: it is the one header of the models that pulls in ceres/jet.h and Eigen.
//
// Thread safety: as Model (immutable; one workspace per thread).
#pragma once

#include <ceres/jet.h>

#include <algorithm>
#include <cstddef>
#include <memory>
#include <vector>

#include "liftmpc/model.hpp"

namespace liftmpc {

/// Adapts a templated functor to `Model`. Derivatives are computed by
/// ceres::Jet in chunks of `Stride` directions (Stride divides the cost of a
/// pass; a pass re-evaluates the residual once).
template <class Functor, int Stride = 8>
class ModelAdapter final : public Model {
 public:
  using Jet = ceres::Jet<double, Stride>;

  explicit ModelAdapter(const std::vector<double>& params)
      : functor_(params.data()) {
    info_ = Functor::make_info(params.data());
    params_ = params;
  }
  const Functor& functor() const { return functor_; }

  struct Workspace final : ModelWorkspace {
    std::vector<Jet> in;   // xdot | x | z | u
    std::vector<Jet> out;  // f or y
  };

  std::unique_ptr<ModelWorkspace> make_workspace() const override {
    auto ws = std::make_unique<Workspace>();
    ws->in.resize(static_cast<std::size_t>(n_jac_cols()));
    ws->out.resize(static_cast<std::size_t>(std::max(nk(), ny())));
    return ws;
  }

  void residual(const double* xdot, const double* x, const double* z, const double* u,
                const double* p, double* f) const override {
    functor_.residual(xdot, x, z, u, p, f);
  }

  void residual_jacobian(const double* xdot, const double* x, const double* z, const double* u,
                         const double* p, double* f, double* jac,
                         ModelWorkspace& wsb) const override {
    auto& ws = static_cast<Workspace&>(wsb);
    const int nx_ = nx(), nz_ = nz(), nu_ = nu(), nk_ = nk(), nc = n_jac_cols();
    Jet* in = ws.in.data();
    for (int i = 0; i < nx_; ++i) in[i] = Jet(xdot[i]);
    for (int i = 0; i < nx_; ++i) in[nx_ + i] = Jet(x[i]);
    for (int i = 0; i < nz_; ++i) in[2 * nx_ + i] = Jet(z[i]);
    for (int i = 0; i < nu_; ++i) in[2 * nx_ + nz_ + i] = Jet(u[i]);
    for (int c0 = 0; c0 < nc; c0 += Stride) {
      const int cn = std::min(Stride, nc - c0);
      for (int j = 0; j < cn; ++j) in[c0 + j].v[j] = 1.0;
      functor_.residual(in, in + nx_, in + 2 * nx_, in + 2 * nx_ + nz_, p, ws.out.data());
      for (int j = 0; j < cn; ++j) {
        in[c0 + j].v[j] = 0.0;
        double* col = jac + static_cast<std::size_t>(c0 + j) * nk_;
        for (int r = 0; r < nk_; ++r) col[r] = ws.out[r].v[j];
      }
    }
    for (int r = 0; r < nk_; ++r) f[r] = ws.out[r].a;
    if (nc == 0) functor_.residual(xdot, x, z, u, p, f);
  }

  void residual_directional(const double* xdot, const double* x, const double* z,
                            const double* u, const double* p, int ndir, const double* dxdot,
                            const double* dx, const double* dz, const double* du, double* f,
                            double* df, ModelWorkspace& wsb) const override {
    auto& ws = static_cast<Workspace&>(wsb);
    const int nx_ = nx(), nz_ = nz(), nu_ = nu(), nk_ = nk();
    if (ndir <= 0) {
      functor_.residual(xdot, x, z, u, p, f);
      return;
    }
    Jet* in = ws.in.data();
    // Value parts once; the derivative parts are overwritten by every pass.
    for (int i = 0; i < nx_; ++i) in[i].a = xdot[i];
    for (int i = 0; i < nx_; ++i) in[nx_ + i].a = x[i];
    for (int i = 0; i < nz_; ++i) in[2 * nx_ + i].a = z[i];
    for (int i = 0; i < nu_; ++i) in[2 * nx_ + nz_ + i].a = u[i];
    auto seed = [](Jet* dst, const double* s, int n, int c0, int cn) {
      for (int i = 0; i < n; ++i) {
        auto& v = dst[i].v;
        if (s == nullptr) {
          v.setZero();
          continue;
        }
        for (int j = 0; j < cn; ++j) v[j] = s[i + static_cast<std::size_t>(c0 + j) * n];
        for (int j = cn; j < Stride; ++j) v[j] = 0.0;
      }
    };
    for (int c0 = 0; c0 < ndir; c0 += Stride) {
      const int cn = std::min(Stride, ndir - c0);
      seed(in, dxdot, nx_, c0, cn);
      seed(in + nx_, dx, nx_, c0, cn);
      seed(in + 2 * nx_, dz, nz_, c0, cn);
      seed(in + 2 * nx_ + nz_, du, nu_, c0, cn);
      functor_.residual(in, in + nx_, in + 2 * nx_, in + 2 * nx_ + nz_, p, ws.out.data());
      for (int j = 0; j < cn; ++j) {
        double* col = df + static_cast<std::size_t>(c0 + j) * nk_;
        for (int r = 0; r < nk_; ++r) col[r] = ws.out[r].v[j];
      }
    }
    for (int r = 0; r < nk_; ++r) f[r] = ws.out[r].a;
  }

  void outputs(const double* x, const double* u, const double* p, double* y) const override {
    if constexpr (detail::HasOutputs<Functor, double, double>) {
      functor_.outputs(x, u, p, y);
    }
  }

  void outputs_jacobian(const double* x, const double* u, const double* p, double* y,
                        double* jac, ModelWorkspace& wsb) const override {
    if constexpr (detail::HasOutputs<Functor, Jet, double>) {
      auto& ws = static_cast<Workspace&>(wsb);
      const int nx_ = nx(), nu_ = nu(), ny_ = ny(), nc = nx_ + nu_;
      Jet* in = ws.in.data();
      for (int i = 0; i < nx_; ++i) in[i] = Jet(x[i]);
      for (int i = 0; i < nu_; ++i) in[nx_ + i] = Jet(u[i]);
      for (int c0 = 0; c0 < nc; c0 += Stride) {
        const int cn = std::min(Stride, nc - c0);
        for (int j = 0; j < cn; ++j) in[c0 + j].v[j] = 1.0;
        functor_.outputs(in, in + nx_, p, ws.out.data());
        for (int j = 0; j < cn; ++j) {
          in[c0 + j].v[j] = 0.0;
          double* col = jac + static_cast<std::size_t>(c0 + j) * ny_;
          for (int r = 0; r < ny_; ++r) col[r] = ws.out[r].v[j];
        }
      }
      for (int r = 0; r < ny_; ++r) y[r] = ws.out[r].a;
    } else {
      (void)x; (void)u; (void)p; (void)y; (void)jac; (void)wsb;
    }
  }

 private:
  Functor functor_;
};

}  // namespace liftmpc
