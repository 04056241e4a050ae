// Expression models: lexer + recursive-descent parser (grammar in docs/models.md) that
// builds a hash-consed DAG (common subexpressions shared, constants folded, a few exact
// algebraic identities), the checks, and the compilation into tapes and derivative plans.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <unordered_map>
#include <unordered_set>

#include "liftmpc/expression/expression.hpp"
#include "native.hpp"

namespace liftmpc {

using expr::CompiledModel;
using expr::GradPlan;
using expr::Instruction;
using expr::Op;
using expr::Tape;

namespace {

struct Failure {
  std::string msg;
};

std::string num(double v) {
  if (std::isnan(v)) return "nan";
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

// The value of one operation on doubles: the one definition of the operations' semantics,
// used by the constant folding at definition time (apply) and by the evaluation
// (eval_value), so that a folded constant equals what the program would compute.
// SINCOS: its sine (the evaluation also writes the cosine slot).
inline double scalar_op(Op op, double a, double b) {
  switch (op) {
    case Op::ADD: return a + b;
    case Op::SUB: return a - b;
    case Op::MUL: return a * b;
    case Op::DIV: return a / b;
    case Op::NEG: return -a;
    case Op::SQ: return a * a;
    case Op::POWC: return std::pow(a, b);
    case Op::POW: return std::pow(a, b);
    case Op::SIN: return std::sin(a);
    case Op::COS: return std::cos(a);
    case Op::TAN: return std::tan(a);
    case Op::ASIN: return std::asin(a);
    case Op::ACOS: return std::acos(a);
    case Op::ATAN: return std::atan(a);
    case Op::ATAN2: return std::atan2(a, b);
    case Op::SINH: return std::sinh(a);
    case Op::COSH: return std::cosh(a);
    case Op::TANH: return std::tanh(a);
    case Op::EXP: return std::exp(a);
    case Op::LOG: return std::log(a);
    case Op::SQRT: return std::sqrt(a);
    case Op::ABS: return std::abs(a);
    case Op::MIN: return std::min(a, b);
    case Op::MAX: return std::max(a, b);
    case Op::SIGN: return a > 0.0 ? 1.0 : (a < 0.0 ? -1.0 : 0.0);
    case Op::NLT: return !(b < a) ? 1.0 : 0.0;
    case Op::POWLOG: return a == 0.0 ? 0.0 : a * std::log(b);
    case Op::SINCOS: return std::sin(a);
  }
  return NAN;
}

double apply(Op op, double a, double b) { return scalar_op(op, a, b); }

struct FunctionSpec {
  const char* name;
  int arity;
  Op op;
};
// Sorted by name.
constexpr FunctionSpec kFunctions[] = {
    {"abs", 1, Op::ABS},   {"acos", 1, Op::ACOS}, {"asin", 1, Op::ASIN}, {"atan", 1, Op::ATAN},
    {"atan2", 2, Op::ATAN2}, {"cos", 1, Op::COS}, {"cosh", 1, Op::COSH}, {"exp", 1, Op::EXP},
    {"log", 1, Op::LOG},   {"max", 2, Op::MAX},   {"min", 2, Op::MIN},   {"pow", 2, Op::POW},
    {"sin", 1, Op::SIN},   {"sinh", 1, Op::SINH}, {"sqrt", 1, Op::SQRT}, {"tan", 1, Op::TAN},
    {"tanh", 1, Op::TANH},
};

const FunctionSpec* find_function(std::string_view n) {
  for (const auto& f : kFunctions)
    if (n == f.name) return &f;
  return nullptr;
}

// ----------------------------------------------------------------------------- DAG

enum Flag : std::uint8_t { USES_XDOT = 1, USES_Z = 2, USES_U = 4 };

struct Node {
  bool is_input = false, is_const = false;
  Op op = Op::ADD;
  std::int32_t a = -1, b = -1;
  double c = 0.0;
  std::int32_t input = -1;
  std::uint8_t flags = 0;
};

struct Key {
  Op op;
  std::int32_t a, b;
  bool operator==(const Key&) const = default;
};
struct KeyHash {
  std::size_t operator()(const Key& k) const {
    std::uint64_t h = static_cast<std::uint64_t>(k.op);
    h = h * 0x9E3779B97F4A7C15ull + static_cast<std::uint32_t>(k.a);
    h = h * 0x9E3779B97F4A7C15ull + static_cast<std::uint32_t>(k.b);
    return static_cast<std::size_t>(h ^ (h >> 29));
  }
};

class Graph {
 public:
  Graph(int n_inputs, const std::vector<std::uint8_t>& input_flags, int max_operations)
      : max_ops_(max_operations) {
    nodes_.resize(static_cast<std::size_t>(n_inputs));
    for (int i = 0; i < n_inputs; ++i) {
      nodes_[i].is_input = true;
      nodes_[i].input = i;
      nodes_[i].flags = input_flags[i];
    }
  }
  const std::vector<Node>& nodes() const { return nodes_; }
  const Node& at(int i) const { return nodes_[static_cast<std::size_t>(i)]; }
  int operations() const { return n_ops_; }

  int constant(double v) {
    if (!std::isfinite(v))
      throw Failure{"a constant subexpression evaluates to " + num(v)};
    if (v == 0.0) v = 0.0;  // one zero
    std::uint64_t bits;
    std::memcpy(&bits, &v, sizeof bits);
    auto it = consts_.find(bits);
    if (it != consts_.end()) return it->second;
    Node n;
    n.is_const = true;
    n.c = v;
    const int id = push(n, false);
    consts_.emplace(bits, id);
    return id;
  }

  int unary(Op op, int a) {
    const Node& na = at(a);
    if (na.is_const) return constant(apply(op, na.c, 0.0));
    if (op == Op::NEG && !na.is_input && !na.is_const && na.op == Op::NEG) return na.a;
    return make(op, a, -1);
  }

  int binary(Op op, int a, int b) {
    const Node& na = at(a);
    const Node& nb = at(b);
    if (na.is_const && nb.is_const) return constant(apply(op, na.c, nb.c));
    auto is_c = [&](const Node& n, double v) { return n.is_const && n.c == v; };
    auto neg_of = [&](const Node& n) { return !n.is_input && !n.is_const && n.op == Op::NEG ? n.a : -1; };
    switch (op) {
      case Op::ADD:
        if (is_c(na, 0.0)) return b;
        if (is_c(nb, 0.0)) return a;
        if (neg_of(nb) >= 0) return binary(Op::SUB, a, neg_of(nb));
        if (neg_of(na) >= 0) return binary(Op::SUB, b, neg_of(na));
        if (a > b) std::swap(a, b);
        break;
      case Op::SUB:
        if (is_c(nb, 0.0)) return a;
        if (is_c(na, 0.0)) return unary(Op::NEG, b);
        if (neg_of(nb) >= 0) return binary(Op::ADD, a, neg_of(nb));
        if (a == b) return constant(0.0);
        break;
      case Op::MUL:
        if (is_c(na, 1.0)) return b;
        if (is_c(nb, 1.0)) return a;
        if (is_c(na, 0.0) || is_c(nb, 0.0)) return constant(0.0);
        if (is_c(na, -1.0)) return unary(Op::NEG, b);
        if (is_c(nb, -1.0)) return unary(Op::NEG, a);
        if (a == b) return make(Op::SQ, a, -1);
        if (a > b) std::swap(a, b);
        break;
      case Op::DIV:
        if (is_c(nb, 1.0)) return a;
        if (is_c(na, 0.0)) return constant(0.0);
        if (is_c(nb, -1.0)) return unary(Op::NEG, a);
        break;
      case Op::POW:
        if (nb.is_const) {
          if (nb.c == 1.0) return a;
          if (nb.c == 0.0) return constant(1.0);
          if (nb.c == 2.0) return make(Op::SQ, a, -1);
          if (nb.c == 0.5) return make(Op::SQRT, a, -1);
          if (nb.c == -1.0) return binary(Op::DIV, constant(1.0), a);
          return make(Op::POWC, a, b);
        }
        break;
      default:
        break;
    }
    return make(op, a, b);
  }

 private:
  int make(Op op, int a, int b) {
    const Key k{op, a, b};
    auto it = memo_.find(k);
    if (it != memo_.end()) return it->second;
    Node n;
    n.op = op;
    n.a = a;
    n.b = b;
    n.flags = at(a).flags | (b >= 0 ? at(b).flags : 0);
    const int id = push(n, true);
    memo_.emplace(k, id);
    return id;
  }
  int push(const Node& n, bool op) {
    if (op) {
      if (n_ops_ >= max_ops_)
        throw Failure{"program size exceeds the limit of " + std::to_string(max_ops_) +
                      " operations (limits.max_operations)"};
      ++n_ops_;
    } else if (static_cast<int>(consts_.size()) >= max_ops_) {
      throw Failure{"program size exceeds the limit of " + std::to_string(max_ops_) +
                    " constants (limits.max_operations)"};
    }
    nodes_.push_back(n);
    return static_cast<int>(nodes_.size()) - 1;
  }

  std::vector<Node> nodes_;
  std::unordered_map<Key, int, KeyHash> memo_;
  std::unordered_map<std::uint64_t, int> consts_;
  int n_ops_ = 0;
  int max_ops_;
};

// ----------------------------------------------------------------------------- parser

enum class SymKind { STATE, ALGEBRAIC, CONTROL, PARAMETER, DEFINITION };
const char* kind_name(SymKind k) {
  switch (k) {
    case SymKind::STATE: return "a differential state";
    case SymKind::ALGEBRAIC: return "an algebraic state";
    case SymKind::CONTROL: return "a control";
    case SymKind::PARAMETER: return "a parameter";
    case SymKind::DEFINITION: return "a definition";
  }
  return "";
}

struct Symbol {
  SymKind kind;
  int index;  // state/alg/control/parameter index
  int node;
};

struct Scope {
  std::unordered_map<std::string, Symbol> map;
  std::vector<std::string> order;  // declared order (for "known: ...")
  int xdot0 = 0;                   // node of der(states[0])

  std::string known() const {
    std::string s;
    const std::size_t shown = std::min<std::size_t>(order.size(), 40);
    for (std::size_t i = 0; i < shown; ++i) s += (i ? ", " : "") + order[i];
    if (order.size() > shown) s += ", ... (" + std::to_string(order.size() - shown) + " more)";
    s += std::string(s.empty() ? "" : ", ") + "pi";
    return s;
  }
};

bool ident_start(char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_'; }
bool ident_char(char c) { return ident_start(c) || (c >= '0' && c <= '9'); }
bool digit(char c) { return c >= '0' && c <= '9'; }

class Parser {
 public:
  Parser(const std::string& s, const Scope& scope, Graph& g, int max_depth)
      : s_(s), scope_(scope), g_(g), max_depth_(max_depth) {}

  /// named := name '=' expr   (definitions and outputs); the name is returned in *name.
  int named(std::string* name) {
    skip();
    if (!ident_start(peek())) fail("expected a name, then '=' and an expression, got " + got());
    *name = ident();
    skip();
    if (peek() != '=') fail("expected '=' after the name '" + *name + "', got " + got());
    ++pos_;
    const int v = expression();
    end();
    return v;
  }

  /// equation := expr [ '=' expr ]
  int equation(bool allow_equals) {
    const int lhs = expression();
    skip();
    if (peek() == '=') {
      if (!allow_equals)
        fail("'=' is not allowed here (write the expression only)");
      ++pos_;
      const int rhs = expression();
      end();
      return g_.binary(Op::SUB, lhs, rhs);
    }
    end();
    return lhs;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw Failure{"column " + std::to_string(pos_ + 1) + ": " + what};
  }
  [[noreturn]] void fail_at(std::size_t col, const std::string& what) const {
    throw Failure{"column " + std::to_string(col + 1) + ": " + what};
  }
  void skip() {
    while (pos_ < s_.size() && (s_[pos_] == ' ' || s_[pos_] == '\t' || s_[pos_] == '\n' || s_[pos_] == '\r'))
      ++pos_;
  }
  char peek() const { return pos_ < s_.size() ? s_[pos_] : '\0'; }
  std::string got() const {
    if (pos_ >= s_.size()) return "end of expression";
    const char c = s_[pos_];
    if (ident_start(c)) {
      std::size_t e = pos_;
      while (e < s_.size() && ident_char(s_[e])) ++e;
      return "'" + s_.substr(pos_, e - pos_) + "'";
    }
    if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) > 0x7e)
      return "character code " + std::to_string(static_cast<unsigned char>(c));
    return std::string("'") + c + "'";
  }
  void end() {
    skip();
    if (pos_ < s_.size()) fail("expected an operator (+ - * / ^) or the end, got " + got());
  }
  struct DepthGuard {
    Parser& p;
    explicit DepthGuard(Parser& pp) : p(pp) {
      if (++p.depth_ > p.max_depth_)
        p.fail("nesting deeper than the limit of " + std::to_string(p.max_depth_) +
               " (limits.max_depth)");
    }
    ~DepthGuard() { --p.depth_; }
  };

  // expr := term { ('+' | '-') term }
  int expression() {
    DepthGuard guard(*this);
    int v = term();
    for (;;) {
      skip();
      const char c = peek();
      if (c != '+' && c != '-') return v;
      ++pos_;
      const int r = term();
      v = g_.binary(c == '+' ? Op::ADD : Op::SUB, v, r);
    }
  }
  // term := unary { ('*' | '/') unary }
  int term() {
    int v = unary();
    for (;;) {
      skip();
      const char c = peek();
      if (c != '*' && c != '/') return v;
      ++pos_;
      const int r = unary();
      v = g_.binary(c == '*' ? Op::MUL : Op::DIV, v, r);
    }
  }
  // unary := ('-' | '+') unary | power
  int unary() {
    DepthGuard guard(*this);
    skip();
    if (peek() == '-') {
      ++pos_;
      return g_.unary(Op::NEG, unary());
    }
    if (peek() == '+') {
      ++pos_;
      return unary();
    }
    return power();
  }
  // power := primary [ '^' unary ]   (right associative; -a^2 = -(a^2))
  int power() {
    const int base = primary();
    skip();
    if (peek() == '^') {
      ++pos_;
      const int e = unary();
      return g_.binary(Op::POW, base, e);
    }
    return base;
  }
  // primary := number | name | function '(' args ')' | 'der' '(' state ')' | '(' expr ')'
  int primary() {
    skip();
    const char c = peek();
    if (digit(c) || (c == '.' && pos_ + 1 < s_.size() && digit(s_[pos_ + 1]))) return number();
    if (c == '(') {
      const std::size_t open = pos_;
      ++pos_;
      const int v = expression();
      skip();
      if (peek() != ')')
        fail("expected ')' to close '(' at column " + std::to_string(open + 1) + ", got " + got());
      ++pos_;
      return v;
    }
    if (ident_start(c)) return name();
    fail("expected a number, a name, '(' or '-', got " + got());
  }
  int number() {
    const std::size_t start = pos_;
    while (digit(peek())) ++pos_;
    if (peek() == '.') {
      ++pos_;
      while (digit(peek())) ++pos_;
    }
    if (peek() == 'e' || peek() == 'E') {
      std::size_t e = pos_ + 1;
      if (e < s_.size() && (s_[e] == '+' || s_[e] == '-')) ++e;
      if (e < s_.size() && digit(s_[e])) {
        pos_ = e;
        while (digit(peek())) ++pos_;
      } else {
        pos_ = e;
        fail("expected the digits of an exponent, got " + got());
      }
    }
    double v = 0.0;
    const auto r = std::from_chars(s_.data() + start, s_.data() + pos_, v);
    if (r.ec != std::errc() || !std::isfinite(v))
      fail_at(start, "number '" + s_.substr(start, pos_ - start) + "' is out of range");
    if (ident_start(peek())) fail("expected an operator after the number, got " + got());
    return g_.constant(v);
  }
  std::string ident() {
    const std::size_t start = pos_;
    while (ident_char(peek())) ++pos_;
    return s_.substr(start, pos_ - start);
  }
  int name() {
    const std::size_t start = pos_;
    const std::string n = ident();
    skip();
    const bool call = peek() == '(';
    if (n == "der") {
      if (!call) fail("expected '(' after der, got " + got());
      ++pos_;
      skip();
      const std::size_t at = pos_;
      if (!ident_start(peek())) fail("der() takes the name of a differential state, got " + got());
      const std::string st = ident();
      auto it = scope_.map.find(st);
      if (it == scope_.map.end())
        fail_at(at, "unknown name '" + st + "' in der() (known: " + scope_.known() + ")");
      if (it->second.kind != SymKind::STATE)
        fail_at(at, "der() of '" + st + "', which is " + kind_name(it->second.kind) +
                        "; der() takes a differential state");
      skip();
      if (peek() != ')') fail("expected ')' after der(" + st + ", got " + got());
      ++pos_;
      return scope_.xdot0 + it->second.index;
    }
    if (const FunctionSpec* f = find_function(n)) {
      if (!call) fail("expected '(' after function " + n + ", got " + got());
      const std::size_t open = pos_;
      ++pos_;
      int args[2] = {-1, -1};
      int count = 0;
      skip();
      if (peek() != ')') {
        for (;;) {
          const int v = expression();
          if (count < 2) args[count] = v;
          ++count;
          skip();
          if (peek() == ',') {
            ++pos_;
            continue;
          }
          break;
        }
      }
      if (peek() != ')')
        fail("expected ',' or ')' to close " + n + "( at column " + std::to_string(open + 1) +
             ", got " + got());
      ++pos_;
      if (count != f->arity)
        fail_at(start, n + "() takes " + std::to_string(f->arity) + " argument" +
                           (f->arity == 1 ? "" : "s") + ", got " + std::to_string(count));
      return f->arity == 1 ? g_.unary(f->op, args[0]) : g_.binary(f->op, args[0], args[1]);
    }
    if (n == "pi") {
      if (call) fail_at(start, "'pi' is a constant, not a function");
      return g_.constant(3.14159265358979323846);
    }
    auto it = scope_.map.find(n);
    if (it == scope_.map.end()) {
      if (call) {
        std::string fl;
        for (const auto& f : kFunctions) fl += (fl.empty() ? "" : ", ") + std::string(f.name);
        fail_at(start, "unknown function '" + n + "' (functions: " + fl + ", der)");
      }
      fail_at(start, "unknown name '" + n + "' (known: " + scope_.known() + ")");
    }
    if (call) fail_at(start, "'" + n + "' is " + kind_name(it->second.kind) + ", not a function");
    return it->second.node;
  }

  const std::string& s_;
  const Scope& scope_;
  Graph& g_;
  int max_depth_;
  int depth_ = 0;
  std::size_t pos_ = 0;
};

// ----------------------------------------------------------------------------- compile

struct Compiler {
  const Graph& g;
  const ExpressionLimits& limits;
  std::size_t derivative_entries = 0;
  std::vector<int> ins_of_node;  // per tape build: instruction index of an op node

