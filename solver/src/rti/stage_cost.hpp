// The least-squares stage cost of an OCP (paper eq. 2): one assembly of the
// residual r_k = y_k - yref_k, its Jacobian J_k, the Gauss-Newton Hessian
// J_k' W J_k and the gradient J_k' W r_k, used both by the solver's
// preparation and by the verification access OcpSolver::stage_terms().
//
//   stage k < N:  y_k = [Vx x_k + Vu u_k ; h_sel(x_k, u_k, p_k)]   (ny rows)
//   terminal:     y_N = [VxN x_N ; hN_sel(x_N, u_{N-1}, p_N)]       (ny_N rows)
//
// The references (Yref, yrefN) live here too: they are per-stage cost data.
// Thread safety: evaluate() is const; each thread passes its own Scratch.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "liftmpc/model.hpp"
#include "liftmpc/types.hpp"

namespace liftmpc::rti {

class StageCost {
 public:
  /// Per-caller workspace (the model's output Jacobians and the residual).
  struct Scratch {
    std::unique_ptr<ModelWorkspace> model_ws;
    Eigen::VectorXd h;   ///< model outputs
    Eigen::MatrixXd hj;  ///< model output Jacobian, ny_model x nw
    Eigen::VectorXd r;   ///< residual (ny or ny_N)
    Eigen::MatrixXd J;   ///< residual Jacobian (ny x nw or ny_N x nx)
    Eigen::VectorXd Wr;  ///< W r
    Eigen::MatrixXd WJ;  ///< W J
  };

  /// Sizes everything from the cost definition (validated before: check_ocp()).
  void setup(const CostDefinition& c, const Model& model, int N);
  Scratch make_scratch(bool terminal) const;

  int ny() const { return ny_; }
  int ny_N() const { return nyN_; }
  /// true when the stage (or terminal) Hessian depends on the iterate.
  bool nonlinear(bool terminal) const { return terminal ? !outN_sel_.empty() : !out_sel_.empty(); }
  const Eigen::MatrixXd& W(bool terminal) const { return terminal ? WN_ : W_; }

  /// Residual and Jacobian of stage k (k = N: terminal; u is then u_{N-1}, only for the
  /// model outputs) into s.r, s.J. Returns 0.5 r' W r; with `derivatives` also
  /// q = J' W r (nw or nx) and, when the cost is nonlinear (or `force_hessian`), Q = J' W J.
  double evaluate(int k, const double* x, const double* u, const double* p, bool derivatives, bool force_hessian,
                  Scratch& s, Eigen::Ref<Eigen::MatrixXd> Q, Eigen::Ref<Eigen::VectorXd> q) const;

  /// References: Yref (ny x N), yrefN (ny_N).
  Eigen::MatrixXd& Yref() { return Yref_; }
  Eigen::VectorXd& yrefN() { return yrefN_; }
  const Eigen::MatrixXd& Yref() const { return Yref_; }
  const Eigen::VectorXd& yrefN() const { return yrefN_; }

 private:
  const Model* model_ = nullptr;
  int nx_ = 0, nu_ = 0, N_ = 0;
  int ny_ = 0, nyN_ = 0, ny_lin_ = 0, nyN_lin_ = 0;
  Eigen::MatrixXd Vx_, Vu_, W_, VxN_, WN_;
  std::vector<int> out_sel_, outN_sel_;
  Eigen::MatrixXd Yref_;
  Eigen::VectorXd yrefN_;
};

/// Row-major OcpDefinition matrix to Eigen.
Eigen::MatrixXd to_eigen(const Matrix& m);

}  // namespace liftmpc::rti
