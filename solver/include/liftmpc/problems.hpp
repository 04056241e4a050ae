// The benchmark problems of the README (shared/spec/benchmarks.md) as OCP
// definitions, for tests, benchmarks, the demo and the fit tool.
#pragma once

#include <array>
#include <vector>

#include "liftmpc/types.hpp"

namespace liftmpc::problems {

/// Delta robot point-to-point OCP (N = 20, Ts = 0.02, weights and bounds of the spec),
/// with p_ref as the reference of the position rows and as the online parameter.
OcpDefinition delta_robot(IntegratorScheme scheme, int stages, int steps,
                          const std::array<double, 3>& p_ref = {0.0, 0.0, -0.565685424949238});

/// The delta robot's equilibrium state at theta = 0 (x, nx = 18) for the default parameters.
std::vector<double> delta_robot_equilibrium_state();

/// The closed-loop reference sequence of the benchmark: 4 targets, 1 s each.
std::vector<std::array<double, 3>> delta_robot_targets();

/// Chain of masses (nm = 3, 4 or 5), N = 15, Ts = 0.25, with the spec's x0 and xref.
OcpDefinition chain(int nm, IntegratorScheme scheme = IntegratorScheme::EXACT_LIFTED,
                    int stages = 3, int steps = 1);
std::vector<double> chain_x0(int nm);
std::vector<double> chain_xref(int nm);
/// Published converged optimal cost (Gauss S = 3, N_s = 1, from xref / u = 0).
double chain_reference_cost(int nm);

}  // namespace liftmpc::problems
