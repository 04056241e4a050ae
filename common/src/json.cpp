// JSON forms of the plain structs (see liftmpc/json.hpp and docs/ocp.md).
#include "liftmpc/json.hpp"

#include <cmath>
#include <cstdint>
#include <fstream>
#include <limits>
#include <new>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace liftmpc {
namespace {

using Json = nlohmann::ordered_json;  // keeps the key order of the documented format

/// Largest {"diag": [...]} accepted: its dense n x n form is allocated.
constexpr std::size_t kMaxDiag = 4096;
/// Deepest nesting accepted in the input (the format itself needs 4).
constexpr int kMaxDepth = 64;

struct Failure {
  std::string message;
};

[[noreturn]] void fail(const std::string& path, const std::string& reason) {
  throw Failure{(path.empty() ? std::string("json") : path) + ": " + reason};
}

std::string sub(const std::string& path, const std::string& key) { return path.empty() ? key : path + "." + key; }
std::string idx(const std::string& path, std::size_t i) { return path + "[" + std::to_string(i) + "]"; }

std::string type_of(const Json& j) {
  if (j.is_number_float()) return "number " + j.dump();
  if (j.is_number()) return "integer " + j.dump();
  if (j.is_string()) {
    std::string s = j.get<std::string>();
    if (s.size() > 40) s = s.substr(0, 40) + "...";
    return "string \"" + s + "\"";
  }
  return j.type_name();
}

// ---------------------------------------------------------------- readers

double read_double(const Json& j, const std::string& path) {
  if (j.is_number()) return j.get<double>();
  if (j.is_string()) {
    const auto& s = j.get_ref<const std::string&>();
    if (s == "inf" || s == "+inf") return std::numeric_limits<double>::infinity();
    if (s == "-inf") return -std::numeric_limits<double>::infinity();
    if (s == "nan") return std::numeric_limits<double>::quiet_NaN();
  }
  fail(path, "expected a number (or \"inf\", \"-inf\", \"nan\"), got " + type_of(j));
}

int64_t read_integer(const Json& j, const std::string& path, int64_t lo, int64_t hi, const char* what) {
  if (j.is_number_unsigned()) {
    const auto v = j.get<uint64_t>();
    if (v > static_cast<uint64_t>(hi)) fail(path, std::string("out of range for ") + what + " (" + j.dump() + ")");
    return static_cast<int64_t>(v);
  }
  if (j.is_number_integer()) {
    const auto v = j.get<int64_t>();
    if (v < lo || v > hi) fail(path, std::string("out of range for ") + what + " (" + j.dump() + ")");
    return v;
  }
  fail(path, std::string("expected ") + what + ", got " + type_of(j));
}

int32_t read_int32(const Json& j, const std::string& path) {
  return static_cast<int32_t>(read_integer(j, path, std::numeric_limits<int32_t>::min(),
                                           std::numeric_limits<int32_t>::max(), "a 32-bit integer"));
}

uint64_t read_uint64(const Json& j, const std::string& path) {
  if (j.is_number_unsigned()) return j.get<uint64_t>();
  if (j.is_number_integer()) fail(path, "expected a non-negative integer, got " + j.dump());
  fail(path, "expected a non-negative integer, got " + type_of(j));
}

int64_t read_int64(const Json& j, const std::string& path) {
  return read_integer(j, path, std::numeric_limits<int64_t>::min(), std::numeric_limits<int64_t>::max(),
                      "a 64-bit integer");
}

std::string read_string(const Json& j, const std::string& path) {
  if (!j.is_string()) fail(path, "expected a string, got " + type_of(j));
  return j.get<std::string>();
}

const Json& require_array(const Json& j, const std::string& path) {
  if (!j.is_array()) fail(path, "expected an array, got " + type_of(j));
  return j;
}

std::vector<double> read_doubles(const Json& j, const std::string& path) {
  require_array(j, path);
  std::vector<double> v;
  v.reserve(j.size());
  for (std::size_t i = 0; i < j.size(); ++i) v.push_back(read_double(j[i], idx(path, i)));
  return v;
}

std::vector<int32_t> read_int32s(const Json& j, const std::string& path) {
  require_array(j, path);
  std::vector<int32_t> v;
  v.reserve(j.size());
  for (std::size_t i = 0; i < j.size(); ++i) v.push_back(read_int32(j[i], idx(path, i)));
  return v;
}

std::vector<std::string> read_strings(const Json& j, const std::string& path) {
  require_array(j, path);
  std::vector<std::string> v;
  v.reserve(j.size());
  for (std::size_t i = 0; i < j.size(); ++i) v.push_back(read_string(j[i], idx(path, i)));
  return v;
}

/// Reads an object key by key; finish() rejects every key that was not asked for.
class ObjectReader {
 public:
  ObjectReader(const Json& j, std::string path) : j_(j), path_(std::move(path)) {
    if (!j.is_object()) fail(path_, "expected an object, got " + type_of(j));
  }
  template <class F>
  void opt(const char* key, F&& f) {
    known_.push_back(key);
    auto it = j_.find(key);
    if (it != j_.end()) f(*it, sub(path_, key));
  }
  bool has(const char* key) const { return j_.contains(key); }
  void finish() const {
    for (auto it = j_.begin(); it != j_.end(); ++it) {
      bool ok = false;
      for (const auto& k : known_) ok = ok || k == it.key();
      if (!ok) {
        std::string list;
        for (const auto& k : known_) list += (list.empty() ? "" : ", ") + k;
        fail(sub(path_, it.key()), "unknown key (expected one of: " + list + ")");
      }
    }
  }

