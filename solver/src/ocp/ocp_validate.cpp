// Validation of OCP definitions and state estimates (see docs/ocp.md for the rules).
//
// Every check is done on sizes first and on values second; nothing is
// allocated from a size taken from the definition before that size has been
// checked against the model's dimensions or the limits of OcpLimits, so no
// input can make the validator run out of memory or index out of range.
// Thread safety: all functions are pure (no shared state); call concurrently.
#include "liftmpc/ocp_validate.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "liftmpc/expression/expression_model.hpp"
#include "liftmpc/registry.hpp"

namespace liftmpc {
namespace {

/// At most this many value errors (NaN, Inf, bound order...) per field; the rest is summarized.
constexpr int kMaxErrorsPerField = 5;

std::string num(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[64];
  auto r = std::to_chars(buf, buf + sizeof buf, v);  // shortest round-trip form
  return std::string(buf, r.ptr);
}

std::string shape(int64_t r, int64_t c) { return std::to_string(r) + "x" + std::to_string(c); }

struct Errors {
  std::vector<ValidationError>& out;
  void add(std::string field, std::string reason) { out.push_back({std::move(field), std::move(reason)}); }
};

/// Counts value errors of one field and summarizes those beyond kMaxErrorsPerField.
class FieldCounter {
 public:
  FieldCounter(Errors& e, std::string field) : e_(e), field_(std::move(field)) {}
  ~FieldCounter() {
    if (n_ > kMaxErrorsPerField)
      e_.add(field_, std::to_string(n_ - kMaxErrorsPerField) + " more invalid values not listed");
  }
  void add(std::string field, std::string reason) {
    if (++n_ <= kMaxErrorsPerField) e_.add(std::move(field), std::move(reason));
  }

 private:
  Errors& e_;
  std::string field_;
  int64_t n_ = 0;
};

void check_finite_vector(Errors& e, const std::string& field, const std::vector<double>& v) {
  FieldCounter fc(e, field);
  for (std::size_t i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i])) fc.add(field + "[" + std::to_string(i) + "]", "not finite (" + num(v[i]) + ")");
}

/// Size in {0, n} or (when per_stage > 0) n * per_stage.
void check_vector_size(Errors& e, const std::string& field, const std::vector<double>& v, int64_t n,
                       int64_t stages, const char* what_n, const char* what_stages) {
  const auto s = static_cast<int64_t>(v.size());
  if (s == 0 || s == n || (stages > 0 && s == n * stages)) return;
  std::string reason = "expected 0 or " + std::to_string(n) + " (" + what_n + ")";
  if (stages > 0) reason += " or " + std::to_string(n * stages) + " (" + what_stages + ")";
  reason += " values, got " + std::to_string(s);
  e.add(field, reason);
}

/// Shape and data of a matrix; true when it is well-formed (rows*cols == data.size()).
bool check_matrix_form(Errors& e, const std::string& field, const Matrix& m) {
  if (m.rows < 0 || m.cols < 0) {
    e.add(field, "negative dimensions " + shape(m.rows, m.cols));
    return false;
  }
  const int64_t expect = static_cast<int64_t>(m.rows) * m.cols;
  if (static_cast<int64_t>(m.data.size()) != expect) {
    e.add(field, "data has " + std::to_string(m.data.size()) + " values, expected rows*cols = " +
                     std::to_string(expect) + " (" + shape(m.rows, m.cols) + ")");
    return false;
  }
  return true;
}

bool check_matrix_finite(Errors& e, const std::string& field, const Matrix& m) {
  FieldCounter fc(e, field);
  bool ok = true;
  for (int32_t r = 0; r < m.rows; ++r)
    for (int32_t c = 0; c < m.cols; ++c) {
      const double v = m(r, c);
      if (!std::isfinite(v)) {
        ok = false;
        fc.add(field + "[" + std::to_string(r) + "," + std::to_string(c) + "]", "not finite (" + num(v) + ")");
      }
    }
  return ok;
}

