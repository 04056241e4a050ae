// JSON forms of the plain structs (see liftmpc/json.hpp and docs/ocp.md).
#include "liftmpc/json.hpp"

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <cstdint>
#include <fstream>
#include <limits>
#include <new>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <type_traits>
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

template <class E>
E read_enum(const Json& j, const std::string& path) {
  if (j.is_string()) {
    const auto& s = j.get_ref<const std::string&>();
    for (const auto& e : enum_names(E{}))
      if (s == e.name) return e.value;
  } else if (j.is_number_integer()) {
    return static_cast<E>(read_int32(j, path));  // out-of-range values are reported by the validation
  }
  std::string list;
  for (const auto& e : enum_names(E{})) list += (list.empty() ? "\"" : ", \"") + std::string(e.name) + "\"";
  fail(path, "expected one of " + list + ", got " + type_of(j));
}

template <class T>
struct IsVector : std::false_type {};
template <class T>
struct IsVector<std::vector<T>> : std::true_type {};

template <class T>
void read_value(const Json& j, const std::string& path, T& out);

/// A described struct: one key per field (its field description), nothing else.
template <class T>
void read_object(const Json& j, const std::string& path, T& out) {
  ObjectReader o(j, path);
  visit_fields(out, [&](const char* key, auto& member, auto) {
    o.opt(key, [&](const Json& v, const std::string& p) { read_value(v, p, member); });
  });
  o.finish();
}

/// Reads one field value of type T (the JSON form follows from the C++ type).
template <class T>
void read_value(const Json& j, const std::string& path, T& out) {
  if constexpr (std::is_same_v<T, Matrix>) {
    out = read_matrix(j, path);
  } else if constexpr (Described<T>) {
    read_object(j, path, out);
  } else if constexpr (std::is_enum_v<T>) {
    out = read_enum<T>(j, path);
  } else if constexpr (std::is_same_v<T, double>) {
    out = read_double(j, path);
  } else if constexpr (std::is_same_v<T, int32_t>) {
    out = read_int32(j, path);
  } else if constexpr (std::is_same_v<T, uint64_t>) {
    out = read_uint64(j, path);
  } else if constexpr (std::is_same_v<T, int64_t>) {
    out = read_int64(j, path);
  } else if constexpr (std::is_same_v<T, std::string>) {
    out = read_string(j, path);
  } else if constexpr (IsVector<T>::value) {
    require_array(j, path);
    T v;
    v.reserve(j.size());
    for (std::size_t i = 0; i < j.size(); ++i) read_value(j[i], idx(path, i), v.emplace_back());
    out = std::move(v);
  } else {
    static_assert(!sizeof(T), "no JSON form for this field type: add it to read_value and write_value");
  }
}

/// Where the first number of `text` that does not fit a double starts, as "line L,
/// column C" (both from 1); empty when there is none. Only called after nlohmann's
/// lexer reported a number overflow, which carries no position.
std::string overflowing_number_position(const std::string& text) {
  bool in_string = false;
  std::size_t line = 1, line_start = 0;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\n') {
      ++line;
      line_start = i + 1;
      continue;
    }
    if (in_string) {
      if (c == '\\') ++i;
      else if (c == '"') in_string = false;
      continue;
    }
    if (c == '"') {
      in_string = true;
      continue;
    }
    if (c == '-' || (c >= '0' && c <= '9')) {
      std::size_t j = i;
      while (j < text.size() && (std::isdigit(static_cast<unsigned char>(text[j])) || text[j] == '-' ||
                                 text[j] == '+' || text[j] == '.' || text[j] == 'e' || text[j] == 'E'))
        ++j;
      const std::string token = text.substr(i, j - i);
      const double v = std::strtod(token.c_str(), nullptr);
      if (std::isinf(v))
        return "line " + std::to_string(line) + ", column " + std::to_string(i - line_start + 1) + " ('" +
               (token.size() > 40 ? token.substr(0, 40) + "..." : token) + "')";
      i = j - 1;
    }
  }
  return "";
}

