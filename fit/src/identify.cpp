#include "liftmpc/fit/identify.hpp"

#include <ceres/ceres.h>

#include <array>
#include <chrono>
#include <cmath>
#include <memory>
#include <nlohmann/json.hpp>
#include <numbers>
#include <random>

#include "liftmpc/fit/collocation.hpp"
#include "least_squares.hpp"
#include "liftmpc/models/delta_robot.hpp"

namespace liftmpc::fit {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using DR = DeltaRobot;
constexpr int kNx = DR::kNx, kNz = DR::kNz, kNu = DR::kNu, kNp = DR::NP;
constexpr int kMaxEstimated = 10;
constexpr int kStartDim = 6;  // (p, pdot)
using StartJet = ceres::Jet<double, kStartDim + kMaxEstimated>;

inline double val(double v) { return v; }
template <int N>
double val(const ceres::Jet<double, N>& j) {
  return j.a;
}

// Consistent start state from (p, pdot), the parameters and the torques (see header).
template <class T>
bool start_state(const T* s, const T* prm, const double* torque, T* x) {
  using std::acos;
  using std::atan2;
  using std::cos;
  using std::sin;
  using std::sqrt;
  using namespace delta_robot_detail;
  const T& l = prm[DR::L];
  const T& la = prm[DR::L_ARM];
  const T* p = s;
  const T* pd = s + 3;
  for (int k = 0; k < 3; ++k) {
    const T px = kCosAlpha[k] * p[0] + kSinAlpha[k] * p[1];
    const T py = -kSinAlpha[k] * p[0] + kCosAlpha[k] * p[1];
    const T pz = p[2];
    const T C = (px * px + py * py + pz * pz + la * la - l * l) / (2.0 * la);
    const T R = sqrt(px * px + pz * pz);
    const double ratio = val(C) / val(R);
    if (!(val(R) > 0.0) || !(std::abs(ratio) < 1.0)) return false;
    const T phi = atan2(pz, px);
    const T a = acos(C / R);
    const double two_pi = 2.0 * std::numbers::pi;
    const double t1 = val(phi + a), t2 = val(phi - a);
    const double w1 = std::remainder(t1, two_pi), w2 = std::remainder(t2, two_pi);
    const T th = std::abs(w1) <= std::abs(w2) ? T(phi + a) + (w1 - t1) : T(phi - a) + (w2 - t2);
    x[k] = th;
    const T ct = cos(th), st = sin(th);
    const T d[3] = {p[0] - la * (kCosAlpha[k] * ct), p[1] - la * (kSinAlpha[k] * ct), p[2] - la * st};
    const T ep[3] = {la * (-kCosAlpha[k] * st), la * (-kSinAlpha[k] * st), la * ct};
    const T den = d[0] * ep[0] + d[1] * ep[1] + d[2] * ep[2];
    if (!(std::abs(val(den)) > 1e-12)) return false;
    x[6 + k] = (d[0] * pd[0] + d[1] * pd[1] + d[2] * pd[2]) / den;
  }
  for (int i = 0; i < 3; ++i) {
    x[3 + i] = p[i];
    x[9 + i] = pd[i];
    x[12 + i] = T(torque[i]);
    x[15 + i] = T(0.0);
  }
  return true;
}

// One multiple-shooting segment: samples i0..i1 (outputs), integrated to i1 + 1
// when a next segment exists (continuity residual).
class SegmentCost final : public ceres::CostFunction {
 public:
  SegmentCost(const Experiment& data, int i0, int i1, bool has_next, const std::vector<double>& p_fixed,
              const std::vector<int>& est, double wy, double wc, const GaussLegendreTableau& tab, int steps)
      : data_(data), i0_(i0), i1_(i1), has_next_(has_next), p_fixed_(p_fixed), est_(est), wy_(wy), wc_(wc),
        integ_(DR(p_fixed.data()), kNx, kNz, kNu, kNp, tab, steps) {
    ne_ = static_cast<int>(est.size());
    nd_ = kStartDim + ne_;
    mutable_parameter_block_sizes()->push_back(kStartDim);
    if (has_next_) mutable_parameter_block_sizes()->push_back(kStartDim);
    mutable_parameter_block_sizes()->push_back(ne_);
    set_num_residuals(6 * (i1 - i0 + 1) + (has_next ? kStartDim : 0));
    Sp_ = MatrixXd::Zero(kNp, nd_);
    for (int e = 0; e < ne_; ++e) Sp_(est_[e], kStartDim + e) = 1.0;
    Sx_.resize(kNx, nd_);
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const double* s = parameters[0];
    const double* s_next = has_next_ ? parameters[1] : nullptr;
    const double* theta = parameters[has_next_ ? 2 : 1];
    std::vector<double> p = p_fixed_;
    for (int e = 0; e < ne_; ++e) p[est_[e]] = theta[e];
    const bool jac = jacobians != nullptr;

    // Start state and its derivatives by Jets: directions (s, theta).
    StartJet sj[kStartDim], pj[kNp], xj[kNx];
    for (int i = 0; i < kStartDim; ++i) sj[i] = StartJet(s[i], i);
    for (int i = 0; i < kNp; ++i) pj[i] = StartJet(p[i]);
    for (int e = 0; e < ne_; ++e) pj[est_[e]].v[kStartDim + e] = 1.0;
    const double* T0 = data_.T.col(i0_).data();
    if (!start_state(sj, pj, T0, xj)) return false;
    double x[kNx];
    for (int i = 0; i < kNx; ++i) {
      x[i] = xj[i].a;
      for (int d = 0; d < nd_; ++d) Sx_(i, d) = xj[i].v[d];
    }
    integ_.reset_guess();
    const int n_out = i1_ - i0_ + 1;
    const int i_end = has_next_ ? i1_ + 1 : i1_;
    // Jacobian rows are accumulated in a dense (residuals x nd) matrix, then split.
    if (jac) D_.setZero(num_residuals(), nd_);
    double xn[kNx];
    for (int i = i0_; i <= i_end; ++i) {
      if (i <= i1_) {
        const int row = 6 * (i - i0_);
        for (int j = 0; j < 6; ++j) residuals[row + j] = wy_ * (x[j] - data_.y(j, i));
        if (jac) D_.middleRows(row, 6) = wy_ * Sx_.topRows(6);
      }
      if (i == i_end) break;
      const double dt = data_.t[i + 1] - data_.t[i];
      if (!integ_.integrate(x, data_.u.col(i).data(), p.data(), dt, xn, jac ? &Sx_ : nullptr, nullptr,
                            jac ? &Sp_ : nullptr, nullptr))
        return false;
      std::copy(xn, xn + kNx, x);
    }
    if (has_next_) {
      const int row = 6 * n_out;
      static constexpr int kIdx[kStartDim] = {3, 4, 5, 9, 10, 11};
      for (int j = 0; j < kStartDim; ++j) {
        residuals[row + j] = wc_ * (x[kIdx[j]] - s_next[j]);
        if (jac) D_.row(row + j) = wc_ * Sx_.row(kIdx[j]);
      }
    }
    if (jac) {
      const int nr = num_residuals();
      using RowMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
      if (jacobians[0]) Eigen::Map<RowMat>(jacobians[0], nr, kStartDim) = D_.leftCols(kStartDim);
      if (has_next_ && jacobians[1]) {
        Eigen::Map<RowMat> J1(jacobians[1], nr, kStartDim);
        J1.setZero();
        for (int j = 0; j < kStartDim; ++j) J1(6 * n_out + j, j) = -wc_;
      }
      double* jt = jacobians[has_next_ ? 2 : 1];
      if (jt) Eigen::Map<RowMat>(jt, nr, ne_) = D_.rightCols(ne_);
    }
    return true;
  }

