#include "stage_cost.hpp"

#include <algorithm>

namespace liftmpc::rti {

using Eigen::MatrixXd;
using Eigen::VectorXd;

MatrixXd to_eigen(const Matrix& m) {
  MatrixXd e(m.rows, m.cols);
  for (int r = 0; r < m.rows; ++r)
    for (int c = 0; c < m.cols; ++c) e(r, c) = m(r, c);
  return e;
}

void StageCost::setup(const CostDefinition& c, const Model& model, int N) {
  model_ = &model;
  nx_ = model.nx();
  nu_ = model.nu();
  N_ = N;
  const ModelInfo& info = model.info();
  ny_lin_ = c.Vx.empty() ? (c.Vu.empty() ? 0 : c.Vu.rows) : c.Vx.rows;
  Vx_ = c.Vx.empty() ? MatrixXd::Zero(ny_lin_, nx_) : to_eigen(c.Vx);
  Vu_ = c.Vu.empty() ? MatrixXd::Zero(ny_lin_, nu_) : to_eigen(c.Vu);
  out_sel_.clear();
  for (const auto& name : c.outputs) out_sel_.push_back(info.output_index(name));
  ny_ = ny_lin_ + static_cast<int>(out_sel_.size());
  W_ = to_eigen(c.W);
  nyN_lin_ = c.Vx_N.empty() ? 0 : c.Vx_N.rows;
  VxN_ = c.Vx_N.empty() ? MatrixXd::Zero(0, nx_) : to_eigen(c.Vx_N);
  outN_sel_.clear();
  for (const auto& name : c.outputs_N) outN_sel_.push_back(info.output_index(name));
  nyN_ = nyN_lin_ + static_cast<int>(outN_sel_.size());
  WN_ = c.W_N.empty() ? MatrixXd::Zero(nyN_, nyN_) : to_eigen(c.W_N);

  Yref_.setZero(ny_, N);
  if (static_cast<int>(c.yref.size()) == ny_) {
    for (int k = 0; k < N; ++k)
      for (int i = 0; i < ny_; ++i) Yref_(i, k) = c.yref[i];
  } else if (static_cast<int>(c.yref.size()) == N * ny_) {
    for (int k = 0; k < N; ++k)
      for (int i = 0; i < ny_; ++i) Yref_(i, k) = c.yref[k * ny_ + i];
  }
  yrefN_.setZero(nyN_);
  if (static_cast<int>(c.yref_N.size()) == nyN_)
    for (int i = 0; i < nyN_; ++i) yrefN_(i) = c.yref_N[i];
}

StageCost::Scratch StageCost::make_scratch(bool terminal) const {
  Scratch s;
  const int nw = nx_ + nu_;
  const int nym = std::max(1, model_->ny());
  s.model_ws = model_->make_workspace();
  s.h.setZero(nym);
  s.hj.setZero(nym, nw);
  const int rows = terminal ? nyN_ : ny_;
  s.r.setZero(rows);
  s.Wr.setZero(rows);
  if (terminal) {
    s.J.setZero(nyN_, nx_);
    s.J.topRows(nyN_lin_) = VxN_;
    s.WJ.setZero(nyN_, nx_);
  } else {
    s.J.setZero(ny_, nw);
    s.J.leftCols(nx_).topRows(ny_lin_) = Vx_;
    s.J.rightCols(nu_).topRows(ny_lin_) = Vu_;
    s.WJ.setZero(ny_, nw);
  }
  return s;
}

double StageCost::evaluate(int k, const double* xp, const double* up, const double* p, bool derivatives,
                           bool force_hessian, Scratch& s, Eigen::Ref<MatrixXd> Q, Eigen::Ref<VectorXd> q) const {
  const bool terminal = k == N_;
  Eigen::Map<const VectorXd> x(xp, nx_);
  Eigen::Map<const VectorXd> u(up, nu_);
  const std::vector<int>& sel = terminal ? outN_sel_ : out_sel_;
  const int lin = terminal ? nyN_lin_ : ny_lin_;
  if (terminal) {
    s.r.head(lin).noalias() = VxN_ * x;
  } else {
    s.r.head(lin).noalias() = Vx_ * x;
    s.r.head(lin).noalias() += Vu_ * u;
  }
  if (!sel.empty()) {
    model_->outputs_jacobian(xp, up, p, s.h.data(), s.hj.data(), *s.model_ws);
    for (std::size_t j = 0; j < sel.size(); ++j) {
      s.r(lin + static_cast<int>(j)) = s.h(sel[j]);
      if (terminal)
        s.J.row(lin + static_cast<int>(j)) = s.hj.row(sel[j]).head(nx_);
      else
        s.J.row(lin + static_cast<int>(j)) = s.hj.row(sel[j]);
    }
  }
  if (terminal)
    s.r -= yrefN_;
  else
    s.r -= Yref_.col(k);
  const MatrixXd& W = terminal ? WN_ : W_;
  s.Wr.noalias() = W * s.r;
  const double value = 0.5 * s.r.dot(s.Wr);
  if (derivatives) {
    q.noalias() = s.J.transpose() * s.Wr;
    if (!sel.empty() || force_hessian) {
      s.WJ.noalias() = W * s.J;
      Q.noalias() = s.J.transpose() * s.WJ;
    }
  }
  return value;
}

}  // namespace liftmpc::rti
