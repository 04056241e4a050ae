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
// derivatives in the offline fit). `ModelAdapter<Functor>`
// (liftmpc/model_adapter.hpp, included only by the .cpp files that register
// compiled models) turns it into the runtime interface `Model`, which the solver
// uses through virtual calls. This header is the runtime interface only: it
// includes neither Ceres nor Eigen, so any implementation of Model (compiled
// functor, expression model...) and any user of it sees plain arrays.
//
// Thread safety: a Model is immutable after construction; all its const
// methods may be called concurrently as long as each thread uses its own
// ModelWorkspace.
#pragma once

#include <algorithm>
#include <cstddef>
#include <memory>
#include <string>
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

/// Runtime interface of a model. Matrices are column-major.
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
  /// Optional: residual_directional in the lane layout of a hand-written tangent, for
  /// callers that keep their directions interleaved (the lifted integrators): nchunk
  /// chunks of 8 directions, seeds[(c * n_jac_cols() + v) * 8 + l] = the seed of
  /// variable v (order [xdot | x | z | u]) in direction 8 c + l, and
  /// df[(c * nk() + i) * 8 + l] = row i of direction 8 c + l; f as residual(). Both
  /// buffers 64-byte aligned. No transposition on either side. Returns false (and
  /// computes nothing) when the model does not implement it: the default; then
  /// has_directional_lanes() is false too and callers use residual_directional.
  virtual bool residual_directional_lanes(const double* /*xdot*/, const double* /*x*/,
                                          const double* /*z*/, const double* /*u*/,
                                          const double* /*p*/, int /*nchunk*/,
                                          const double* /*seeds*/, double* /*f*/,
                                          double* /*df*/, ModelWorkspace& /*ws*/) const {
    return false;
  }
  virtual bool has_directional_lanes() const { return false; }
  /// All ny outputs y(x, u, p).
  virtual void outputs(const double* x, const double* u, const double* p, double* y) const = 0;
  /// Outputs and their Jacobian ny x (nx + nu), column-major, leading dimension ny.
  virtual void outputs_jacobian(const double* x, const double* u, const double* p, double* y,
                                double* jac, ModelWorkspace& ws) const = 0;

 protected:
  ModelInfo info_;
  std::vector<double> params_;
};

/// The optional outputs member of a model functor (see the top of this file).
namespace detail {
template <class F, class T, class P>
concept HasOutputs = requires(const F& f, const T* x, const T* u, const P* p, T* y) {
  f.outputs(x, u, p, y);
};
}  // namespace detail

}  // namespace liftmpc
