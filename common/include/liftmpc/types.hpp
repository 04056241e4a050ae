// liftmpc plain data types: the OCP description, state estimates, solutions and
// statuses, shared by the solver, the service and the client library.
//
// These structs carry no Eigen and no DDS types. The IDL (idl/liftmpc.idl)
// mirrors them field by field; the conversion lives in one place
// (idl/include/liftmpc/dds/convert.hpp) that the service and the client share.
//
// Conventions
// - Matrices are dense, row-major: element (r, c) is data[r * cols + c].
// - Stage k runs from 0 to N; controls exist on stages 0..N-1.
// - Every "optional" vector is optional by being empty (no DDS @optional).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace liftmpc {

/// Dense row-major matrix.
struct Matrix {
  int32_t rows = 0;
  int32_t cols = 0;
  std::vector<double> data;  ///< rows * cols values, row-major

  Matrix() = default;
  Matrix(int32_t r, int32_t c, double fill = 0.0)
      : rows(r), cols(c), data(static_cast<std::size_t>(r) * c, fill) {}
  static Matrix identity(int32_t n) {
    Matrix m(n, n);
    for (int32_t i = 0; i < n; ++i) m(i, i) = 1.0;
    return m;
  }
  static Matrix diagonal(const std::vector<double>& d) {
    Matrix m(static_cast<int32_t>(d.size()), static_cast<int32_t>(d.size()));
    for (std::size_t i = 0; i < d.size(); ++i) m(i, i) = d[i];
    return m;
  }
  double& operator()(int32_t r, int32_t c) { return data[static_cast<std::size_t>(r) * cols + c]; }
  double operator()(int32_t r, int32_t c) const { return data[static_cast<std::size_t>(r) * cols + c]; }
  bool empty() const { return rows == 0 && cols == 0 && data.empty(); }
};

/// The integrator schemes of the seed paper (Quirynen, Gros, Diehl 2015).
enum class IntegratorScheme : int32_t {
  STANDARD = 0,           ///< Algorithm 1: L Newton iterations + fresh Jacobian for eq. (8)
  EXACT_LIFTED = 1,       ///< Algorithm 2 with eq. (9)
  INEXACT_REUSE = 2,      ///< eq. (12) with the Jacobian of eq. (13) reused over the N_s steps
  SIMPLIFIED_NEWTON = 3,  ///< eq. (15)-(18), complex arithmetic for complex pairs
  SINGLE_NEWTON = 4,      ///< eq. (19)-(20), S = 3 and 4
};

/// Integrator settings of one OCP.
struct IntegratorSettings {
  IntegratorScheme scheme = IntegratorScheme::EXACT_LIFTED;
  int32_t stages = 4;             ///< Gauss-Legendre stages S (1..4)
  int32_t steps = 1;              ///< integration steps per shooting interval N_s (1..100)
  int32_t newton_iterations = 5;  ///< L, the Newton iterations of STANDARD (1..100)
};

/// Least-squares cost  0.5 * sum_k |y_k - yref_k|^2_W + 0.5 |y_N - yref_N|^2_{W_N}
/// with  y_k = [Vx x_k + Vu u_k ; h(x_k, u_k)]  where h stacks the model outputs
/// named in `outputs` (nonlinear least squares), and y_N = [Vx_N x_N ; h_N(x_N)].
/// A cost may be purely linear (outputs empty), purely nonlinear (Vx, Vu empty),
/// or both. Terminal outputs may only depend on x.
struct CostDefinition {
  Matrix Vx;                          ///< ny_lin x nx (or empty when ny_lin = 0)
  Matrix Vu;                          ///< ny_lin x nu (or empty when ny_lin = 0)
  std::vector<std::string> outputs;   ///< model output names appended to y
  Matrix W;                           ///< ny x ny, symmetric positive semidefinite
  std::vector<double> yref;           ///< ny (all stages) or N * ny (per stage); empty = 0

  Matrix Vx_N;                        ///< ny_N_lin x nx (or empty)
  std::vector<std::string> outputs_N; ///< terminal model outputs (depending on x only)
  Matrix W_N;                         ///< ny_N x ny_N
  std::vector<double> yref_N;         ///< ny_N; empty = 0
};

/// Simple bounds lower <= v[idx[j]] <= upper on selected components.
struct Bounds {
  std::vector<int32_t> idx;
  std::vector<double> lower;
  std::vector<double> upper;
  bool empty() const { return idx.empty(); }
};

/// Constraints. Bounds with +-inf (or +-1e20 and beyond) on one side are one-sided.
struct ConstraintsDefinition {
  Bounds x;                      ///< state bounds on stages 1..N-1 (x_0 is fixed by the estimate)
  Bounds u;                      ///< control bounds on stages 0..N-1
  Matrix D;                      ///< nd x (nx + nu): general lower_D <= D [x_k; u_k] <= upper_D, stages 0..N-1
  std::vector<double> lower_D;   ///< nd
  std::vector<double> upper_D;   ///< nd
  Bounds x_N;                    ///< terminal state bounds on stage N
};

enum class SolverMode : int32_t {
  RTI = 0,  ///< one SQP iteration per sample, split into prepare() and feedback()
  SQP = 1,  ///< iterate to `sqp_tolerance` (verification, or users who want it)
};

struct SolverOptions {
  SolverMode mode = SolverMode::RTI;
  int32_t max_sqp_iterations = 50;  ///< SQP mode only
  double sqp_tolerance = 1e-10;     ///< SQP mode: stop when ||dW||_inf and the KKT residual fall below
  int32_t max_qp_iterations = 500;  ///< active-set changes allowed per QP
  double hessian_regularization = 1e-10;  ///< added to the condensed Hessian's diagonal
};

