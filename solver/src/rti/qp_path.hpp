// The QP interface of the RTI solver: how the stage-wise Gauss-Newton QP
//
//   min  sum_k 0.5 [dx;du]' Q_k [dx;du] + q_k' [dx;du] + 0.5 dx_N' QN dx_N + qN' dx_N
//   s.t. dx_0 = x0 - xbar_0,  dx_{k+1} = A_k dx_k + B_k du_k + d_k,
//        the layout's bounds and rows on (xbar + dx, ubar + du)
//
// held in ShootingMemory is solved. Two paths:
//   condensed_path.cpp  full condensing + DenseQpSolver (active set; quadratic-cubic in N,
//                       fastest for short horizons: everything but x0 is prepared)
//   riccati_path.cpp    RiccatiIpmSolver on the stage-wise QP (linear in N)
// Both add options.hessian_regularization to the Quu blocks (the condensed
// Hessian's diagonal), so that both solve the same QP.
#pragma once

#include <memory>
#include <string>

#include "liftmpc/ocp_solver.hpp"
#include "liftmpc/qp.hpp"
#include "ocp_layout.hpp"
#include "shooting_memory.hpp"

namespace liftmpc::rti {

struct QpPathResult {
  QpStatus status = QpStatus::OPTIMAL;
  int iterations = 0;
  double qp_us = 0;
  /// inf-norm of the stationarity of the condensed QP at du = 0 with the
  /// QP's multipliers (part of the NLP KKT residual); valid when OPTIMAL.
  double stationarity = 0;
};

class QpPath {
 public:
  virtual ~QpPath() = default;
  /// The method this path runs (for statistics and benchmarks).
  virtual QpSolverKind kind() const = 0;
  /// Preparation: everything that does not depend on x0. false and *error on failure.
  virtual bool prepare(const ShootingMemory& s, const char** error) = 0;
  /// Feedback: solve at x0; on OPTIMAL writes the step into s.dX, s.dU (dX(:,0) = x0 - X(:,0)).
  virtual QpPathResult solve(const double* x0, ShootingMemory& s) = 0;
};

std::unique_ptr<QpPath> make_condensed_path(const OcpLayout& layout);
std::unique_ptr<QpPath> make_riccati_path(const OcpLayout& layout);

}  // namespace liftmpc::rti