/// Parses with duplicate-key and depth checks; throws Failure.
Json parse(const std::string& text) {
  struct Frame {
    std::set<std::string> keys;
    std::string last;
    bool object;
    std::size_t count = 0;  ///< arrays: elements completed so far
  };
  std::vector<Frame> stack;
  std::string problem;
  auto path_of = [&](const std::string& key) {
    std::string p;
    for (std::size_t i = 0; i + 1 < stack.size(); ++i)
      if (stack[i].object) p = sub(p, stack[i].last);
    return sub(p, key);
  };
  // The path of the value being read now (the lexer stopped inside it).
  auto current_path = [&] {
    std::string p;
    for (const Frame& f : stack) p = f.object ? sub(p, f.last) : idx(p, f.count);
    return p.empty() ? std::string("json") : p;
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
        if (!stack.empty() && !stack.back().object) ++stack.back().count;
        break;
      case E::key:
        if (!stack.empty() && parsed.is_string()) {
          const std::string k = parsed.get<std::string>();
          if (!stack.back().keys.insert(k).second && problem.empty())
            problem = path_of(k) + ": duplicate key";
          stack.back().last = k;
        }
        break;
      case E::value:
        if (!stack.empty() && !stack.back().object) ++stack.back().count;
        break;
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
  } catch (const Json::out_of_range&) {
    // A number beyond the double range (nlohmann: "number overflow parsing ..."):
    // name the field and where the number is.
    const std::string where = overflowing_number_position(text);
    throw Failure{current_path() + ": number outside the range of a double (magnitude above " +
                  "1.7976931348623157e308)" + (where.empty() ? std::string() : " at " + where)};
  }
  if (!problem.empty()) throw Failure{problem};
  return j;
}

template <class T>
bool parse_into(const std::string& text, T& out, std::string* error) {
  try {
    T v{};
    read_object(parse(text), "", v);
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

template <class E>
Json write_enum(E v) {
  if (const char* name = enum_name(v)) return Json(name);
  return Json(static_cast<int32_t>(v));  // not a named value: keep it exact
}

/// Writes one field value of type T (the inverse of read_value).
template <class T>
Json write_value(const T& v) {
  if constexpr (std::is_same_v<T, Matrix>) {
    return wm(v);
  } else if constexpr (Described<T>) {
    Json o = Json::object();
    visit_fields(v, [&](const char* key, const auto& member, auto) { o[key] = write_value(member); });
    return o;
  } else if constexpr (std::is_enum_v<T>) {
    return write_enum(v);
  } else if constexpr (std::is_same_v<T, double>) {
    return wd(v);
  } else if constexpr (IsVector<T>::value) {
    Json a = Json::array();
    for (const auto& x : v) a.push_back(write_value(x));
    return a;
  } else {
    static_assert(std::is_integral_v<T> || std::is_same_v<T, std::string>,
                  "no JSON form for this field type: add it to read_value and write_value");
    return Json(v);
  }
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

std::string to_json(const OcpDefinition& d, int indent) { return dump(write_value(d), indent); }
std::string to_json(const StateEstimate& e, int indent) { return dump(write_value(e), indent); }
std::string to_json(const RtiSolution& s, int indent) { return dump(write_value(s), indent); }
std::string to_json(const OcpStatus& s, int indent) { return dump(write_value(s), indent); }
std::string to_json(const ServiceDiagnostics& d, int indent) { return dump(write_value(d), indent); }

bool from_json(const std::string& text, OcpDefinition& out, std::string* error) {
  return parse_into(text, out, error);
}
bool from_json(const std::string& text, StateEstimate& out, std::string* error) {
  return parse_into(text, out, error);
}
bool from_json(const std::string& text, RtiSolution& out, std::string* error) {
  return parse_into(text, out, error);
}
bool from_json(const std::string& text, OcpStatus& out, std::string* error) {
  return parse_into(text, out, error);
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