  // fuse_sincos: sin(a) and cos(a) of the same a in one SINCOS instruction (a tape built so
  // is evaluated by Tape::forward() only: the derivative plans index one instruction per node).
  Tape build_tape(const std::vector<int>& roots, std::vector<char>& reach, bool fuse_sincos = false) {
    const auto& nodes = g.nodes();
    const int nn = static_cast<int>(nodes.size());
    reach.assign(static_cast<std::size_t>(nn), 0);
    for (int r : roots) reach[r] = 1;
    for (int i = nn - 1; i >= 0; --i) {
      if (!reach[i] || nodes[i].is_input || nodes[i].is_const) continue;
      reach[nodes[i].a] = 1;
      if (nodes[i].b >= 0) reach[nodes[i].b] = 1;
    }
    Tape t;
    int n_inputs = 0;
    for (const auto& n : nodes) n_inputs += n.is_input ? 1 : 0;
    t.n_inputs = n_inputs;
    t.const_slot0 = n_inputs;
    std::vector<int> slot(static_cast<std::size_t>(nn), -1);
    for (int i = 0; i < n_inputs; ++i) slot[i] = i;
    for (int i = 0; i < nn; ++i)
      if (reach[i] && nodes[i].is_const) {
        slot[i] = t.const_slot0 + static_cast<int>(t.constants.size());
        t.constants.push_back(nodes[i].c);
      }
    const int base = t.const_slot0 + static_cast<int>(t.constants.size());
    // Last use of every op node (instruction order = node order); roots live to the end.
    std::vector<int> last(static_cast<std::size_t>(nn), -1);
    for (int i = 0; i < nn; ++i) {
      if (!reach[i] || nodes[i].is_input || nodes[i].is_const) continue;
      last[nodes[i].a] = i;
      if (nodes[i].b >= 0) last[nodes[i].b] = i;
    }
    for (int r : roots) last[r] = nn;
    std::vector<int> free_slots;
    int next = base;
    auto take_slot = [&]() {
      if (free_slots.empty()) return next++;
      const int k = free_slots.back();
      free_slots.pop_back();
      return k;
    };
    // The reachable sin/cos partner of every sin/cos node (fuse_sincos), -1 if none.
    std::vector<int> partner;
    if (fuse_sincos) {
      partner.assign(static_cast<std::size_t>(nn), -1);
      std::unordered_map<int, int> sin_of, cos_of;
      for (int i = 0; i < nn; ++i)
        if (reach[i] && !nodes[i].is_input && !nodes[i].is_const) {
          if (nodes[i].op == Op::SIN) sin_of.emplace(nodes[i].a, i);
          if (nodes[i].op == Op::COS) cos_of.emplace(nodes[i].a, i);
        }
      for (const auto& [a, i] : sin_of) {
        auto it = cos_of.find(a);
        if (it != cos_of.end()) partner[i] = it->second, partner[it->second] = i;
      }
    }
    ins_of_node.assign(static_cast<std::size_t>(nn), -1);
    for (int i = 0; i < nn; ++i) {
      if (!reach[i] || nodes[i].is_input || nodes[i].is_const) continue;
      const Node& n = nodes[i];
      Instruction in{n.op, -1, slot[n.a], n.b >= 0 ? slot[n.b] : 0};
      auto release = [&](int c) {
        if (c >= 0 && !nodes[c].is_input && !nodes[c].is_const && last[c] == i) free_slots.push_back(slot[c]);
      };
      release(n.a);
      if (n.b != n.a) release(n.b);
      const int pj = fuse_sincos ? partner[i] : -1;
      if (pj >= 0 && slot[i] >= 0) continue;  // computed with its partner
      slot[i] = take_slot();
      in.dst = slot[i];
      if (pj >= 0) {  // sin and cos of the same operand: one instruction, both slots
        slot[pj] = take_slot();
        in.op = Op::SINCOS;
        in.dst = slot[n.op == Op::SIN ? i : pj];
        in.b = slot[n.op == Op::SIN ? pj : i];
        ins_of_node[pj] = static_cast<int>(t.ins.size());
      }
      ins_of_node[i] = static_cast<int>(t.ins.size());
      t.ins.push_back(in);
    }
    t.n_slots = next;
    for (int r : roots) t.root_slot.push_back(slot[r]);
    return t;
  }