 private:
  const Json& j_;
  std::string path_;
  std::vector<std::string> known_;
};

Matrix read_matrix(const Json& j, const std::string& path) {
  Matrix m;
  if (j.is_array()) {
    if (j.empty()) return m;
    std::size_t cols = 0;
    for (std::size_t r = 0; r < j.size(); ++r) {
      const std::string rp = idx(path, r);
      if (!j[r].is_array()) fail(rp, "expected a row (array of numbers), got " + type_of(j[r]));
      if (r == 0) cols = j[r].size();
      else if (j[r].size() != cols)
        fail(rp, "row has " + std::to_string(j[r].size()) + " values, row 0 has " + std::to_string(cols));
    }
    if (j.size() > static_cast<std::size_t>(std::numeric_limits<int32_t>::max()) ||
        cols > static_cast<std::size_t>(std::numeric_limits<int32_t>::max()))
      fail(path, "too many rows or columns");
    m.rows = static_cast<int32_t>(j.size());
    m.cols = static_cast<int32_t>(cols);
    m.data.reserve(j.size() * cols);
    for (std::size_t r = 0; r < j.size(); ++r)
      for (std::size_t c = 0; c < cols; ++c) m.data.push_back(read_double(j[r][c], idx(idx(path, r), c)));
    return m;
  }
  if (!j.is_object())
    fail(path, "expected a matrix ([[row], ...], {\"rows\", \"cols\", \"data\"} or {\"diag\"}), got " + type_of(j));
  if (j.contains("diag")) {
    ObjectReader o(j, path);
    o.opt("diag", [&](const Json& v, const std::string& p) {
      require_array(v, p);
      if (v.size() > kMaxDiag)
        fail(p, "more than " + std::to_string(kMaxDiag) + " values (" + std::to_string(v.size()) + ")");
      m = Matrix::diagonal(read_doubles(v, p));
    });
    o.finish();
    return m;
  }
  ObjectReader o(j, path);
  bool has_rows = false, has_cols = false;
  o.opt("rows", [&](const Json& v, const std::string& p) { m.rows = read_int32(v, p); has_rows = true; });
  o.opt("cols", [&](const Json& v, const std::string& p) { m.cols = read_int32(v, p); has_cols = true; });
  o.opt("data", [&](const Json& v, const std::string& p) { m.data = read_doubles(v, p); });
  o.finish();
  if (!has_rows) fail(sub(path, "rows"), "missing (a {rows, cols, data} matrix needs all three)");
  if (!has_cols) fail(sub(path, "cols"), "missing (a {rows, cols, data} matrix needs all three)");
  // data.size() != rows * cols is kept as is: check_ocp reports it with the field name.
  return m;
}

template <class E, std::size_t K>
E read_enum(const Json& j, const std::string& path, const std::pair<const char*, E> (&table)[K]) {
  if (j.is_string()) {
    const auto& s = j.get_ref<const std::string&>();
    for (const auto& [name, value] : table)
      if (s == name) return value;
  } else if (j.is_number_integer()) {
    return static_cast<E>(read_int32(j, path));  // out-of-range values are reported by the validation
  }
  std::string list;
  for (const auto& [name, value] : table) list += (list.empty() ? "\"" : ", \"") + std::string(name) + "\"";
  fail(path, "expected one of " + list + ", got " + type_of(j));
}

constexpr std::pair<const char*, IntegratorScheme> kSchemes[] = {
    {"standard", IntegratorScheme::STANDARD},
    {"exact", IntegratorScheme::EXACT_LIFTED},
    {"reuse", IntegratorScheme::INEXACT_REUSE},
    {"simplified", IntegratorScheme::SIMPLIFIED_NEWTON},
    {"single", IntegratorScheme::SINGLE_NEWTON},
};
constexpr std::pair<const char*, SolverMode> kModes[] = {{"rti", SolverMode::RTI}, {"sqp", SolverMode::SQP}};
constexpr std::pair<const char*, SolveStatus> kSolveStatuses[] = {
    {"SUCCESS", SolveStatus::SUCCESS},
    {"MAX_ITERATIONS", SolveStatus::MAX_ITERATIONS},
    {"QP_INFEASIBLE", SolveStatus::QP_INFEASIBLE},
    {"QP_MAX_ITERATIONS", SolveStatus::QP_MAX_ITERATIONS},
    {"NUMERICAL_ERROR", SolveStatus::NUMERICAL_ERROR},
    {"INVALID_INPUT", SolveStatus::INVALID_INPUT},
    {"UNKNOWN_OCP", SolveStatus::UNKNOWN_OCP},
    {"NOT_READY", SolveStatus::NOT_READY},
};
constexpr std::pair<const char*, OcpStatusCode> kStatusCodes[] = {
    {"ACCEPTED", OcpStatusCode::ACCEPTED},
    {"REJECTED", OcpStatusCode::REJECTED},
    {"REMOVED", OcpStatusCode::REMOVED},
    {"FAILED", OcpStatusCode::FAILED},
};

template <class E, std::size_t K>
Json write_enum(E v, const std::pair<const char*, E> (&table)[K]) {
  for (const auto& [name, value] : table)
    if (value == v) return Json(name);
  return Json(static_cast<int32_t>(v));  // not a named value: keep it exact
}

Bounds read_bounds(const Json& j, const std::string& path) {
  Bounds b;
  ObjectReader o(j, path);
  o.opt("idx", [&](const Json& v, const std::string& p) { b.idx = read_int32s(v, p); });
  o.opt("lower", [&](const Json& v, const std::string& p) { b.lower = read_doubles(v, p); });
  o.opt("upper", [&](const Json& v, const std::string& p) { b.upper = read_doubles(v, p); });
  o.finish();
  return b;
}

// Field readers: each assigns one member.
#define LIFTMPC_F(key, member, reader) \
  o.opt(key, [&](const Json& v, const std::string& p) { member = reader(v, p); })

void read_def(const Json& j, OcpDefinition& d) {
  ObjectReader o(j, "");
  LIFTMPC_F("id", d.id, read_string);
  LIFTMPC_F("model", d.model, read_string);
  LIFTMPC_F("model_parameters", d.model_parameters, read_doubles);
  LIFTMPC_F("N", d.N, read_int32);
  LIFTMPC_F("Ts", d.Ts, read_double);
  o.opt("integrator", [&](const Json& v, const std::string& path) {
    ObjectReader o(v, path);
    auto& s = d.integrator;
    o.opt("scheme", [&](const Json& v, const std::string& p) { s.scheme = read_enum(v, p, kSchemes); });
    LIFTMPC_F("stages", s.stages, read_int32);
    LIFTMPC_F("steps", s.steps, read_int32);
    LIFTMPC_F("newton_iterations", s.newton_iterations, read_int32);
    o.finish();
  });
  o.opt("cost", [&](const Json& v, const std::string& path) {
    ObjectReader o(v, path);
    auto& c = d.cost;
    LIFTMPC_F("Vx", c.Vx, read_matrix);
    LIFTMPC_F("Vu", c.Vu, read_matrix);
    LIFTMPC_F("outputs", c.outputs, read_strings);
    LIFTMPC_F("W", c.W, read_matrix);
    LIFTMPC_F("yref", c.yref, read_doubles);
    LIFTMPC_F("Vx_N", c.Vx_N, read_matrix);
    LIFTMPC_F("outputs_N", c.outputs_N, read_strings);
    LIFTMPC_F("W_N", c.W_N, read_matrix);
    LIFTMPC_F("yref_N", c.yref_N, read_doubles);
    o.finish();
  });
  o.opt("constraints", [&](const Json& v, const std::string& path) {
    ObjectReader o(v, path);
    auto& k = d.constraints;
    LIFTMPC_F("x", k.x, read_bounds);
    LIFTMPC_F("u", k.u, read_bounds);
    LIFTMPC_F("D", k.D, read_matrix);
    LIFTMPC_F("lower_D", k.lower_D, read_doubles);
    LIFTMPC_F("upper_D", k.upper_D, read_doubles);
    LIFTMPC_F("x_N", k.x_N, read_bounds);
    o.finish();
  });
  o.opt("options", [&](const Json& v, const std::string& path) {
    ObjectReader o(v, path);
    auto& s = d.options;
    o.opt("mode", [&](const Json& v, const std::string& p) { s.mode = read_enum(v, p, kModes); });
    LIFTMPC_F("max_sqp_iterations", s.max_sqp_iterations, read_int32);
    LIFTMPC_F("sqp_tolerance", s.sqp_tolerance, read_double);
    LIFTMPC_F("max_qp_iterations", s.max_qp_iterations, read_int32);
    LIFTMPC_F("hessian_regularization", s.hessian_regularization, read_double);
    o.finish();
  });
  LIFTMPC_F("x_init", d.x_init, read_doubles);
  LIFTMPC_F("u_init", d.u_init, read_doubles);
  o.finish();
}

void read_est(const Json& j, StateEstimate& e) {
  ObjectReader o(j, "");
  LIFTMPC_F("ocp_id", e.ocp_id, read_string);
  LIFTMPC_F("sequence", e.sequence, read_uint64);
  LIFTMPC_F("stamp_ns", e.stamp_ns, read_int64);
  LIFTMPC_F("x0", e.x0, read_doubles);
  LIFTMPC_F("yref", e.yref, read_doubles);
  LIFTMPC_F("yref_N", e.yref_N, read_doubles);
  LIFTMPC_F("parameters", e.parameters, read_doubles);
  o.finish();
}

void read_sol(const Json& j, RtiSolution& s) {
  ObjectReader o(j, "");
  LIFTMPC_F("ocp_id", s.ocp_id, read_string);
  LIFTMPC_F("sequence", s.sequence, read_uint64);
  LIFTMPC_F("stamp_ns", s.stamp_ns, read_int64);
  o.opt("status", [&](const Json& v, const std::string& p) { s.status = read_enum(v, p, kSolveStatuses); });
  LIFTMPC_F("message", s.message, read_string);
  LIFTMPC_F("u0", s.u0, read_doubles);
  LIFTMPC_F("U", s.U, read_doubles);
  LIFTMPC_F("X", s.X, read_doubles);
  o.opt("stats", [&](const Json& v, const std::string& path) {
    ObjectReader o(v, path);
    auto& t = s.stats;
    LIFTMPC_F("feedback_us", t.feedback_us, read_double);
    LIFTMPC_F("preparation_us", t.preparation_us, read_double);
    LIFTMPC_F("integration_us", t.integration_us, read_double);
    LIFTMPC_F("condensing_us", t.condensing_us, read_double);
    LIFTMPC_F("qp_us", t.qp_us, read_double);
    LIFTMPC_F("total_us", t.total_us, read_double);
    LIFTMPC_F("qp_iterations", t.qp_iterations, read_int32);
    LIFTMPC_F("sqp_iterations", t.sqp_iterations, read_int32);
    LIFTMPC_F("kkt_residual", t.kkt_residual, read_double);
    LIFTMPC_F("cost", t.cost, read_double);
    o.finish();
  });
  o.finish();
}

void read_status(const Json& j, OcpStatus& s) {
  ObjectReader o(j, "");
  LIFTMPC_F("ocp_id", s.ocp_id, read_string);
  o.opt("code", [&](const Json& v, const std::string& p) { s.code = read_enum(v, p, kStatusCodes); });
  LIFTMPC_F("message", s.message, read_string);
  o.opt("dims", [&](const Json& v, const std::string& path) {
    ObjectReader o(v, path);
    auto& d = s.dims;
    LIFTMPC_F("nx", d.nx, read_int32);
    LIFTMPC_F("nz", d.nz, read_int32);
    LIFTMPC_F("nu", d.nu, read_int32);
    LIFTMPC_F("np", d.np, read_int32);
    LIFTMPC_F("ny", d.ny, read_int32);
    LIFTMPC_F("ny_N", d.ny_N, read_int32);
    LIFTMPC_F("N", d.N, read_int32);
    o.finish();
  });
  o.finish();
}
#undef LIFTMPC_F

/// Parses with duplicate-key and depth checks; throws Failure.
Json parse(const std::string& text) {
  struct Frame {
    std::set<std::string> keys;
    std::string last;
    bool object;
  };
  std::vector<Frame> stack;
  std::string problem;
  auto path_of = [&](const std::string& key) {
    std::string p;
    for (std::size_t i = 0; i + 1 < stack.size(); ++i)
      if (stack[i].object) p = sub(p, stack[i].last);
    return sub(p, key);
  };
  Json::parser_callback_t cb = [&](int depth, Json::parse_event_t ev, Json& parsed) {
    using E = Json::parse_event_t;
    if (depth > kMaxDepth && problem.empty())
      problem = "json: nested deeper than " + std::to_string(kMaxDepth) + " levels";
    switch (ev) {
      case E::object_start: stack.push_back({{}, {}, true}); break;
      case E::array_start: stack.push_back({{}, {}, false}); break;
      case E::object_end:
      case E::array_end:
        if (!stack.empty()) stack.pop_back();
        break;
      case E::key:
        if (!stack.empty() && parsed.is_string()) {
          const std::string k = parsed.get<std::string>();
          if (!stack.back().keys.insert(k).second && problem.empty())
            problem = path_of(k) + ": duplicate key";
          stack.back().last = k;
        }
        break;
      case E::value: break;
    }
    return true;
  };
  Json j;
  try {
    j = Json::parse(text, cb, true, false);
  } catch (const Json::parse_error& e) {
    std::string w = e.what();
    const auto pos = w.find("] ");
    throw Failure{"json: " + (pos == std::string::npos ? w : w.substr(pos + 2))};
  }
  if (!problem.empty()) throw Failure{problem};
  return j;
}

template <class T, class R>
bool parse_into(const std::string& text, T& out, std::string* error, R reader) {
  try {
    T v{};
    reader(parse(text), v);
    out = std::move(v);
    return true;
  } catch (const Failure& f) {
    if (error) *error = f.message;
  } catch (const std::bad_alloc&) {
    if (error) *error = "json: out of memory";
  } catch (const std::exception& e) {
    if (error) *error = std::string("json: ") + e.what();
  }
  return false;
}

// ---------------------------------------------------------------- writers

Json wd(double v) {
  if (std::isnan(v)) return Json("nan");
  if (std::isinf(v)) return Json(v > 0 ? "inf" : "-inf");
  return Json(v);
}

Json wv(const std::vector<double>& v) {
  Json a = Json::array();
  for (double x : v) a.push_back(wd(x));
  return a;
}

template <class T>
Json wv_plain(const std::vector<T>& v) {
  Json a = Json::array();
  for (const auto& x : v) a.push_back(x);
  return a;
}

Json wm(const Matrix& m) {
  const bool consistent = m.rows >= 0 && m.cols >= 0 &&
                          static_cast<int64_t>(m.data.size()) == static_cast<int64_t>(m.rows) * m.cols;
  if (consistent && m.rows == 0 && m.cols == 0) return Json::array();
  if (consistent && m.rows > 0 && m.cols > 0) {
    bool diagonal = m.rows == m.cols;
    for (int32_t r = 0; diagonal && r < m.rows; ++r)
      for (int32_t c = 0; diagonal && c < m.cols; ++c)
        if (r != c && (m(r, c) != 0.0 || std::signbit(m(r, c)))) diagonal = false;
    if (diagonal && m.rows > 1) {
      std::vector<double> d;
      for (int32_t i = 0; i < m.rows; ++i) d.push_back(m(i, i));
      Json o = Json::object();
      o["diag"] = wv(d);
      return o;
    }
    Json a = Json::array();
    for (int32_t r = 0; r < m.rows; ++r) {
      Json row = Json::array();
      for (int32_t c = 0; c < m.cols; ++c) row.push_back(wd(m(r, c)));
      a.push_back(std::move(row));
    }
    return a;
  }
  Json o = Json::object();
  o["rows"] = m.rows;
  o["cols"] = m.cols;
  o["data"] = wv(m.data);
  return o;
}

Json wb(const Bounds& b) {
  Json o = Json::object();
  o["idx"] = wv_plain(b.idx);
  o["lower"] = wv(b.lower);
  o["upper"] = wv(b.upper);
  return o;
}

bool is_scalar(const Json& j) { return !j.is_array() && !j.is_object(); }

/// Pretty printer: arrays of scalars on one line, everything else indented.
void print(const Json& j, int indent, int level, std::string& out) {
  const std::string pad(static_cast<std::size_t>(indent * (level + 1)), ' ');
  const std::string pad0(static_cast<std::size_t>(indent * level), ' ');
  if (j.is_object()) {
    if (j.empty()) { out += "{}"; return; }
    out += "{\n";
    bool first = true;
    for (auto it = j.begin(); it != j.end(); ++it) {
      if (!first) out += ",\n";
      first = false;
      out += pad + Json(it.key()).dump() + ": ";
      print(it.value(), indent, level + 1, out);
    }
    out += "\n" + pad0 + "}";
  } else if (j.is_array()) {
    bool flat = true;
    for (const auto& e : j) flat = flat && is_scalar(e);
    if (flat) {
      out += "[";
      for (std::size_t i = 0; i < j.size(); ++i) out += (i ? ", " : "") + j[i].dump();
      out += "]";
      return;
    }
    out += "[\n";
    for (std::size_t i = 0; i < j.size(); ++i) {
      if (i) out += ",\n";
      out += pad;
      print(j[i], indent, level + 1, out);
    }
    out += "\n" + pad0 + "]";
  } else {
    out += j.dump();
  }
}

std::string dump(const Json& j, int indent) {
  if (indent < 0) return j.dump();
  std::string out;
  print(j, indent, 0, out);
  out += "\n";
  return out;
}

}  // namespace

