#include "liftmpc/fit/model_fit.hpp"

#include <ceres/ceres.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "liftmpc/expression/reference_models.hpp"
#include "liftmpc/fit/collocation.hpp"
#include "least_squares.hpp"

namespace liftmpc::fit {
namespace {

using Eigen::MatrixXd;
using RowMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// The integrator's model interface for an ExpressionModel (exact full Jacobians).
struct ExpressionFunctor {
  const ExpressionModel* model;
  std::shared_ptr<ModelWorkspace> ws;
  void residual_jacobian_full(const double* xdot, const double* x, const double* z, const double* u,
                              const double* p, double* f, double* jac) const {
    model->residual_jacobian_full(xdot, x, z, u, p, f, jac, *ws);
  }
};

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& n : v) s += (s.empty() ? "" : ", ") + n;
  return s;
}

// One multiple-shooting segment [i0, i1]: parameter blocks x_start (nx),
// [x_next_start (nx)], theta (ne). Residuals: per sample i0..i1 the measured
// columns (weight wy), then (if has_next) x(t_i1) - x_next_start (weight wc).
class SegmentCost final : public ceres::CostFunction {
 public:
  SegmentCost(const ExpressionModel& model, const ModelExperiment& data, int i0, int i1, bool has_next,
              std::vector<double> p_fixed, std::vector<int> est, double wy, double wc,
              const GaussLegendreTableau& tab, int steps)
      : model_(model), data_(data), i0_(i0), i1_(i1), has_next_(has_next), p_(std::move(p_fixed)),
        est_(std::move(est)), wy_(wy), wc_(wc), nx_(model.nx()), nu_(model.nu()), np_(model.np()),
        ne_(static_cast<int>(est_.size())), nm_(static_cast<int>(data.measured.size())),
        integ_(ExpressionFunctor{&model, std::shared_ptr<ModelWorkspace>(model.make_workspace())}, model.nx(),
               model.nz(), model.nu(), model.np(), tab, steps),
        ows_(model.make_workspace()) {
    nd_ = nx_ + ne_;
    mutable_parameter_block_sizes()->push_back(nx_);
    if (has_next_) mutable_parameter_block_sizes()->push_back(nx_);
    mutable_parameter_block_sizes()->push_back(ne_);
    set_num_residuals(nm_ * (i1_ - i0_ + 1) + (has_next_ ? nx_ : 0));
    Sp_ = MatrixXd::Zero(np_, nd_);
    for (int e = 0; e < ne_; ++e) Sp_(est_[e], nx_ + e) = 1.0;
    y_.resize(std::max(1, model.ny()));
    Jy_.resize(std::max(1, model.ny()), nx_ + nu_ + np_);
  }

  bool Evaluate(double const* const* params, double* residuals, double** jacobians) const override {
    const double* xs = params[0];
    const double* theta = params[has_next_ ? 2 : 1];
    std::vector<double>& p = p_;
    for (int e = 0; e < ne_; ++e) p[static_cast<std::size_t>(est_[e])] = theta[e];
    const bool jac = jacobians != nullptr;
    if (jac) D_ = MatrixXd::Zero(num_residuals(), nd_ + (has_next_ ? nx_ : 0));
    Eigen::VectorXd x = Eigen::Map<const Eigen::VectorXd>(xs, nx_), xn(nx_);
    Sx_ = MatrixXd::Zero(nx_, nd_);
    Sx_.leftCols(nx_).setIdentity();
    integ_.reset_guess();
    int row = 0;
    for (int i = i0_; i <= i1_; ++i) {
      const double* u = data_.u.col(i).data();
      measure(x, u, p.data(), i, residuals + row, jac ? &D_ : nullptr, row);
      row += nm_;
      if (i == i1_ && !has_next_) break;
      // (from the last sample, the step to the next segment's start time)
      std::string err;
      if (!integ_.integrate(x.data(), u, p.data(), data_.t[i + 1] - data_.t[i], xn.data(), jac ? &Sx_ : nullptr,
                            nullptr, jac ? &Sp_ : nullptr, &err))
        return false;  // Ceres treats it as an infeasible step and shrinks the trust region
      x = xn;
      if (i == i1_) break;
    }
    if (has_next_) {  // x = x(t_{i1 + 1}), the next segment's start time
      const double* xnext = params[1];
      for (int k = 0; k < nx_; ++k) residuals[row + k] = wc_ * (x[k] - xnext[k]);
      if (jac) {
        D_.middleRows(row, nx_).leftCols(nd_) = wc_ * Sx_;
        for (int k = 0; k < nx_; ++k) D_(row + k, nd_ + k) = -wc_;
      }
    }
    if (jac) {
      const int nr = num_residuals();
      if (jacobians[0]) Eigen::Map<RowMat>(jacobians[0], nr, nx_) = D_.leftCols(nx_);
      if (has_next_ && jacobians[1]) Eigen::Map<RowMat>(jacobians[1], nr, nx_) = D_.rightCols(nx_);
      double* jt = jacobians[has_next_ ? 2 : 1];
      if (jt && ne_ > 0) Eigen::Map<RowMat>(jt, nr, ne_) = D_.middleCols(nx_, ne_);
    }
    return true;
  }

