// liftmpc plain data types: the OCP description, state estimates, solutions and
// statuses, shared by the solver, the service and the client library.
//
// These structs carry no Eigen and no DDS types. Each wire struct describes its
// fields ONCE, in its static `fields()` (LIFTMPC_FIELD lines, in declaration
// order); the JSON reader/writer (common/src/json.cpp) and the DDS conversions
// (idl/src/convert.cpp) are driven by that description. The IDL
// (idl/liftmpc.idl) lists the same fields in the same order, checked by
// tests/ocp/test_contract.cpp. How to add a field: docs/architecture.md.
//
// Conventions
// - Matrices are dense, row-major: element (r, c) is data[r * cols + c].
// - Stage k runs from 0 to N; controls exist on stages 0..N-1.
// - Every "optional" vector is optional by being empty (no DDS @optional).
#pragma once

#include <cstdint>
#include <string>
#include <type_traits>
#include <vector>

#include "liftmpc/limits.hpp"
#include "liftmpc/schemes.hpp"

namespace liftmpc {

// ------------------------------------------------------------ field descriptions
//
// Inside `template <class S, class V> static void fields(S& s, V&& v)`,
// LIFTMPC_FIELD(name) calls
//     v("name", s.name, get)
// where `get` is a generic accessor: get(m) returns m.name(), the member of the
// same name of any other object m (the generated DDS type). The name is the
// JSON key, the C++ member and the DDS member (IDL `_sequence` is the escaped
// spelling of `sequence`).
#define LIFTMPC_FIELD(name) v(#name, s.name, [](auto& m) -> decltype(auto) { return m.name(); })

/// True for the structs that carry a field description.
template <class T>
concept Described = requires(std::remove_const_t<T>& t) {
  std::remove_const_t<T>::fields(t, [](const char*, auto&, auto) {});
};

/// Calls v(name, member, get) for every field of s, in declaration (= wire) order.
/// s may be const (members are then const).
template <Described T, class V>
void visit_fields(T& s, V&& v) {
  std::remove_const_t<T>::fields(s, v);
}

/// One named value of an enum (the names are the JSON spelling).
template <class E>
struct EnumName {
  E value;
  const char* name;
};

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
    for (std::size_t i = 0; i < d.size(); ++i) m(static_cast<int32_t>(i), static_cast<int32_t>(i)) = d[i];
    return m;
  }
  double& operator()(int32_t r, int32_t c) { return data[static_cast<std::size_t>(r) * cols + c]; }
  double operator()(int32_t r, int32_t c) const { return data[static_cast<std::size_t>(r) * cols + c]; }
  bool empty() const { return rows == 0 && cols == 0 && data.empty(); }

  template <class S, class V>
  static void fields(S& s, V&& v) {
    LIFTMPC_FIELD(rows);
    LIFTMPC_FIELD(cols);
    LIFTMPC_FIELD(data);
  }
};

// IntegratorScheme and its table: liftmpc/schemes.hpp.

/// Integrator settings of one OCP.
struct IntegratorSettings {
  IntegratorScheme scheme = IntegratorScheme::EXACT_LIFTED;
  int32_t stages = 4;             ///< Gauss-Legendre stages S (1..OcpLimits::kMaxStages, as the scheme supports)
  int32_t steps = 1;              ///< integration steps per shooting interval N_s (1..OcpLimits::kMaxSteps)
  int32_t newton_iterations = 5;  ///< L, the Newton iterations of STANDARD (1..OcpLimits::kMaxNewtonIterations)

  template <class S, class V>
  static void fields(S& s, V&& v) {
    LIFTMPC_FIELD(scheme);
    LIFTMPC_FIELD(stages);
    LIFTMPC_FIELD(steps);
    LIFTMPC_FIELD(newton_iterations);
  }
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

