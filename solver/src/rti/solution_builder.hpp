// The solver's answer: sizing an RtiSolution once (OcpSolver::make_solution())
// and filling it from the iterate without allocation afterwards.
#pragma once

#include <Eigen/Core>
#include <string>

#include "liftmpc/types.hpp"

namespace liftmpc::rti {

/// Capacity reserved for RtiSolution::message (messages longer than this allocate).
inline constexpr std::size_t kMessageCapacity = 256;

/// A solution with every buffer sized (u0, U, X) or reserved (ocp_id, message).
RtiSolution make_solution(const std::string& ocp_id, int N, int nx, int nu);

/// u0, U, X from the iterate (resize() is a no-op on a solution from make_solution()).
void fill_trajectory(const Eigen::MatrixXd& X, const Eigen::MatrixXd& U, RtiSolution& out);

/// status and message together (no stale message survives).
void set_status(RtiSolution& out, SolveStatus s, const char* prefix, const std::string& detail);

}  // namespace liftmpc::rti
