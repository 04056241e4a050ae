// Gauss-Legendre tableaus and the Simplified / Single Newton transformations.
#include "liftmpc/collocation.hpp"

#include <Eigen/Dense>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

namespace liftmpc {

namespace {

// Legendre polynomial P_n(t) and its derivative by the three-term recurrence.
void legendre(int n, double t, double* p, double* dp) {
  double p0 = 1.0, p1 = t;
  if (n == 0) {
    *p = 1.0;
    *dp = 0.0;
    return;
  }
  for (int k = 2; k <= n; ++k) {
    const double p2 = ((2.0 * k - 1.0) * t * p1 - (k - 1.0) * p0) / k;
    p0 = p1;
    p1 = p2;
  }
  *p = p1;
  *dp = n * (t * p1 - p0) / (t * t - 1.0);
}

// Lagrange polynomial j of the nodes c, at t.
double lagrange(const Eigen::VectorXd& c, int j, double t) {
  double v = 1.0;
  for (int m = 0; m < c.size(); ++m)
    if (m != j) v *= (t - c[m]) / (c[j] - c[m]);
  return v;
}

}  // namespace

bool gauss_legendre_tableau(int S, CollocationTableau* out, std::string* error) {
  if (S < 1 || S > 20) {
    if (error) *error = "integrator.stages: must be in 1..20 for a Gauss-Legendre tableau, got " +
                        std::to_string(S);
    return false;
  }
  CollocationTableau t;
  t.S = S;
  t.c.resize(S);
  Eigen::VectorXd w(S);  // quadrature weights on [0, 1]
  for (int i = 0; i < S; ++i) {
    // Root i of P_S on [-1, 1] from the classical cosine guess, then Newton.
    double x = std::cos(M_PI * (i + 0.75) / (S + 0.5));
    for (int it = 0; it < 100; ++it) {
      double p = 0, dp = 0;
      legendre(S, x, &p, &dp);
      const double dx = p / dp;
      x -= dx;
      if (std::abs(dx) < 1e-16) break;
    }
    t.c[i] = 0.5 * (1.0 + x);
  }
  std::sort(t.c.data(), t.c.data() + S);
  // Gauss weights on [0, 1]: 1 / ((1 - x^2) P_S'(x)^2) with x = 2c - 1, used
  // only as the quadrature rule below (b is computed from the nodes).
  for (int i = 0; i < S; ++i) {
    double p = 0, dp = 0;
    const double x = 2.0 * t.c[i] - 1.0;
    legendre(S, x, &p, &dp);
    w[i] = 1.0 / ((1.0 - x * x) * dp * dp);
  }
  // A_ij = int_0^{c_i} L_j = c_i sum_q w_q L_j(c_i c_q); b_j = sum_q w_q L_j(c_q).
  // The S-point Gauss rule is exact for degree 2S-1 >= S-1 = deg L_j.
  t.A.resize(S, S);
  t.b.resize(S);
  for (int j = 0; j < S; ++j) {
    double bj = 0.0;
    for (int q = 0; q < S; ++q) bj += w[q] * lagrange(t.c, j, t.c[q]);
    t.b[j] = bj;
    for (int i = 0; i < S; ++i) {
      double a = 0.0;
      for (int q = 0; q < S; ++q) a += w[q] * lagrange(t.c, j, t.c[i] * t.c[q]);
      t.A(i, j) = t.c[i] * a;
    }
  }
  *out = std::move(t);
  return true;
}

bool simplified_newton_transform(const Eigen::MatrixXd& A, SimplifiedNewtonTransform* out,
                                 std::string* error) {
  const int S = static_cast<int>(A.rows());
  Eigen::FullPivLU<Eigen::MatrixXd> lu(A);
  if (S == 0 || A.cols() != S || !lu.isInvertible()) {
    if (error) *error = "collocation: the coefficient matrix A is singular";
    return false;
  }
  const Eigen::MatrixXd Ainv = lu.inverse();
  Eigen::EigenSolver<Eigen::MatrixXd> es(Ainv);
  if (es.info() != Eigen::Success) {
    if (error) *error = "collocation: eigen-decomposition of inv(A) failed";
    return false;
  }
  const Eigen::VectorXcd ev = es.eigenvalues();
  const Eigen::MatrixXcd evec = es.eigenvectors();
  SimplifiedNewtonTransform t;
  t.V.setZero(S, S);
  t.Lambda.setZero(S, S);
  const double tol = 1e-12 * std::max(1.0, ev.cwiseAbs().maxCoeff());
  int pos = 0;
  // Real eigenvalues first (the paper's gamma), then the pairs (imag > 0 member).
  for (int i = 0; i < S; ++i) {
    if (std::abs(ev[i].imag()) <= tol) {
      SimplifiedNewtonTransform::Block b;
      b.index = pos;
      b.alpha = ev[i].real();
      t.V.col(pos) = evec.col(i).real();
      t.Lambda(pos, pos) = b.alpha;
      t.blocks.push_back(b);
      ++pos;
    }
  }
  for (int i = 0; i < S; ++i) {
    if (ev[i].imag() > tol) {
      SimplifiedNewtonTransform::Block b;
      b.complex = true;
      b.index = pos;
      b.alpha = ev[i].real();
      b.beta = ev[i].imag();
      // inv(A) q = (a + ib) q with q = qr + i qi gives, for V = [qr, -qi],
      // inv(A) V = V [[a, -b], [b, a]].
      t.V.col(pos) = evec.col(i).real();
      t.V.col(pos + 1) = -evec.col(i).imag();
      t.Lambda(pos, pos) = b.alpha;
      t.Lambda(pos, pos + 1) = -b.beta;
      t.Lambda(pos + 1, pos) = b.beta;
      t.Lambda(pos + 1, pos + 1) = b.alpha;
      t.blocks.push_back(b);
      pos += 2;
    }
  }
  if (pos != S) {
    if (error) *error = "collocation: unexpected eigenvalue structure of inv(A)";
    return false;
  }
  Eigen::FullPivLU<Eigen::MatrixXd> vlu(t.V);
  if (!vlu.isInvertible()) {
    if (error) *error = "collocation: eigenvectors of inv(A) are not independent";
    return false;
  }
  t.Vinv = vlu.inverse();
  t.reconstruction_error = (t.V * t.Lambda * t.Vinv - Ainv).cwiseAbs().maxCoeff();
  if (!(t.reconstruction_error <= 1e-10 * std::max(1.0, Ainv.cwiseAbs().maxCoeff()))) {
    if (error) *error = "collocation: V Lambda inv(V) does not reproduce inv(A)";
    return false;
  }
  *out = std::move(t);
  return true;
}

bool single_newton_tableau(int S, SingleNewtonTableau* out, std::string* error) {
  SingleNewtonTableau t;
  t.S = S;
  t.E.setZero(S > 0 ? S : 0, S > 0 ? S : 0);
  t.Winv.resize(S > 0 ? S : 0, S > 0 ? S : 0);
  switch (S) {
    case 1:
      // Implicit midpoint: A = [1/2] has the single eigenvalue 1/2 already, so
      // A~ = A and the Single Newton scheme is the (reused) exact Newton matrix.
      t.tau = 0.5;
      t.Winv << 1.0;
      break;
    case 3:
      // Gauss S = 3 (order 6), stages ascending. Single Newton coefficients
      // published by Gonzalez-Pinto et al. (1995), the reference the seed paper
      // (Quirynen, Gros, Diehl 2015, Section 4.3) gives for the 3-stage Gauss
      // method; values as tabulated in the project's single-newton spec
      // (tests check that A~ has the single eigenvalue tau and is near A).
      t.tau = 0.202740066519113;
      t.E(1, 0) = 1.291180015430378;
      t.E(2, 0) = -1.430998974529736;
      t.E(2, 1) = 2.108070244672127;
      t.Winv << 1.000000000000000, 0.358037439038676, -0.031545235223924,  //
          -1.291180015430378, 0.537709213937389, 0.059994748344832,        //
          1.430998974529736, -1.595719036564529, 0.914248574982086;
      break;
    case 4:
      // Gauss S = 4 (order 8), stages ascending. Coefficients published by
      // Gonzalez-Pinto et al. (2001), the seed paper's reference for the
      // 4-stage Gauss method (Section 4.3); values as tabulated in the
      // project's single-newton spec.
      t.tau = 0.1561969968460128;
      t.E(1, 0) = 0.9627423789846739;
      t.E(2, 0) = -1.194428300588649;
      t.E(2, 1) = 1.918753137082504;
      t.E(3, 0) = 1.649572580382698;
      t.E(3, 1) = -2.628995768624925;
      t.E(3, 2) = 2.357166809194904;
      t.Winv << 1.000000000000000e+00, 6.677448107835342e-01, 1.416759981647328e-02,
          -6.505535658246753e-02,  //
          -9.627423789846739e-01, 3.571337723115894e-01, 2.017094296173482e-01,
          -2.664322715789577e-02,  //
          1.194428300588649e+00, -1.121179837511438e+00, 6.037202706082401e-01,
          1.783722705962468e-02,  //
          -1.649572580382698e+00, 1.527502238063574e+00, -1.814385214672611e+00,
          1.051177861607520e+00;
      break;
    default:
      if (error) {
        *error = "integrator.stages: SINGLE_NEWTON supports S = 1, 3, 4; got " + std::to_string(S);
      }
      return false;
  }
  t.gamma = 1.0 / t.tau;
  t.W = t.Winv.inverse();
  const Eigen::MatrixXd IE = Eigen::MatrixXd::Identity(S, S) - t.E;
  t.Atilde = t.tau * t.W * IE.inverse() * t.Winv;
  *out = std::move(t);
  return true;
}

double newton_contraction_rate(const Eigen::MatrixXd& A, const Eigen::MatrixXd& At,
                               std::complex<double> z) {
  const int S = static_cast<int>(A.rows());
  const Eigen::MatrixXcd I = Eigen::MatrixXcd::Identity(S, S);
  const Eigen::MatrixXcd Ac = A.cast<std::complex<double>>();
  const Eigen::MatrixXcd Atc = At.cast<std::complex<double>>();
  const Eigen::MatrixXcd Mt = I - z * Atc;
  const Eigen::MatrixXcd Mx = I - z * Ac;
  const Eigen::MatrixXcd it = I - Mt.partialPivLu().solve(Mx);
  Eigen::ComplexEigenSolver<Eigen::MatrixXcd> es(it);
  return es.eigenvalues().cwiseAbs().maxCoeff();
}

}  // namespace liftmpc
