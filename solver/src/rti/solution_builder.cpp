#include "solution_builder.hpp"

#include <algorithm>

namespace liftmpc::rti {

RtiSolution make_solution(const std::string& ocp_id, int N, int nx, int nu) {
  RtiSolution s;
  s.ocp_id.reserve(std::max<std::size_t>(ocp_id.size(), 64));
  s.ocp_id = ocp_id;
  s.message.reserve(kMessageCapacity);
  s.u0.assign(static_cast<std::size_t>(nu), 0.0);
  s.U.assign(static_cast<std::size_t>(N) * nu, 0.0);
  s.X.assign(static_cast<std::size_t>(N + 1) * nx, 0.0);
  return s;
}

void fill_trajectory(const Eigen::MatrixXd& X, const Eigen::MatrixXd& U, RtiSolution& out) {
  const auto nu = static_cast<std::size_t>(U.rows());
  out.u0.resize(nu);
  out.U.resize(static_cast<std::size_t>(U.size()));
  out.X.resize(static_cast<std::size_t>(X.size()));
  for (std::size_t i = 0; i < nu; ++i) out.u0[i] = U(static_cast<Eigen::Index>(i), 0);
  std::copy(U.data(), U.data() + U.size(), out.U.begin());
  std::copy(X.data(), X.data() + X.size(), out.X.begin());
}

void set_status(RtiSolution& out, SolveStatus s, const char* prefix, const std::string& detail) {
  out.status = s;
  out.message.clear();
  if (s == SolveStatus::SUCCESS && detail.empty()) return;
  out.message += prefix;
  out.message += detail;
}

}  // namespace liftmpc::rti