  // colmap: input index -> column or -1.
  GradPlan build_plan(const std::vector<int>& roots, const std::vector<char>& reach,
                      const std::vector<int>& colmap, int n_columns) {
    const auto& nodes = g.nodes();
    const int nn = static_cast<int>(nodes.size());
    GradPlan p;
    p.n_columns = n_columns;
    std::vector<std::vector<std::int32_t>> S(static_cast<std::size_t>(nn));
    std::vector<std::int32_t> goff(static_cast<std::size_t>(nn), -1);
    auto count = [&](std::size_t k) {
      derivative_entries += k;
      if (derivative_entries > limits.max_derivative_entries)
        throw Failure{"the derivative program exceeds the limit of " +
                      std::to_string(limits.max_derivative_entries) +
                      " entries (limits.max_derivative_entries)"};
    };
    int ng = 0;
    for (int i = 0; i < nn; ++i) {
      if (!reach[i] || !nodes[i].is_input) continue;
      const int c = colmap[nodes[i].input];
      if (c < 0) continue;
      count(1);
      S[i] = {c};
      goff[i] = ng++;
    }
    p.n_seed = ng;
    for (int i = 0; i < nn; ++i) {
      if (!reach[i] || nodes[i].is_input || nodes[i].is_const) continue;
      const Node& n = nodes[i];
      const bool use_b = n.b >= 0 && n.op != Op::POWC;
      const auto& sa = S[n.a];
      static const std::vector<std::int32_t> kEmpty;
      const auto& sb = use_b ? S[n.b] : kEmpty;
      std::vector<std::int32_t> s;
      count(sa.size() + sb.size());
      s.reserve(sa.size() + sb.size());
      std::set_union(sa.begin(), sa.end(), sb.begin(), sb.end(), std::back_inserter(s));
      if (s.empty()) continue;
      goff[i] = ng;
      ng += static_cast<int>(s.size());
      const int ins = ins_of_node[i];
      bool first = true;
      auto add_child = [&](int c, int partial) {
        const auto& sc = S[c];
        if (sc.empty()) return;
        GradPlan::Step st{};
        if (first && sc.size() != s.size())
          p.steps.push_back({GradPlan::ZERO, 0, goff[i], goff[i] + static_cast<int>(s.size())});
        st.kind = first && sc.size() == s.size() ? GradPlan::ASSIGN : GradPlan::ACCUMULATE;
        first = false;
        st.partial = partial;
        st.begin = static_cast<std::int32_t>(p.dst.size());
        std::size_t k = 0;
        for (std::size_t j = 0; j < sc.size(); ++j) {
          while (s[k] != sc[j]) ++k;
          p.dst.push_back(goff[i] + static_cast<std::int32_t>(k));
          p.src.push_back(goff[c] + static_cast<std::int32_t>(j));
        }
        st.end = static_cast<std::int32_t>(p.dst.size());
        p.steps.push_back(st);
      };
      add_child(n.a, 2 * ins);
      if (use_b) add_child(n.b, 2 * ins + 1);
      S[i] = std::move(s);
    }
    p.n_grad = ng;
    p.row_begin.push_back(0);
    for (int r : roots) {
      for (std::size_t j = 0; j < S[r].size(); ++j) {
        p.entry_col.push_back(S[r][j]);
        p.entry_grad.push_back(goff[r] + static_cast<std::int32_t>(j));
      }
      p.row_begin.push_back(static_cast<std::int32_t>(p.entry_col.size()));
    }
    return p;
  }
};

// Symbolic forward-mode differentiation on the DAG: the gradient of every node reachable
// from `roots` over the columns colmap[input] >= 0, every entry a node of the same graph
// (which folds constants and shares common subexpressions, so the derivatives reuse the
// values' nodes, e.g. d sin(a) = cos(a) of the value's own cos(a)). Returns per root its
// (column, node) entries sorted by column. The partials are those of eval_partials().
// Throws Failure beyond max_entries gradient entries or the graph's operation limit.
std::vector<std::vector<std::pair<int, int>>> symbolic_gradients(Graph& g, const std::vector<int>& roots,
                                                                 const std::vector<int>& colmap,
                                                                 std::size_t max_entries) {
  const int nn = static_cast<int>(g.nodes().size());
  std::vector<char> reach(static_cast<std::size_t>(nn), 0);
  for (int r : roots) reach[r] = 1;
  for (int i = nn - 1; i >= 0; --i) {
    const Node& n = g.at(i);
    if (!reach[i] || n.is_input || n.is_const) continue;
    reach[n.a] = 1;
    if (n.b >= 0) reach[n.b] = 1;
  }
  using Grad = std::vector<std::pair<int, int>>;
  std::vector<Grad> G(static_cast<std::size_t>(nn));
  std::size_t entries = 0;
  const int one = g.constant(1.0);
  const Grad none;
  for (int i = 0; i < nn; ++i) {
    if (!reach[i]) continue;
    const Node n = g.at(i);  // a copy: the graph grows below
    if (n.is_const) continue;
    if (n.is_input) {
      const int c = colmap[n.input];
      if (c >= 0) G[i] = {{c, one}}, ++entries;
      continue;
    }
    const int a = n.a, b = n.b;
    int pa = -1, pb = -1;  // partial nodes; -1: none
    auto mul = [&](int x, int y) { return g.binary(Op::MUL, x, y); };
    auto cst = [&](double v) { return g.constant(v); };
    switch (n.op) {
      case Op::ADD: pa = one, pb = one; break;
      case Op::SUB: pa = one, pb = cst(-1.0); break;
      case Op::MUL: pa = b, pb = a; break;
      case Op::DIV:  // one reciprocal shared by the terms (as the Jet's division by a scalar)
        pa = g.binary(Op::DIV, one, b);
        pb = g.unary(Op::NEG, mul(i, pa));
        break;
      case Op::NEG: pa = cst(-1.0); break;
      case Op::SQ: pa = mul(cst(2.0), a); break;
      case Op::POWC: pa = mul(b, g.binary(Op::POW, a, cst(g.at(b).c - 1.0))); break;
      case Op::POW:
        pa = mul(b, g.binary(Op::POW, a, g.binary(Op::SUB, b, one)));
        pb = g.binary(Op::POWLOG, i, a);
        break;
      case Op::SIN: pa = g.unary(Op::COS, a); break;
      case Op::COS: pa = g.unary(Op::NEG, g.unary(Op::SIN, a)); break;
      case Op::TAN: pa = g.binary(Op::ADD, one, mul(i, i)); break;
      case Op::ASIN: pa = g.binary(Op::DIV, one, g.unary(Op::SQRT, g.binary(Op::SUB, one, mul(a, a)))); break;
      case Op::ACOS: pa = g.binary(Op::DIV, cst(-1.0), g.unary(Op::SQRT, g.binary(Op::SUB, one, mul(a, a)))); break;
      case Op::ATAN: pa = g.binary(Op::DIV, one, g.binary(Op::ADD, one, mul(a, a))); break;
      case Op::ATAN2: {
        const int q = g.binary(Op::ADD, mul(a, a), mul(b, b));
        pa = g.binary(Op::DIV, b, q);
        pb = g.unary(Op::NEG, g.binary(Op::DIV, a, q));
        break;
      }
      case Op::SINH: pa = g.unary(Op::COSH, a); break;
      case Op::COSH: pa = g.unary(Op::SINH, a); break;
      case Op::TANH: pa = g.binary(Op::SUB, one, mul(i, i)); break;
      case Op::EXP: pa = i; break;
      case Op::LOG: pa = g.binary(Op::DIV, one, a); break;
      case Op::SQRT: pa = g.binary(Op::DIV, cst(0.5), i); break;
      case Op::ABS: pa = g.unary(Op::SIGN, a); break;
      case Op::MIN: pa = g.binary(Op::NLT, a, b), pb = g.binary(Op::SUB, one, pa); break;
      case Op::MAX: pa = g.binary(Op::NLT, b, a), pb = g.binary(Op::SUB, one, pa); break;
      case Op::SIGN: case Op::NLT: break;  // piecewise constant
      case Op::POWLOG: case Op::SINCOS: throw Failure{"internal operation in a definition"};
    }
    // p x, with constant factors gathered: c1 (c2 y) = (c1 c2) y, c1 (-y) = (-c1) y (in the
    // derivative nodes only; a rounding of the constant product, well within 1e-15 relative).
    auto term = [&](int p, int x) {
      const Node np = g.at(p), nx = g.at(x);  // copies: cst() may grow the graph
      if (np.is_const && !nx.is_input && !nx.is_const) {
        if (nx.op == Op::NEG) return mul(cst(-np.c), nx.a);
        if (nx.op == Op::MUL && g.at(nx.a).is_const) return mul(cst(np.c * g.at(nx.a).c), nx.b);
        if (nx.op == Op::MUL && g.at(nx.b).is_const) return mul(cst(np.c * g.at(nx.b).c), nx.a);
      }
      return mul(p, x);
    };
    const Grad& ga = pa >= 0 ? G[a] : none;
    const Grad& gb = pb >= 0 && b >= 0 ? G[b] : none;
    entries += ga.size() + gb.size();
    if (entries > max_entries)
      throw Failure{"the symbolic derivatives exceed the limit of " + std::to_string(max_entries) +
                    " entries (limits.max_derivative_entries)"};
    Grad out;
    out.reserve(ga.size() + gb.size());
    constexpr int kNoCol = std::numeric_limits<int>::max();
    std::size_t ja = 0, jb = 0;
    while (ja < ga.size() || jb < gb.size()) {
      const int ca = ja < ga.size() ? ga[ja].first : kNoCol, cb = jb < gb.size() ? gb[jb].first : kNoCol;
      const int col = std::min(ca, cb);
      int t = -1;
      if (ca == col) t = term(pa, ga[ja++].second);
      if (cb == col) {
        const int tb = term(pb, gb[jb++].second);
        t = t >= 0 ? g.binary(Op::ADD, t, tb) : tb;
      }
      out.emplace_back(col, t);
    }
    G[i] = std::move(out);
  }
  std::vector<Grad> result;
  for (int r : roots) result.push_back(G[r]);
  return result;
}

// Greedy distance-2 coloring of the columns of a plan's rows.
std::vector<std::int32_t> color_columns(const GradPlan& p, int* n_colors) {
  const int nc = p.n_columns, nr = static_cast<int>(p.row_begin.size()) - 1;
  std::vector<std::vector<int>> col_rows(static_cast<std::size_t>(nc));
  for (int r = 0; r < nr; ++r)
    for (int e = p.row_begin[r]; e < p.row_begin[r + 1]; ++e) col_rows[p.entry_col[e]].push_back(r);
  std::vector<std::int32_t> color(static_cast<std::size_t>(nc), -1);
  std::vector<int> mark;
  int used = 0;
  for (int c = 0; c < nc; ++c) {
    if (col_rows[c].empty()) continue;
    for (int r : col_rows[c])
      for (int e = p.row_begin[r]; e < p.row_begin[r + 1]; ++e) {
        const int k = color[p.entry_col[e]];
        if (k >= 0) mark[k] = c;
      }
    int k = 0;
    while (k < used && mark[k] == c) ++k;
    if (k == used) {
      mark.push_back(-1);
      ++used;
    }
    color[c] = k;
  }
  *n_colors = used;
  return color;
}

bool valid_identifier(const std::string& n) {
  if (n.empty() || !ident_start(n[0])) return false;
  for (char c : n)
    if (!ident_char(c)) return false;
  return true;
}

}  // namespace

const std::vector<std::string>& expression_functions() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> v;
    for (const auto& f : kFunctions) v.emplace_back(f.name);
    return v;
  }();
  return names;
}

