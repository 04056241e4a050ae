// Gauss-Legendre collocation tableaus and the linear-algebra transformations
// behind the Simplified and Single Newton schemes (seed paper, Sections 2.3,
// 4.2 and 4.3).
//
// Everything here is computed once at setup (allocates); the integrators keep
// the results. All functions are pure and thread-safe.
#pragma once

#include <Eigen/Core>
#include <complex>
#include <string>
#include <vector>

namespace liftmpc {

/// Butcher tableau of the S-stage Gauss-Legendre collocation method on [0, 1].
/// Nodes are ascending (c_1 < ... < c_S), A_ij = int_0^{c_i} L_j(t) dt and
/// b_j = int_0^1 L_j(t) dt with L_j the Lagrange polynomials of the nodes.
struct CollocationTableau {
  int S = 0;
  Eigen::VectorXd c;  ///< S nodes, ascending, in (0, 1)
  Eigen::VectorXd b;  ///< S weights
  Eigen::MatrixXd A;  ///< S x S coefficient matrix
};

/// Gauss-Legendre tableau for S = 1..4 (any S >= 1 works numerically; the
/// integrators accept 1..4). Nodes: Legendre roots by Newton's method, shifted
/// to [0, 1]; A and b: the Lagrange integrals, evaluated exactly by S-point
/// Gauss quadrature (L_j has degree S-1). Returns false and sets *error for S < 1.
bool gauss_legendre_tableau(int S, CollocationTableau* out, std::string* error = nullptr);

/// Real block-diagonal eigen-decomposition inv(A) = V Lambda inv(V), with
/// Lambda made of 1x1 blocks [gamma] (real eigenvalues, first) and 2x2 blocks
/// [[alpha, -beta], [beta, alpha]] (complex pairs alpha +- i beta, beta > 0).
/// With this block the 2n-dimensional real system of a pair (eq. 18),
/// [[aH + J, -bH], [bH, aH + J]] [y_i; y_{i+1}] = [r_i; r_{i+1}], is the complex
/// n-dimensional system ((a + i b) H + J)(y_i + i y_{i+1}) = r_i + i r_{i+1}.
struct SimplifiedNewtonTransform {
  struct Block {
    bool complex = false;
    int index = 0;       ///< first position in Lambda
    double alpha = 0.0;  ///< real eigenvalue (gamma) or real part
    double beta = 0.0;   ///< imaginary part (> 0) of a pair; 0 for a real eigenvalue
  };
  std::vector<Block> blocks;
  Eigen::MatrixXd V;       ///< S x S
  Eigen::MatrixXd Vinv;    ///< S x S
  Eigen::MatrixXd Lambda;  ///< S x S real block diagonal
  double reconstruction_error = 0.0;  ///< max |V Lambda Vinv - inv(A)|
};

/// Computes the transform of inv(A) (at setup). Returns false with *error if A
/// is singular or the decomposition does not reproduce inv(A) to 1e-10.
bool simplified_newton_transform(const Eigen::MatrixXd& A, SimplifiedNewtonTransform* out,
                                 std::string* error = nullptr);

/// Single Newton approximation A~ of the Gauss matrix A (eq. 19-20):
/// inv(A~) = gamma W (I - E) inv(W), E strictly lower triangular, so that
/// A~ has the single eigenvalue tau = 1/gamma.
struct SingleNewtonTableau {
  int S = 0;
  double tau = 0.0;    ///< single eigenvalue of A~
  double gamma = 0.0;  ///< 1 / tau
  Eigen::MatrixXd E;      ///< S x S strictly lower triangular
  Eigen::MatrixXd W;      ///< S x S
  Eigen::MatrixXd Winv;   ///< S x S
  Eigen::MatrixXd Atilde; ///< tau W inv(I - E) inv(W)
};

/// The published coefficients for S = 3 and S = 4 (Gonzalez-Pinto, Montijano,
/// Perez-Rodriguez 1995 and Gonzalez-Pinto, Perez-Rodriguez, Montijano 2001),
/// for the Gauss stages in ascending order; S = 1 is exact (A~ = A = 1/2).
/// Returns false and sets *error for S = 2 and S outside 1..4.
bool single_newton_tableau(int S, SingleNewtonTableau* out, std::string* error = nullptr);

/// Spectral radius of I - inv(I - z At) (I - z A): the contraction of the
/// Newton-type iteration with matrix At on y' = lambda y, z = h lambda.
double newton_contraction_rate(const Eigen::MatrixXd& A, const Eigen::MatrixXd& At,
                               std::complex<double> z);

}  // namespace liftmpc
