#include "liftmpc/fit/collocation.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>

namespace liftmpc::fit {

bool gauss_legendre_tableau(int S, GaussLegendreTableau* out, std::string* error) {
  if (S < 1 || S > 8) {
    if (error) *error = "stages: must be 1..8, got " + std::to_string(S);
    return false;
  }
  // Golub-Welsch: the Jacobi matrix of the Legendre polynomials has zero diagonal
  // and off-diagonal k / sqrt(4 k^2 - 1); its eigenvalues are the roots on [-1, 1].
  Eigen::MatrixXd T = Eigen::MatrixXd::Zero(S, S);
  for (int k = 1; k < S; ++k) {
    const double beta = k / std::sqrt(4.0 * k * k - 1.0);
    T(k, k - 1) = T(k - 1, k) = beta;
  }
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(T);
  Eigen::VectorXd c = (es.eigenvalues().array() + 1.0) * 0.5;  // ascending
  // V(q, j) = c_j^q; A V^T = R with R(i, q) = c_i^(q+1) / (q+1); V b = 1/(q+1).
  Eigen::MatrixXd V(S, S), R(S, S);
  Eigen::VectorXd rb(S);
  for (int q = 0; q < S; ++q) {
    rb(q) = 1.0 / (q + 1);
    for (int j = 0; j < S; ++j) {
      V(q, j) = std::pow(c(j), q);
      R(j, q) = std::pow(c(j), q + 1) / (q + 1);
    }
  }
  Eigen::FullPivLU<Eigen::MatrixXd> lu(V);
  out->S = S;
  out->c = c;
  out->b = lu.solve(rb);
  // A = R V^{-T}  <=>  V A^T = R^T
  out->A = lu.solve(R.transpose()).transpose();
  return true;
}

}  // namespace liftmpc::fit
