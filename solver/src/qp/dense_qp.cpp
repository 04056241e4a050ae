// DenseQpSolver: input checks, the preparation-phase factorization, dispatch
// to the active-set or interior point method; qp_kkt_residual().
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>

#include "qp_internal.hpp"

namespace liftmpc {

using qp_detail::has_lower;
using qp_detail::has_upper;

const char* to_string(QpStatus s) {
  switch (s) {
    case QpStatus::OPTIMAL: return "OPTIMAL";
    case QpStatus::INFEASIBLE: return "INFEASIBLE";
    case QpStatus::MAX_ITERATIONS: return "MAX_ITERATIONS";
    case QpStatus::NOT_CONVEX: return "NOT_CONVEX";
    case QpStatus::NUMERICAL_ERROR: return "NUMERICAL_ERROR";
  }
  return "UNKNOWN";
}

const char* to_string(QpMethod m) {
  switch (m) {
    case QpMethod::ACTIVE_SET: return "ACTIVE_SET";
    case QpMethod::INTERIOR_POINT: return "INTERIOR_POINT";
  }
  return "UNKNOWN";
}

using qp_detail::kkt_residual_ws;

struct DenseQpSolver::Impl {
  QpOptions options;
  qp_detail::QpData data;
  qp_detail::ActiveSetSolver as;
  qp_detail::InteriorPointSolver ip;  ///< sized only when the method is selected (ensure_method_workspace)
  bool ip_sized = false;
  Eigen::VectorXd z, yb, yA, Hz, wm;
  char message[160] = {0};

  template <class... Args>
  void fail(const char* fmt, Args... args) {
    std::snprintf(message, sizeof(message), fmt, args...);
  }
  void ok() { message[0] = 0; }

  /// The interior point workspace (O(n^2 + m n)) exists only once the method is selected.
  void ensure_method_workspace() {
    if (options.method == QpMethod::INTERIOR_POINT && !ip_sized) {
      ip.resize(data.n, data.m);
      ip_sized = true;
    }
  }

