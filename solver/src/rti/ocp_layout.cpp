#include "ocp_layout.hpp"

#include <limits>

#include "liftmpc/ocp_validate.hpp"
#include "stage_cost.hpp"

namespace liftmpc::rti {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
double clean_bound(double v) {
  if (v >= kNoBound) return kInf;
  if (v <= -kNoBound) return -kInf;
  return v;
}
}  // namespace

void OcpLayout::setup(const OcpDefinition& def, int nx_, int nu_, int np_) {
  N = def.N;
  nx = nx_;
  nu = nu_;
  np = np_;
  nw = nx + nu;
  options = def.options;
  const ConstraintsDefinition& cons = def.constraints;
  lbu.setConstant(nu, -kInf);
  ubu.setConstant(nu, kInf);
  for (std::size_t j = 0; j < cons.u.idx.size(); ++j) {
    lbu(cons.u.idx[j]) = clean_bound(cons.u.lower[j]);
    ubu(cons.u.idx[j]) = clean_bound(cons.u.upper[j]);
  }
  const int nd_ = cons.D.empty() ? 0 : cons.D.rows;
  Dx.setZero(nd_, nx);
  Du.setZero(nd_, nu);
  if (nd_ > 0) {
    const Eigen::MatrixXd D = to_eigen(cons.D);
    Dx = D.leftCols(nx);
    Du = D.rightCols(nu);
  }
  rows.clear();
  stage_row_begin.assign(N + 2, 0);
  for (int k = 0; k < N; ++k) {
    stage_row_begin[k] = static_cast<int>(rows.size());
    if (k >= 1)
      for (std::size_t j = 0; j < cons.x.idx.size(); ++j)
        rows.push_back({k, cons.x.idx[j], false, clean_bound(cons.x.lower[j]), clean_bound(cons.x.upper[j])});
    for (int r = 0; r < nd_; ++r)
      rows.push_back({k, r, true, clean_bound(cons.lower_D[r]), clean_bound(cons.upper_D[r])});
  }
  stage_row_begin[N] = static_cast<int>(rows.size());
  for (std::size_t j = 0; j < cons.x_N.idx.size(); ++j)
    rows.push_back({N, cons.x_N.idx[j], false, clean_bound(cons.x_N.lower[j]), clean_bound(cons.x_N.upper[j])});
  stage_row_begin[N + 1] = static_cast<int>(rows.size());
}

}  // namespace liftmpc::rti