  template <class S, class V>
  static void fields(S& s, V&& v) {
    LIFTMPC_FIELD(Vx);
    LIFTMPC_FIELD(Vu);
    LIFTMPC_FIELD(outputs);
    LIFTMPC_FIELD(W);
    LIFTMPC_FIELD(yref);
    LIFTMPC_FIELD(Vx_N);
    LIFTMPC_FIELD(outputs_N);
    LIFTMPC_FIELD(W_N);
    LIFTMPC_FIELD(yref_N);
  }
};

/// Simple bounds lower <= v[idx[j]] <= upper on selected components.
struct Bounds {
  std::vector<int32_t> idx;
  std::vector<double> lower;
  std::vector<double> upper;
  bool empty() const { return idx.empty(); }

  template <class S, class V>
  static void fields(S& s, V&& v) {
    LIFTMPC_FIELD(idx);
    LIFTMPC_FIELD(lower);
    LIFTMPC_FIELD(upper);
  }
};

/// Constraints. Bounds with +-inf (or beyond +-kNoBound = 1e20) on one side are one-sided.
struct ConstraintsDefinition {
  Bounds x;                      ///< state bounds on stages 1..N-1 (x_0 is fixed by the estimate)
  Bounds u;                      ///< control bounds on stages 0..N-1
  Matrix D;                      ///< nd x (nx + nu): general lower_D <= D [x_k; u_k] <= upper_D, stages 0..N-1
  std::vector<double> lower_D;   ///< nd
  std::vector<double> upper_D;   ///< nd
  Bounds x_N;                    ///< terminal state bounds on stage N

  template <class S, class V>
  static void fields(S& s, V&& v) {
    LIFTMPC_FIELD(x);
    LIFTMPC_FIELD(u);
    LIFTMPC_FIELD(D);
    LIFTMPC_FIELD(lower_D);
    LIFTMPC_FIELD(upper_D);
    LIFTMPC_FIELD(x_N);
  }
};

enum class SolverMode : int32_t {
  RTI = 0,  ///< one SQP iteration per sample, split into prepare() and feedback()
  SQP = 1,  ///< iterate to `sqp_tolerance` (verification, or users who want it)
};

inline constexpr EnumName<SolverMode> kSolverModeNames[] = {{SolverMode::RTI, "rti"}, {SolverMode::SQP, "sqp"}};
constexpr const auto& enum_names(SolverMode) { return kSolverModeNames; }

struct SolverOptions {
  SolverMode mode = SolverMode::RTI;
  int32_t max_sqp_iterations = 50;  ///< SQP mode only
  double sqp_tolerance = 1e-10;     ///< SQP mode: stop when ||dW||_inf and the KKT residual fall below
  int32_t max_qp_iterations = 500;  ///< active-set changes allowed per QP
  double hessian_regularization = 1e-10;  ///< added to the condensed Hessian's diagonal

  template <class S, class V>
  static void fields(S& s, V&& v) {
    LIFTMPC_FIELD(mode);
    LIFTMPC_FIELD(max_sqp_iterations);
    LIFTMPC_FIELD(sqp_tolerance);
    LIFTMPC_FIELD(max_qp_iterations);
    LIFTMPC_FIELD(hessian_regularization);
  }
};

/// A model carried by the OCP definition instead of a compiled model's name (docs/models.md):
/// named variables, parameters and equations as strings in a small infix language,
/// compiled by the service when the definition arrives. Strings and sequences only.
/// Used when any of its lists (or its name) is set; then `model` must be empty.
struct ModelDefinition {
  std::string name;                            ///< informative (the model's name)
  std::string form = "implicit";               ///< "explicit" (der(x_i) = F_i) or "implicit" (f = 0)
  std::vector<std::string> states;             ///< nx differential states
  std::vector<std::string> algebraic_states;   ///< nz algebraic states
  std::vector<std::string> controls;           ///< nu controls
  std::vector<std::string> parameters;         ///< np parameter names
  std::vector<double> parameter_defaults;      ///< np default values
  std::vector<double> parameter_lower;         ///< np admissible lower bounds, or empty (-inf)
  std::vector<double> parameter_upper;         ///< np admissible upper bounds, or empty (+inf)
  std::vector<std::string> parameter_kinds;    ///< np "physical" / "online", or empty (physical)
  std::vector<std::string> parameter_docs;     ///< np descriptions (units), or empty
  std::vector<std::string> definitions;        ///< "name = expression", in order
  std::vector<std::string> equations;          ///< nx + nz: explicit F_i then g_j; implicit f(der(x), x, z, u, p)
  std::vector<std::string> outputs;            ///< "name = expression": outputs y(x, u, p) for the LS cost

