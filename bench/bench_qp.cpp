// liftmpc-bench qp [--json] [--samples N]: the dense QP solver on QPs shaped like
// the delta robot's condensed RTI subproblem (n = 60 = 20 stages x 3 controls,
// |u| <= 20 on all 60, 60 dense block-lower-triangular rows |T| <= 0.5, badly
// scaled Gauss-Newton Hessian, 5-20 constraints active), as a sequence of
// nearby QPs like consecutive RTI samples. Times: set_hessian() + set_constraints()
// (preparation) and solve() (feedback) for the active-set method cold and warm
// started and for the interior point method.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "cli.hpp"
#include "liftmpc/qp.hpp"
#include "machine.hpp"

namespace {

using liftmpc::DenseQpSolver;
using liftmpc::QpInfo;
using liftmpc::QpMethod;
using liftmpc::QpOptions;
using liftmpc::QpStatus;
using liftmpc::bench::now_us;
using liftmpc::bench::summarize;
using liftmpc::bench::Summary;

struct Qp {
  Eigen::MatrixXd H, A;
  Eigen::VectorXd g, lb, ub, lbA, ubA;
};

/// Sample k of a closed-loop-like sequence: the structure is fixed, the
/// linearization drifts slowly and the "reference" moves, so that the
/// torque rows saturate during part of the horizon.
Qp make_sample(int k, const Eigen::MatrixXd& A0, const Eigen::MatrixXd& B0, const Eigen::VectorXd& w) {
  const int n = static_cast<int>(A0.cols()), m = static_cast<int>(A0.rows()), nu = 3;
  Qp p;
  const double drift = 1 + 0.05 * std::sin(0.1 * k);
  p.A = A0 * drift;
  const Eigen::MatrixXd B = B0 * (1 + 0.03 * std::cos(0.07 * k));
  p.H = B.transpose() * w.asDiagonal() * B + 1e-3 * Eigen::MatrixXd::Identity(n, n) +
        1e-8 * Eigen::MatrixXd::Identity(n, n);
  // Desired controls: a move that needs more torque than allowed early in the horizon.
  Eigen::VectorXd u_des(n);
  for (int i = 0; i < n; ++i) {
    const int stage = i / nu, axis = i % nu;
    u_des[i] = 6.0 * std::sin(0.15 * k + axis) * std::exp(-0.15 * stage);
  }
  p.g = -p.H * u_des;
  p.lb = Eigen::VectorXd::Constant(n, -20);
  p.ub = Eigen::VectorXd::Constant(n, 20);
  // Torque at the previous sample enters the condensed bounds (x0 contribution).
  Eigen::VectorXd T0(m);
  for (int i = 0; i < m; ++i) T0[i] = 0.3 * std::sin(0.15 * k + i % nu);
  p.lbA = Eigen::VectorXd::Constant(m, -0.5) - T0;
  p.ubA = Eigen::VectorXd::Constant(m, 0.5) - T0;
  return p;
}

struct Row {
  std::string name;
  Summary solve, prep;
  double iters = 0, active = 0, max_kkt = 0;
  int failures = 0;
};

}  // namespace

