// Models defined by expressions: the definition, the limits, and the compiled program.
//
// A ModelDefinition names its variables and gives its equations as strings in a small
// infix language (grammar: docs/models.md). `compile_model()` parses, checks, simplifies
// (constant folding, shared common subexpressions) and compiles them, once, into flat
// evaluation programs (tapes) plus sparse derivative plans. Evaluating a program never
// parses and never allocates; a CompiledModel is immutable and may be shared by threads
// (each thread brings its own scratch, see ExpressionModel's workspace).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "liftmpc/model.hpp"
#include "liftmpc/types.hpp"  // ModelDefinition (the wire form)

namespace liftmpc {

enum class EquationForm {
  EXPLICIT,  ///< equations[i < nx] = F_i in der(x_i) = F_i(x, z, u, p); then nz algebraic g_j = 0
  IMPLICIT,  ///< nx + nz residuals f(der(x), x, z, u, p) = 0 ("lhs = rhs" means lhs - rhs)
};

/// What a definition may cost the service. Every limit is checked before anything beyond
/// it is allocated; the error names the limit.
struct ExpressionLimits {
  std::size_t max_string_length = 4096;  ///< characters of one expression or name
  int max_symbols = 1024;                ///< declared names (all lists together)
  int max_depth = 64;                    ///< nesting of parentheses, calls and operators
  int max_operations = 50000;            ///< program size: operations after simplification
  std::size_t max_derivative_entries = 2000000;  ///< sparse gradient entries of all plans
  /// Translate the tapes into machine code at definition time (x86-64 Linux; elsewhere,
  /// or where the system refuses executable memory, the interpreter runs them). Not a
  /// limit: the switch for tests and for systems that forbid generated code.
  bool native_code = true;
};

namespace expr {

/// Operations of the tape. `a`, `b` are slots; POWC's b is the slot of a constant.
enum class Op : std::uint8_t {
  ADD, SUB, MUL, DIV, NEG, SQ, POWC, POW,
  SIN, COS, TAN, ASIN, ACOS, ATAN, ATAN2, SINH, COSH, TANH, EXP, LOG, SQRT, ABS, MIN, MAX,
  // Internal (not in the language), for the symbolic derivatives:
  SIGN,     ///< a > 0 ? 1 : a < 0 ? -1 : 0 (the partial of ABS)
  NLT,      ///< !(b < a) ? 1 : 0 (the partials of MIN and MAX)
  POWLOG,   ///< a == 0 ? 0 : a log(b) (the exponent's partial of POW: a = pow(x, y), b = x)
  SINCOS,   ///< dst = sin(a) and b = cos(a) (b is a destination slot here)
};

struct Instruction {
  Op op;
  std::int32_t dst, a, b;
};

class NativeCode;  ///< machine code of a tape (native.cpp)

/// A flat evaluation program. Slots: [inputs (xdot | x | z | u | p) | constants | temporaries].
struct Tape {
  int n_inputs = 0;
  int const_slot0 = 0;
  std::vector<double> constants;
  std::vector<Instruction> ins;
  int n_slots = 0;
  std::vector<std::int32_t> root_slot;  ///< one per result row
  /// The same program as machine code (build_native), shared by copies of the tape; used by
  /// forward() when set. Bit for bit the interpreter's results (the same IEEE operations
  /// and the same library calls).
  std::shared_ptr<const NativeCode> native;
  void (*native_entry)(double* slots) = nullptr;