std::shared_ptr<const CompiledModel> compile_model(const ModelDefinition& def, std::string* error,
                                                   const ExpressionLimits& limits,
                                                   const std::string& prefix) {
  std::string field = prefix;
  auto fail = [&](const std::string& f, const std::string& msg) -> std::shared_ptr<const CompiledModel> {
    if (error) *error = f + ": " + msg;
    return nullptr;
  };
  const std::size_t nx = def.states.size(), nz = def.algebraic_states.size(),
                    nu = def.controls.size(), np = def.parameters.size();
  // Limits first: nothing is built before the counts and lengths are known to be in range.
  const std::size_t n_symbols = nx + nz + nu + np + def.definitions.size() + def.outputs.size();
  if (n_symbols > static_cast<std::size_t>(limits.max_symbols))
    return fail(prefix, std::to_string(n_symbols) + " declared names exceed the limit of " +
                            std::to_string(limits.max_symbols) + " (limits.max_symbols)");
  if (def.equations.size() > static_cast<std::size_t>(limits.max_symbols))
    return fail(prefix + ".equations", std::to_string(def.equations.size()) +
                                           " equations exceed the limit of " +
                                           std::to_string(limits.max_symbols) + " (limits.max_symbols)");
  auto too_long = [&](const std::string& s) { return s.size() > limits.max_string_length; };
  const std::string len_msg = "longer than the limit of " + std::to_string(limits.max_string_length) +
                              " characters (limits.max_string_length)";
  if (too_long(def.name)) return fail(prefix + ".name", len_msg);
  if (too_long(def.form)) return fail(prefix + ".form", len_msg);
  EquationForm form;
  if (def.form == "explicit") form = EquationForm::EXPLICIT;
  else if (def.form == "implicit" || def.form.empty()) form = EquationForm::IMPLICIT;
  else return fail(prefix + ".form", "must be \"explicit\" or \"implicit\", got \"" + def.form + "\"");
  if (nx == 0) return fail(prefix + ".states", "at least one differential state is required");
  // Parameter lists: np values each (the optional ones may be empty).
  auto count_ok = [&](const char* f, std::size_t n, bool optional) -> std::string {
    if (n == np || (optional && n == 0)) return "";
    return prefix + "." + f + ": expected " + std::to_string(np) + " values (one per parameter" +
           (optional ? ", or none" : "") + "), got " + std::to_string(n);
  };
  for (const std::string& e : {count_ok("parameter_defaults", def.parameter_defaults.size(), false),
                               count_ok("parameter_lower", def.parameter_lower.size(), true),
                               count_ok("parameter_upper", def.parameter_upper.size(), true),
                               count_ok("parameter_kinds", def.parameter_kinds.size(), true),
                               count_ok("parameter_docs", def.parameter_docs.size(), true)})
    if (!e.empty()) {
      if (error) *error = e;
      return nullptr;
    }
  if (def.equations.size() != nx + nz)
    return fail(prefix + ".equations",
                "expected " + std::to_string(nx + nz) + " equations (" + std::to_string(nx) +
                    " differential" + (form == EquationForm::EXPLICIT ? " right-hand sides" : "") +
                    " + " + std::to_string(nz) + " algebraic), got " + std::to_string(def.equations.size()));

  // Names.
  Scope scope;
  const int nin = static_cast<int>(2 * nx + nz + nu + np);
  const int X0 = static_cast<int>(nx), Z0 = static_cast<int>(2 * nx), U0 = static_cast<int>(2 * nx + nz),
            P0 = static_cast<int>(2 * nx + nz + nu);
  scope.xdot0 = 0;
  std::unordered_map<std::string, std::string> where;  // name -> field that declared it
  auto declare = [&](const std::string& f, const std::string& n, Symbol sym) -> std::string {
    if (too_long(n)) return f + ": " + len_msg;
    if (!valid_identifier(n))
      return f + ": '" + n + "' is not a valid name (a letter or '_', then letters, digits, '_')";
    if (n == "pi" || n == "der" || find_function(n))
      return f + ": '" + n + "' is reserved (a function or constant of the language)";
    auto it = where.find(n);
    if (it != where.end()) return f + ": '" + n + "' is declared twice (first as " + it->second + ")";
    where.emplace(n, f);
    scope.map.emplace(n, sym);
    scope.order.push_back(n);
    return "";
  };
  std::string err;
  for (std::size_t i = 0; i < nx && err.empty(); ++i)
    err = declare(prefix + ".states[" + std::to_string(i) + "]", def.states[i],
                  {SymKind::STATE, static_cast<int>(i), X0 + static_cast<int>(i)});
  for (std::size_t i = 0; i < nz && err.empty(); ++i)
    err = declare(prefix + ".algebraic_states[" + std::to_string(i) + "]", def.algebraic_states[i],
                  {SymKind::ALGEBRAIC, static_cast<int>(i), Z0 + static_cast<int>(i)});
  for (std::size_t i = 0; i < nu && err.empty(); ++i)
    err = declare(prefix + ".controls[" + std::to_string(i) + "]", def.controls[i],
                  {SymKind::CONTROL, static_cast<int>(i), U0 + static_cast<int>(i)});
  std::vector<ParameterInfo> params(np);
  for (std::size_t i = 0; i < np && err.empty(); ++i) {
    const std::string I = "[" + std::to_string(i) + "]";
    err = declare(prefix + ".parameters" + I, def.parameters[i],
                  {SymKind::PARAMETER, static_cast<int>(i), P0 + static_cast<int>(i)});
    if (!err.empty()) break;
    ParameterInfo& pi = params[i];
    pi.name = def.parameters[i];
    pi.default_value = def.parameter_defaults[i];
    pi.lower = def.parameter_lower.empty() ? -HUGE_VAL : def.parameter_lower[i];
    pi.upper = def.parameter_upper.empty() ? HUGE_VAL : def.parameter_upper[i];
    pi.kind = ParameterKind::PHYSICAL;
    if (!def.parameter_docs.empty()) pi.doc = def.parameter_docs[i];
    const std::string kind = def.parameter_kinds.empty() ? "physical" : def.parameter_kinds[i];
    if (too_long(pi.doc)) err = prefix + ".parameter_docs" + I + ": " + len_msg;
    else if (kind == "online") pi.kind = ParameterKind::ONLINE;
    else if (kind != "physical")
      err = prefix + ".parameter_kinds" + I + ": must be \"physical\" or \"online\", got \"" +
            kind.substr(0, 64) + "\" (a defined model's dimensions come from its lists)";
    if (!err.empty()) break;
    if (std::isnan(pi.lower)) err = prefix + ".parameter_lower" + I + ": must not be nan";
    else if (std::isnan(pi.upper)) err = prefix + ".parameter_upper" + I + ": must not be nan";
    else if (pi.lower > pi.upper)
      err = prefix + ".parameter_lower" + I + ": " + num(pi.lower) + " is above the upper bound " + num(pi.upper);
    else if (!std::isfinite(pi.default_value))
      err = prefix + ".parameter_defaults" + I + " (" + pi.name + "): must be finite, got " + num(pi.default_value);
    else if (pi.default_value < pi.lower || pi.default_value > pi.upper)
      err = prefix + ".parameter_defaults" + I + " (" + pi.name + "): " + num(pi.default_value) +
            " is outside the admissible range [" + num(pi.lower) + ", " + num(pi.upper) + "]";
  }
  if (!err.empty()) {
    if (error) *error = err;
    return nullptr;
  }

  std::vector<std::uint8_t> input_flags(static_cast<std::size_t>(nin), 0);
  for (int i = 0; i < X0; ++i) input_flags[i] = USES_XDOT;
  for (int i = Z0; i < U0; ++i) input_flags[i] = USES_Z;
  for (int i = U0; i < P0; ++i) input_flags[i] = USES_U;
  try {
    Graph g(nin, input_flags, limits.max_operations);
    // Definitions, in order.
    for (std::size_t i = 0; i < def.definitions.size(); ++i) {
      field = prefix + ".definitions[" + std::to_string(i) + "]";
      if (too_long(def.definitions[i])) return fail(field, len_msg);
      int node = -1;
      std::string name;
      try {
        node = Parser(def.definitions[i], scope, g, limits.max_depth).named(&name);
      } catch (const Failure& f) {
        return fail(field, f.msg);
      }
      err = declare(field, name, {SymKind::DEFINITION, static_cast<int>(i), node});
      if (!err.empty()) {
        if (error) *error = err;
        return nullptr;
      }
    }
    // Equations -> residual rows.
    std::vector<int> rows;
    for (std::size_t i = 0; i < def.equations.size(); ++i) {
      field = prefix + ".equations[" + std::to_string(i) + "]";
      if (too_long(def.equations[i])) return fail(field, len_msg);
      const bool rhs = form == EquationForm::EXPLICIT && i < nx;
      int node = -1;
      try {
        node = Parser(def.equations[i], scope, g, limits.max_depth).equation(!rhs);
      } catch (const Failure& f) {
        return fail(field, f.msg);
      }
      if (form == EquationForm::EXPLICIT && (g.at(node).flags & USES_XDOT))
        return fail(field, std::string("uses der(); in the explicit form ") +
                               (rhs ? "equation " + std::to_string(i) + " is the right-hand side F in der(" +
                                          def.states[i] + ") = F"
                                    : "algebraic equations g = 0 do not use der()"));
      if (rhs) node = g.binary(Op::SUB, static_cast<int>(i), node);
      rows.push_back(node);
    }
    // Outputs.
    std::vector<int> outs;
    std::unordered_set<std::string> out_names;
    auto model = std::make_shared<CompiledModel>();
    for (std::size_t i = 0; i < def.outputs.size(); ++i) {
      field = prefix + ".outputs[" + std::to_string(i) + "]";
      if (too_long(def.outputs[i])) return fail(field, len_msg);
      int node = -1;
      std::string name;
      try {
        node = Parser(def.outputs[i], scope, g, limits.max_depth).named(&name);
      } catch (const Failure& f) {
        return fail(field, f.msg);
      }
      if (!out_names.insert(name).second) return fail(field, "output '" + name + "' is declared twice");
      const auto fl = g.at(node).flags;
      if (fl & (USES_XDOT | USES_Z))
        return fail(field, std::string("depends on ") +
                                               ((fl & USES_XDOT) ? "der()" : "an algebraic state") +
                                               "; outputs are functions of the states x, controls u and parameters p");
      outs.push_back(node);
      model->info.output_names.push_back(name);
      model->info.output_uses_u.push_back((fl & USES_U) != 0);
    }
    field = prefix;
    Compiler c{g, limits, 0, {}};
    std::vector<char> reach;
    model->residual = c.build_tape(rows, reach);
    std::vector<int> cm(static_cast<std::size_t>(nin), -1);
    for (int i = 0; i < P0; ++i) cm[i] = i;
    model->residual_states = c.build_plan(rows, reach, cm, P0);
    for (int i = P0; i < nin; ++i) cm[i] = i;
    model->residual_all = c.build_plan(rows, reach, cm, nin);
    model->outputs = c.build_tape(outs, reach);
    std::fill(cm.begin(), cm.end(), -1);
    for (int i = 0; i < static_cast<int>(nx); ++i) cm[X0 + i] = i;
    for (int i = 0; i < static_cast<int>(nu); ++i) cm[U0 + i] = static_cast<int>(nx) + i;
    model->outputs_states = c.build_plan(outs, reach, cm, static_cast<int>(nx + nu));
    for (int i = 0; i < static_cast<int>(np); ++i) cm[P0 + i] = static_cast<int>(nx + nu) + i;
    model->outputs_all = c.build_plan(outs, reach, cm, static_cast<int>(nx + nu + np));
    model->operations = g.operations();
    // Symbolic Jacobians (the derivatives as nodes of the same graph): over the limits,
    // the colored forward mode stays the only way (residual_sym/outputs_sym empty).
    auto symbolic = [&](const std::vector<int>& roots, const std::vector<int>& colmap, int n_columns,
                        expr::SymbolicJacobian& J) {
      try {
        const auto grads = symbolic_gradients(g, roots, colmap, limits.max_derivative_entries);
        std::vector<int> all = roots;
        J.rows = static_cast<int>(roots.size());
        J.n_columns = n_columns;
        J.row_begin.push_back(0);
        for (const auto& gr : grads) {
          for (const auto& [col, node] : gr) {
            if (g.at(node).is_const && g.at(node).c == 0.0) continue;  // folded to zero
            J.col.push_back(col);
            all.push_back(node);
          }
          J.row_begin.push_back(static_cast<std::int32_t>(J.col.size()));
        }
        std::vector<char> r;
        J.tape = c.build_tape(all, r, true);
      } catch (const Failure&) {
        J = expr::SymbolicJacobian{};
      }
    };
    std::fill(cm.begin(), cm.end(), -1);
    for (int i = 0; i < P0; ++i) cm[i] = i;
    symbolic(rows, cm, P0, model->residual_sym);
    std::fill(cm.begin(), cm.end(), -1);
    for (int i = 0; i < static_cast<int>(nx); ++i) cm[X0 + i] = i;
    for (int i = 0; i < static_cast<int>(nu); ++i) cm[U0 + i] = static_cast<int>(nx) + i;
    if (!outs.empty()) symbolic(outs, cm, static_cast<int>(nx + nu), model->outputs_sym);
    model->residual_color = color_columns(model->residual_states, &model->residual_colors);
    model->outputs_color = color_columns(model->outputs_states, &model->outputs_colors);
    // Structure: every der(x_i) and z_j must enter some equation (else f_(xdot,z) is singular).
    std::vector<char> used(static_cast<std::size_t>(P0), 0);
    for (int col : model->residual_states.entry_col) used[col] = 1;
    for (std::size_t i = 0; i < nx; ++i)
      if (!used[i])
        return fail(prefix + ".equations", "der(" + def.states[i] +
                                               ") appears in no equation (the DAE must determine every derivative)");
    for (std::size_t j = 0; j < nz; ++j)
      if (!used[Z0 + j])
        return fail(prefix + ".equations", "algebraic state '" + def.algebraic_states[j] +
                                               "' appears in no equation (index > 1 or underdetermined)");
    ModelInfo& info = model->info;
    info.name = def.name.empty() ? "expression" : def.name;
    info.nx = static_cast<int>(nx);
    info.nz = static_cast<int>(nz);
    info.nu = static_cast<int>(nu);
    info.parameters = std::move(params);
    info.state_names = def.states;
    info.algebraic_names = def.algebraic_states;
    info.control_names = def.controls;
    model->form = form;
    if (limits.native_code)  // where this fails, the interpreter runs the tape
      for (Tape* t : {&model->residual, &model->outputs, &model->residual_sym.tape, &model->outputs_sym.tape})
        expr::build_native(*t);
    return model;
  } catch (const Failure& f) {
    return fail(field, f.msg);
  } catch (const std::bad_alloc&) {
    return fail(field, "out of memory while compiling");
  }
}