 private:
  const Experiment& data_;
  int i0_, i1_;
  bool has_next_;
  std::vector<double> p_fixed_;
  std::vector<int> est_;
  double wy_, wc_;
  int ne_ = 0, nd_ = 0;
  MatrixXd Sp_;
  // Scratch (Evaluate is const for Ceres; the problem is solved single-threaded).
  mutable SensitivityIntegrator<DR> integ_;
  mutable MatrixXd Sx_, D_;
};

std::string num(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

}  // namespace

bool parse_parameter_json(const std::string& text, const std::string& source, ParameterSet* out,
                          std::string* error) {
  auto fail = [&](const std::string& m) {
    if (error) *error = source + ": " + m;
    return false;
  };
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const std::exception& e) {
    return fail(std::string("json: ") + e.what());
  }
  if (!j.is_object()) return fail("expected a JSON object");
  std::string model = "delta_robot";
  if (j.contains("model")) {
    if (!j["model"].is_string()) return fail("model: expected a string");
    model = j["model"].get<std::string>();
  }
  if (model != "delta_robot") return fail("model: only 'delta_robot' is supported, got '" + model + "'");
  const ModelInfo info = DR::make_info(nullptr);
  std::vector<double> v = info.default_parameters();
  if (j.contains("model_parameters")) {
    const auto& a = j["model_parameters"];
    if (!a.is_array() || static_cast<int>(a.size()) != info.np())
      return fail("model_parameters: expected an array of " + std::to_string(info.np()) + " numbers");
    for (int i = 0; i < info.np(); ++i) {
      if (!a[i].is_number()) return fail("model_parameters[" + std::to_string(i) + "]: expected a number");
      v[i] = a[i].get<double>();
    }
  } else if (j.contains("parameters")) {
    const auto& o = j["parameters"];
    if (!o.is_object()) return fail("parameters: expected an object {\"name\": value}");
    for (auto it = o.begin(); it != o.end(); ++it) {
      const int idx = info.parameter_index(it.key());
      if (idx < 0) {
        std::string known;
        for (const auto& pi : info.parameters) known += (known.empty() ? "" : ", ") + pi.name;
        return fail("parameters." + it.key() + ": unknown parameter (known: " + known + ")");
      }
      if (!it.value().is_number()) return fail("parameters." + it.key() + ": expected a number");
      v[idx] = it.value().get<double>();
    }
  } else {
    return fail("expected \"parameters\": {name: value} or \"model_parameters\": [values]");
  }
  for (int i = 0; i < info.np(); ++i) {
    const auto& pi = info.parameters[i];
    if (!std::isfinite(v[i]) || v[i] < pi.lower || v[i] > pi.upper)
      return fail("parameters." + pi.name + ": " + num(v[i]) + " is outside the admissible range [" +
                  num(pi.lower) + ", " + num(pi.upper) + "]");
  }
  out->model = model;
  out->values = v;
  return true;
}