std::string to_json(const OcpDefinition& d, int indent) {
  Json j = Json::object();
  j["id"] = d.id;
  j["model"] = d.model;
  j["model_parameters"] = wv(d.model_parameters);
  j["N"] = d.N;
  j["Ts"] = wd(d.Ts);
  Json& ig = j["integrator"] = Json::object();
  ig["scheme"] = write_enum(d.integrator.scheme, kSchemes);
  ig["stages"] = d.integrator.stages;
  ig["steps"] = d.integrator.steps;
  ig["newton_iterations"] = d.integrator.newton_iterations;
  Json& c = j["cost"] = Json::object();
  c["Vx"] = wm(d.cost.Vx);
  c["Vu"] = wm(d.cost.Vu);
  c["outputs"] = wv_plain(d.cost.outputs);
  c["W"] = wm(d.cost.W);
  c["yref"] = wv(d.cost.yref);
  c["Vx_N"] = wm(d.cost.Vx_N);
  c["outputs_N"] = wv_plain(d.cost.outputs_N);
  c["W_N"] = wm(d.cost.W_N);
  c["yref_N"] = wv(d.cost.yref_N);
  Json& k = j["constraints"] = Json::object();
  k["x"] = wb(d.constraints.x);
  k["u"] = wb(d.constraints.u);
  k["D"] = wm(d.constraints.D);
  k["lower_D"] = wv(d.constraints.lower_D);
  k["upper_D"] = wv(d.constraints.upper_D);
  k["x_N"] = wb(d.constraints.x_N);
  Json& o = j["options"] = Json::object();
  o["mode"] = write_enum(d.options.mode, kModes);
  o["max_sqp_iterations"] = d.options.max_sqp_iterations;
  o["sqp_tolerance"] = wd(d.options.sqp_tolerance);
  o["max_qp_iterations"] = d.options.max_qp_iterations;
  o["hessian_regularization"] = wd(d.options.hessian_regularization);
  j["x_init"] = wv(d.x_init);
  j["u_init"] = wv(d.u_init);
  return dump(j, indent);
}