  /// Values only (inputs already in slots[0, n_inputs)).
  void forward(double* slots) const;
  /// The interpreter (what forward() runs without machine code).
  void interpret(double* slots) const;
  /// Values and the local partial derivatives of every instruction (2 per instruction).
  void forward_partials(double* slots, double* partials) const;
  /// Values and K tangent lanes per slot, forward mode vectorized over K directions:
  /// T is n_slots x K (slot-major); the caller sets the rows of the inputs and constants.
  /// Instantiated for K = 4, 8, 16, 24, 32.
  template <int K>
  void forward_tangents(double* slots, double* T) const;
};

/// Translates t into machine code (t.native, t.native_entry); false (t unchanged) where
/// unsupported (not x86-64 Linux, executable memory refused, slots out of range).
bool build_native(Tape& t);

/// Largest K of Tape::forward_tangents; the K used for n directions.
inline constexpr int kMaxLanes = 32;
inline int lanes_for(int n) { return n <= 4 ? 4 : n <= 8 ? 8 : n <= 16 ? 16 : n <= 24 ? 24 : 32; }

/// Sparse forward-mode derivative plan of a tape over a set of input columns: every node
/// carries its gradient restricted to the inputs it depends on (a sparsity pattern known
/// at compile time), so a Jacobian costs one pass of multiply-adds over those entries.
struct GradPlan {
  enum Kind : std::int32_t { ASSIGN, ACCUMULATE, ZERO };
  struct Step {
    Kind kind;
    std::int32_t partial;  ///< index into the partials (ASSIGN/ACCUMULATE)
    std::int32_t begin, end;  ///< ranges of dst/src (ASSIGN/ACCUMULATE); grad range (ZERO)
  };
  int n_columns = 0;
  int n_seed = 0;   ///< grad[0, n_seed) are input gradients, always 1
  int n_grad = 0;
  std::vector<Step> steps;
  std::vector<std::int32_t> dst, src;
  /// Entries of the result rows: row r has entries [row_begin[r], row_begin[r+1]).
  std::vector<std::int32_t> row_begin, entry_col, entry_grad;

  void propagate(const double* partials, double* grad) const;
};

/// A Jacobian differentiated symbolically at compile time: the derivative of every
/// structurally nonzero entry is a node of the same DAG (folded, shared with the values and
/// with each other), so one scalar pass of `tape` gives the values (result rows [0, rows))
/// and the entries (result rows rows + e); constant entries are constant slots.
struct SymbolicJacobian {
  Tape tape;
  int rows = 0;                     ///< value rows (nk, ny)
  int n_columns = 0;
  std::vector<std::int32_t> row_begin;  ///< entries of row r: [row_begin[r], row_begin[r+1])
  std::vector<std::int32_t> col;        ///< column of every entry (sorted within a row)
  bool empty() const { return row_begin.empty(); }
};

/// A compiled definition: residual and output programs and their derivative plans.
struct CompiledModel {
  ModelInfo info;  ///< dims, names, parameters (defaults), outputs and output_uses_u
  EquationForm form = EquationForm::IMPLICIT;
  Tape residual;   ///< nk rows
  Tape outputs;    ///< ny rows
  GradPlan residual_states;  ///< columns [xdot | x | z | u]
  GradPlan residual_all;     ///< columns [xdot | x | z | u | p]
  GradPlan outputs_states;   ///< columns [x | u]
  GradPlan outputs_all;      ///< columns [x | u | p]
  int operations = 0;        ///< DAG operations after simplification (both programs)
  /// Column colorings (Curtis-Powell-Reid): columns of one color share no row, so one
  /// tangent lane per color gives the whole Jacobian. -1 for a column no row depends on.
  std::vector<std::int32_t> residual_color, outputs_color;
  int residual_colors = 0, outputs_colors = 0;
  /// Symbolic Jacobians over [xdot | x | z | u] and [x | u] (empty when they would exceed
  /// the limits: the colored forward mode is used then).
  SymbolicJacobian residual_sym, outputs_sym;
};

}  // namespace expr

/// Parses, checks, simplifies and compiles `def`. On failure returns nullptr and sets
/// *error to "field: reason" with fields under `prefix` (e.g. "model_definition.equations[2]:
/// column 7: expected ')' ..."). Does not evaluate anything (see ExpressionModel::check_at).
std::shared_ptr<const expr::CompiledModel> compile_model(const ModelDefinition& def,
                                                         std::string* error,
                                                         const ExpressionLimits& limits = {},
                                                         const std::string& prefix =
                                                             "model_definition");

/// The language's function names (sorted) and constants, for messages and docs.
const std::vector<std::string>& expression_functions();

}  // namespace liftmpc