/// W: ny x ny, finite, symmetric (relative 1e-12), positive semidefinite.
void check_weight(Errors& e, const std::string& field, const Matrix& W, int ny, const std::string& ny_text) {
  if (!check_matrix_form(e, field, W)) return;
  if (W.rows != ny || W.cols != ny) {
    e.add(field, "expected " + shape(ny, ny) + " (" + ny_text + "), got " + shape(W.rows, W.cols));
    return;
  }
  if (ny == 0) return;
  if (!check_matrix_finite(e, field, W)) return;
  double scale = 0.0;
  for (double v : W.data) scale = std::max(scale, std::abs(v));
  const double sym_tol = 1e-12 * scale;
  for (int r = 0; r < ny; ++r)
    for (int c = r + 1; c < ny; ++c)
      if (std::abs(W(r, c) - W(c, r)) > sym_tol) {
        e.add(field, "not symmetric: [" + std::to_string(r) + "," + std::to_string(c) + "] = " + num(W(r, c)) +
                         " but [" + std::to_string(c) + "," + std::to_string(r) + "] = " + num(W(c, r)));
        return;
      }
  // Positive semidefinite: smallest eigenvalue of the symmetric part >= -1e-10 * |W|_max.
  Eigen::MatrixXd A(ny, ny);
  for (int r = 0; r < ny; ++r)
    for (int c = 0; c < ny; ++c) A(r, c) = 0.5 * (W(r, c) + W(c, r));
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(A, Eigen::EigenvaluesOnly);
  if (es.info() != Eigen::Success) {
    e.add(field, "eigenvalue computation failed (cannot prove positive semidefinite)");
    return;
  }
  const double lmin = es.eigenvalues().minCoeff();
  if (lmin < -1e-10 * scale)
    e.add(field, "not positive semidefinite (smallest eigenvalue " + num(lmin) + ")");
}

void check_bounds(Errors& e, const std::string& field, const Bounds& b, int n, const std::string& n_text) {
  const std::size_t ni = b.idx.size();
  bool sizes_ok = true;
  if (b.lower.size() != ni) {
    e.add(field + ".lower", "expected " + std::to_string(ni) + " values (size of idx), got " +
                                std::to_string(b.lower.size()));
    sizes_ok = false;
  }
  if (b.upper.size() != ni) {
    e.add(field + ".upper", "expected " + std::to_string(ni) + " values (size of idx), got " +
                                std::to_string(b.upper.size()));
    sizes_ok = false;
  }
  {
    FieldCounter fc(e, field + ".idx");
    std::vector<int64_t> first(static_cast<std::size_t>(std::max(n, 0)), -1);  // n is a model dimension
    for (std::size_t j = 0; j < ni; ++j) {
      const int32_t i = b.idx[j];
      const std::string f = field + ".idx[" + std::to_string(j) + "]";
      if (i < 0 || i >= n) {
        fc.add(f, "out of range: " + std::to_string(i) + " not in 0.." + std::to_string(n - 1) + " (" + n_text + ")");
      } else if (first[static_cast<std::size_t>(i)] >= 0) {
        fc.add(f, "duplicate of idx[" + std::to_string(first[static_cast<std::size_t>(i)]) + "] (" +
                      std::to_string(i) + ")");
      } else {
        first[static_cast<std::size_t>(i)] = static_cast<int64_t>(j);
      }
    }
  }
  FieldCounter fl(e, field + ".lower"), fu(e, field + ".upper");
  for (std::size_t j = 0; j < b.lower.size(); ++j) {
    const double lo = b.lower[j];
    const std::string f = field + ".lower[" + std::to_string(j) + "]";
    if (std::isnan(lo)) fl.add(f, "not a number (nan); use -inf or -1e20 for no lower bound");
    else if (lo >= OcpLimits::kInfinity) fl.add(f, "is " + num(lo) + " (no value can satisfy it)");
  }
  for (std::size_t j = 0; j < b.upper.size(); ++j) {
    const double up = b.upper[j];
    const std::string f = field + ".upper[" + std::to_string(j) + "]";
    if (std::isnan(up)) fu.add(f, "not a number (nan); use inf or 1e20 for no upper bound");
    else if (up <= -OcpLimits::kInfinity) fu.add(f, "is " + num(up) + " (no value can satisfy it)");
  }
  if (!sizes_ok) return;
  for (std::size_t j = 0; j < ni; ++j) {
    const double lo = b.lower[j], up = b.upper[j];
    if (lo > up)  // false for NaN
      fl.add(field + ".lower[" + std::to_string(j) + "]", "greater than upper (" + num(lo) + " > " + num(up) + ")");
  }
}