  /// True when the definition carries a model (any list or the name is set).
  bool carried() const {
    return !name.empty() || !states.empty() || !algebraic_states.empty() || !controls.empty() ||
           !parameters.empty() || !parameter_defaults.empty() || !equations.empty() ||
           !definitions.empty() || !outputs.empty();
  }

  template <class S, class V>
  static void fields(S& s, V&& v) {
    LIFTMPC_FIELD(name);
    LIFTMPC_FIELD(form);
    LIFTMPC_FIELD(states);
    LIFTMPC_FIELD(algebraic_states);
    LIFTMPC_FIELD(controls);
    LIFTMPC_FIELD(parameters);
    LIFTMPC_FIELD(parameter_defaults);
    LIFTMPC_FIELD(parameter_lower);
    LIFTMPC_FIELD(parameter_upper);
    LIFTMPC_FIELD(parameter_kinds);
    LIFTMPC_FIELD(parameter_docs);
    LIFTMPC_FIELD(definitions);
    LIFTMPC_FIELD(equations);
    LIFTMPC_FIELD(outputs);
  }
};

/// Everything a client defines about an OCP. Keyed by `id`.
struct OcpDefinition {
  std::string id;                       ///< 1..kMaxIdLength printable ASCII characters (liftmpc/limits.hpp)
  std::string model;                    ///< registry name, e.g. "delta_robot", "chain", "pendulum"
  std::vector<double> model_parameters; ///< np values, or empty = the model's defaults
  ModelDefinition model_definition;     ///< a carried model (then `model` is empty); see docs/models.md
  int32_t N = 20;                       ///< shooting intervals (1..OcpLimits::kMaxN)
  double Ts = 0.02;                     ///< interval length [s] (OcpLimits::kMinTs <= Ts <= OcpLimits::kMaxTs)
  /// The period [s] at which the client will send estimates (1 / its rate), for the
  /// service's admission (docs/dds.md, "Admission"): 0 = not declared (the load is then
  /// only known once it is fed); else in [OcpLimits::kMinTs, OcpLimits::kMaxTs].
  double sample_period = 0;
  IntegratorSettings integrator;
  CostDefinition cost;
  ConstraintsDefinition constraints;
  SolverOptions options;
  std::vector<double> x_init;           ///< nx: initial guess for every x_k; empty = first x0
  std::vector<double> u_init;           ///< nu: initial guess for every u_k; empty = 0
  /// Placement in a group of services (docs/scale-out.md): the name of the service
  /// that must run this OCP; empty = the group decides (rendezvous hashing).
  std::string service;
  /// 1 = a hot standby: a second service receives the same estimates and keeps its
  /// solver warm; consumers see one stream (EXCLUSIVE ownership). 0 = none.
  int32_t hot_standby = 0;

  template <class S, class V>
  static void fields(S& s, V&& v) {
    LIFTMPC_FIELD(id);
    LIFTMPC_FIELD(model);
    LIFTMPC_FIELD(model_parameters);
    LIFTMPC_FIELD(model_definition);
    LIFTMPC_FIELD(N);
    LIFTMPC_FIELD(Ts);
    LIFTMPC_FIELD(sample_period);
    LIFTMPC_FIELD(integrator);
    LIFTMPC_FIELD(cost);
    LIFTMPC_FIELD(constraints);
    LIFTMPC_FIELD(options);
    LIFTMPC_FIELD(x_init);
    LIFTMPC_FIELD(u_init);
    LIFTMPC_FIELD(service);
    LIFTMPC_FIELD(hot_standby);
  }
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