  void after_preparation() {
    if (options.warm_start && options.method == QpMethod::ACTIVE_SET) {
      as.prepare_warm(data);
    } else {
      as.invalidate_warm();
    }
  }
};

DenseQpSolver::DenseQpSolver(int n, int m, const QpOptions& options) : impl_(nullptr) {
  if (n < 1 || m < 0) {
    throw std::invalid_argument("DenseQpSolver: n must be >= 1 and m >= 0 (got n=" + std::to_string(n) +
                                ", m=" + std::to_string(m) + ")");
  }
  impl_ = new Impl;
  impl_->options = options;
  impl_->data.resize(n, m);
  impl_->as.resize(n, m);
  impl_->ensure_method_workspace();
  impl_->z.setZero(n);
  impl_->yb.setZero(n);
  impl_->yA.setZero(m);
  impl_->Hz.setZero(n);
  impl_->wm.setZero(m);
  // m == 0: no general constraints, nothing to set.
  impl_->data.constraints_ok = (m == 0);
}

DenseQpSolver::~DenseQpSolver() { delete impl_; }

int DenseQpSolver::n() const { return impl_->data.n; }
int DenseQpSolver::m() const { return impl_->data.m; }
const Eigen::VectorXd& DenseQpSolver::z() const { return impl_->z; }
const Eigen::VectorXd& DenseQpSolver::y_bounds() const { return impl_->yb; }
const Eigen::VectorXd& DenseQpSolver::y_A() const { return impl_->yA; }
const char* DenseQpSolver::last_message() const { return impl_->message; }
const QpOptions& DenseQpSolver::options() const { return impl_->options; }
void DenseQpSolver::set_options(const QpOptions& options) {
  impl_->options = options;
  impl_->ensure_method_workspace();  // allocates when switching to the interior point method
  impl_->after_preparation();
}

QpStatus DenseQpSolver::set_hessian(const Eigen::Ref<const Eigen::MatrixXd>& H) { return set_hessian_impl(H, true); }

void DenseQpSolver::set_constraints(const Eigen::Ref<const Eigen::MatrixXd>& A) { set_constraints_impl(A, true); }

QpStatus DenseQpSolver::set_problem(const Eigen::Ref<const Eigen::MatrixXd>& H,
                                    const Eigen::Ref<const Eigen::MatrixXd>& A) {
  // One warm-start preparation (with the new H and A) instead of one per call.
  const QpStatus st = set_hessian_impl(H, false);
  char msg[sizeof(impl_->message)];
  std::memcpy(msg, impl_->message, sizeof msg);
  set_constraints_impl(A, true);
  if (st != QpStatus::OPTIMAL && impl_->message[0] == 0) std::memcpy(impl_->message, msg, sizeof msg);
  return st;
}

QpStatus DenseQpSolver::set_hessian_impl(const Eigen::Ref<const Eigen::MatrixXd>& H, bool warm) {
  auto& d = impl_->data;
  const int n = d.n;
  d.hessian_ok = false;
  impl_->as.invalidate_warm();
  if (H.rows() != n || H.cols() != n) {
    impl_->fail("H: expected %d x %d, got %d x %d", n, n, static_cast<int>(H.rows()), static_cast<int>(H.cols()));
    return QpStatus::NUMERICAL_ERROR;
  }
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      if (!std::isfinite(H(i, j))) {
        impl_->fail("H(%d,%d) is not finite", i, j);
        return QpStatus::NUMERICAL_ERROR;
      }
    }
  }
  d.H = H;
  d.L = H;
  if (!qp_detail::cholesky_in_place(d.L)) {
    impl_->fail("H is not positive definite (Cholesky pivot <= 1e-15 * max diagonal)");
    return QpStatus::NOT_CONVEX;
  }
  d.L.triangularView<Eigen::StrictlyUpper>().setZero();
  // J0 = L^{-T}: X = L^{-1} column by column (forward substitution as axpy
  // updates on the contiguous columns of L), then transposed in place.
  // The reciprocal pivots once: a division per (j, k) was ~45 % of this function
  // (a 13-cycle divide on the substitution's critical path, 1830 of them for n = 60).
  d.J0.setZero();
  for (int k = 0; k < n; ++k) d.rdiag[k] = 1.0 / d.L(k, k);
  for (int j = 0; j < n; ++j) {
    double* x = d.J0.col(j).data();
    x[j] = 1.0;
    for (int k = j; k < n; ++k) {
      const double xk = x[k] * d.rdiag[k];
      x[k] = xk;
      if (xk == 0.0) continue;
      const double* l = d.L.col(k).data();
      for (int i = k + 1; i < n; ++i) x[i] -= xk * l[i];
    }
  }
  d.J0.transposeInPlace();
  d.hessian_ok = true;
  impl_->ok();
  if (warm) impl_->after_preparation();
  return QpStatus::OPTIMAL;
}

void DenseQpSolver::set_constraints_impl(const Eigen::Ref<const Eigen::MatrixXd>& A, bool warm) {
  auto& d = impl_->data;
  d.constraints_ok = false;
  impl_->as.invalidate_warm();
  if (A.rows() != d.m || A.cols() != d.n) {
    impl_->fail("A: expected %d x %d, got %d x %d", d.m, d.n, static_cast<int>(A.rows()),
                static_cast<int>(A.cols()));
    return;
  }
  for (int j = 0; j < d.n; ++j) {
    for (int i = 0; i < d.m; ++i) {
      if (!std::isfinite(A(i, j))) {
        impl_->fail("A(%d,%d) is not finite", i, j);
        return;
      }
    }
  }
  d.A = A;
  d.At = A.transpose();
  d.anorm = d.A.rowwise().norm();
  d.constraints_ok = true;
  impl_->ok();
  if (warm) impl_->after_preparation();
}