 private:
  // Measured columns at sample i: residual wy (predicted - measured), and its
  // derivative rows through Sx_ (d x / d [x_start, theta]) and the parameters.
  void measure(const Eigen::VectorXd& x, const double* u, const double* p, int i, double* r, MatrixXd* D,
               int row) const {
    const bool outputs = std::any_of(data_.output.begin(), data_.output.end(), [](int o) { return o >= 0; });
    if (outputs) model_.outputs_jacobian_full(x.data(), u, p, y_.data(), Jy_.data(), *ows_);
    for (int m = 0; m < nm_; ++m) {
      const int s = data_.state[m], o = data_.output[m];
      const double pred = s >= 0 ? x[s] : y_[static_cast<std::size_t>(o)];
      r[m] = wy_ * (pred - data_.y(m, i));
      if (!D) continue;
      if (s >= 0) {
        D->row(row + m).head(nd_) = wy_ * Sx_.row(s);
      } else {
        // dy = y_x Sx + y_p Sp (u is data: no derivative).
        D->row(row + m).head(nd_) = wy_ * (Jy_.row(o).head(nx_) * Sx_ + Jy_.row(o).tail(np_) * Sp_);
      }
    }
  }

  const ExpressionModel& model_;
  const ModelExperiment& data_;
  int i0_, i1_;
  bool has_next_;
  // Scratch (Evaluate is const for Ceres; the problem is solved single-threaded).
  mutable std::vector<double> p_;
  std::vector<int> est_;
  double wy_, wc_;
  int nx_, nu_, np_, ne_, nm_, nd_ = 0;
  MatrixXd Sp_;
  mutable SensitivityIntegrator<ExpressionFunctor> integ_;
  std::unique_ptr<ModelWorkspace> ows_;
  mutable std::vector<double> y_;
  mutable MatrixXd Jy_, Sx_, D_;
};

}  // namespace

std::unique_ptr<ExpressionModel> expression_model_of(const OcpDefinition& def, std::string* error) {
  ModelDefinition md;
  std::string prefix = "model_definition";
  if (def.model.empty()) {
    md = def.model_definition;
  } else if (def.model == "delta_robot") {
    md = delta_robot_definition();
    prefix = "model";
  } else if (def.model == "pendulum") {
    md = pendulum_definition();
    prefix = "model";
  } else {
    if (error)
      *error = "model: '" + def.model +
               "' has no expression form for the fit (compiled models that have one: delta_robot, pendulum; "
               "or carry the model as \"model_definition\", docs/models.md)";
    return nullptr;
  }
  return ExpressionModel::create(md, def.model_parameters, error, {}, prefix);
}

