#include "shooting_memory.hpp"

#include <stdexcept>
#include <string>
#include <algorithm>
#include <utility>

namespace liftmpc::rti {

using Eigen::MatrixXd;
using Eigen::VectorXd;

void ShootingMemory::setup(const OcpDefinition& def, const OcpLayout& layout, const Model& model,
                           const Integrator& integ, const StageCost& cost) {
  model_ = &model;
  N_ = layout.N;
  nx_ = layout.nx;
  nu_ = layout.nu;
  np_ = layout.np;
  const int N = N_, nx = nx_, nu = nu_, nw = nx + nu;
  Pstage.resize(np_, N + 1);
  const std::vector<double>& p0 = model.parameters();
  for (int k = 0; k <= N; ++k)
    for (int i = 0; i < np_; ++i) Pstage(i, k) = p0[i];
  X.setZero(nx, N + 1);
  U.setZero(nu, N);
  if (!def.u_init.empty())
    for (int k = 0; k < N; ++k)
      for (int i = 0; i < nu; ++i) U(i, k) = def.u_init[i];
  if (!def.x_init.empty()) {
    for (int k = 0; k <= N; ++k)
      for (int i = 0; i < nx; ++i) X(i, k) = def.x_init[i];
    have_trajectory = true;
  }
  mems.clear();
  mems.reserve(N);
  for (int k = 0; k < N; ++k) mems.push_back(integ.make_memory());
  dphi.assign(N, MatrixXd::Zero(nx, nw));
  phi.setZero(nx, N);
  d.setZero(nx, N);
  Q.assign(N, MatrixXd::Zero(nw, nw));
  q.setZero(nw, N);
  QN.setZero(nx, nx);
  qN.setZero(nx);
  stage_value.setZero(N + 1);
  dX.setZero(nx, N + 1);
  dU.setZero(nu, N);
  nonlinear_ = cost.nonlinear(false);
  nonlinear_N_ = cost.nonlinear(true);
  // Linear least squares: the Gauss-Newton Hessians are constant, computed once here.
  LinearizationWorker w;
  w.cost = cost.make_scratch(false);
  w.cost_N = cost.make_scratch(true);
  VectorXd zx = VectorXd::Zero(nx), zu = VectorXd::Zero(nu), qtmp(nw), qtmpN(nx);
  if (!nonlinear_) {
    cost.evaluate(0, zx.data(), zu.data(), Pstage.col(0).data(), true, true, w.cost, Q[0], qtmp);
    for (int k = 1; k < N; ++k) Q[k] = Q[0];
  }
  if (!nonlinear_N_) cost.evaluate(N, zx.data(), zu.data(), Pstage.col(N).data(), true, true, w.cost_N, QN, qtmpN);
}

LinearizationWorker ShootingMemory::make_worker(const Integrator& proto, const StageCost& cost) const {
  LinearizationWorker w;
  std::string err;
  w.integrator = Integrator::create(proto.model(), proto.settings(), proto.Ts(), &err);
  if (!w.integrator) throw std::runtime_error("integrator for a preparation thread: " + err);
  w.cost = cost.make_scratch(false);
  w.cost_N = cost.make_scratch(true);
  w.Qdummy.setZero(nx_ + nu_, nx_ + nu_);
  w.qdummy.setZero(nx_ + nu_);
  return w;
}

void ShootingMemory::initialize(const double* x0) {
  for (int k = 0; k <= N_; ++k) X.col(k) = Eigen::Map<const VectorXd>(x0, nx_);
  for (auto& m : mems) m.initialized = false;
  pending_lift = false;
  have_trajectory = true;
}

void ShootingMemory::shift() {
  const int N = N_;
  ++shifts;
  for (int k = 0; k < N; ++k) X.col(k) = X.col(k + 1);
  for (int k = 0; k + 1 < N; ++k) U.col(k) = U.col(k + 1);
  // Rotate the lifted memories (swaps: no allocation); the last interval
  // keeps a copy of its previous memory as the guess for the new one.
  for (int k = 0; k + 1 < N; ++k) std::swap(mems[k], mems[k + 1]);
  if (N >= 2) {
    mems[N - 1].K = mems[N - 2].K;
    mems[N - 1].Kw = mems[N - 2].Kw;
    mems[N - 1].initialized = mems[N - 2].initialized;
  }
}

void ShootingMemory::apply_pending_lift(const Integrator& integ) {
  if (!pending_lift) return;
  for (int k = 0; k < N_; ++k) integ.lift(mems[k], dX.col(k).data(), dU.col(k).data());
  pending_lift = false;
}

void ShootingMemory::shift_and_defer_lift(bool do_shift) {
  if (do_shift) shift();
  if (pending_lift) {
    deferred_lift_ = do_shift ? 2 : 1;
    pending_lift = false;
  }
}

void ShootingMemory::lift_deferred(const Integrator& integ, int k) {
  // After a shift memory k is the old memory k + 1 (the last one a copy of the
  // old last): the step of that old interval lifts it.
  const int j = deferred_lift_ == 2 ? std::min(k + 1, N_ - 1) : k;
  integ.lift(mems[k], dX.col(j).data(), dU.col(j).data());
}

void ShootingMemory::apply_deferred_lift(const Integrator& integ) {
  if (deferred_lift_ == 0) return;
  for (int k = 0; k < N_; ++k) lift_deferred(integ, k);
  deferred_lift_ = 0;
}

int ShootingMemory::linearize(int k0, int k1, const StageCost& cost, LinearizationWorker& w, const char** message) {
  const int kend = k1 < N_ ? k1 : N_;
  for (int k = k0; k < kend; ++k) {
    if (deferred_lift_ != 0) lift_deferred(*w.integrator, k);
    IntegratorResult r = w.integrator->integrate(X.col(k).data(), U.col(k).data(), Pstage.col(k).data(), mems[k],
                                                 phi.col(k).data(), dphi[k].data());
    if (!r.ok()) {
      // The rest of this range is still lifted (every interval exactly once).
      if (deferred_lift_ != 0)
        for (int j = k + 1; j < kend; ++j) lift_deferred(*w.integrator, j);
      *message = r.message;
      return k;
    }
    stage_value(k) = cost.evaluate(k, X.col(k).data(), U.col(k).data(), Pstage.col(k).data(), true, false, w.cost,
                                   Q[k], q.col(k));
  }
  if (k1 > N_)
    stage_value(N_) = cost.evaluate(N_, X.col(N_).data(), U.col(N_ - 1).data(), Pstage.col(N_).data(), true, false,
                                    w.cost_N, QN, qN);
  return -1;
}

double ShootingMemory::finish_linearization() {
  d = phi - X.rightCols(N_);
  double total = 0;
  for (int k = 0; k <= N_; ++k) total += stage_value(k);
  return total;
}

double ShootingMemory::evaluate_cost(const StageCost& cost, LinearizationWorker& w) {
  double total = 0;
  for (int k = 0; k < N_; ++k)
    total += cost.evaluate(k, X.col(k).data(), U.col(k).data(), Pstage.col(k).data(), false, false, w.cost, w.Qdummy,
                           w.qdummy);
  total += cost.evaluate(N_, X.col(N_).data(), U.col(N_ - 1).data(), Pstage.col(N_).data(), false, false, w.cost_N,
                         w.Qdummy.topLeftCorner(nx_, nx_), w.qdummy.head(nx_));
  return total;
}

}  // namespace liftmpc::rti
