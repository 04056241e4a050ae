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
#include <cstring>
#include <memory>
#include <vector>

#include "liftmpc/model.hpp"

// Without AVX-512 GCC notes that passing 64-byte vectors by value has a different ABI;
// the helpers below are inline and internal, so the note does not apply.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"

namespace liftmpc {

namespace adapter_detail {
// Moving seeds into Jets and derivatives out of them is a transposition: the seeds
// and results are column-major (one column per direction), a Jet holds 8 directions
// of one variable. Element by element that was most of the adapter's own time (a
// scalar load and store per value, with a branch on the direction count); these
// move 8 x 8 blocks with three rounds of two-register shuffles (GCC vector
// extensions: AVX-512 vpermt2pd, split into AVX2 / SSE2 on other targets).
typedef double v8d __attribute__((vector_size(64)));
typedef long long v8i __attribute__((vector_size(64)));

inline v8d load8(const double* p) {
  v8d v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline void store8(double* p, v8d v) { std::memcpy(p, &v, sizeof v); }

// Two-input 8-lane shuffle: GCC's __builtin_shuffle, clang's __builtin_shufflevector
// (the fuzz build, docs/fuzzing.md, uses clang).
#if defined(__clang__)
#define LIFTMPC_SHUFFLE8(a, b, i0, i1, i2, i3, i4, i5, i6, i7) \
  __builtin_shufflevector(a, b, i0, i1, i2, i3, i4, i5, i6, i7)
#else
#define LIFTMPC_SHUFFLE8(a, b, i0, i1, i2, i3, i4, i5, i6, i7) \
  __builtin_shuffle(a, b, v8i{i0, i1, i2, i3, i4, i5, i6, i7})
#endif

/// In place: r[j][i] -> r[i][j].
__attribute__((always_inline)) inline void transpose8(v8d* r) {
  v8d s[8], t[8];
  for (int k = 0; k < 8; k += 2) {
    s[k] = LIFTMPC_SHUFFLE8(r[k], r[k + 1], 0, 8, 2, 10, 4, 12, 6, 14);
    s[k + 1] = LIFTMPC_SHUFFLE8(r[k], r[k + 1], 1, 9, 3, 11, 5, 13, 7, 15);
  }
  for (int k : {0, 1, 4, 5}) {
    t[k] = LIFTMPC_SHUFFLE8(s[k], s[k + 2], 0, 1, 8, 9, 4, 5, 12, 13);
    t[k + 2] = LIFTMPC_SHUFFLE8(s[k], s[k + 2], 2, 3, 10, 11, 6, 7, 14, 15);
  }
  for (int k = 0; k < 4; ++k) {
    r[k] = LIFTMPC_SHUFFLE8(t[k], t[k + 4], 0, 1, 2, 3, 8, 9, 10, 11);
    r[k + 4] = LIFTMPC_SHUFFLE8(t[k], t[k + 4], 4, 5, 6, 7, 12, 13, 14, 15);
  }
}
#undef LIFTMPC_SHUFFLE8

/// dst[i].v[j] = s[i + (c0 + j) n] for i < n, j < cn, and 0 for cn <= j < 8
/// (s == nullptr: all 0). Jet8 = ceres::Jet<double, 8>.
template <class Jet8>
void seed8(Jet8* dst, const double* s, int n, int c0, int cn) {
  if (s == nullptr) {
    for (int i = 0; i < n; ++i) dst[i].v.setZero();
    return;
  }
  const double* base = s + static_cast<std::size_t>(c0) * n;
  int i0 = 0;
  for (; i0 + 8 <= n; i0 += 8) {
    v8d r[8];
    for (int j = 0; j < 8; ++j)
      r[j] = j < cn ? load8(base + i0 + static_cast<std::size_t>(j) * n) : v8d{};
    transpose8(r);
    for (int i = 0; i < 8; ++i) store8(&dst[i0 + i].v[0], r[i]);
  }
  for (int i = i0; i < n; ++i) {
    double* v = &dst[i].v[0];
    for (int j = 0; j < 8; ++j) v[j] = j < cn ? base[i + static_cast<std::size_t>(j) * n] : 0.0;
  }
}

/// seed8 into plain lanes: variable i's 8 direction values at dst + i stride
/// (stride >= 8 doubles; memcpy only, so dst may be the storage of vectors).
/// Whole 8 x 8 transpositions, the last n % 8 rows element by element.
inline void seed8_lanes(double* dst, std::size_t stride, const double* s, int n, int c0, int cn) {
  if (n <= 0) return;
  if (s == nullptr) {
    const v8d z{};
    for (int i = 0; i < n; ++i) store8(dst + i * stride, z);
    return;
  }
  const double* base = s + static_cast<std::size_t>(c0) * n;
  auto block = [&](int i0) __attribute__((always_inline)) {
    v8d r[8];
    for (int j = 0; j < 8; ++j)
      r[j] = j < cn ? load8(base + i0 + static_cast<std::size_t>(j) * n) : v8d{};
    transpose8(r);
    for (int i = 0; i < 8; ++i) store8(dst + (i0 + i) * stride, r[i]);
  };
  int i0 = 0;
  for (; i0 + 8 <= n; i0 += 8) block(i0);
  for (int i = i0; i < n; ++i) {
    double v[8];
    for (int j = 0; j < 8; ++j) v[j] = j < cn ? base[i + static_cast<std::size_t>(j) * n] : 0.0;
    std::memcpy(dst + i * stride, v, sizeof v);
  }
}

/// unseed8 from plain lanes (row r's 8 values at out + r * 8), the same blocking.
inline void unseed8_lanes(const double* out, int rows, double* d, std::size_t ld, int c0, int cn) {
  double* base = d + static_cast<std::size_t>(c0) * ld;
  auto block = [&](int r0) __attribute__((always_inline)) {
    v8d q[8];
    for (int i = 0; i < 8; ++i) q[i] = load8(out + (r0 + i) * 8);
    transpose8(q);
    for (int j = 0; j < cn; ++j) store8(base + r0 + j * ld, q[j]);
  };
  if (rows >= 8) {
    int r0 = 0;
    for (; r0 + 8 <= rows; r0 += 8) block(r0);
    if (r0 < rows) block(rows - 8);
    return;
  }
  for (int r = 0; r < rows; ++r) {
    double v[8];
    std::memcpy(v, out + r * 8, sizeof v);
    for (int j = 0; j < cn; ++j) base[r + j * ld] = v[j];
  }
}

/// A functor with a hand-written tangent (see DeltaRobot::residual_tangent).
template <class F>
concept HasTangent8 = requires(const F& f, const double* a, double* d, const v8d* cv, v8d* v, int n) {
  f.residual_tangent(a, a, a, a, a, n, cv, n, d, v, n);
};

/// d[r + (c0 + j) ld] = out[r].v[j] for r < rows, j < cn.
template <class Jet8>
void unseed8(const Jet8* out, int rows, double* d, std::size_t ld, int c0, int cn) {
  double* base = d + static_cast<std::size_t>(c0) * ld;
  int r0 = 0;
  for (; r0 + 8 <= rows; r0 += 8) {
    v8d q[8];
    for (int i = 0; i < 8; ++i) q[i] = load8(&out[r0 + i].v[0]);
    transpose8(q);
    for (int j = 0; j < cn; ++j) store8(base + r0 + j * ld, q[j]);
  }
  for (int r = r0; r < rows; ++r)
    for (int j = 0; j < cn; ++j) base[r + j * ld] = out[r].v[j];
}
}  // namespace adapter_detail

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