bool model_experiment(const NamedTable& table, const ModelInfo& info, const std::string& source,
                      ModelExperiment* out, std::string* error) {
  auto fail = [&](const std::string& m) {
    if (error) *error = source + ": " + m;
    return false;
  };
  ModelExperiment e;
  const int n = table.samples();
  const int tc = table.column("t");
  e.t.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) e.t[static_cast<std::size_t>(i)] = table.rows[static_cast<std::size_t>(i)][static_cast<std::size_t>(tc)];
  e.u.resize(info.nu, n);
  for (int c = 0; c < info.nu; ++c) {
    const int col = table.column(info.control_names[static_cast<std::size_t>(c)]);
    if (col < 0)
      return fail("header: missing control column '" + info.control_names[static_cast<std::size_t>(c)] +
                  "' (every control is needed: " + joined(info.control_names) + ")");
    for (int i = 0; i < n; ++i) e.u(c, i) = table.rows[static_cast<std::size_t>(i)][static_cast<std::size_t>(col)];
  }
  std::vector<int> cols;
  for (std::size_t j = 0; j < table.names.size(); ++j) {
    const std::string& name = table.names[j];
    if (name == "t" || std::find(info.control_names.begin(), info.control_names.end(), name) != info.control_names.end())
      continue;
    const auto it = std::find(info.state_names.begin(), info.state_names.end(), name);
    const int s = it == info.state_names.end() ? -1 : static_cast<int>(it - info.state_names.begin());
    const int o = s >= 0 ? -1 : info.output_index(name);
    if (s < 0 && o < 0)
      return fail("header: column '" + name + "' is neither a differential state (" + joined(info.state_names) +
                  ") nor an output (" + (info.output_names.empty() ? "none" : joined(info.output_names)) +
                  ") nor a control of model '" + info.name + "'");
    e.measured.push_back(name);
    e.state.push_back(s);
    e.output.push_back(o);
    cols.push_back(static_cast<int>(j));
  }
  if (e.measured.empty())
    return fail("header: no measured column (name at least one state or output of model '" + info.name + "')");
  e.y.resize(static_cast<int>(cols.size()), n);
  for (std::size_t m = 0; m < cols.size(); ++m)
    for (int i = 0; i < n; ++i)
      e.y(static_cast<int>(m), i) = table.rows[static_cast<std::size_t>(i)][static_cast<std::size_t>(cols[m])];
  *out = std::move(e);
  return true;
}

