// The sizes and the constraint description of one OCP, shared by every part
// of the solver (shooting memory, QP paths, solution builder). Built once at
// setup from a validated definition; immutable afterwards.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "liftmpc/types.hpp"

namespace liftmpc::rti {

/// One inequality of the stage-wise QP, in the original (not step) variables:
/// lower <= x_k(idx) <= upper (state bound, stage k >= 1) or
/// lower <= D.row(idx) [x_k; u_k] <= upper (general row, stage k < N).
struct ConstraintRow {
  int stage;
  int idx;
  bool general;  ///< D row (else state bound)
  double lower, upper;
};

struct OcpLayout {
  int N = 0, nx = 0, nu = 0, np = 0, nw = 0;
  SolverOptions options;
  // Constraints (+-inf where a side is absent).
  Eigen::VectorXd lbu, ubu;          ///< nu, every stage
  Eigen::MatrixXd Dx, Du;            ///< nd x nx, nd x nu
  std::vector<ConstraintRow> rows;   ///< stage-ordered: x bounds then D rows per stage, then x_N bounds
  std::vector<int> stage_row_begin;  ///< N + 2 entries: rows of stage k are [begin[k], begin[k+1])

  void setup(const OcpDefinition& def, int nx_, int nu_, int np_);
  int nd() const { return static_cast<int>(Dx.rows()); }
  int n_rows() const { return static_cast<int>(rows.size()); }
};

}  // namespace liftmpc::rti