/// Everything a client defines about an OCP. Keyed by `id`.
struct OcpDefinition {
  std::string id;
  std::string model;                    ///< registry name, e.g. "delta_robot", "chain", "pendulum"
  std::vector<double> model_parameters; ///< np values, or empty = the model's defaults
  int32_t N = 20;                       ///< shooting intervals (1..1000)
  double Ts = 0.02;                     ///< interval length [s] (> 0)
  IntegratorSettings integrator;
  CostDefinition cost;
  ConstraintsDefinition constraints;
  SolverOptions options;
  std::vector<double> x_init;           ///< nx: initial guess for every x_k; empty = first x0
  std::vector<double> u_init;           ///< nu: initial guess for every u_k; empty = 0
};

/// A state estimate: triggers one feedback (and the next preparation).
struct StateEstimate {
  std::string ocp_id;
  uint64_t sequence = 0;
  int64_t stamp_ns = 0;
  std::vector<double> x0;          ///< nx
  std::vector<double> yref;        ///< empty (keep), ny or N * ny
  std::vector<double> yref_N;      ///< empty (keep) or ny_N
  std::vector<double> parameters;  ///< empty (keep), np (all stages) or (N + 1) * np
};

enum class SolveStatus : int32_t {
  SUCCESS = 0,
  MAX_ITERATIONS = 1,     ///< SQP mode: iteration limit reached before the tolerance
  QP_INFEASIBLE = 2,      ///< the QP has no feasible point; the previous solution is kept
  QP_MAX_ITERATIONS = 3,  ///< QP iteration limit reached; step not applied
  NUMERICAL_ERROR = 4,    ///< singular Newton matrix, non-finite values, Hessian not PD
  INVALID_INPUT = 5,      ///< the estimate is malformed (size, NaN/Inf): see message
  UNKNOWN_OCP = 6,        ///< no accepted OCP has this id
  NOT_READY = 7,          ///< the OCP exists but could not be set up (see message)
};

const char* to_string(SolveStatus s);

struct SolveStatistics {
  double feedback_us = 0;      ///< estimate in -> u0 out (embedding x0, QP, expansion)
  double preparation_us = 0;   ///< the preparation phase that preceded this feedback
  double integration_us = 0;   ///< of the preparation: integrators and sensitivities
  double condensing_us = 0;    ///< of the preparation: condensing (and QP factorization)
  double qp_us = 0;            ///< of the feedback: QP solve
  double total_us = 0;         ///< preparation + feedback
  int32_t qp_iterations = 0;
  int32_t sqp_iterations = 0;
  double kkt_residual = 0;     ///< inf-norm of the NLP KKT residual at the linearization point
  double cost = 0;             ///< objective at the linearization point
};

struct RtiSolution {
  std::string ocp_id;
  uint64_t sequence = 0;           ///< the estimate's sequence number this answers
  int64_t stamp_ns = 0;            ///< the estimate's time stamp
  SolveStatus status = SolveStatus::SUCCESS;
  std::string message;             ///< empty on success; otherwise names the field and reason
  std::vector<double> u0;          ///< nu
  std::vector<double> U;           ///< N * nu (predicted controls)
  std::vector<double> X;           ///< (N + 1) * nx (predicted states)
  SolveStatistics stats;
};

enum class OcpStatusCode : int32_t { ACCEPTED = 0, REJECTED = 1, REMOVED = 2, FAILED = 3 };

const char* to_string(OcpStatusCode c);

/// Dimensions the service expects for an accepted OCP.
struct OcpDimensions {
  int32_t nx = 0, nz = 0, nu = 0, np = 0, ny = 0, ny_N = 0, N = 0;
};

struct OcpStatus {
  std::string ocp_id;
  OcpStatusCode code = OcpStatusCode::ACCEPTED;
  std::string message;  ///< "field: reason" lines for REJECTED/FAILED
  OcpDimensions dims;
};

inline const char* to_string(SolveStatus s) {
  switch (s) {
    case SolveStatus::SUCCESS: return "SUCCESS";
    case SolveStatus::MAX_ITERATIONS: return "MAX_ITERATIONS";
    case SolveStatus::QP_INFEASIBLE: return "QP_INFEASIBLE";
    case SolveStatus::QP_MAX_ITERATIONS: return "QP_MAX_ITERATIONS";
    case SolveStatus::NUMERICAL_ERROR: return "NUMERICAL_ERROR";
    case SolveStatus::INVALID_INPUT: return "INVALID_INPUT";
    case SolveStatus::UNKNOWN_OCP: return "UNKNOWN_OCP";
    case SolveStatus::NOT_READY: return "NOT_READY";
  }
  return "UNKNOWN";
}

inline const char* to_string(OcpStatusCode c) {
  switch (c) {
    case OcpStatusCode::ACCEPTED: return "ACCEPTED";
    case OcpStatusCode::REJECTED: return "REJECTED";
    case OcpStatusCode::REMOVED: return "REMOVED";
    case OcpStatusCode::FAILED: return "FAILED";
  }
  return "UNKNOWN";
}

inline const char* to_string(IntegratorScheme s) {
  switch (s) {
    case IntegratorScheme::STANDARD: return "standard";
    case IntegratorScheme::EXACT_LIFTED: return "exact";
    case IntegratorScheme::INEXACT_REUSE: return "reuse";
    case IntegratorScheme::SIMPLIFIED_NEWTON: return "simplified";
    case IntegratorScheme::SINGLE_NEWTON: return "single";
  }
  return "unknown";
}

}  // namespace liftmpc