std::string to_json(const StateEstimate& e, int indent) {
  Json j = Json::object();
  j["ocp_id"] = e.ocp_id;
  j["sequence"] = e.sequence;
  j["stamp_ns"] = e.stamp_ns;
  j["x0"] = wv(e.x0);
  j["yref"] = wv(e.yref);
  j["yref_N"] = wv(e.yref_N);
  j["parameters"] = wv(e.parameters);
  return dump(j, indent);
}

std::string to_json(const RtiSolution& s, int indent) {
  Json j = Json::object();
  j["ocp_id"] = s.ocp_id;
  j["sequence"] = s.sequence;
  j["stamp_ns"] = s.stamp_ns;
  j["status"] = write_enum(s.status, kSolveStatuses);
  j["message"] = s.message;
  j["u0"] = wv(s.u0);
  j["U"] = wv(s.U);
  j["X"] = wv(s.X);
  Json& t = j["stats"] = Json::object();
  t["feedback_us"] = wd(s.stats.feedback_us);
  t["preparation_us"] = wd(s.stats.preparation_us);
  t["integration_us"] = wd(s.stats.integration_us);
  t["condensing_us"] = wd(s.stats.condensing_us);
  t["qp_us"] = wd(s.stats.qp_us);
  t["total_us"] = wd(s.stats.total_us);
  t["qp_iterations"] = s.stats.qp_iterations;
  t["sqp_iterations"] = s.stats.sqp_iterations;
  t["kkt_residual"] = wd(s.stats.kkt_residual);
  t["cost"] = wd(s.stats.cost);
  return dump(j, indent);
}

