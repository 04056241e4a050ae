// The delta-robot closed loop of the benchmark (shared by tests, benchmarks and
// the CLI's in-process mode): the plant is simulated separately and more
// accurately than the controller's model, the controller is an OcpSolver.
#pragma once

#include <array>
#include <functional>
#include <string>
#include <vector>

#include "liftmpc/ocp_solver.hpp"
#include "liftmpc/simulator.hpp"
#include "liftmpc/types.hpp"

namespace liftmpc {

struct ClosedLoopOptions {
  int samples_per_target = 50;  ///< 1 s per target at Ts = 0.02
  SimulatorSettings plant;      ///< the plant's (finer) integrator
  ExecutionOptions exec;        ///< the controller's QP path and preparation threads
};

struct ClosedLoopRecord {
  double t = 0;                   ///< time of the sample [s]
  std::vector<double> x;          ///< plant state at t (nx)
  std::vector<double> u;          ///< control applied on [t, t + Ts) (nu)
  std::array<double, 3> p_ref{};  ///< the reference in force
  SolveStatus status = SolveStatus::SUCCESS;
  SolveStatistics stats;          ///< of the controller's answer at t
  /// CPU time of the calling thread in the controller for this sample: the
  /// previous sample's prepare() plus this feedback() (with the estimate's
  /// checks), in us. Unlike the wall-clock statistics it leaves out the time the
  /// thread was preempted, so benchmarks on a shared machine stay comparable;
  /// with ExecutionOptions::threads > 1 it misses the pool's threads. 0 for
  /// the first sample (its preparation is the set-up's).
  double cpu_us = 0;
};

/// Runs `def` (a delta-robot OCP such as problems::delta_robot) through the
/// benchmark's targets from the equilibrium. Each estimate carries p_ref as the
/// online parameter and as the reference of the position rows. `on_sample`
/// (optional) sees every record as it is made. Returns an empty vector and sets
/// *error on failure to set up.
std::vector<ClosedLoopRecord> run_delta_robot_closed_loop(
    const OcpDefinition& def, const ClosedLoopOptions& options, std::string* error,
    const std::function<void(const ClosedLoopRecord&)>& on_sample = {});

/// The estimate for delta-robot OCP `def` at state x with reference p_ref
/// (parameters with p_ref, yref / yref_N with p_ref in the position rows).
StateEstimate delta_robot_estimate(const OcpDefinition& def, const std::vector<double>& x,
                                   const std::array<double, 3>& p_ref, uint64_t sequence);

}  // namespace liftmpc
