// Lifted implicit collocation integrators (seed paper, Sections 2.3, 3 and 4).
//
// One Integrator object holds the workspace for one model and one setting;
// the lifted memory (K, K^w) of each shooting interval lives in an
// IntervalMemory that the caller owns (one per interval), so one Integrator
// serves all N intervals of an OCP, and shifting the horizon is a swap of
// IntervalMemory objects (no allocation).
//
// Thread safety: integrate() uses the object's workspace: one Integrator per
// thread. IntervalMemory objects must not be shared between concurrent calls.
// Setup (create, make_memory) allocates; integrate() and lift() never do.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>

#include "liftmpc/model.hpp"
#include "liftmpc/types.hpp"

namespace liftmpc {

/// Lifted memory of one shooting interval. Layout of K: for step j = 0..Ns-1,
/// for stage r = 0..S-1: [k_r (nx) ; Z_r (nz)], i.e. index (j*S + r)*nk.
struct IntervalMemory {
  Eigen::VectorXd K;   ///< Ns*S*nk collocation variables
  Eigen::MatrixXd Kw;  ///< Ns*S*nk x (nx+nu): lifted sensitivities dK/dw (unused by STANDARD)
  bool initialized = false;  ///< false: the next integrate() starts from K = 0 (xdot = 0, z = 0)
};

enum class IntegratorStatus {
  OK = 0,
  NON_FINITE_INPUT,   ///< x, u or p has NaN/Inf
  SINGULAR_MATRIX,    ///< a Newton matrix has a (numerically) zero pivot
  NON_FINITE_RESULT,  ///< the iteration produced NaN/Inf
  BAD_MEMORY,         ///< the IntervalMemory is not sized for this integrator (make_memory())
};

struct IntegratorResult {
  IntegratorStatus status = IntegratorStatus::OK;
  const char* message = "";  ///< static string, e.g. "x: non-finite value"
  bool ok() const { return status == IntegratorStatus::OK; }
};

class Integrator {
 public:
  /// Validates (scheme, S, Ns, L, Ts) and sizes the workspace. nullptr and
  /// *error = "integrator.stages: ..." etc. on failure (e.g. SINGLE_NEWTON with S = 2).
  static std::unique_ptr<Integrator> create(const Model& model, const IntegratorSettings& settings,
                                            double Ts, std::string* error);
  virtual ~Integrator() = default;

  const Model& model() const { return model_; }
  const IntegratorSettings& settings() const { return settings_; }
  double Ts() const { return Ts_; }
  int nx() const { return model_.nx(); }
  int nu() const { return model_.nu(); }
  int nw() const { return model_.nx() + model_.nu(); }
  int n_collocation() const { return settings_.steps * settings_.stages * model_.nk(); }

  /// A memory sized for this integrator (allocates; call at setup).
  IntervalMemory make_memory() const;

  /// One call of the scheme at w = (x, u) with parameters p (np values):
  /// phi = x(t + Ts) (nx) and dphi/dw, nx x (nx + nu), column-major (ld nx).
  /// STANDARD: L Newton iterations from mem.K, then a fresh Jacobian for eq. (8).
  /// Lifted schemes: one (exact or inexact) Newton step from mem.K / mem.Kw,
  /// which are replaced by K~ and K~^w.
  virtual IntegratorResult integrate(const double* x, const double* u, const double* p,
                                     IntervalMemory& mem, double* phi, double* dphi_dw) = 0;

  /// The lifting update of eq. (11): K <- K~ + K~^w dw with dw = (dx, du).
  /// A no-op for STANDARD (which keeps its last K as the next initial guess).
  void lift(IntervalMemory& mem, const double* dx, const double* du) const;

  /// Number of floating point operations of one integrate() call according to
  /// the paper's Table 1 (linear algebra only), for the benchmark.
  double table1_flops() const;

 protected:
  Integrator(const Model& model, const IntegratorSettings& s, double Ts)
      : model_(model), settings_(s), Ts_(Ts) {}
  const Model& model_;
  IntegratorSettings settings_;
  double Ts_;
};

}  // namespace liftmpc