bool simulate_experiment(const std::vector<double>& params, const SimulateOptions& opt, Experiment* out,
                         std::string* error) {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (static_cast<int>(params.size()) != kNp) return fail("params: expected 8 values");
  if (!(opt.noise >= 0.0) || !std::isfinite(opt.noise)) return fail("noise: must be >= 0");
  if (!(opt.duration > 0.0) || !std::isfinite(opt.duration)) return fail("duration: must be > 0");
  if (!(opt.Ts > 0.0) || !std::isfinite(opt.Ts)) return fail("Ts: must be > 0");
  const int n = static_cast<int>(std::floor(opt.duration / opt.Ts + 1e-9)) + 1;
  if (n < 2) return fail("duration: shorter than one sample");

  std::vector<double> x;
  std::string err;
  const double l = params[DR::L], la = params[DR::L_ARM];
  if (!(l > la)) return fail("parameters: l must be greater than l_arm");
  const std::array<double, 3> p0 = {0.0, 0.0, -std::sqrt(l * l - la * la)};
  if (!delta_robot_consistent_state(p0, params, x, nullptr, true, &err)) return fail(err);

  GaussLegendreTableau tab;
  gauss_legendre_tableau(4, &tab, nullptr);
  SensitivityIntegrator<DR> plant(DR(params.data()), kNx, kNz, kNu, kNp, tab, 4);

  // Multisine angle references (rad) and the controller (see header).
  std::mt19937_64 rng(opt.seed);
  std::uniform_real_distribution<double> phase(0.0, 2.0 * std::numbers::pi);
  std::normal_distribution<double> noise(0.0, 1.0);
  constexpr int kSines = 5;
  const double freq[kSines] = {0.3, 0.7, 1.3, 2.1, 3.1};  // Hz
  const double amp = 0.04;                                // rad per sine
  double ph[3][kSines];
  for (auto& a : ph)
    for (double& v : a) v = phase(rng);
  const double T_eq = params[DR::MASS] * params[DR::GRAVITY] * la / 3.0;
  const double Kp = 2.0, Kd = 0.4, tau = 0.02, u_max = 20.0, T_max = 0.45;

  out->t.resize(n);
  out->y.resize(6, n);
  out->T.resize(3, n);
  out->u.resize(3, n);
  std::vector<double> xn(kNx);
  for (int i = 0; i < n; ++i) {
    const double t = i * opt.Ts;
    out->t[i] = t;
    for (int j = 0; j < 6; ++j) out->y(j, i) = x[j] + opt.noise * noise(rng);
    for (int j = 0; j < 3; ++j) out->T(j, i) = x[12 + j];
    for (int k = 0; k < 3; ++k) {
      double ref = 0.0;
      for (int m = 0; m < kSines; ++m) {
        // Ramp in over 0.5 s so that the start is at rest.
        const double ramp = std::min(1.0, t / 0.5);
        ref += ramp * amp * std::sin(2.0 * std::numbers::pi * freq[m] * t + ph[k][m]);
      }
      const double T_des = T_eq + Kp * (ref - x[k]) - Kd * x[6 + k];
      double u = std::clamp((T_des - x[12 + k]) / tau, -u_max, u_max);
      // keep T within +-T_max at the end of the sample
      u = std::clamp(u, (-T_max - x[12 + k]) / opt.Ts, (T_max - x[12 + k]) / opt.Ts);
      out->u(k, i) = u;
    }
    if (i + 1 == n) break;
    if (!plant.integrate(x.data(), out->u.col(i).data(), params.data(), opt.Ts, xn.data(), nullptr, nullptr,
                         nullptr, &err))
      return fail("simulation at t = " + num(t) + ": " + err);
    x = xn;
  }
  return true;
}