  template <class S, class V>
  static void fields(S& s, V&& v) {
    LIFTMPC_FIELD(ocp_id);
    LIFTMPC_FIELD(sequence);
    LIFTMPC_FIELD(stamp_ns);
    LIFTMPC_FIELD(x0);
    LIFTMPC_FIELD(yref);
    LIFTMPC_FIELD(yref_N);
    LIFTMPC_FIELD(parameters);
  }
};

enum class SolveStatus : int32_t {
  SUCCESS = 0,
  MAX_ITERATIONS = 1,     ///< SQP mode: iteration limit reached before the tolerance
  QP_INFEASIBLE = 2,      ///< the QP has no feasible point; the previous solution is kept
  QP_MAX_ITERATIONS = 3,  ///< QP iteration limit reached; step not applied
  NUMERICAL_ERROR = 4,    ///< singular Newton matrix, non-finite values, Hessian not PD
  INVALID_INPUT = 5,      ///< the estimate is malformed (size, NaN/Inf): see message
  UNKNOWN_OCP = 6,        ///< no accepted OCP has this id
  NOT_READY = 7,          ///< the OCP is being set up or failed (see message)
  OVERLOADED = 8,         ///< the OCP runs, but the service could not solve this estimate in time (its queue
                          ///< was full or it waited longer than --max-wait-ms): docs/dds.md, "Overload"
};

inline constexpr EnumName<SolveStatus> kSolveStatusNames[] = {
    {SolveStatus::SUCCESS, "SUCCESS"},
    {SolveStatus::MAX_ITERATIONS, "MAX_ITERATIONS"},
    {SolveStatus::QP_INFEASIBLE, "QP_INFEASIBLE"},
    {SolveStatus::QP_MAX_ITERATIONS, "QP_MAX_ITERATIONS"},
    {SolveStatus::NUMERICAL_ERROR, "NUMERICAL_ERROR"},
    {SolveStatus::INVALID_INPUT, "INVALID_INPUT"},
    {SolveStatus::UNKNOWN_OCP, "UNKNOWN_OCP"},
    {SolveStatus::NOT_READY, "NOT_READY"},
    {SolveStatus::OVERLOADED, "OVERLOADED"},
};
constexpr const auto& enum_names(SolveStatus) { return kSolveStatusNames; }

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

  template <class S, class V>
  static void fields(S& s, V&& v) {
    LIFTMPC_FIELD(feedback_us);
    LIFTMPC_FIELD(preparation_us);
    LIFTMPC_FIELD(integration_us);
    LIFTMPC_FIELD(condensing_us);
    LIFTMPC_FIELD(qp_us);
    LIFTMPC_FIELD(total_us);
    LIFTMPC_FIELD(qp_iterations);
    LIFTMPC_FIELD(sqp_iterations);
    LIFTMPC_FIELD(kkt_residual);
    LIFTMPC_FIELD(cost);
  }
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
  std::string service;             ///< the name of the service that answered

  template <class S, class V>
  static void fields(S& s, V&& v) {
    LIFTMPC_FIELD(ocp_id);
    LIFTMPC_FIELD(sequence);
    LIFTMPC_FIELD(stamp_ns);
    LIFTMPC_FIELD(status);
    LIFTMPC_FIELD(message);
    LIFTMPC_FIELD(u0);
    LIFTMPC_FIELD(U);
    LIFTMPC_FIELD(X);
    LIFTMPC_FIELD(stats);
    LIFTMPC_FIELD(service);
  }
};

enum class OcpStatusCode : int32_t { ACCEPTED = 0, REJECTED = 1, REMOVED = 2, FAILED = 3 };

