// The closed-loop demo of liftmpc-client: the delta-robot benchmark OCP solved by
// liftmpc-service over DDS, the plant simulated here by a more accurate integrator.
#pragma once

#include <string>

#include "liftmpc/client.hpp"

namespace liftmpc::cli {

struct ClosedLoopOptions {
  std::string ocp_id = "delta_robot_closed_loop";
  IntegratorScheme scheme = IntegratorScheme::SINGLE_NEWTON;  ///< the OCP's integrator
  int stages = 4;                 ///< S of the OCP's integrator
  int steps = 1;                  ///< N_s of the OCP's integrator
  int plant_stages = 4;           ///< plant: STANDARD Gauss-Legendre, S
  int plant_steps = 4;            ///< plant: N_s
  int plant_newton = 10;          ///< plant: L Newton iterations
  double duration = 4.0;          ///< [s]: 4 targets of 1 s each = 200 samples
  double target_duration = 1.0;   ///< [s] per target
  std::string out_dir = "out";    ///< closed_loop.csv, closed_loop.png, closed_loop.gp
  bool plot = true;               ///< run gnuplot
  bool realtime = false;          ///< pace the loop at Ts (otherwise as fast as the service answers)
  int timeout_ms = 5000;          ///< per define / solve
  int progress_every = 25;        ///< samples between progress lines (0 = per target only)
  bool keep_ocp = false;          ///< do not remove the OCP at the end
};

/// Runs the loop; prints progress and the summary to stdout. Returns the exit code:
/// 0 success, 1 the service rejected / failed / timed out, 2 bad options or I/O.
int run_closed_loop(client::Client& client, const ClosedLoopOptions& opt);

}  // namespace liftmpc::cli
