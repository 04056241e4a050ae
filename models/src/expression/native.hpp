// Internal to the expression engine: what the machine code of a tape (native.cpp) calls.
#pragma once

#include <cstdint>

namespace liftmpc::expr::native_detail {

/// s[dst] = the operation `op` on s[a], s[b] (SINCOS also writes s[b]), exactly as
/// Tape::interpret() evaluates it: the operations the machine code does not inline.
void eval_other(double* s, std::int32_t op, std::int32_t dst, std::int32_t a, std::int32_t b);

}  // namespace liftmpc::expr::native_detail
