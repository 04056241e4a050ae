// The closed loop of liftmpc-client: an OCP solved by liftmpc-service over DDS, the
// plant (the same model, optionally other parameters) simulated here by the solver's
// Simulator (a finer STANDARD collocation integrator). Without --ocp FILE it runs the
// delta-robot benchmark with its four targets; with it, any definition file.
#pragma once

#include <string>

#include <spdlog/spdlog.h>

#include "liftmpc/client.hpp"

namespace liftmpc::cli {

struct ClosedLoopOptions {
  std::string ocp_file;           ///< --ocp FILE.json (empty: the delta-robot benchmark)
  std::string ocp_id;             ///< --id (empty: the file's id, or delta_robot_closed_loop)
  std::string x0_text;            ///< --x0 v1,v2,... (file mode; default: the file's x_init)
  std::string plant_params_text;  ///< --plant-params p1,p2,... (file mode; default: the file's)
  std::string scenario_file;      ///< --scenario FILE.json (file mode): time-stamped targets (scenario.hpp)
  std::string set_text;           ///< --set NAME=V,... (file mode): targets from t = 0
  std::string params_file;        ///< --params FIT.json (file mode): the OCP's physical parameters
  bool duration_given = false;    ///< --duration given (else a scenario's duration wins)
  IntegratorScheme scheme = IntegratorScheme::SINGLE_NEWTON;  ///< the OCP's integrator (benchmark only)
  int stages = 4;                 ///< S of the OCP's integrator (benchmark only)
  int steps = 1;                  ///< N_s of the OCP's integrator (benchmark only)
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
  spdlog::logger* log = nullptr;  ///< errors and warnings (log_line.hpp); must be set
};

/// Runs the loop; prints progress and the summary to stdout. Returns the exit code:
/// 0 success, 1 the service rejected / failed / timed out, 2 bad options or I/O.
int run_closed_loop(client::Client& client, const ClosedLoopOptions& opt);

}  // namespace liftmpc::cli