void check_int_range(Errors& e, const std::string& field, int64_t v, int64_t lo, int64_t hi) {
  if (v < lo || v > hi)
    e.add(field, "must be in " + std::to_string(lo) + ".." + std::to_string(hi) + ", got " + std::to_string(v));
}

/// Splits the registry's "field: reason" message.
void add_registry_error(Errors& e, const std::string& msg, const std::string& default_field) {
  const auto pos = msg.find(": ");
  if (pos == std::string::npos || pos == 0) {
    e.add(default_field, msg.empty() ? "could not be created" : msg);
  } else {
    e.add(msg.substr(0, pos), msg.substr(pos + 2));
  }
}

std::string join_names(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& n : v) s += (s.empty() ? "" : ", ") + n;
  return s;
}

/// ny_lin of (Vx, Vu) or -1 when inconsistent; no error output.
int linear_rows(const Matrix& Vx, const Matrix* Vu, const ModelInfo& info) {
  auto well_formed = [](const Matrix& m) {
    return m.rows >= 0 && m.cols >= 0 &&
           static_cast<int64_t>(m.data.size()) == static_cast<int64_t>(m.rows) * m.cols;
  };
  if (!well_formed(Vx) || (Vu && !well_formed(*Vu))) return -1;
  const bool vx_empty = Vx.rows == 0 && Vx.cols == 0;
  const bool vu_empty = !Vu || (Vu->rows == 0 && Vu->cols == 0);
  if (vx_empty && vu_empty) return 0;
  if (Vx.cols != info.nx) return -1;
  if (Vu && (Vu->rows != Vx.rows || Vu->cols != info.nu)) return -1;
  return Vx.rows;
}

}  // namespace

std::string format_errors(const std::vector<ValidationError>& errors) {
  std::string s;
  for (const auto& e : errors) {
    if (!s.empty()) s += "; ";
    s += e.field + ": " + e.reason;
  }
  return s;
}

int cost_ny(const CostDefinition& cost, const ModelInfo& info) {
  const int lin = linear_rows(cost.Vx, &cost.Vu, info);
  if (lin < 0) return -1;
  for (const auto& o : cost.outputs)
    if (info.output_index(o) < 0) return -1;
  const int64_t ny = static_cast<int64_t>(lin) + static_cast<int64_t>(cost.outputs.size());
  return ny > OcpLimits::kMaxCostRows ? -1 : static_cast<int>(ny);
}

int cost_ny_N(const CostDefinition& cost, const ModelInfo& info) {
  const int lin = linear_rows(cost.Vx_N, nullptr, info);
  if (lin < 0) return -1;
  for (const auto& o : cost.outputs_N) {
    const int j = info.output_index(o);
    if (j < 0) return -1;
    if (static_cast<std::size_t>(j) < info.output_uses_u.size() && info.output_uses_u[j]) return -1;
  }
  const int64_t ny = static_cast<int64_t>(lin) + static_cast<int64_t>(cost.outputs_N.size());
  return ny > OcpLimits::kMaxCostRows ? -1 : static_cast<int>(ny);
}