QpStatus DenseQpSolver::solve(const Eigen::Ref<const Eigen::VectorXd>& g, const Eigen::Ref<const Eigen::VectorXd>& lb,
                              const Eigen::Ref<const Eigen::VectorXd>& ub,
                              const Eigen::Ref<const Eigen::VectorXd>& lbA,
                              const Eigen::Ref<const Eigen::VectorXd>& ubA, QpInfo* info) {
  Impl& I = *impl_;
  auto& d = I.data;
  const int n = d.n, m = d.m;
  QpInfo local;
  QpInfo& inf = info ? *info : local;
  inf = QpInfo{};
  auto fail = [&](QpStatus st) {
    I.as.forget_warm();
    return st;
  };
  if (!d.hessian_ok) {
    I.fail("solve: no valid Hessian (set_hessian() not called or it failed)");
    return fail(QpStatus::NUMERICAL_ERROR);
  }
  if (!d.constraints_ok) {
    I.fail("solve: no valid constraint matrix (set_constraints() not called or it failed)");
    return fail(QpStatus::NUMERICAL_ERROR);
  }
  if (g.size() != n || lb.size() != n || ub.size() != n || lbA.size() != m || ubA.size() != m) {
    I.fail("solve: sizes g=%d lb=%d ub=%d (expected %d), lbA=%d ubA=%d (expected %d)", static_cast<int>(g.size()),
           static_cast<int>(lb.size()), static_cast<int>(ub.size()), n, static_cast<int>(lbA.size()),
           static_cast<int>(ubA.size()), m);
    return fail(QpStatus::NUMERICAL_ERROR);
  }
  // The Ref's may be strided / non-contiguous only if they are views; Ref<const VectorXd>
  // guarantees inner stride 1, so raw pointers are valid.
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(g[i])) {
      I.fail("g(%d) is not finite", i);
      return fail(QpStatus::NUMERICAL_ERROR);
    }
    if (std::isnan(lb[i]) || std::isnan(ub[i])) {
      I.fail("%s(%d) is NaN", std::isnan(lb[i]) ? "lb" : "ub", i);
      return fail(QpStatus::NUMERICAL_ERROR);
    }
    if (lb[i] > ub[i] || lb[i] >= kNoBound || ub[i] <= -kNoBound) {
      I.fail("lb(%d) = %g > ub(%d) = %g (or a side at the wrong infinity)", i, lb[i], i, ub[i]);
      return fail(QpStatus::INFEASIBLE);
    }
  }
  for (int i = 0; i < m; ++i) {
    if (std::isnan(lbA[i]) || std::isnan(ubA[i])) {
      I.fail("%s(%d) is NaN", std::isnan(lbA[i]) ? "lbA" : "ubA", i);
      return fail(QpStatus::NUMERICAL_ERROR);
    }
    if (lbA[i] > ubA[i] || lbA[i] >= kNoBound || ubA[i] <= -kNoBound) {
      I.fail("lbA(%d) = %g > ubA(%d) = %g (or a side at the wrong infinity)", i, lbA[i], i, ubA[i]);
      return fail(QpStatus::INFEASIBLE);
    }
  }
  const qp_detail::QpBounds b{g.data(), lb.data(), ub.data(), lbA.data(), ubA.data()};
  QpStatus st;
  if (I.options.method == QpMethod::INTERIOR_POINT) {
    st = I.ip.solve(d, b, I.options, I.z, I.yb, I.yA, inf);
  } else {
    st = I.as.solve(d, b, I.options, I.z, I.yb, I.yA, inf);
  }
  if (st != QpStatus::OPTIMAL) {
    I.fail("solve: %s after %d iterations (%s)", to_string(st), inf.iterations, to_string(I.options.method));
    return fail(st);
  }
  I.Hz.noalias() = d.H * I.z;
  inf.objective = 0.5 * I.z.dot(I.Hz) + g.dot(I.z);
  inf.kkt_residual = kkt_residual_ws(d.H, g, d.A, lb, ub, lbA, ubA, I.z, I.yb, I.yA, I.Hz, I.wm);
  if (!std::isfinite(inf.kkt_residual)) {
    I.fail("solve: non-finite KKT residual (breakdown)");
    return fail(QpStatus::NUMERICAL_ERROR);
  }
  I.ok();
  return QpStatus::OPTIMAL;
}