// ----------------------------------------------------------------------------- evaluation

namespace {
// The value of one instruction (SINCOS also writes its cosine slot).
inline double eval_value(Op op, double a, double b, double* s, std::int32_t bslot) {
  if (op == Op::SINCOS) {
    double r;
    ::sincos(a, &r, &s[bslot]);
    return r;
  }
  return scalar_op(op, a, b);
}
}  // namespace

// The operations the machine code calls out for (native.cpp): eval_value, as interpret().
void expr::native_detail::eval_other(double* s, std::int32_t op, std::int32_t dst, std::int32_t a,
                                     std::int32_t b) {
  s[dst] = eval_value(static_cast<Op>(op), s[a], s[b], s, b);
}

void expr::Tape::forward(double* s) const {
  if (native_entry != nullptr) {
    std::copy(constants.begin(), constants.end(), s + const_slot0);
    native_entry(s);
    return;
  }
  interpret(s);
}

void expr::Tape::interpret(double* s) const {
  std::copy(constants.begin(), constants.end(), s + const_slot0);
  const Instruction* p = ins.data();
  const Instruction* const end = p + ins.size();
  if (p == end) return;
#if defined(__GNUC__)
  // Direct threading (GCC/clang labels as values): the arithmetic operations dispatch the
  // next instruction from their own indirect jump, which the branch predictor learns per
  // operation (one shared switch jump mispredicts much more often on a long program);
  // ~1.3x on the delta robot's programs. The rest go through eval_value().
  static_assert(static_cast<int>(Op::SINCOS) == 27, "the label table lists every Op in order");
  static const void* const kLabels[28] = {
      &&l_add, &&l_sub, &&l_mul, &&l_div, &&l_neg, &&l_sq, &&l_other, &&l_other, &&l_other, &&l_other,
      &&l_other, &&l_other, &&l_other, &&l_other, &&l_other, &&l_other, &&l_other, &&l_other, &&l_other, &&l_other,
      &&l_other, &&l_other, &&l_other, &&l_other, &&l_other, &&l_other, &&l_other, &&l_other};
#define LIFTMPC_NEXT()                                  \
  do {                                                  \
    if (++p == end) return;                             \
    goto* kLabels[static_cast<std::uint8_t>(p->op)];    \
  } while (0)
  goto* kLabels[static_cast<std::uint8_t>(p->op)];
l_add:
  s[p->dst] = s[p->a] + s[p->b];
  LIFTMPC_NEXT();
l_sub:
  s[p->dst] = s[p->a] - s[p->b];
  LIFTMPC_NEXT();
l_mul:
  s[p->dst] = s[p->a] * s[p->b];
  LIFTMPC_NEXT();
l_div:
  s[p->dst] = s[p->a] / s[p->b];
  LIFTMPC_NEXT();
l_neg:
  s[p->dst] = -s[p->a];
  LIFTMPC_NEXT();
l_sq: {
  const double a = s[p->a];
  s[p->dst] = a * a;
  LIFTMPC_NEXT();
}
l_other:
  s[p->dst] = eval_value(p->op, s[p->a], s[p->b], s, p->b);
  LIFTMPC_NEXT();
#undef LIFTMPC_NEXT
#else
  for (; p != end; ++p) s[p->dst] = eval_value(p->op, s[p->a], s[p->b], s, p->b);
#endif
}