double estimate_memory_bytes(int64_t N, int64_t S, int64_t Ns, int64_t nx, int64_t nz, int64_t nu, int64_t ny,
                             int64_t nbx, int64_t nd) {
  // A generous estimate of the solver's memory in doubles, computed in floating point
  // so that it cannot overflow. Per shooting interval: the lifted variables K and
  // their sensitivities K^w (Ns*S*nk*(1 + nw)), A, B and the residuals, the cost
  // Jacobians; once: the collocation Newton matrix and its factors (S*nk)^2 (x 4 for
  // complex / transformed variants); the condensed QP: Hessian (N nu)^2, the
  // state-to-control map (N+1) nx x N nu, constraint rows (N nbx + N nd) x N nu,
  // plus factorization workspace of the same order as the Hessian.
  const double n = static_cast<double>(N), nk = static_cast<double>(nx + nz), nw = static_cast<double>(nx + nu);
  const double ncol = static_cast<double>(Ns) * S * nk;
  const double per_interval = ncol * (1.0 + nw) + nx * nw + 4.0 * nx + ny * nw + ny;
  const double once = 4.0 * (S * nk) * (S * nk) + 2.0 * ncol * nw;
  const double nU = n * nu;
  const double qp = 3.0 * nU * nU + (n + 1) * nx * nU + (n * static_cast<double>(nbx + nd)) * nU + 10.0 * nU;
  return 8.0 * (n * per_interval + once + qp);
}