bool identify(const Experiment& data, const IdentifyOptions& opt, IdentifyResult* out, std::string* error) {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  const auto t_start = std::chrono::steady_clock::now();
  const ModelInfo info = DR::make_info(nullptr);
  std::vector<double> p0 = opt.initial.empty() ? info.default_parameters() : opt.initial;
  if (static_cast<int>(p0.size()) != kNp) return fail("initial: expected 8 parameter values");
  std::vector<int> est;
  for (const auto& name : opt.estimate) {
    const int idx = info.parameter_index(name);
    if (idx < 0) return fail("estimate: unknown parameter '" + name + "'");
    if (info.parameters[idx].kind != ParameterKind::PHYSICAL)
      return fail("estimate: '" + name + "' is not a physical parameter");
    for (int e : est)
      if (e == idx) return fail("estimate: '" + name + "' listed twice");
    est.push_back(idx);
  }
  if (est.empty() || static_cast<int>(est.size()) > kMaxEstimated)
    return fail("estimate: 1.." + std::to_string(kMaxEstimated) + " parameters");
  if (opt.segment_samples < 2) return fail("segment_samples: must be >= 2");
  if (!(opt.continuity_weight > 0)) return fail("continuity_weight: must be > 0");
  if (!(opt.bound_factor > 1)) return fail("bound_factor: must be > 1");
  const int n = data.samples();
  if (n < opt.segment_samples) {
    return fail("data: too few samples: " + std::to_string(n) + " (at least one segment of " +
                std::to_string(opt.segment_samples) + " needed)");
  }
  GaussLegendreTableau tab;
  std::string err;
  if (!gauss_legendre_tableau(opt.stages, &tab, &err)) return fail(err);
  if (opt.steps < 1) return fail("steps: must be >= 1");

  const double sigma_w = opt.sigma > 0 ? opt.sigma : 1e-3;  // nominal weighting if sigma unknown
  const double wy = 1.0 / sigma_w, wc = opt.continuity_weight * wy;

  // Segments: [k L, (k+1) L - 1], the last one takes the remainder.
  const std::vector<std::pair<int, int>> segs = detail::shooting_segments(n, opt.segment_samples);
  const int M = static_cast<int>(segs.size());
  std::vector<std::array<double, kStartDim>> starts(M);
  for (int j = 0; j < M; ++j) {
    const int i = segs[j].first;
    const int a = std::max(0, i - 1), b = std::min(n - 1, i + 1);
    for (int c = 0; c < 3; ++c) {
      starts[j][c] = data.y(3 + c, i);
      starts[j][3 + c] = (data.y(3 + c, b) - data.y(3 + c, a)) / (data.t[b] - data.t[a]);
    }
  }
  const int ne = static_cast<int>(est.size());
  std::vector<double> theta(ne);
  for (int e = 0; e < ne; ++e) theta[e] = p0[est[e]];

  ceres::Problem::Options popt;
  popt.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(popt);
  for (int j = 0; j < M; ++j) problem.AddParameterBlock(starts[j].data(), kStartDim);
  problem.AddParameterBlock(theta.data(), ne);
  out->names.clear();
  out->initial.assign(theta.begin(), theta.end());
  out->lower.resize(ne);
  out->upper.resize(ne);
  for (int e = 0; e < ne; ++e) {
    const auto& pi = info.parameters[est[e]];
    const double v = std::abs(theta[e]);
    double lo = std::max(v / opt.bound_factor, pi.lower), hi = std::min(v * opt.bound_factor, pi.upper);
    if (theta[e] < 0) lo = std::max(-v * opt.bound_factor, pi.lower), hi = std::min(-v / opt.bound_factor, pi.upper);
    out->lower[e] = lo;
    out->upper[e] = hi;
    problem.SetParameterLowerBound(theta.data(), e, lo);
    problem.SetParameterUpperBound(theta.data(), e, hi);
    out->names.push_back(pi.name);
  }
  for (int j = 0; j < M; ++j) {
    const bool has_next = j + 1 < M;
    auto* cost = new SegmentCost(data, segs[j].first, segs[j].second, has_next, p0, est, wy, wc, tab, opt.steps);
    if (has_next)
      problem.AddResidualBlock(cost, nullptr, starts[j].data(), starts[j + 1].data(), theta.data());
    else
      problem.AddResidualBlock(cost, nullptr, starts[j].data(), theta.data());
  }

  if (!detail::solve_least_squares(problem, opt.max_iterations, out, error)) return false;

  if (!detail::finish_fit(problem, theta, segs, 6, kStartDim, sigma_w, wc, opt.sigma > 0, p0, est, out, error)) return false;
  out->samples = n;
  out->parameter_names.clear();
  for (const auto& pi : info.parameters) out->parameter_names.push_back(pi.name);
  out->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  return true;
}