namespace {
// Value and local partials of one instruction.
inline double eval_partials(Op op, double a, double b, double& da, double& db) {
  double r;
  da = 0.0;
  db = 0.0;
  switch (op) {
    case Op::ADD: r = a + b; da = 1.0; db = 1.0; break;
    case Op::SUB: r = a - b; da = 1.0; db = -1.0; break;
    case Op::MUL: r = a * b; da = b; db = a; break;
    case Op::DIV: r = a / b; da = 1.0 / b; db = -r / b; break;
    case Op::NEG: r = -a; da = -1.0; break;
    case Op::SQ: r = a * a; da = 2.0 * a; break;
    case Op::POWC: r = std::pow(a, b); da = b * std::pow(a, b - 1.0); break;
    case Op::POW:
      r = std::pow(a, b);
      da = b * std::pow(a, b - 1.0);
      db = r == 0.0 ? 0.0 : r * std::log(a);
      break;
    case Op::SIN: {
      double c;
      ::sincos(a, &r, &c);  // one call for the value and the partial
      da = c;
      break;
    }
    case Op::COS: {
      double sn;
      ::sincos(a, &sn, &r);
      da = -sn;
      break;
    }
    case Op::TAN: r = std::tan(a); da = 1.0 + r * r; break;
    case Op::ASIN: r = std::asin(a); da = 1.0 / std::sqrt(1.0 - a * a); break;
    case Op::ACOS: r = std::acos(a); da = -1.0 / std::sqrt(1.0 - a * a); break;
    case Op::ATAN: r = std::atan(a); da = 1.0 / (1.0 + a * a); break;
    case Op::ATAN2: {
      r = std::atan2(a, b);
      const double q = a * a + b * b;
      da = b / q;
      db = -a / q;
      break;
    }
    case Op::SINH: r = std::sinh(a); da = std::cosh(a); break;
    case Op::COSH: r = std::cosh(a); da = std::sinh(a); break;
    case Op::TANH: r = std::tanh(a); da = 1.0 - r * r; break;
    case Op::EXP: r = std::exp(a); da = r; break;
    case Op::LOG: r = std::log(a); da = 1.0 / a; break;
    case Op::SQRT: r = std::sqrt(a); da = 0.5 / r; break;
    case Op::ABS: r = std::abs(a); da = a > 0.0 ? 1.0 : (a < 0.0 ? -1.0 : 0.0); break;
    case Op::MIN: r = std::min(a, b); (b < a ? db : da) = 1.0; break;
    case Op::MAX: r = std::max(a, b); (a < b ? db : da) = 1.0; break;
    case Op::SIGN: r = a > 0.0 ? 1.0 : (a < 0.0 ? -1.0 : 0.0); break;
    case Op::NLT: r = !(b < a) ? 1.0 : 0.0; break;
    case Op::POWLOG:
      r = a == 0.0 ? 0.0 : a * std::log(b);
      if (a != 0.0) da = std::log(b), db = a / b;
      break;
    default: r = NAN; break;  // SINCOS: only in the symbolic tapes, evaluated by forward()
  }
  return r;
}
}  // namespace