inline constexpr EnumName<OcpStatusCode> kOcpStatusCodeNames[] = {
    {OcpStatusCode::ACCEPTED, "ACCEPTED"},
    {OcpStatusCode::REJECTED, "REJECTED"},
    {OcpStatusCode::REMOVED, "REMOVED"},
    {OcpStatusCode::FAILED, "FAILED"},
};
constexpr const auto& enum_names(OcpStatusCode) { return kOcpStatusCodeNames; }

/// Dimensions the service expects for an accepted OCP.
struct OcpDimensions {
  int32_t nx = 0, nz = 0, nu = 0, np = 0, ny = 0, ny_N = 0, N = 0;

  template <class S, class V>
  static void fields(S& s, V&& v) {
    LIFTMPC_FIELD(nx);
    LIFTMPC_FIELD(nz);
    LIFTMPC_FIELD(nu);
    LIFTMPC_FIELD(np);
    LIFTMPC_FIELD(ny);
    LIFTMPC_FIELD(ny_N);
    LIFTMPC_FIELD(N);
  }
};

struct OcpStatus {
  std::string ocp_id;
  OcpStatusCode code = OcpStatusCode::ACCEPTED;
  std::string message;  ///< "field: reason" lines for REJECTED/FAILED
  OcpDimensions dims;
  std::string service;  ///< the name of the service that serves (or rejected) the OCP
  /// ACCEPTED: CPU time [us] of one RTI step (preparation + feedback) of this OCP, measured
  /// by the serving service at set-up; the group places by it (docs/scale-out.md). 0 = not measured.
  double step_cpu_us = 0;

  template <class S, class V>
  static void fields(S& s, V&& v) {
    LIFTMPC_FIELD(ocp_id);
    LIFTMPC_FIELD(code);
    LIFTMPC_FIELD(message);
    LIFTMPC_FIELD(dims);
    LIFTMPC_FIELD(service);
    LIFTMPC_FIELD(step_cpu_us);
  }
};

/// One OCP in a ServiceDiagnostics sample (docs/observability.md). Percentiles
/// are over the OCP's last 1024 samples; 0 when there were none.
struct OcpDiagnostics {
  std::string ocp;                  ///< the OCP's id
  std::string model;
  uint64_t samples = 0;             ///< estimates answered with a solver solution (total)
  uint64_t errors = 0;              ///< estimates answered with an error status (total)
  uint64_t overloads = 0;           ///< of the errors: OVERLOADED (the OCP could not keep up)
  double rate_hz = 0;               ///< answered estimates (samples + errors) per second over the last period
  double feedback_p50_us = 0;
  double feedback_p99_us = 0;
  double preparation_p50_us = 0;
  double preparation_p99_us = 0;
  double roundtrip_p50_us = 0;      ///< in the service: estimate received -> its solution written
  double roundtrip_p99_us = 0;
  int32_t queue_depth = 0;          ///< estimates waiting for this OCP now
  double demand_workers = 0;        ///< workers this OCP needs at the rate it is fed: rate_hz x (feedback_p50_us +
                                    ///< preparation_p50_us) x 1e-6 (docs/dds.md, "Admission")
  int32_t overloaded = 0;           ///< 1: estimates of this OCP were answered OVERLOADED in the last period
  double step_cpu_us = 0;           ///< CPU time of its first preparation + feedback, measured at set-up (the
                                    ///< admission's prediction of one RTI step; 0 = not measured)
  double sample_period = 0;         ///< the definition's sample_period [s] (0 = not declared)

  template <class S, class V>
  static void fields(S& s, V&& v) {
    LIFTMPC_FIELD(ocp);
    LIFTMPC_FIELD(model);
    LIFTMPC_FIELD(samples);
    LIFTMPC_FIELD(errors);
    LIFTMPC_FIELD(overloads);
    LIFTMPC_FIELD(rate_hz);
    LIFTMPC_FIELD(feedback_p50_us);
    LIFTMPC_FIELD(feedback_p99_us);
    LIFTMPC_FIELD(preparation_p50_us);
    LIFTMPC_FIELD(preparation_p99_us);
    LIFTMPC_FIELD(roundtrip_p50_us);
    LIFTMPC_FIELD(roundtrip_p99_us);
    LIFTMPC_FIELD(queue_depth);
    LIFTMPC_FIELD(demand_workers);
    LIFTMPC_FIELD(overloaded);
    LIFTMPC_FIELD(step_cpu_us);
    LIFTMPC_FIELD(sample_period);
  }
};

