// Expression definitions of the compiled models (same equations, same names, same
// parameter table), for tests and benchmarks that compare the two, and as examples of
// the language. examples/models/*.json hold the same definitions as files.
#pragma once

#include "liftmpc/expression/expression.hpp"

namespace liftmpc {

/// The delta robot, implicit DAE exactly as ../shared/spec/delta-robot.md (and
/// models/src/delta_robot.cpp): 18 states, 3 algebraic, 3 controls, 8 parameters.
ModelDefinition delta_robot_definition();

/// The hanging chain with nm masses (2..20), `form` explicit or implicit. Parameters
/// m, D, L, g (the compiled chain's nm is structural; here nm fixes the lists).
ModelDefinition chain_definition(int nm, EquationForm form = EquationForm::EXPLICIT);

/// The pendulum in Cartesian coordinates (index-1 DAE), as models/.../pendulum.hpp.
ModelDefinition pendulum_definition();

}  // namespace liftmpc