std::string fit_result_json(const IdentifyResult& r) {
  nlohmann::ordered_json j;
  j["model"] = r.model;
  j["parameter_names"] = r.parameter_names;
  j["model_parameters"] = r.model_parameters;
  nlohmann::ordered_json params = nlohmann::ordered_json::object();
  for (std::size_t i = 0; i < r.parameter_names.size(); ++i) params[r.parameter_names[i]] = r.model_parameters[i];
  j["parameters"] = params;
  nlohmann::ordered_json est = nlohmann::ordered_json::array();
  for (std::size_t e = 0; e < r.names.size(); ++e) {
    nlohmann::ordered_json o;
    o["name"] = r.names[e];
    o["value"] = r.value[e];
    o["std"] = r.stddev[e];
    o["initial"] = r.initial[e];
    o["lower"] = r.lower[e];
    o["upper"] = r.upper[e];
    est.push_back(o);
  }
  j["estimated"] = est;
  nlohmann::ordered_json cov = nlohmann::ordered_json::array();
  for (int a = 0; a < r.covariance.rows(); ++a) {
    std::vector<double> row(r.covariance.cols());
    for (int b = 0; b < r.covariance.cols(); ++b) row[b] = r.covariance(a, b);
    cov.push_back(row);
  }
  j["covariance"] = cov;
  j["cost"] = r.cost;
  j["sigma_hat"] = r.sigma_hat;
  j["max_continuity_defect"] = r.max_continuity_defect;
  j["iterations"] = r.iterations;
  j["termination"] = r.termination;
  j["converged"] = r.converged;
  j["samples"] = r.samples;
  j["segments"] = r.segments;
  j["unknowns"] = r.unknowns;
  j["residuals"] = r.residuals;
  j["seconds"] = r.seconds;
  return j.dump(2) + "\n";
}

}  // namespace liftmpc::fit
