// The multiple-shooting memory of one OCP (paper eq. 2): the iterate (X, U),
// the per-stage parameters, the lifted integrator memories, and what the
// preparation phase produces from them: the linearized dynamics
// dx_{k+1} = A_k dx_k + B_k du_k + d_k and the Gauss-Newton stage cost
// 0.5 [dx;du]' Q_k [dx;du] + q_k' [dx;du] (terminal QN, qN). Also the step
// (dX, dU) of the last feedback, for the lifting update (eq. 11).
//
// Every interval's linearization is independent of the others: linearize()
// takes a range [k0, k1) and the caller's integrator and cost scratch, so that
// the preparation can run over several threads (prep_pool.hpp). The total cost
// is summed in stage order afterwards, so the result does not depend on how
// the intervals were split.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "liftmpc/integrator.hpp"
#include "ocp_layout.hpp"
#include "stage_cost.hpp"

namespace liftmpc::rti {

/// What one thread needs to linearize intervals: its own integrator workspace and cost scratch.
struct LinearizationWorker {
  std::unique_ptr<Integrator> integrator;
  StageCost::Scratch cost, cost_N;
  Eigen::MatrixXd Qdummy;
  Eigen::VectorXd qdummy;
};

class ShootingMemory {
 public:
  void setup(const OcpDefinition& def, const OcpLayout& layout, const Model& model, const Integrator& integ,
             const StageCost& cost);

  // Iterate and per-stage data.
  Eigen::MatrixXd X, U, Pstage;  ///< nx x (N+1), nu x N, np x (N+1)
  std::vector<IntervalMemory> mems;
  // Linearization (written by the preparation).
  std::vector<Eigen::MatrixXd> dphi;  ///< nx x nw per interval: [A_k B_k]
  Eigen::MatrixXd phi;                ///< nx x N
  Eigen::MatrixXd d;                  ///< nx x N: phi_k - x_{k+1}
  std::vector<Eigen::MatrixXd> Q;     ///< nw x nw per stage 0..N-1
  Eigen::MatrixXd q;                  ///< nw x N
  Eigen::MatrixXd QN;                 ///< nx x nx
  Eigen::VectorXd qN;
  Eigen::VectorXd stage_value;        ///< N + 1: 0.5 |r_k|_W^2 per stage
  // Step of the last feedback.
  Eigen::MatrixXd dX;  ///< nx x (N+1)
  Eigen::MatrixXd dU;  ///< nu x N
  bool pending_lift = false;
  bool have_trajectory = false;
  /// Incremented by every shift() (a QP path's warm start follows the shift).
  long shifts = 0;

  /// true when every Q[k] (k < N) is the same matrix (a linear least-squares stage cost:
  /// computed once at setup, never rewritten); a QP path may then read Q[0] for every stage.
  bool constant_stage_hessians() const { return !nonlinear_; }
  int N() const { return N_; }
  int nx() const { return nx_; }
  int nu() const { return nu_; }

  /// X = x0 everywhere, fresh lifted variables.
  void initialize(const double* x0);
  /// Move the trajectory and the lifted memories one interval forward (no allocation).
  void shift();
  /// The lifting update (eq. 11) with the last step, if one is pending.
  void apply_pending_lift(const Integrator& integ);
  /// The RTI preparation's order: shift() if asked, and the pending lifting update
  /// deferred into linearize(), which lifts each interval right before integrating it
  /// (its K^w is then read once, from cache, instead of in a separate pass over every
  /// interval). Bit for bit the results of apply_pending_lift() followed by shift():
  /// after a shift interval k takes the step of k + 1 (the last interval: its own).
  /// The deferred lift must be consumed by linearize() over every interval, then
  /// end_deferred_lift(); apply_deferred_lift() lifts whatever was not (no linearize).
  void shift_and_defer_lift(bool shift);
  void apply_deferred_lift(const Integrator& integ);
  void end_deferred_lift() { deferred_lift_ = 0; }
  /// Integrate and linearize intervals [k0, k1) (k1 <= N) and their stage costs; the
  /// terminal cost too when k1 == N + 1. Returns -1, or the first failing interval
  /// with *message set (static string).
  int linearize(int k0, int k1, const StageCost& cost, LinearizationWorker& w, const char** message);
  /// After linearize() over all stages: the defects d and the total cost.
  double finish_linearization();
  /// Only the cost at the current iterate (no integrator call), serially.
  double evaluate_cost(const StageCost& cost, LinearizationWorker& w);

  LinearizationWorker make_worker(const Integrator& proto_settings_owner, const StageCost& cost) const;

 private:
  int N_ = 0, nx_ = 0, nu_ = 0, np_ = 0;
  const Model* model_ = nullptr;
  bool nonlinear_ = false, nonlinear_N_ = false;
  int deferred_lift_ = 0;  ///< 0 none, 1 deferred (interval k: step k), 2 deferred after a shift (step k + 1)
  void lift_deferred(const Integrator& integ, int k);
};

}  // namespace liftmpc::rti