  /// Chunks of 8 directions per call of a hand-written tangent (HasTangent8):
  /// 24 directions, enough for the lifted integrators' 1 + nw = 22 of the delta robot.
  static constexpr int kTangentChunks = 3;
  /// A hand-written tangent replaces the Jet passes of residual_jacobian and
  /// residual_directional (it works in 8-lane chunks whatever the Jet Stride).
  static constexpr bool kTangent = adapter_detail::HasTangent8<Functor>;

  struct Workspace final : ModelWorkspace {
    std::vector<Jet> in;   // xdot | x | z | u
    std::vector<Jet> out;  // f or y
    std::vector<adapter_detail::v8d> tin, tout;  // tangent seeds / results (kTangent)
    std::vector<adapter_detail::v8d> tunit;      // unit seeds of all Jacobian columns (kTangent)
  };

  std::unique_ptr<ModelWorkspace> make_workspace() const override {
    auto ws = std::make_unique<Workspace>();
    ws->in.resize(static_cast<std::size_t>(n_jac_cols()));
    ws->out.resize(static_cast<std::size_t>(std::max(nk(), ny())));
    if constexpr (kTangent) {
      const int nc = n_jac_cols(), ncc = (nc + 7) / 8;
      ws->tin.resize(static_cast<std::size_t>(kTangentChunks) * nc);
      ws->tout.resize(static_cast<std::size_t>(std::max(kTangentChunks, ncc)) * nk());
      ws->tunit.assign(static_cast<std::size_t>(ncc) * nc, adapter_detail::v8d{});
      auto* t = reinterpret_cast<double*>(ws->tunit.data());
      for (int col = 0; col < nc; ++col)  // chunk col / 8, variable col, lane col % 8
        t[(static_cast<std::size_t>(col / 8) * nc + col) * 8 + col % 8] = 1.0;
    }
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
    if constexpr (kTangent) {
      // All columns in one tangent call (the unit seeds are built once, in make_workspace).
      if (nc == 0) {
        functor_.residual(xdot, x, z, u, p, f);
        return;
      }
      const int ncc = (nc + 7) / 8;
      const auto* tout = reinterpret_cast<const double*>(ws.tout.data());
      functor_.residual_tangent(xdot, x, z, u, p, ncc, ws.tunit.data(), nc, f, ws.tout.data(), nk_);
      for (int c = 0; c < ncc; ++c)
        adapter_detail::unseed8_lanes(tout + static_cast<std::size_t>(c) * nk_ * 8, nk_, jac,
                                      static_cast<std::size_t>(nk_), 8 * c, std::min(8, nc - 8 * c));
      return;
    }
    Jet* in = ws.in.data();
    for (int i = 0; i < nx_; ++i) in[i] = Jet(xdot[i]);
    for (int i = 0; i < nx_; ++i) in[nx_ + i] = Jet(x[i]);
    for (int i = 0; i < nz_; ++i) in[2 * nx_ + i] = Jet(z[i]);
    for (int i = 0; i < nu_; ++i) in[2 * nx_ + nz_ + i] = Jet(u[i]);
    for (int c0 = 0; c0 < nc; c0 += Stride) {
      const int cn = std::min(Stride, nc - c0);
      for (int j = 0; j < cn; ++j) in[c0 + j].v[j] = 1.0;
      functor_.residual(in, in + nx_, in + 2 * nx_, in + 2 * nx_ + nz_, p, ws.out.data());
      for (int j = 0; j < cn; ++j) in[c0 + j].v[j] = 0.0;
      if constexpr (Stride == 8) {
        adapter_detail::unseed8(ws.out.data(), nk_, jac, static_cast<std::size_t>(nk_), c0, cn);
      } else {
        for (int j = 0; j < cn; ++j) {
          double* col = jac + static_cast<std::size_t>(c0 + j) * nk_;
          for (int r = 0; r < nk_; ++r) col[r] = ws.out[r].v[j];
        }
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
    if constexpr (kTangent) {
      const int nc = n_jac_cols();
      auto* tin = reinterpret_cast<double*>(ws.tin.data());
      const auto* tout = reinterpret_cast<const double*>(ws.tout.data());
      for (int b0 = 0; b0 < ndir; b0 += 8 * kTangentChunks) {
        const int nb = std::min(kTangentChunks, (ndir - b0 + 7) / 8);
        for (int c = 0; c < nb; ++c) {
          const int c0 = b0 + 8 * c, cn = std::min(8, ndir - c0);
          double* t = tin + static_cast<std::size_t>(c) * nc * 8;
          adapter_detail::seed8_lanes(t, 8, dxdot, nx_, c0, cn);
          adapter_detail::seed8_lanes(t + nx_ * 8, 8, dx, nx_, c0, cn);
          adapter_detail::seed8_lanes(t + 2 * nx_ * 8, 8, dz, nz_, c0, cn);
          adapter_detail::seed8_lanes(t + (2 * nx_ + nz_) * 8, 8, du, nu_, c0, cn);
        }
        functor_.residual_tangent(xdot, x, z, u, p, nb, ws.tin.data(), nc, f, ws.tout.data(), nk_);
        for (int c = 0; c < nb; ++c) {
          const int c0 = b0 + 8 * c, cn = std::min(8, ndir - c0);
          adapter_detail::unseed8_lanes(tout + static_cast<std::size_t>(c) * nk_ * 8, nk_, df,
                                        static_cast<std::size_t>(nk_), c0, cn);
        }
      }
      return;
    }
    Jet* in = ws.in.data();
    // Value parts once; the derivative parts are overwritten by every pass.
    for (int i = 0; i < nx_; ++i) in[i].a = xdot[i];
    for (int i = 0; i < nx_; ++i) in[nx_ + i].a = x[i];
    for (int i = 0; i < nz_; ++i) in[2 * nx_ + i].a = z[i];
    for (int i = 0; i < nu_; ++i) in[2 * nx_ + nz_ + i].a = u[i];
    [[maybe_unused]] auto seed = [](Jet* dst, const double* s, int n, int c0, int cn) {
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
      if constexpr (Stride == 8) {
        adapter_detail::seed8(in, dxdot, nx_, c0, cn);
        adapter_detail::seed8(in + nx_, dx, nx_, c0, cn);
        adapter_detail::seed8(in + 2 * nx_, dz, nz_, c0, cn);
        adapter_detail::seed8(in + 2 * nx_ + nz_, du, nu_, c0, cn);
      } else {
        seed(in, dxdot, nx_, c0, cn);
        seed(in + nx_, dx, nx_, c0, cn);
        seed(in + 2 * nx_, dz, nz_, c0, cn);
        seed(in + 2 * nx_ + nz_, du, nu_, c0, cn);
      }
      functor_.residual(in, in + nx_, in + 2 * nx_, in + 2 * nx_ + nz_, p, ws.out.data());
      if constexpr (Stride == 8) {
        adapter_detail::unseed8(ws.out.data(), nk_, df, static_cast<std::size_t>(nk_), c0, cn);
      } else {
        for (int j = 0; j < cn; ++j) {
          double* col = df + static_cast<std::size_t>(c0 + j) * nk_;
          for (int r = 0; r < nk_; ++r) col[r] = ws.out[r].v[j];
        }
      }
    }
    for (int r = 0; r < nk_; ++r) f[r] = ws.out[r].a;
  }

  /// The lane layout is the tangent's own: one call, no transposition (functors
  /// without a hand-written tangent do not implement it).
  bool has_directional_lanes() const override { return kTangent; }
  bool residual_directional_lanes(const double* xdot, const double* x, const double* z, const double* u,
                                  const double* p, int nchunk, const double* seeds, double* f, double* df,
                                  ModelWorkspace&) const override {
    if constexpr (kTangent) {
      using adapter_detail::v8d;
      functor_.residual_tangent(xdot, x, z, u, p, nchunk, reinterpret_cast<const v8d*>(seeds), n_jac_cols(), f,
                                reinterpret_cast<v8d*>(df), nk());
      return true;
    } else {
      (void)xdot, (void)x, (void)z, (void)u, (void)p, (void)nchunk, (void)seeds, (void)f, (void)df;
      return false;
    }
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

#pragma GCC diagnostic pop
