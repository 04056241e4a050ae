// liftmpc::client references by name (docs/client.md, "Targets by name"; target
// liftmpc::references, SDK component `references`): the rows of an OCP's cost
// named after the states, controls and outputs they select, NAME=VALUE targets
// applied to a definition, fitted parameters applied to a definition, and the
// delta robot's target in one place. Works on plain OcpDefinition structs (no
// DDS); the model (compiled by name, or carried in the definition) comes from
// the model registry.
//
// Row names: a linear row of [Vx Vu] with exactly one nonzero coefficient 1
// selects that state or control and gets its name; any other linear row is
// "y<r>" ("yN<r>" in the terminal cost); output rows are named by their output.
// A name that two rows share (e.g. a state selected by Vx and an output of the
// same name) sets both. Example, examples/delta_robot.json: stage rows
// px py pz dtheta1 dtheta2 dtheta3 vx vy vz T1 T2 T3 I1 I2 I3 dT1 dT2 dT3
// (the angles theta have no cost row; the last three rows are controls, Vu),
// terminal rows px py pz dtheta1 dtheta2 dtheta3 vx vy vz.
//
// The delta robot's target lives in one place: the online parameters p_ref =
// (p_ref_x, p_ref_y, p_ref_z) of model_parameters. A target given as px / py /
// pz sets p_ref, and every dependent reference is derived from it and the
// physical parameters (l, l_arm, m, g): the reference state x* = (theta* =
// IK(p*), p*, zero velocities, T* = the static holding torques of that pose,
// I* = 0) and u* = 0, and every cost row, stage (each stage of a per-stage
// yref) and terminal, is its row of [Vx Vu] (x*, u*) (output rows: the output
// at x*). set_model_parameters re-derives them from p_ref with the new
// physical parameters, and makes x_init consistent again (at rest at its own
// position with that pose's angles and holding torques). reference_state gives
// x* itself (e.g. to start a plant at the target).
//
// Every function applies its change to a copy and assigns it only on success:
// on an error the definition is unchanged and *error names the option / field
// and the reason. Thread safety: pure functions (no shared state).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "liftmpc/types.hpp"

namespace liftmpc::client {

struct CostRowNames {
  std::vector<std::string> y;    ///< ny names (stage cost rows: linear rows, then outputs)
  std::vector<std::string> y_N;  ///< ny_N names (terminal cost rows)
};

/// NAME=VALUE pairs, applied in order.
using Targets = std::vector<std::pair<std::string, double>>;

/// The row names of `def`'s cost. False + *error ("model: ...", "cost.Vx: ...")
/// when the model cannot be resolved or the matrices do not fit it.
bool cost_row_names(const OcpDefinition& def, CostRowNames* out, std::string* error);

/// Parses "a=1,b=-0.5" (spaces allowed). False + *error naming the item.
bool parse_targets(const std::string& text, Targets* out, std::string* error);

/// Applies the targets to def.cost.yref (every stage; an empty yref becomes
/// zeros of ny first) and def.cost.yref_N. Delta robot: px / py / pz set p_ref
/// and derive every dependent reference (header comment); other names are set
/// as given afterwards. An unknown name is an error listing the row names.
bool set_targets(OcpDefinition& def, const Targets& targets, std::string* error);

/// Replaces the PHYSICAL parameters with `params` (np values in the model's
/// order, e.g. a FIT.json's model_parameters; ONLINE ones keep def's values),
/// checked against the model's parameter table; for the delta robot it then
/// re-derives the references of p_ref and makes x_init consistent.
bool set_model_parameters(OcpDefinition& def, const std::vector<double>& params, std::string* error);

/// Reads the parameters of a liftmpc-fit FIT.json (docs/fit.md) for `def`'s
/// model: its "model_parameters" array (np numbers), else its "parameters"
/// object {name: value} (names not given keep def's values). A FIT.json whose
/// "model" names another model is an error.
bool read_fit_parameters(const std::string& fit_json_text, const OcpDefinition& def, std::vector<double>* params,
                         std::string* error);

/// The state the references describe, when the model defines one (delta robot:
/// x* at p_ref, header comment). False + *error for other models.
bool reference_state(const OcpDefinition& def, std::vector<double>* x, std::string* error);

/// What a StateEstimate carries to switch a running OCP to def's references:
/// est.yref = def.cost.yref, est.yref_N = def.cost.yref_N, est.parameters =
/// def.model_parameters (so the delta robot's p_ref travels with them).
void copy_references(const OcpDefinition& def, StateEstimate* est);

}  // namespace liftmpc::client