bool identify_model(const ExpressionModel& model, const std::vector<double>& x_guess, const ModelExperiment& data,
                    const ModelFitOptions& opt, IdentifyResult* out, std::string* error) {
  const auto t_start = std::chrono::steady_clock::now();
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  const ModelInfo& info = model.info();
  const int nx = info.nx, n = data.samples(), nm = static_cast<int>(data.measured.size());
  if (static_cast<int>(x_guess.size()) != nx)
    return fail("x_init: expected " + std::to_string(nx) + " values (the model's states), got " +
                std::to_string(x_guess.size()));
  if (opt.segment_samples < 2) return fail("segment: must be >= 2 samples, got " + std::to_string(opt.segment_samples));
  if (opt.steps < 1) return fail("steps: must be >= 1, got " + std::to_string(opt.steps));
  if (!(opt.continuity_weight > 0)) return fail("continuity-weight: must be > 0");
  if (!(opt.bound_factor > 1)) return fail("bound-factor: must be > 1");
  GaussLegendreTableau tab;
  std::string err;
  if (!gauss_legendre_tableau(opt.stages, &tab, &err)) return fail(err);

  std::vector<int> est;
  std::vector<std::string> names = opt.estimate;
  if (names.empty())
    for (const auto& pi : info.parameters)
      if (pi.kind == ParameterKind::PHYSICAL) names.push_back(pi.name);
  for (const auto& nme : names) {
    const int k = info.parameter_index(nme);
    if (k < 0) return fail("estimate: unknown parameter '" + nme + "' of model '" + info.name + "'");
    if (info.parameters[static_cast<std::size_t>(k)].kind == ParameterKind::STRUCTURAL)
      return fail("estimate: '" + nme + "' is a structural parameter (it fixes dimensions)");
    if (std::find(est.begin(), est.end(), k) != est.end()) return fail("estimate: '" + nme + "' given twice");
    est.push_back(k);
  }
  if (est.empty()) return fail("estimate: no parameter to estimate (model '" + info.name + "' has no physical one)");
  const int ne = static_cast<int>(est.size());
  // The model's values (an ExpressionModel created with no values holds none: its defaults).
  const std::vector<double> p0 =
      static_cast<int>(model.parameters().size()) == info.np() ? model.parameters() : info.default_parameters();
  const double sigma_w = opt.sigma > 0 ? opt.sigma : 1.0;
  const double wy = 1.0 / sigma_w, wc = opt.continuity_weight * wy;

  const std::vector<std::pair<int, int>> segs = detail::shooting_segments(n, opt.segment_samples);
  const int M = static_cast<int>(segs.size());
  std::vector<std::vector<double>> starts(static_cast<std::size_t>(M), x_guess);
  for (int j = 0; j < M; ++j)
    for (int m = 0; m < nm; ++m)
      if (data.state[static_cast<std::size_t>(m)] >= 0)
        starts[static_cast<std::size_t>(j)][static_cast<std::size_t>(data.state[static_cast<std::size_t>(m)])] =
            data.y(m, segs[static_cast<std::size_t>(j)].first);
  std::vector<double> theta(static_cast<std::size_t>(ne));
  for (int e = 0; e < ne; ++e) theta[static_cast<std::size_t>(e)] = p0[static_cast<std::size_t>(est[static_cast<std::size_t>(e)])];

  ceres::Problem::Options popt;
  popt.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(popt);
  for (auto& s : starts) problem.AddParameterBlock(s.data(), nx);
  problem.AddParameterBlock(theta.data(), ne);
  out->model = info.name;
  out->names.clear();
  out->initial = theta;
  out->lower.resize(static_cast<std::size_t>(ne));
  out->upper.resize(static_cast<std::size_t>(ne));
  for (int e = 0; e < ne; ++e) {
    const auto& pi = info.parameters[static_cast<std::size_t>(est[static_cast<std::size_t>(e)])];
    const double v = std::abs(theta[static_cast<std::size_t>(e)]);
    double lo = pi.lower, hi = pi.upper;
    if (v > 0) {
      const bool neg = theta[static_cast<std::size_t>(e)] < 0;
      lo = std::max(neg ? -v * opt.bound_factor : v / opt.bound_factor, pi.lower);
      hi = std::min(neg ? -v / opt.bound_factor : v * opt.bound_factor, pi.upper);
    }
    out->lower[static_cast<std::size_t>(e)] = lo;
    out->upper[static_cast<std::size_t>(e)] = hi;
    if (lo > -1e299) problem.SetParameterLowerBound(theta.data(), e, lo);
    if (hi < 1e299) problem.SetParameterUpperBound(theta.data(), e, hi);
    out->names.push_back(pi.name);
  }
  for (int j = 0; j < M; ++j) {
    const bool has_next = j + 1 < M;
    auto* cost = new SegmentCost(model, data, segs[static_cast<std::size_t>(j)].first,
                                 segs[static_cast<std::size_t>(j)].second, has_next, p0, est, wy, wc, tab, opt.steps);
    if (has_next)
      problem.AddResidualBlock(cost, nullptr, starts[static_cast<std::size_t>(j)].data(),
                               starts[static_cast<std::size_t>(j) + 1].data(), theta.data());
    else
      problem.AddResidualBlock(cost, nullptr, starts[static_cast<std::size_t>(j)].data(), theta.data());
  }

  if (!detail::solve_least_squares(problem, opt.max_iterations, out, error)) return false;

  if (!detail::finish_fit(problem, theta, segs, nm, nx, sigma_w, wc, opt.sigma > 0, p0, est, out, error)) return false;
  out->samples = n;
  out->parameter_names.clear();
  for (const auto& pi : info.parameters) out->parameter_names.push_back(pi.name);
  out->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  return true;
}

}  // namespace liftmpc::fit