namespace {
/// Residual contribution of one two-sided constraint with value v = c'z and multiplier y.
double constraint_residual(double v, double lo, double up, double y) {
  // Violation, and |y| times the slack of the side its sign selects (a multiplier
  // on a side that does not exist is infinitely wrong).
  double r = 0;
  if (has_lower(lo)) r = std::max(r, lo - v);
  if (has_upper(up)) r = std::max(r, v - up);
  if (y > 0) {  // upper side active
    r = std::max(r, has_upper(up) ? y * std::abs(up - v) : std::abs(y) * 1e300);
  } else if (y < 0) {
    r = std::max(r, has_lower(lo) ? -y * std::abs(v - lo) : std::abs(y) * 1e300);
  }
  return r;
}

}  // namespace

/// The residual with caller-provided scratch (n and m entries): vectorized, allocation free.
double qp_detail::kkt_residual_ws(const Eigen::Ref<const Eigen::MatrixXd>& H, const Eigen::Ref<const Eigen::VectorXd>& g,
                       const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::Ref<const Eigen::VectorXd>& lb,
                       const Eigen::Ref<const Eigen::VectorXd>& ub, const Eigen::Ref<const Eigen::VectorXd>& lbA,
                       const Eigen::Ref<const Eigen::VectorXd>& ubA, const Eigen::Ref<const Eigen::VectorXd>& z,
                       const Eigen::Ref<const Eigen::VectorXd>& y_b, const Eigen::Ref<const Eigen::VectorXd>& y_A,
                       Eigen::VectorXd& wn, Eigen::VectorXd& wm) {
  const Eigen::Index n = H.rows(), m = A.rows();
  wn.noalias() = H * z;
  wn += g + y_b;
  if (m > 0) wn.noalias() += A.transpose() * y_A;
  double r = wn.lpNorm<Eigen::Infinity>();
  for (Eigen::Index i = 0; i < n; ++i) r = std::max(r, constraint_residual(z[i], lb[i], ub[i], y_b[i]));
  if (m > 0) {
    wm.noalias() = A * z;
    for (Eigen::Index k = 0; k < m; ++k) r = std::max(r, constraint_residual(wm[k], lbA[k], ubA[k], y_A[k]));
  }
  if (std::isnan(r)) return std::numeric_limits<double>::infinity();
  return r;
}

double qp_kkt_residual(const Eigen::Ref<const Eigen::MatrixXd>& H, const Eigen::Ref<const Eigen::VectorXd>& g,
                       const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::Ref<const Eigen::VectorXd>& lb,
                       const Eigen::Ref<const Eigen::VectorXd>& ub, const Eigen::Ref<const Eigen::VectorXd>& lbA,
                       const Eigen::Ref<const Eigen::VectorXd>& ubA, const Eigen::Ref<const Eigen::VectorXd>& z,
                       const Eigen::Ref<const Eigen::VectorXd>& y_b, const Eigen::Ref<const Eigen::VectorXd>& y_A) {
  const Eigen::Index n = H.rows(), m = A.rows();
  if (H.cols() != n || g.size() != n || z.size() != n || lb.size() != n || ub.size() != n || y_b.size() != n ||
      A.cols() != n || lbA.size() != m || ubA.size() != m || y_A.size() != m) {
    return std::numeric_limits<double>::infinity();
  }
  Eigen::VectorXd wn(n), wm(m);
  return kkt_residual_ws(H, g, A, lb, ub, lbA, ubA, z, y_b, y_A, wn, wm);
}

}  // namespace liftmpc