template <int K>
void expr::Tape::forward_tangents(double* s, double* T) const {
  std::copy(constants.begin(), constants.end(), s + const_slot0);
  for (const Instruction& in : ins) {
    double da, db;
    s[in.dst] = eval_partials(in.op, s[in.a], s[in.b], da, db);
    const double* ta = T + static_cast<std::ptrdiff_t>(in.a) * K;
    const double* tb = T + static_cast<std::ptrdiff_t>(in.b) * K;
    double* td = T + static_cast<std::ptrdiff_t>(in.dst) * K;
    double v[K];
    if (db == 0.0) {
      for (int j = 0; j < K; ++j) v[j] = da * ta[j];
    } else {
      for (int j = 0; j < K; ++j) v[j] = da * ta[j] + db * tb[j];
    }
    for (int j = 0; j < K; ++j) td[j] = v[j];
  }
}
template void expr::Tape::forward_tangents<4>(double*, double*) const;
template void expr::Tape::forward_tangents<8>(double*, double*) const;
template void expr::Tape::forward_tangents<16>(double*, double*) const;
template void expr::Tape::forward_tangents<24>(double*, double*) const;
template void expr::Tape::forward_tangents<32>(double*, double*) const;

void expr::Tape::forward_partials(double* s, double* d) const {
  std::copy(constants.begin(), constants.end(), s + const_slot0);
  for (const Instruction& in : ins) {
    s[in.dst] = eval_partials(in.op, s[in.a], s[in.b], d[0], d[1]);
    d += 2;
  }
}

void expr::GradPlan::propagate(const double* partials, double* grad) const {
  const std::int32_t* D = dst.data();
  const std::int32_t* S = src.data();
  for (const Step& st : steps) {
    switch (st.kind) {
      case ASSIGN: {
        const double p = partials[st.partial];
        for (std::int32_t k = st.begin; k < st.end; ++k) grad[D[k]] = p * grad[S[k]];
        break;
      }
      case ACCUMULATE: {
        const double p = partials[st.partial];
        for (std::int32_t k = st.begin; k < st.end; ++k) grad[D[k]] += p * grad[S[k]];
        break;
      }
      case ZERO:
        std::fill(grad + st.begin, grad + st.end, 0.0);
        break;
    }
  }
}

}  // namespace liftmpc
