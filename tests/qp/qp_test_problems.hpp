// Generated QPs with a known solution: choose z*, the active set and the
// multipliers first, then the gradient g = -(H z* + y_b + A' y_A), so that
// (z*, y*) satisfies the KKT conditions by construction and z* is the unique
// minimizer (H is positive definite).
#pragma once

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <random>

namespace liftmpc::test {

struct TestQp {
  Eigen::MatrixXd H, A;
  Eigen::VectorXd g, lb, ub, lbA, ubA;
  Eigen::VectorXd z_star, yb_star, yA_star;
  int n_active = 0;
};

/// Random symmetric positive definite matrix with condition number `cond`.
inline Eigen::MatrixXd random_spd(int n, double cond, std::mt19937& rng) {
  std::normal_distribution<double> N(0, 1);
  Eigen::MatrixXd X(n, n);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) X(i, j) = N(rng);
  const Eigen::MatrixXd Q = Eigen::HouseholderQR<Eigen::MatrixXd>(X).householderQ();
  Eigen::VectorXd ev(n);
  for (int i = 0; i < n; ++i) ev[i] = n == 1 ? 1.0 : std::pow(cond, -static_cast<double>(i) / (n - 1));
  Eigen::MatrixXd H = Q * ev.asDiagonal() * Q.transpose();
  return 0.5 * (H + H.transpose());
}

/// Kinds of a constraint (bound or row) in a generated QP.
enum class Kind { ACTIVE_LOWER, ACTIVE_UPPER, WEAK_ACTIVE, EQUALITY, INACTIVE, ONE_SIDED_LOWER, ONE_SIDED_UPPER, FREE };

/// `degenerate`: whether weakly active constraints (active, zero multiplier) may occur.
inline TestQp random_qp(int n, int m, double cond, double active_fraction, std::mt19937& rng,
                        bool with_equalities = true, bool degenerate = true) {
  std::normal_distribution<double> N(0, 1);
  std::uniform_real_distribution<double> U(0, 1);
  TestQp p;
  p.H = random_spd(n, cond, rng);
  p.A.resize(m, n);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < m; ++i) p.A(i, j) = N(rng);
  p.z_star.resize(n);
  for (int i = 0; i < n; ++i) p.z_star[i] = 2 * U(rng) - 1;
  p.yb_star.setZero(n);
  p.yA_star.setZero(m);
  p.lb.resize(n);
  p.ub.resize(n);
  p.lbA.resize(m);
  p.ubA.resize(m);
  const double inf = std::numeric_limits<double>::infinity();
  const Eigen::VectorXd Az = p.A * p.z_star;
  // At most n active (strictly or weakly): random rows are then independent.
  int budget = std::max(0, std::min(n, static_cast<int>(std::lround(active_fraction * (n + m)))));
  for (int k = 0; k < n + m; ++k) {
    const double v = k < n ? p.z_star[k] : Az[k - n];
    double lo, up, y = 0;
    Kind kind;
    const double r = U(rng);
    if (budget > 0 && r < active_fraction * 1.5) {
      const double r2 = U(rng);
      kind = r2 < 0.4 ? Kind::ACTIVE_LOWER : r2 < 0.8 ? Kind::ACTIVE_UPPER : r2 < 0.9 ? Kind::WEAK_ACTIVE : Kind::EQUALITY;
      if (!with_equalities && kind == Kind::EQUALITY) kind = Kind::ACTIVE_UPPER;
      if (!degenerate && kind == Kind::WEAK_ACTIVE) kind = Kind::ACTIVE_LOWER;
      --budget;
    } else {
      const double r2 = U(rng);
      kind = r2 < 0.5 ? Kind::INACTIVE : r2 < 0.7 ? Kind::ONE_SIDED_LOWER : r2 < 0.9 ? Kind::ONE_SIDED_UPPER : Kind::FREE;
    }
    const double gap = 0.1 + U(rng), gap2 = 0.1 + U(rng), mag = 0.1 + 2 * U(rng);
    switch (kind) {
      case Kind::ACTIVE_LOWER: lo = v; up = U(rng) < 0.5 ? v + gap : inf; y = -mag; break;
      case Kind::ACTIVE_UPPER: up = v; lo = U(rng) < 0.5 ? v - gap : -1e20; y = mag; break;
      case Kind::WEAK_ACTIVE: lo = v; up = v + gap; y = 0; break;
      case Kind::EQUALITY: lo = up = v; y = (U(rng) < 0.5 ? -1 : 1) * mag; break;
      case Kind::INACTIVE: lo = v - gap; up = v + gap2; break;
      case Kind::ONE_SIDED_LOWER: lo = v - gap; up = inf; break;
      case Kind::ONE_SIDED_UPPER: lo = -inf; up = v + gap; break;
      case Kind::FREE: default: lo = -inf; up = inf; break;
    }
    if (kind != Kind::INACTIVE && kind != Kind::ONE_SIDED_LOWER && kind != Kind::ONE_SIDED_UPPER && kind != Kind::FREE)
      ++p.n_active;
    if (k < n) {
      p.lb[k] = lo;
      p.ub[k] = up;
      p.yb_star[k] = y;
    } else {
      p.lbA[k - n] = lo;
      p.ubA[k - n] = up;
      p.yA_star[k - n] = y;
    }
  }
  p.g = -(p.H * p.z_star + p.yb_star + p.A.transpose() * p.yA_star);
  return p;
}

/// Scale for the KKT residual: the magnitude of the terms that cancel in it.
inline double kkt_scale(const TestQp& p) {
  return 1 + p.g.lpNorm<Eigen::Infinity>() + p.H.lpNorm<Eigen::Infinity>() * p.z_star.lpNorm<Eigen::Infinity>() +
         p.yb_star.lpNorm<Eigen::Infinity>() + p.A.cwiseAbs().colwise().sum().maxCoeff() * p.yA_star.lpNorm<Eigen::Infinity>();
}

}  // namespace liftmpc::test
