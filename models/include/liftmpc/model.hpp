// liftmpc models: implicit DAE residuals f(xdot, x, z, u, p) = 0.
//
// A model is written once as a functor with templated members (see
// models/include/liftmpc/models/pendulum.hpp for the smallest example):
//
//   struct MyModel {
//     static ModelInfo make_info(const double* p);      // dims, names, defaults
//     explicit MyModel(const double* p);                 // p: np values (structural ones fix dims)
//     template <class T, class P>
//     void residual(const T* xdot, const T* x, const T* z, const T* u, const P* p, T* f) const;
//     template <class T, class P>                        // optional: ny named scalar outputs
//     void outputs(const T* x, const T* u, const P* p, T* y) const;
//   };
//
// The functor is evaluated on double, and on ceres::Jet for forward-mode
// derivatives (T = Jet for state derivatives, P = Jet too for parameter
// derivatives in the offline fit). `ModelAdapter<Functor>` turns it into the
// runtime interface `Model`, which the solver uses through virtual calls.
//
// Thread safety: a Model is immutable after construction; all its const
// methods may be called concurrently as long as each thread uses its own
// ModelWorkspace.
#pragma once

#include <ceres/jet.h>

#include <Eigen/Core>
#include <algorithm>
#include <memory>
#include <string>
#include <type_traits>
#include <vector>

namespace liftmpc {

enum class ParameterKind {
  STRUCTURAL,  ///< fixes dimensions (e.g. the number of masses); cannot change online
  PHYSICAL,    ///< a physical constant (mass, length...): set per OCP, estimated offline
  ONLINE,      ///< meant to change at run time (e.g. a reference), per stage
};

struct ParameterInfo {
  std::string name;
  double default_value = 0.0;
  ParameterKind kind = ParameterKind::PHYSICAL;
  std::string doc;
  double lower = -1e300;  ///< admissible range (validation); inclusive
  double upper = 1e300;
};

struct ModelInfo {
  std::string name;
  int nx = 0;  ///< differential states
  int nz = 0;  ///< algebraic states
  int nu = 0;  ///< controls
  std::vector<ParameterInfo> parameters;
  std::vector<std::string> state_names;    ///< nx
  std::vector<std::string> algebraic_names;///< nz
  std::vector<std::string> control_names;  ///< nu
  std::vector<std::string> output_names;   ///< ny scalar outputs (nonlinear LS costs)
  std::vector<bool> output_uses_u;         ///< ny: false when output j depends on x only
  int np() const { return static_cast<int>(parameters.size()); }
  int ny() const { return static_cast<int>(output_names.size()); }
  int nk() const { return nx + nz; }
  /// Index of a parameter / output by name, or -1.
  int parameter_index(const std::string& n) const {
    for (int i = 0; i < np(); ++i) if (parameters[i].name == n) return i;
    return -1;
  }
  int output_index(const std::string& n) const {
    for (int i = 0; i < ny(); ++i) if (output_names[i] == n) return i;
    return -1;
  }
  std::vector<double> default_parameters() const {
    std::vector<double> p;
    for (const auto& pi : parameters) p.push_back(pi.default_value);
    return p;
  }
};

/// Opaque per-thread scratch for derivative evaluation (sized at setup).
class ModelWorkspace {
 public:
  virtual ~ModelWorkspace() = default;
  /// Scratch of the default Model::residual_directional (sized on its first use).
  std::vector<double> fallback_jacobian;
};

/// Runtime interface of a model. Matrices are column-major (Eigen's default).
class Model {
 public:
  virtual ~Model() = default;
  const ModelInfo& info() const { return info_; }
  int nx() const { return info_.nx; }
  int nz() const { return info_.nz; }
  int nu() const { return info_.nu; }
  int np() const { return info_.np(); }
  int ny() const { return info_.ny(); }
  int nk() const { return info_.nk(); }
  /// Columns of residual_jacobian: [xdot (nx) | x (nx) | z (nz) | u (nu)].
  int n_jac_cols() const { return 2 * info_.nx + info_.nz + info_.nu; }
  /// The parameter vector this model was created with (np).
  const std::vector<double>& parameters() const { return params_; }

  virtual std::unique_ptr<ModelWorkspace> make_workspace() const = 0;

  /// f (nk = nx + nz values).
  virtual void residual(const double* xdot, const double* x, const double* z, const double* u,
                        const double* p, double* f) const = 0;
  /// f and its Jacobian, nk x n_jac_cols(), column-major with leading dimension nk.
  virtual void residual_jacobian(const double* xdot, const double* x, const double* z,
                                 const double* u, const double* p, double* f, double* jac,
                                 ModelWorkspace& ws) const = 0;
  /// f and ndir directional derivatives (forward mode):
  ///   df = f_xdot dxdot + f_x dx + f_z dz + f_u du   (nk x ndir, column-major, ld nk).
  /// Seed matrices are column-major with ndir columns and leading dimensions nx, nx, nz, nu;
  /// nullptr means a zero seed. This is the product residual_jacobian * [dxdot; dx; dz; du]
  /// without forming the Jacobian. The default implementation does form it (into
  /// ws.fallback_jacobian, which allocates on its first use); ModelAdapter overrides it
  /// with ceil(ndir / Stride) Jet passes on the seeds and does not allocate.
  virtual void residual_directional(const double* xdot, const double* x, const double* z,
                                    const double* u, const double* p, int ndir,
                                    const double* dxdot, const double* dx, const double* dz,
                                    const double* du, double* f, double* df,
                                    ModelWorkspace& ws) const {
    const int nx_ = nx(), nz_ = nz(), nu_ = nu(), nk_ = nk();
    auto& J = ws.fallback_jacobian;
    if (J.size() < static_cast<std::size_t>(nk_) * n_jac_cols())
      J.resize(static_cast<std::size_t>(nk_) * n_jac_cols());
    residual_jacobian(xdot, x, z, u, p, f, J.data(), ws);
    const double* seeds[4] = {dxdot, dx, dz, du};
    const int rows[4] = {nx_, nx_, nz_, nu_};
    for (int d = 0; d < ndir; ++d) {
      double* out = df + static_cast<std::size_t>(d) * nk_;
      std::fill(out, out + nk_, 0.0);
      int c = 0;
      for (int b = 0; b < 4; ++b) {
        for (int i = 0; i < rows[b]; ++i, ++c) {
          if (seeds[b] == nullptr) continue;
          const double s = seeds[b][i + static_cast<std::size_t>(d) * rows[b]];
          if (s == 0.0) continue;
          const double* col = J.data() + static_cast<std::size_t>(c) * nk_;
          for (int r = 0; r < nk_; ++r) out[r] += col[r] * s;
        }
      }
    }
  }
  /// All ny outputs y(x, u, p).
  virtual void outputs(const double* x, const double* u, const double* p, double* y) const = 0;
  /// Outputs and their Jacobian ny x (nx + nu), column-major, leading dimension ny.
  virtual void outputs_jacobian(const double* x, const double* u, const double* p, double* y,
                                double* jac, ModelWorkspace& ws) const = 0;

 protected:
  ModelInfo info_;
  std::vector<double> params_;
};

namespace detail {
template <class F, class T, class P>
concept HasOutputs = requires(const F& f, const T* x, const T* u, const P* p, T* y) {
  f.outputs(x, u, p, y);
};
}  // namespace detail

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
