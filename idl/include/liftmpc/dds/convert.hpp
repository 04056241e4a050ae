// liftmpc::dds conversion between the plain structs (liftmpc/types.hpp) and the
// generated DDS types (liftmpc::msg, from idl/liftmpc.idl). The ONE place where
// the wire format meets the library: the service and the client both use it.
//
// - Field by field, same names and order, driven by the field descriptions of
//   liftmpc/types.hpp (idl/src/convert.cpp names no field); enums travel as
//   int32 values.
// - from_msg of a type with enum fields returns false (and "field: reason" in
//   *error) when a value is outside the enum; the other fields are still copied
//   (the enum field keeps the raw value cast to the enum type, so it never
//   matches a valid case).
// - Sizes are NOT validated here (that is check_ocp / validate_estimate's job).
// - No allocation once the destination's vectors and strings have the capacity
//   (reuse one destination object per stream on hot paths).
// Thread safety: pure functions; distinct objects may be converted concurrently.
#pragma once

#include <string>

#include "liftmpc/msg/liftmpc.h"
#include "liftmpc/types.hpp"

namespace liftmpc::dds {

void to_msg(const OcpDefinition& in, msg::OcpDefinition& out);
bool from_msg(const msg::OcpDefinition& in, OcpDefinition& out, std::string* error = nullptr);

void to_msg(const OcpStatus& in, msg::OcpStatus& out);
bool from_msg(const msg::OcpStatus& in, OcpStatus& out, std::string* error = nullptr);

void to_msg(const StateEstimate& in, msg::StateEstimate& out);
void from_msg(const msg::StateEstimate& in, StateEstimate& out);

void to_msg(const RtiSolution& in, msg::RtiSolution& out);
bool from_msg(const msg::RtiSolution& in, RtiSolution& out, std::string* error = nullptr);

void to_msg(const ServiceDiagnostics& in, msg::ServiceDiagnostics& out);
void from_msg(const msg::ServiceDiagnostics& in, ServiceDiagnostics& out);

/// The removal request of OCP `ocp_id` (topic liftmpc/ocp/removal).
void to_removal_msg(const std::string& ocp_id, msg::OcpRemoval& out);

// Pieces (also used by the above).
void to_msg(const Matrix& in, msg::Matrix& out);
void from_msg(const msg::Matrix& in, Matrix& out);
void to_msg(const OcpDimensions& in, msg::OcpDimensions& out);
void from_msg(const msg::OcpDimensions& in, OcpDimensions& out);
void to_msg(const SolveStatistics& in, msg::SolveStatistics& out);
void from_msg(const msg::SolveStatistics& in, SolveStatistics& out);

}  // namespace liftmpc::dds