std::string to_json(const OcpStatus& s, int indent) {
  Json j = Json::object();
  j["ocp_id"] = s.ocp_id;
  j["code"] = write_enum(s.code, kStatusCodes);
  j["message"] = s.message;
  Json& d = j["dims"] = Json::object();
  d["nx"] = s.dims.nx;
  d["nz"] = s.dims.nz;
  d["nu"] = s.dims.nu;
  d["np"] = s.dims.np;
  d["ny"] = s.dims.ny;
  d["ny_N"] = s.dims.ny_N;
  d["N"] = s.dims.N;
  return dump(j, indent);
}

bool from_json(const std::string& text, OcpDefinition& out, std::string* error) {
  return parse_into(text, out, error, read_def);
}
bool from_json(const std::string& text, StateEstimate& out, std::string* error) {
  return parse_into(text, out, error, read_est);
}
bool from_json(const std::string& text, RtiSolution& out, std::string* error) {
  return parse_into(text, out, error, read_sol);
}
bool from_json(const std::string& text, OcpStatus& out, std::string* error) {
  return parse_into(text, out, error, read_status);
}

bool read_text_file(const std::string& path, std::string* text, std::string* error) {
  std::ifstream f(path, std::ios::binary);
  if (!f) {
    if (error) *error = path + ": cannot open file";
    return false;
  }
  std::ostringstream ss;
  ss << f.rdbuf();
  if (f.bad()) {
    if (error) *error = path + ": read error";
    return false;
  }
  if (text) *text = ss.str();
  return true;
}

}  // namespace liftmpc