/// Topic liftmpc/diagnostics (keyed by service_name): what one liftmpc-service
/// reports about itself and its OCPs every --diagnostics-period seconds.
struct ServiceDiagnostics {
  std::string service_name;         ///< "liftmpc-service@HOST:PID" (unique per process)
  int64_t stamp_ns = 0;             ///< system clock, ns since the epoch
  double period_s = 0;              ///< time the rates and CPU cover
  double cpu_percent = 0;           ///< process CPU time over the period / wall time (100 = one core)
  double rss_mb = 0;                ///< resident memory of the process
  double memory_budget_mb = 0;      ///< 0 = unlimited
  double memory_used_mb = 0;        ///< estimated solver memory of the OCPs
  int32_t ocp_count = 0;
  int32_t threads = 0;              ///< worker threads
  uint64_t samples = 0;             ///< totals over the OCPs
  uint64_t errors = 0;
  double demand_workers = 0;        ///< workers the OCPs need at the rates they are fed (sum of the OCPs')
  double capacity_workers = 0;      ///< workers that can solve at once: min(threads, CPUs the process may use)
  int32_t overloaded = 0;           ///< 1: demand above capacity or OVERLOADED answers in the last period
  std::string admission;            ///< --admission: "reject", "warn" or "off" (docs/dds.md, "Admission")
  uint64_t admission_rejections = 0;  ///< definitions REJECTED by admission control (total)
  std::vector<OcpDiagnostics> ocps; ///< sorted by id

  template <class S, class V>
  static void fields(S& s, V&& v) {
    LIFTMPC_FIELD(service_name);
    LIFTMPC_FIELD(stamp_ns);
    LIFTMPC_FIELD(period_s);
    LIFTMPC_FIELD(cpu_percent);
    LIFTMPC_FIELD(rss_mb);
    LIFTMPC_FIELD(memory_budget_mb);
    LIFTMPC_FIELD(memory_used_mb);
    LIFTMPC_FIELD(ocp_count);
    LIFTMPC_FIELD(threads);
    LIFTMPC_FIELD(samples);
    LIFTMPC_FIELD(errors);
    LIFTMPC_FIELD(demand_workers);
    LIFTMPC_FIELD(capacity_workers);
    LIFTMPC_FIELD(overloaded);
    LIFTMPC_FIELD(admission);
    LIFTMPC_FIELD(admission_rejections);
    LIFTMPC_FIELD(ocps);
  }
};

/// The name of v in its enum's table, or nullptr when v is not a named value
/// (e.g. an out-of-range number from the wire).
template <class E>
constexpr const char* enum_name(E v) {
  for (const auto& e : enum_names(E{}))
    if (e.value == v) return e.name;
  return nullptr;
}

/// True when v is one of the enum's named values.
template <class E>
constexpr bool is_named(E v) { return enum_name(v) != nullptr; }

/// The named values of E for messages: "0 standard, 1 exact, 2 reuse, ...".
template <class E>
std::string enum_values_text(E = E{}) {
  std::string out;
  for (const auto& e : enum_names(E{}))
    out += (out.empty() ? "" : ", ") + std::to_string(static_cast<int32_t>(e.value)) + " " + e.name;
  return out;
}

inline const char* to_string(SolveStatus s) { return is_named(s) ? enum_name(s) : "UNKNOWN"; }
inline const char* to_string(OcpStatusCode c) { return is_named(c) ? enum_name(c) : "UNKNOWN"; }
inline const char* to_string(IntegratorScheme s) { return is_named(s) ? enum_name(s) : "unknown"; }

}  // namespace liftmpc