int liftmpc_bench_qp(int argc, char** argv) {
  bool json = false;
  int samples = 400;
  auto cli = liftmpc::bench::make_subcommand("qp", "The dense QP solvers on condensed MPC QPs");
  cli.add_flag("--json", json, "print JSON instead of the table");
  cli.add_option("--samples", samples, "QPs per method")->capture_default_str()->check(CLI::Range(1, 100000000));
  if (const int rc = liftmpc::bench::parse_subcommand(cli, argc, argv); rc >= 0) return rc;
  const int ns = 20, nu = 3, n = ns * nu, m = ns * nu;
  std::mt19937 rng(1);
  std::normal_distribution<double> N(0, 1);
  Eigen::MatrixXd A0 = Eigen::MatrixXd::Zero(m, n), B0 = Eigen::MatrixXd::Zero(m, n);
  const double dt = 0.01;
  for (int k = 0; k < ns; ++k)
    for (int j = 0; j <= k; ++j)
      for (int a = 0; a < nu; ++a)
        for (int c = 0; c < nu; ++c) {
          // torque = integral of the control (torque rate) with a little coupling
          A0(k * nu + a, j * nu + c) = dt * ((a == c ? 1.0 : 0.0) + 0.05 * N(rng));
          B0(k * nu + a, j * nu + c) = dt * dt * (k - j + 1) * ((a == c ? 1.0 : 0.0) + 0.3 * N(rng));
        }
  Eigen::VectorXd w(m);
  for (int i = 0; i < m; ++i) w[i] = std::pow(10.0, -3 + 7.0 * (i % 7) / 6.0);  // 1e-3 .. 1e4

  std::vector<Qp> seq;
  seq.reserve(static_cast<std::size_t>(samples));
  for (int k = 0; k < samples; ++k) seq.push_back(make_sample(k, A0, B0, w));

  struct Config {
    const char* name;
    QpMethod method;
    bool warm;
  };
  const Config configs[] = {{"active_set_cold", QpMethod::ACTIVE_SET, false},
                            {"active_set_warm", QpMethod::ACTIVE_SET, true},
                            {"interior_point", QpMethod::INTERIOR_POINT, false}};
  std::vector<Row> rows;
  for (const Config& c : configs) {
    QpOptions o;
    o.method = c.method;
    o.warm_start = c.warm;
    DenseQpSolver s(n, m, o);
    Row r;
    r.name = c.name;
    std::vector<double> ts, tp;
    for (int rep = 0; rep < 3; ++rep) {  // 3 passes over the sequence, all timed
      for (const Qp& p : seq) {
        const double t0 = now_us();
        const QpStatus hs = s.set_hessian(p.H);
        s.set_constraints(p.A);
        const double t1 = now_us();
        QpInfo info;
        const QpStatus st = s.solve(p.g, p.lb, p.ub, p.lbA, p.ubA, &info);
        const double t2 = now_us();
        tp.push_back(t1 - t0);
        ts.push_back(t2 - t1);
        if (hs != QpStatus::OPTIMAL || st != QpStatus::OPTIMAL) {
          ++r.failures;
          continue;
        }
        r.iters += info.iterations;
        r.active += info.active_constraints;
        r.max_kkt = std::max(r.max_kkt, info.kkt_residual / (1 + p.g.lpNorm<Eigen::Infinity>()));
      }
    }
    const double cnt = static_cast<double>(ts.size() - static_cast<std::size_t>(r.failures));
    r.iters /= cnt;
    r.active /= cnt;
    r.solve = summarize(ts);
    r.prep = summarize(tp);
    rows.push_back(r);
  }

  if (json) {
    std::printf("{\"benchmark\":\"qp\",\"machine\":\"%s\",\"n\":%d,\"m\":%d,\"samples\":%zu,\"results\":[",
                liftmpc::bench::machine_description().c_str(), n, m, rows[0].solve.samples);
    for (std::size_t i = 0; i < rows.size(); ++i) {
      const Row& r = rows[i];
      std::printf(
          "%s{\"method\":\"%s\",\"solve_us\":{\"median\":%.3f,\"min\":%.3f,\"max\":%.3f,\"p99\":%.3f},"
          "\"prep_us\":{\"median\":%.3f,\"min\":%.3f,\"max\":%.3f},\"mean_iterations\":%.2f,"
          "\"mean_active\":%.2f,\"max_rel_kkt\":%.3e,\"failures\":%d}",
          i ? "," : "", r.name.c_str(), r.solve.median, r.solve.min, r.solve.max, r.solve.p99, r.prep.median,
          r.prep.min, r.prep.max, r.iters, r.active, r.max_kkt, r.failures);
    }
    std::printf("]}\n");
  } else {
    std::printf("QP solver, delta-robot-shaped QPs: n = %d, %d bounds, %d dense block-lower-triangular rows\n", n, n,
                m);
    std::printf("machine: %s; %zu solves per method (a %d-sample sequence x 3)\n\n",
                liftmpc::bench::machine_description().c_str(), rows[0].solve.samples, samples);
    std::printf("%-17s %10s %9s %9s %9s | %12s | %7s %7s %10s %5s\n", "method", "solve med", "min", "max", "p99",
                "prep med", "iters", "active", "max relKKT", "fail");
    for (const Row& r : rows) {
      std::printf("%-17s %8.2fus %7.2fus %7.2fus %7.2fus | %10.2fus | %7.1f %7.1f %10.1e %5d\n", r.name.c_str(),
                  r.solve.median, r.solve.min, r.solve.max, r.solve.p99, r.prep.median, r.iters, r.active, r.max_kkt,
                  r.failures);
    }
    std::printf("\nprep = set_hessian() + set_constraints() (preparation phase; includes the warm-start\n"
                "factorization of the previous active set for active_set_warm); solve = feedback phase.\n");
  }
  return 0;
}
