// ExpressionModel: a Model whose equations come from a ModelDefinition (expression.hpp),
// compiled once and evaluated by tapes. Derivatives are exact:
// - residual_jacobian / outputs_jacobian: one scalar pass of the symbolic Jacobian's tape
//   (values and nonzero entries, differentiated at compile time, CompiledModel::*_sym);
// - residual_directional: the same pass, then the sparse Jacobian times the seeds,
//   vectorized over the directions (K = 4..32 lanes per chunk of directions);
//   residual_directional_lanes: the same with the seeds and results already in lanes of 8;
// - without a symbolic Jacobian (over the limits): forward mode over the residual program
//   vectorized over K tangent lanes, one lane per column color for the Jacobians (columns
//   that share no row share a lane), one pass per 32 seed directions;
// - *_jacobian_full (parameter columns too, offline): the sparse gradient plans.
//
// Thread safety: immutable after construction; const methods may run concurrently, each
// thread with its own workspace (make_workspace). residual()/outputs() take no workspace:
// they use a stack buffer (programs up to 1024 live slots; larger ones use one buffer per
// thread, allocated on that thread's first call).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "liftmpc/expression/expression.hpp"
#include "liftmpc/model.hpp"

namespace liftmpc {

class ExpressionModel final : public Model {
 public:
  /// `params`: np values, or empty for the definition's defaults (not range-checked here:
  /// create() and the registry check them).
  ExpressionModel(std::shared_ptr<const expr::CompiledModel> program, const std::vector<double>& params);

  /// Compiles `def` and checks `params` (empty = defaults) against the parameter ranges.
  /// nullptr and *error = "field: reason" on failure.
  static std::unique_ptr<ExpressionModel> create(const ModelDefinition& def,
                                                 const std::vector<double>& params,
                                                 std::string* error,
                                                 const ExpressionLimits& limits = {},
                                                 const std::string& prefix = "model_definition");

  const expr::CompiledModel& program() const { return *prog_; }
  std::shared_ptr<const expr::CompiledModel> shared_program() const { return prog_; }

  /// Checks the model at a point (xdot = 0): every residual and output finite, and the
  /// matrix [f_xdot f_z] (nk x nk) nonsingular. Returns "" or "field: reason"; `where`
  /// names the point (e.g. "x_init").
  std::string check_at(const double* x, const double* z, const double* u, const double* p,
                       const std::string& prefix, const std::string& where) const;

  std::unique_ptr<ModelWorkspace> make_workspace() const override;
  void residual(const double* xdot, const double* x, const double* z, const double* u,
                const double* p, double* f) const override;
  void residual_jacobian(const double* xdot, const double* x, const double* z, const double* u,
                         const double* p, double* f, double* jac, ModelWorkspace& ws) const override;
  void residual_directional(const double* xdot, const double* x, const double* z,
                            const double* u, const double* p, int ndir, const double* dxdot,
                            const double* dx, const double* dz, const double* du, double* f,
                            double* df, ModelWorkspace& ws) const override;
  /// The lane layout of Model::residual_directional_lanes (8 directions per chunk, the
  /// integrators' interleaved seeds): the symbolic Jacobian's pass (reused at bitwise the
  /// workspace's last point, as residual_directional) times the seeds, no transposition.
  /// Only with a symbolic Jacobian (has_directional_lanes() false otherwise).
  bool residual_directional_lanes(const double* xdot, const double* x, const double* z, const double* u,
                                  const double* p, int nchunk, const double* seeds, double* f, double* df,
                                  ModelWorkspace& ws) const override;
  bool has_directional_lanes() const override { return !prog_->residual_sym.empty(); }
  void outputs(const double* x, const double* u, const double* p, double* y) const override;
  void outputs_jacobian(const double* x, const double* u, const double* p, double* y,
                        double* jac, ModelWorkspace& ws) const override;

  /// f and its Jacobian over [xdot | x | z | u | p]: nk x (n_jac_cols() + np), ld nk.
  /// (Parameter derivatives, for the offline fit.)
  void residual_jacobian_full(const double* xdot, const double* x, const double* z,
                              const double* u, const double* p, double* f, double* jac,
                              ModelWorkspace& ws) const;
  /// y and its Jacobian over [x | u | p]: ny x (nx + nu + np), ld ny.
  void outputs_jacobian_full(const double* x, const double* u, const double* p, double* y,
                             double* jac, ModelWorkspace& ws) const;

 private:
  std::shared_ptr<const expr::CompiledModel> prog_;
};

}  // namespace liftmpc