OcpCheck check_ocp(const OcpDefinition& def) {
  OcpCheck out;
  Errors e{out.errors};

  // --- id
  if (def.id.empty()) {
    e.add("id", "must not be empty");
  } else if (def.id.size() > 256) {
    e.add("id", "longer than 256 characters (" + std::to_string(def.id.size()) + ")");
  } else {
    for (std::size_t i = 0; i < def.id.size(); ++i) {
      const auto c = static_cast<unsigned char>(def.id[i]);
      if (c < 0x20 || c > 0x7e) {
        e.add("id", "character " + std::to_string(i) + " is not printable ASCII (code " + std::to_string(c) + ")");
        break;
      }
    }
  }

  // --- model: pre-check the parameters against the registry's ranges, then create.
  // A compiled model's name or a model carried in the definition (ModelRegistry).
  const ModelRegistry registry;
  std::string resolve_error;
  const auto resolved = registry.resolve(def.model, def.model_definition, &resolve_error);
  const ModelInfo* info0 = resolved ? &resolved->info : nullptr;
  if (!info0) {
    add_registry_error(e, resolve_error, "model");
  } else {
    bool params_ok = true;
    const auto& pi = info0->parameters;
    if (!def.model_parameters.empty() && def.model_parameters.size() != pi.size()) {
      e.add("model_parameters", "expected 0 (defaults) or " + std::to_string(pi.size()) + " values for model '" +
                                    def.model + "', got " + std::to_string(def.model_parameters.size()));
      params_ok = false;
    } else {
      for (std::size_t i = 0; i < def.model_parameters.size(); ++i) {
        const double v = def.model_parameters[i];
        const std::string f = "model_parameters[" + std::to_string(i) + "]";
        if (!std::isfinite(v)) {
          e.add(f, "(" + pi[i].name + ") not finite (" + num(v) + ")");
          params_ok = false;
        } else if (pi[i].kind == ParameterKind::STRUCTURAL && v != std::round(v)) {
          e.add(f, "(" + pi[i].name + ") must be an integer, got " + num(v));
          params_ok = false;
        } else if (v < pi[i].lower || v > pi[i].upper) {
          e.add(f, "(" + pi[i].name + ") " + num(v) + " outside the admissible range [" + num(pi[i].lower) + ", " +
                       num(pi[i].upper) + "]");
          params_ok = false;
        }
      }
    }
    if (params_ok) {
      std::string err;
      out.model = registry.create(*resolved, def.model_parameters, &err);
      if (!out.model) add_registry_error(e, err, "model");
      // A carried model is also checked at the initial guess (x_init or 0, u_init or 0,
      // z = 0): finite residuals, derivatives and outputs; [f_xdot f_z] nonsingular.
      if (const auto* em = dynamic_cast<const ExpressionModel*>(out.model.get())) {
        const std::vector<double> x = def.x_init.size() == static_cast<std::size_t>(em->nx())
                                          ? def.x_init : std::vector<double>(em->nx(), 0.0);
        const std::vector<double> u = def.u_init.size() == static_cast<std::size_t>(em->nu())
                                          ? def.u_init : std::vector<double>(em->nu(), 0.0);
        const std::vector<double> z(em->nz(), 0.0);
        bool finite = true;
        for (double v : x) finite = finite && std::isfinite(v);
        for (double v : u) finite = finite && std::isfinite(v);
        const std::string at = def.x_init.empty() ? "x = 0 (x_init is empty)" : "x_init";
        const std::string msg = finite ? em->check_at(x.data(), z.data(), u.data(), em->parameters().data(),
                                                      "model_definition", at + (def.u_init.empty() ? ", u = 0" : ", u_init"))
                                       : "";
        if (!msg.empty()) {
          add_registry_error(e, msg, "model_definition");
          out.model.reset();
        }
      }
    }
  }

  // --- horizon
  const bool N_ok = def.N >= 1 && def.N <= OcpLimits::kMaxN;
  check_int_range(e, "N", def.N, 1, OcpLimits::kMaxN);
  if (!std::isfinite(def.Ts)) e.add("Ts", "not finite (" + num(def.Ts) + ")");
  else if (def.Ts <= 0) e.add("Ts", "must be > 0, got " + num(def.Ts));
  else if (def.Ts > OcpLimits::kMaxTs) e.add("Ts", "must be <= " + num(OcpLimits::kMaxTs) + ", got " + num(def.Ts));

  // --- integrator
  const auto& ig = def.integrator;
  const auto scheme = static_cast<int32_t>(ig.scheme);
  if (scheme < 0 || scheme > static_cast<int32_t>(IntegratorScheme::SINGLE_NEWTON))
    e.add("integrator.scheme", "invalid value " + std::to_string(scheme) +
                                   " (standard=0, exact=1, reuse=2, simplified=3, single=4)");
  const bool S_ok = ig.stages >= 1 && ig.stages <= OcpLimits::kMaxStages;
  const bool Ns_ok = ig.steps >= 1 && ig.steps <= OcpLimits::kMaxSteps;
  check_int_range(e, "integrator.stages", ig.stages, 1, OcpLimits::kMaxStages);
  if (S_ok && ig.scheme == IntegratorScheme::SINGLE_NEWTON && ig.stages == 2)
    e.add("integrator.stages", "the single Newton scheme supports S = 1, 3 or 4, not 2");
  check_int_range(e, "integrator.steps", ig.steps, 1, OcpLimits::kMaxSteps);
  check_int_range(e, "integrator.newton_iterations", ig.newton_iterations, 1, OcpLimits::kMaxNewtonIterations);

  // --- options
  const auto& op = def.options;
  if (op.mode != SolverMode::RTI && op.mode != SolverMode::SQP)
    e.add("options.mode", "invalid value " + std::to_string(static_cast<int32_t>(op.mode)) + " (rti=0, sqp=1)");
  check_int_range(e, "options.max_sqp_iterations", op.max_sqp_iterations, 1, 1000);
  if (!std::isfinite(op.sqp_tolerance) || op.sqp_tolerance <= 0)
    e.add("options.sqp_tolerance", "must be finite and > 0, got " + num(op.sqp_tolerance));
  check_int_range(e, "options.max_qp_iterations", op.max_qp_iterations, 1, 100000);
  if (!std::isfinite(op.hessian_regularization) || op.hessian_regularization < 0)
    e.add("options.hessian_regularization", "must be finite and >= 0, got " + num(op.hessian_regularization));

  if (!out.model) {
    // Without a model there are no dimensions: only the model-independent value checks.
    check_finite_vector(e, "x_init", def.x_init);
    check_finite_vector(e, "u_init", def.u_init);
    return out;
  }

  const ModelInfo& info = out.model->info();
  const int nx = info.nx, nu = info.nu, N = def.N;
  const std::string nx_t = "nx = " + std::to_string(nx), nu_t = "nu = " + std::to_string(nu);
  out.dims.nx = nx;
  out.dims.nz = info.nz;
  out.dims.nu = nu;
  out.dims.np = info.np();
  out.dims.N = N;

  // --- cost, stage
  const auto& c = def.cost;
  int ny_lin = -1;
  {
    const bool fx = check_matrix_form(e, "cost.Vx", c.Vx);
    const bool fu = check_matrix_form(e, "cost.Vu", c.Vu);
    if (fx && fu) {
      if (c.Vx.empty() && c.Vu.empty()) {
        ny_lin = 0;
      } else {
        bool ok = true;
        if (c.Vx.cols != nx) {
          e.add("cost.Vx", "expected " + std::to_string(nx) + " columns (" + nx_t + "), got " + shape(c.Vx.rows, c.Vx.cols));
          ok = false;
        }
        if (c.Vu.rows != c.Vx.rows || c.Vu.cols != nu) {
          e.add("cost.Vu", "expected " + shape(c.Vx.rows, nu) + " (rows of cost.Vx, " + nu_t + "), got " +
                               shape(c.Vu.rows, c.Vu.cols));
          ok = false;
        }
        if (c.Vx.rows > OcpLimits::kMaxCostRows) {
          e.add("cost.Vx", "more than " + std::to_string(OcpLimits::kMaxCostRows) + " rows (" + std::to_string(c.Vx.rows) + ")");
          ok = false;
        }
        check_matrix_finite(e, "cost.Vx", c.Vx);
        check_matrix_finite(e, "cost.Vu", c.Vu);
        if (ok) ny_lin = c.Vx.rows;
      }
    }
  }
  bool outputs_ok = true;
  for (std::size_t i = 0; i < c.outputs.size(); ++i)
    if (info.output_index(c.outputs[i]) < 0) {
      e.add("cost.outputs[" + std::to_string(i) + "]",
            "unknown output '" + c.outputs[i] + "' of model '" + info.name + "' (known: " +
                (info.output_names.empty() ? std::string("none") : join_names(info.output_names)) + ")");
      outputs_ok = false;
    }
  if (c.outputs.size() > static_cast<std::size_t>(OcpLimits::kMaxCostRows)) {
    e.add("cost.outputs", "more than " + std::to_string(OcpLimits::kMaxCostRows) + " entries");
    outputs_ok = false;
  }
  int ny = -1;
  if (ny_lin >= 0 && outputs_ok) {
    const int64_t t = ny_lin + static_cast<int64_t>(c.outputs.size());
    if (t > OcpLimits::kMaxCostRows)
      e.add("cost", "ny = " + std::to_string(t) + " residual rows, more than " + std::to_string(OcpLimits::kMaxCostRows));
    else
      ny = static_cast<int>(t);
  }
  if (ny >= 0) {
    const std::string nyt = "ny = " + std::to_string(ny_lin) + " linear rows + " + std::to_string(c.outputs.size()) + " outputs";
    check_weight(e, "cost.W", c.W, ny, nyt);
    check_vector_size(e, "cost.yref", c.yref, ny, N_ok ? N : 0, "ny", "N * ny");
    out.dims.ny = ny;
  } else {
    check_matrix_form(e, "cost.W", c.W);
  }
  check_finite_vector(e, "cost.yref", c.yref);

  // --- cost, terminal
  int ny_lin_N = -1;
  if (check_matrix_form(e, "cost.Vx_N", c.Vx_N)) {
    if (c.Vx_N.empty()) {
      ny_lin_N = 0;
    } else if (c.Vx_N.cols != nx) {
      e.add("cost.Vx_N", "expected " + std::to_string(nx) + " columns (" + nx_t + "), got " + shape(c.Vx_N.rows, c.Vx_N.cols));
    } else if (c.Vx_N.rows > OcpLimits::kMaxCostRows) {
      e.add("cost.Vx_N", "more than " + std::to_string(OcpLimits::kMaxCostRows) + " rows (" + std::to_string(c.Vx_N.rows) + ")");
    } else {
      ny_lin_N = c.Vx_N.rows;
    }
    check_matrix_finite(e, "cost.Vx_N", c.Vx_N);
  }
  bool outputs_N_ok = c.outputs_N.size() <= static_cast<std::size_t>(OcpLimits::kMaxCostRows);
  if (!outputs_N_ok) e.add("cost.outputs_N", "more than " + std::to_string(OcpLimits::kMaxCostRows) + " entries");
  for (std::size_t i = 0; outputs_N_ok && i < c.outputs_N.size(); ++i) {
    const int j = info.output_index(c.outputs_N[i]);
    const std::string f = "cost.outputs_N[" + std::to_string(i) + "]";
    if (j < 0) {
      e.add(f, "unknown output '" + c.outputs_N[i] + "' of model '" + info.name + "' (known: " +
                   (info.output_names.empty() ? std::string("none") : join_names(info.output_names)) + ")");
      outputs_N_ok = false;
    } else if (static_cast<std::size_t>(j) < info.output_uses_u.size() && info.output_uses_u[j]) {
      e.add(f, "output '" + c.outputs_N[i] + "' depends on u, which the terminal stage does not have");
      outputs_N_ok = false;
    }
  }
  if (ny_lin_N >= 0 && outputs_N_ok) {
    const int64_t t = ny_lin_N + static_cast<int64_t>(c.outputs_N.size());
    if (t > OcpLimits::kMaxCostRows) {
      e.add("cost", "ny_N = " + std::to_string(t) + " terminal rows, more than " + std::to_string(OcpLimits::kMaxCostRows));
    } else {
      const int ny_N = static_cast<int>(t);
      const std::string t_text = "ny_N = " + std::to_string(ny_lin_N) + " linear rows + " +
                                 std::to_string(c.outputs_N.size()) + " outputs";
      check_weight(e, "cost.W_N", c.W_N, ny_N, t_text);
      check_vector_size(e, "cost.yref_N", c.yref_N, ny_N, 0, "ny_N", "");
      out.dims.ny_N = ny_N;
    }
  } else {
    check_matrix_form(e, "cost.W_N", c.W_N);
  }
  check_finite_vector(e, "cost.yref_N", c.yref_N);
  if (ny == 0 && out.dims.ny_N == 0 && std::isfinite(op.hessian_regularization) && op.hessian_regularization == 0)
    e.add("cost", "the cost is empty (ny = ny_N = 0) and options.hessian_regularization = 0: the QP would be singular");

  // --- constraints
  const auto& k = def.constraints;
  check_bounds(e, "constraints.x", k.x, nx, nx_t);
  check_bounds(e, "constraints.u", k.u, nu, nu_t);
  check_bounds(e, "constraints.x_N", k.x_N, nx, nx_t);
  int64_t nd = 0;
  if (check_matrix_form(e, "constraints.D", k.D)) {
    if (k.D.empty()) {
      if (!k.lower_D.empty() || !k.upper_D.empty())
        e.add("constraints.lower_D", "given without constraints.D (expected 0 values, got " +
                                         std::to_string(k.lower_D.size()) + " lower and " +
                                         std::to_string(k.upper_D.size()) + " upper)");
    } else {
      nd = k.D.rows;
      if (k.D.cols != nx + nu)
        e.add("constraints.D", "expected " + std::to_string(nx + nu) + " columns (nx + nu), got " + shape(k.D.rows, k.D.cols));
      check_matrix_finite(e, "constraints.D", k.D);
      // lower_D / upper_D as bounds on the nd rows (idx = 0..nd-1 implicitly).
      Bounds b;
      bool sizes = true;
      if (static_cast<int64_t>(k.lower_D.size()) != nd) {
        e.add("constraints.lower_D", "expected " + std::to_string(nd) + " values (rows of D), got " + std::to_string(k.lower_D.size()));
        sizes = false;
      }
      if (static_cast<int64_t>(k.upper_D.size()) != nd) {
        e.add("constraints.upper_D", "expected " + std::to_string(nd) + " values (rows of D), got " + std::to_string(k.upper_D.size()));
        sizes = false;
      }
      FieldCounter fl(e, "constraints.lower_D"), fu(e, "constraints.upper_D");
      for (std::size_t j = 0; j < k.lower_D.size(); ++j) {
        const double lo = k.lower_D[j];
        if (std::isnan(lo)) fl.add("constraints.lower_D[" + std::to_string(j) + "]", "not a number (nan)");
        else if (lo >= OcpLimits::kInfinity) fl.add("constraints.lower_D[" + std::to_string(j) + "]", "is " + num(lo) + " (no value can satisfy it)");
        if (sizes && lo > k.upper_D[j])
          fl.add("constraints.lower_D[" + std::to_string(j) + "]", "greater than upper (" + num(lo) + " > " + num(k.upper_D[j]) + ")");
      }
      for (std::size_t j = 0; j < k.upper_D.size(); ++j) {
        const double up = k.upper_D[j];
        if (std::isnan(up)) fu.add("constraints.upper_D[" + std::to_string(j) + "]", "not a number (nan)");
        else if (up <= -OcpLimits::kInfinity) fu.add("constraints.upper_D[" + std::to_string(j) + "]", "is " + num(up) + " (no value can satisfy it)");
      }
    }
  }

  // --- initial guesses
  if (!def.x_init.empty() && static_cast<int64_t>(def.x_init.size()) != nx)
    e.add("x_init", "expected 0 or " + std::to_string(nx) + " values (" + nx_t + "), got " + std::to_string(def.x_init.size()));
  check_finite_vector(e, "x_init", def.x_init);
  if (!def.u_init.empty() && static_cast<int64_t>(def.u_init.size()) != nu)
    e.add("u_init", "expected 0 or " + std::to_string(nu) + " values (" + nu_t + "), got " + std::to_string(def.u_init.size()));
  check_finite_vector(e, "u_init", def.u_init);

  // --- memory estimate (only when the sizes it uses are themselves valid)
  if (N_ok && S_ok && Ns_ok) {
    const double bytes = estimate_memory_bytes(N, ig.stages, ig.steps, nx, info.nz, nu, std::max(ny, 0),
                                               static_cast<int64_t>(k.x.idx.size()), nd);
    if (bytes > OcpLimits::kMaxMemoryBytes)
      e.add("N", "the problem is too large: estimated solver memory " + num(std::round(bytes / 1e6)) +
                     " MB (N = " + std::to_string(N) + ", S = " + std::to_string(ig.stages) + ", N_s = " +
                     std::to_string(ig.steps) + ", nx = " + std::to_string(nx) + ", nz = " + std::to_string(info.nz) +
                     ", nu = " + std::to_string(nu) + ") exceeds the limit of " +
                     num(OcpLimits::kMaxMemoryBytes / 1e6) + " MB");
  }
  return out;
}

std::vector<ValidationError> validate_estimate(const StateEstimate& est, const OcpDimensions& d) {
  std::vector<ValidationError> errs;
  Errors e{errs};
  if (static_cast<int64_t>(est.x0.size()) != d.nx)
    e.add("x0", "expected " + std::to_string(d.nx) + " values (nx), got " + std::to_string(est.x0.size()));
  check_finite_vector(e, "x0", est.x0);
  check_vector_size(e, "yref", est.yref, d.ny, d.N, "ny", "N * ny");
  check_finite_vector(e, "yref", est.yref);
  check_vector_size(e, "yref_N", est.yref_N, d.ny_N, 0, "ny_N", "");
  check_finite_vector(e, "yref_N", est.yref_N);
  if (d.np == 0) {
    if (!est.parameters.empty())
      e.add("parameters", "the model has no parameters (np = 0), got " + std::to_string(est.parameters.size()) + " values");
  } else {
    check_vector_size(e, "parameters", est.parameters, d.np, d.N + 1, "np", "(N + 1) * np");
  }
  check_finite_vector(e, "parameters", est.parameters);
  return errs;
}

}  // namespace liftmpc
