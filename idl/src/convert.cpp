#include "liftmpc/dds/convert.hpp"

#include <string>

namespace liftmpc::dds {
namespace {

void append_error(std::string* error, const char* field, int32_t value, const char* expected) {
  if (error == nullptr) return;
  if (!error->empty()) *error += "; ";
  *error += field;
  *error += ": unknown value ";
  *error += std::to_string(value);
  *error += " (expected ";
  *error += expected;
  *error += ")";
}

void to_msg(const Bounds& in, msg::Bounds& out) {
  out.idx().assign(in.idx.begin(), in.idx.end());
  out.lower().assign(in.lower.begin(), in.lower.end());
  out.upper().assign(in.upper.begin(), in.upper.end());
}

void from_msg(const msg::Bounds& in, Bounds& out) {
  out.idx.assign(in.idx().begin(), in.idx().end());
  out.lower.assign(in.lower().begin(), in.lower().end());
  out.upper.assign(in.upper().begin(), in.upper().end());
}

}  // namespace

bool valid_scheme(int32_t v) {
  return v >= static_cast<int32_t>(IntegratorScheme::STANDARD) &&
         v <= static_cast<int32_t>(IntegratorScheme::SINGLE_NEWTON);
}
bool valid_mode(int32_t v) {
  return v == static_cast<int32_t>(SolverMode::RTI) || v == static_cast<int32_t>(SolverMode::SQP);
}
bool valid_solve_status(int32_t v) {
  return v >= static_cast<int32_t>(SolveStatus::SUCCESS) && v <= static_cast<int32_t>(SolveStatus::NOT_READY);
}
bool valid_ocp_status(int32_t v) {
  return v >= static_cast<int32_t>(OcpStatusCode::ACCEPTED) && v <= static_cast<int32_t>(OcpStatusCode::FAILED);
}

void to_msg(const Matrix& in, msg::Matrix& out) {
  out.rows(in.rows);
  out.cols(in.cols);
  out.data().assign(in.data.begin(), in.data.end());
}

void from_msg(const msg::Matrix& in, Matrix& out) {
  out.rows = in.rows();
  out.cols = in.cols();
  out.data.assign(in.data().begin(), in.data().end());
}

void to_msg(const OcpDimensions& in, msg::OcpDimensions& out) {
  out.nx(in.nx);
  out.nz(in.nz);
  out.nu(in.nu);
  out.np(in.np);
  out.ny(in.ny);
  out.ny_N(in.ny_N);
  out.N(in.N);
}

void from_msg(const msg::OcpDimensions& in, OcpDimensions& out) {
  out.nx = in.nx();
  out.nz = in.nz();
  out.nu = in.nu();
  out.np = in.np();
  out.ny = in.ny();
  out.ny_N = in.ny_N();
  out.N = in.N();
}

void to_msg(const SolveStatistics& in, msg::SolveStatistics& out) {
  out.feedback_us(in.feedback_us);
  out.preparation_us(in.preparation_us);
  out.integration_us(in.integration_us);
  out.condensing_us(in.condensing_us);
  out.qp_us(in.qp_us);
  out.total_us(in.total_us);
  out.qp_iterations(in.qp_iterations);
  out.sqp_iterations(in.sqp_iterations);
  out.kkt_residual(in.kkt_residual);
  out.cost(in.cost);
}

void from_msg(const msg::SolveStatistics& in, SolveStatistics& out) {
  out.feedback_us = in.feedback_us();
  out.preparation_us = in.preparation_us();
  out.integration_us = in.integration_us();
  out.condensing_us = in.condensing_us();
  out.qp_us = in.qp_us();
  out.total_us = in.total_us();
  out.qp_iterations = in.qp_iterations();
  out.sqp_iterations = in.sqp_iterations();
  out.kkt_residual = in.kkt_residual();
  out.cost = in.cost();
}

void to_msg(const OcpDefinition& in, msg::OcpDefinition& out) {
  out.id(in.id);
  out.model(in.model);
  out.model_parameters(in.model_parameters);
  out.N(in.N);
  out.Ts(in.Ts);
  out.integrator().scheme(static_cast<int32_t>(in.integrator.scheme));
  out.integrator().stages(in.integrator.stages);
  out.integrator().steps(in.integrator.steps);
  out.integrator().newton_iterations(in.integrator.newton_iterations);

  msg::CostDefinition& c = out.cost();
  to_msg(in.cost.Vx, c.Vx());
  to_msg(in.cost.Vu, c.Vu());
  c.outputs(in.cost.outputs);
  to_msg(in.cost.W, c.W());
  c.yref(in.cost.yref);
  to_msg(in.cost.Vx_N, c.Vx_N());
  c.outputs_N(in.cost.outputs_N);
  to_msg(in.cost.W_N, c.W_N());
  c.yref_N(in.cost.yref_N);

  msg::ConstraintsDefinition& k = out.constraints();
  to_msg(in.constraints.x, k.x());
  to_msg(in.constraints.u, k.u());
  to_msg(in.constraints.D, k.D());
  k.lower_D(in.constraints.lower_D);
  k.upper_D(in.constraints.upper_D);
  to_msg(in.constraints.x_N, k.x_N());

  out.options().mode(static_cast<int32_t>(in.options.mode));
  out.options().max_sqp_iterations(in.options.max_sqp_iterations);
  out.options().sqp_tolerance(in.options.sqp_tolerance);
  out.options().max_qp_iterations(in.options.max_qp_iterations);
  out.options().hessian_regularization(in.options.hessian_regularization);

  out.x_init(in.x_init);
  out.u_init(in.u_init);
}

bool from_msg(const msg::OcpDefinition& in, OcpDefinition& out, std::string* error) {
  bool ok = true;
  out.id = in.id();
  out.model = in.model();
  out.model_parameters = in.model_parameters();
  out.N = in.N();
  out.Ts = in.Ts();
  const int32_t scheme = in.integrator().scheme();
  if (!valid_scheme(scheme)) {
    append_error(error, "integrator.scheme", scheme, "0..4");
    ok = false;
  }
  out.integrator.scheme = static_cast<IntegratorScheme>(scheme);
  out.integrator.stages = in.integrator().stages();
  out.integrator.steps = in.integrator().steps();
  out.integrator.newton_iterations = in.integrator().newton_iterations();

  const msg::CostDefinition& c = in.cost();
  from_msg(c.Vx(), out.cost.Vx);
  from_msg(c.Vu(), out.cost.Vu);
  out.cost.outputs = c.outputs();
  from_msg(c.W(), out.cost.W);
  out.cost.yref = c.yref();
  from_msg(c.Vx_N(), out.cost.Vx_N);
  out.cost.outputs_N = c.outputs_N();
  from_msg(c.W_N(), out.cost.W_N);
  out.cost.yref_N = c.yref_N();

  const msg::ConstraintsDefinition& k = in.constraints();
  from_msg(k.x(), out.constraints.x);
  from_msg(k.u(), out.constraints.u);
  from_msg(k.D(), out.constraints.D);
  out.constraints.lower_D = k.lower_D();
  out.constraints.upper_D = k.upper_D();
  from_msg(k.x_N(), out.constraints.x_N);

  const int32_t mode = in.options().mode();
  if (!valid_mode(mode)) {
    append_error(error, "options.mode", mode, "0 (RTI) or 1 (SQP)");
    ok = false;
  }
  out.options.mode = static_cast<SolverMode>(mode);
  out.options.max_sqp_iterations = in.options().max_sqp_iterations();
  out.options.sqp_tolerance = in.options().sqp_tolerance();
  out.options.max_qp_iterations = in.options().max_qp_iterations();
  out.options.hessian_regularization = in.options().hessian_regularization();

  out.x_init = in.x_init();
  out.u_init = in.u_init();
  return ok;
}

void to_msg(const OcpStatus& in, msg::OcpStatus& out) {
  out.ocp_id(in.ocp_id);
  out.code(static_cast<int32_t>(in.code));
  out.message(in.message);
  to_msg(in.dims, out.dims());
}

bool from_msg(const msg::OcpStatus& in, OcpStatus& out, std::string* error) {
  out.ocp_id = in.ocp_id();
  out.code = static_cast<OcpStatusCode>(in.code());
  out.message = in.message();
  from_msg(in.dims(), out.dims);
  if (!valid_ocp_status(in.code())) {
    append_error(error, "code", in.code(), "0..3");
    return false;
  }
  return true;
}

void to_msg(const StateEstimate& in, msg::StateEstimate& out) {
  out.ocp_id().assign(in.ocp_id);
  out.sequence(in.sequence);
  out.stamp_ns(in.stamp_ns);
  out.x0().assign(in.x0.begin(), in.x0.end());
  out.yref().assign(in.yref.begin(), in.yref.end());
  out.yref_N().assign(in.yref_N.begin(), in.yref_N.end());
  out.parameters().assign(in.parameters.begin(), in.parameters.end());
}

void from_msg(const msg::StateEstimate& in, StateEstimate& out) {
  out.ocp_id.assign(in.ocp_id());
  out.sequence = in.sequence();
  out.stamp_ns = in.stamp_ns();
  out.x0.assign(in.x0().begin(), in.x0().end());
  out.yref.assign(in.yref().begin(), in.yref().end());
  out.yref_N.assign(in.yref_N().begin(), in.yref_N().end());
  out.parameters.assign(in.parameters().begin(), in.parameters().end());
}

void to_msg(const RtiSolution& in, msg::RtiSolution& out) {
  out.ocp_id().assign(in.ocp_id);
  out.sequence(in.sequence);
  out.stamp_ns(in.stamp_ns);
  out.status(static_cast<int32_t>(in.status));
  out.message().assign(in.message);
  out.u0().assign(in.u0.begin(), in.u0.end());
  out.U().assign(in.U.begin(), in.U.end());
  out.X().assign(in.X.begin(), in.X.end());
  to_msg(in.stats, out.stats());
}

bool from_msg(const msg::RtiSolution& in, RtiSolution& out, std::string* error) {
  out.ocp_id.assign(in.ocp_id());
  out.sequence = in.sequence();
  out.stamp_ns = in.stamp_ns();
  out.status = static_cast<SolveStatus>(in.status());
  out.message.assign(in.message());
  out.u0.assign(in.u0().begin(), in.u0().end());
  out.U.assign(in.U().begin(), in.U().end());
  out.X.assign(in.X().begin(), in.X().end());
  from_msg(in.stats(), out.stats);
  if (!valid_solve_status(in.status())) {
    append_error(error, "status", in.status(), "0..7");
    return false;
  }
  return true;
}

void to_removal_msg(const std::string& ocp_id, msg::OcpRemoval& out) { out.ocp_id(ocp_id); }

}  // namespace liftmpc::dds
