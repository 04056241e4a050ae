// The one-contract rule: the field descriptions of liftmpc/types.hpp (which
// drive JSON and the DDS conversions) and idl/liftmpc.idl list the same
// structs, the same fields in the same order with corresponding types, and the
// IDL enum constants are the values of the C++ enum tables.
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include "liftmpc/types.hpp"

using namespace liftmpc;

namespace {

struct Member {
  std::string type;  ///< IDL spelling, whitespace-normalized, bounds removed
  std::string name;  ///< escaped identifiers (_sequence) unescaped
  bool key = false;
  bool operator==(const Member&) const = default;
};
using StructList = std::map<std::string, std::vector<Member>>;

// ------------------------------------------------------------ the C++ side

template <class T>
struct IsVector : std::false_type {};
template <class T>
struct IsVector<std::vector<T>> : std::true_type {};

// Names of the described structs (as in the IDL).
template <class T>
std::string struct_name() {
  if constexpr (std::is_same_v<T, Matrix>) return "Matrix";
  else if constexpr (std::is_same_v<T, IntegratorSettings>) return "IntegratorSettings";
  else if constexpr (std::is_same_v<T, CostDefinition>) return "CostDefinition";
  else if constexpr (std::is_same_v<T, Bounds>) return "Bounds";
  else if constexpr (std::is_same_v<T, ConstraintsDefinition>) return "ConstraintsDefinition";
  else if constexpr (std::is_same_v<T, SolverOptions>) return "SolverOptions";
  else if constexpr (std::is_same_v<T, ModelDefinition>) return "ModelDefinition";
  else if constexpr (std::is_same_v<T, OcpDefinition>) return "OcpDefinition";
  else if constexpr (std::is_same_v<T, StateEstimate>) return "StateEstimate";
  else if constexpr (std::is_same_v<T, SolveStatistics>) return "SolveStatistics";
  else if constexpr (std::is_same_v<T, RtiSolution>) return "RtiSolution";
  else if constexpr (std::is_same_v<T, OcpDimensions>) return "OcpDimensions";
  else if constexpr (std::is_same_v<T, OcpStatus>) return "OcpStatus";
  else if constexpr (std::is_same_v<T, OcpDiagnostics>) return "OcpDiagnostics";
  else if constexpr (std::is_same_v<T, ServiceDiagnostics>) return "ServiceDiagnostics";
  else static_assert(!sizeof(T), "a new described struct: add its name here");
}

/// The IDL type a C++ field type travels as.
template <class T>
std::string idl_type() {
  if constexpr (Described<T>) return struct_name<T>();
  else if constexpr (std::is_enum_v<T>) {
    static_assert(std::is_same_v<std::underlying_type_t<T>, int32_t>);
    return "long";
  } else if constexpr (std::is_same_v<T, int32_t>) return "long";
  else if constexpr (std::is_same_v<T, int64_t>) return "long long";
  else if constexpr (std::is_same_v<T, uint64_t>) return "unsigned long long";
  else if constexpr (std::is_same_v<T, double>) return "double";
  else if constexpr (std::is_same_v<T, std::string>) return "string";
  else if constexpr (IsVector<T>::value) return "sequence<" + idl_type<typename T::value_type>() + ">";
  else static_assert(!sizeof(T), "no IDL type for this C++ field type");
}

template <class T>
void describe(StructList& out) {
  std::vector<Member> m;
  T probe{};
  visit_fields(probe, [&](const char* name, auto& member, auto) {
    const std::string n = name;
    // Keyed structs: the id member is the DDS key (the instance), nothing else is
    // (ServiceDiagnostics: service_name; OcpDiagnostics names its OCP `ocp`, unkeyed).
    const bool key = (n == "id" || n == "ocp_id" || n == "service_name");
    m.push_back({idl_type<std::remove_cvref_t<decltype(member)>>(), n, key});
  });
  out[struct_name<T>()] = m;
}

StructList cpp_structs() {
  StructList s;
  describe<Matrix>(s);
  describe<IntegratorSettings>(s);
  describe<CostDefinition>(s);
  describe<Bounds>(s);
  describe<ConstraintsDefinition>(s);
  describe<SolverOptions>(s);
  describe<ModelDefinition>(s);
  describe<OcpDefinition>(s);
  describe<StateEstimate>(s);
  describe<SolveStatistics>(s);
  describe<RtiSolution>(s);
  describe<OcpDimensions>(s);
  describe<OcpStatus>(s);
  describe<OcpDiagnostics>(s);
  describe<ServiceDiagnostics>(s);
  // IDL-only wire type (no plain struct: dds::to_removal_msg builds it from an id).
  s["OcpRemoval"] = {{"string", "ocp_id", true}};
  return s;
}

// ------------------------------------------------------------ the IDL side

std::string strip_comments(const std::string& t) {
  std::string out;
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (t.compare(i, 2, "//") == 0) {
      while (i < t.size() && t[i] != '\n') ++i;
      out += '\n';
    } else if (t.compare(i, 2, "/*") == 0) {
      const auto e = t.find("*/", i + 2);
      i = e == std::string::npos ? t.size() : e + 1;
      out += ' ';
    } else {
      out += t[i];
    }
  }
  return out;
}

std::string squeeze(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (std::isspace(static_cast<unsigned char>(c))) {
      if (!out.empty() && out.back() != ' ') out += ' ';
    } else {
      out += c;
    }
  }
  while (!out.empty() && out.back() == ' ') out.pop_back();
  // "sequence < double >" -> "sequence<double>"
  std::string t;
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (out[i] == ' ' && ((i + 1 < out.size() && (out[i + 1] == '<' || out[i + 1] == '>' || out[i + 1] == ',')) ||
                          (!t.empty() && (t.back() == '<' || t.back() == ','))))
      continue;
    t += out[i];
  }
  return t;
}

/// Removes bounds: string<128> -> string, sequence<double,4096> -> sequence<double>.
std::string unbounded(const std::string& type) {
  std::string out;
  for (std::size_t i = 0; i < type.size(); ++i) {
    if (type[i] == ',' ) {  // sequence bound
      while (i < type.size() && type[i] != '>') ++i;
      out += '>';
      continue;
    }
    if (type[i] == '<' && type.compare(0, i, "string") == 0) break;  // string bound
    if (type[i] == '<' && i >= 6 && type.compare(i - 6, 6, "string") == 0 && i + 1 < type.size() &&
        std::isdigit(static_cast<unsigned char>(type[i + 1]))) {
      while (i < type.size() && type[i] != '>') ++i;
      continue;
    }
    out += type[i];
  }
  return out;
}

struct Idl {
  StructList structs;
  std::map<std::string, long> constants;  ///< const long NAME = value;
  std::vector<std::string> problems;      ///< unparsable members
};

Idl parse_idl(const std::string& text) {
  Idl idl;
  const std::string t = strip_comments(text);
  std::size_t pos = 0;
  while (true) {
    const auto c = t.find("const long ", pos);
    if (c == std::string::npos) break;
    const auto semi = t.find(';', c);
    std::string decl = t.substr(c + 11, semi - c - 11);
    const auto eq = decl.find('=');
    idl.constants[squeeze(decl.substr(0, eq))] = std::stol(decl.substr(eq + 1));
    pos = semi;
  }
  pos = 0;
  while (true) {
    const auto s = t.find("struct ", pos);
    if (s == std::string::npos) break;
    const auto open = t.find('{', s);
    const auto close = t.find('}', open);
    const std::string name = squeeze(t.substr(s + 7, open - s - 7));
    std::vector<Member> members;
    std::stringstream body(t.substr(open + 1, close - open - 1));
    std::string decl;
    while (std::getline(body, decl, ';')) {
      decl = squeeze(decl);
      if (decl.empty()) continue;
      Member m;
      while (!decl.empty() && decl[0] == '@') {  // annotations
        const auto sp = decl.find(' ');
        if (decl.compare(0, 4, "@key") == 0) m.key = true;
        else idl.problems.push_back(name + ": annotation " + decl.substr(0, sp) + " (only @key is used)");
        decl = sp == std::string::npos ? "" : decl.substr(sp + 1);
      }
      const auto sp = decl.rfind(' ');
      if (sp == std::string::npos) {
        idl.problems.push_back(name + ": cannot read member \"" + decl + "\"");
        continue;
      }
      m.type = unbounded(decl.substr(0, sp));
      m.name = decl.substr(sp + 1);
      if (!m.name.empty() && m.name[0] == '_') m.name.erase(0, 1);  // IDL escaped identifier
      members.push_back(m);
    }
    idl.structs[name] = members;
    pos = close;
  }
  return idl;
}

std::string show(const std::vector<Member>& ms) {
  std::string s;
  for (const auto& m : ms) s += (s.empty() ? "" : ", ") + std::string(m.key ? "@key " : "") + m.type + " " + m.name;
  return "{" + s + "}";
}

std::string upper(std::string s) {
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

/// The IDL constant of each enum value: prefix + upper-case name ("MODE_RTI",
/// "SOLVE_SUCCESS"); schemes: "SCHEME_" + the table's enumerator ("SCHEME_EXACT_LIFTED").
template <class E>
std::string idl_constant(const std::string& prefix, const E& e) {
  if constexpr (std::is_same_v<E, SchemeInfo>) return prefix + e.enumerator;
  else return prefix + upper(e.name);
}

template <class Enum>
void compare_enum(const Idl& idl, const std::string& prefix, std::vector<std::string>& out) {
  std::map<std::string, long> idl_values, cpp_values;
  for (const auto& [name, value] : idl.constants)
    if (name.compare(0, prefix.size(), prefix) == 0) idl_values[name] = value;
  for (const auto& e : enum_names(Enum{})) cpp_values[idl_constant(prefix, e)] = static_cast<long>(e.value);
  if (idl_values != cpp_values) {
    std::string i, c;
    for (const auto& [n, v] : idl_values) i += " " + n + "=" + std::to_string(v);
    for (const auto& [n, v] : cpp_values) c += " " + n + "=" + std::to_string(v);
    out.push_back("constants " + prefix + "*: IDL" + i + " vs C++ table" + c);
  }
}

/// Every disagreement between the IDL text and the C++ field descriptions.
std::vector<std::string> mismatches(const std::string& idl_text) {
  std::vector<std::string> out;
  const Idl idl = parse_idl(idl_text);
  out = idl.problems;
  const StructList cpp = cpp_structs();
  for (const auto& [name, members] : cpp) {
    auto it = idl.structs.find(name);
    if (it == idl.structs.end()) {
      out.push_back(name + ": missing in the IDL");
      continue;
    }
    if (it->second != members)
      out.push_back(name + ": IDL " + show(it->second) + " vs C++ " + show(members));
  }
  for (const auto& [name, members] : idl.structs)
    if (!cpp.count(name)) out.push_back(name + ": in the IDL but has no C++ field description");
  compare_enum<IntegratorScheme>(idl, "SCHEME_", out);
  compare_enum<SolverMode>(idl, "MODE_", out);
  compare_enum<SolveStatus>(idl, "SOLVE_", out);
  compare_enum<OcpStatusCode>(idl, "OCP_", out);
  // The id limit (liftmpc/limits.hpp) is published to other vendors as MAX_ID_LENGTH.
  const auto max_id = idl.constants.find("MAX_ID_LENGTH");
  if (max_id == idl.constants.end() || max_id->second != static_cast<long>(kMaxIdLength))
    out.push_back("MAX_ID_LENGTH: the IDL constant must equal kMaxIdLength = " + std::to_string(kMaxIdLength));
  return out;
}

std::string read_idl() {
  std::ifstream f(LIFTMPC_IDL_FILE);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

std::string replace_once(std::string s, const std::string& from, const std::string& to) {
  const auto p = s.find(from);
  EXPECT_NE(p, std::string::npos) << from;
  if (p != std::string::npos) s.replace(p, from.size(), to);
  return s;
}

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += x + "\n";
  return s;
}

}  // namespace

TEST(Contract, IdlMatchesTheFieldDescriptions) {
  const std::string idl = read_idl();
  ASSERT_FALSE(idl.empty()) << LIFTMPC_IDL_FILE;
  const auto m = mismatches(idl);
  EXPECT_TRUE(m.empty()) << join(m);
  // The parse saw every wire struct.
  EXPECT_EQ(parse_idl(idl).structs.size(), 16u);
}

TEST(Contract, EveryKindOfDisagreementIsFound) {
  const std::string idl = read_idl();
  // Two fields swapped.
  auto m = mismatches(replace_once(idl, "  long stages;             // Gauss-Legendre stages S (1..4)\n  long steps;",
                                   "  long steps;\n  long stages;"));
  ASSERT_EQ(m.size(), 1u) << join(m);
  EXPECT_NE(m[0].find("IntegratorSettings"), std::string::npos) << m[0];
  // A field renamed, a type changed, a field dropped, a field added.
  EXPECT_EQ(mismatches(replace_once(idl, "double sqp_tolerance;", "double sqp_tol;")).size(), 1u);
  EXPECT_EQ(mismatches(replace_once(idl, "double sqp_tolerance;", "float sqp_tolerance;")).size(), 1u);
  EXPECT_EQ(mismatches(replace_once(idl, "  double kkt_residual;\n", "")).size(), 1u);
  EXPECT_EQ(mismatches(replace_once(idl, "  long nx;\n", "  long nx;\n  long nw;\n")).size(), 1u);
  // The key moved, a struct missing, an enum constant missing.
  EXPECT_EQ(mismatches(replace_once(idl, "@key string id;", "string id;")).size(), 1u);
  EXPECT_EQ(mismatches(replace_once(idl, "struct OcpDimensions", "struct OcpDims")).size(), 2u);
  EXPECT_EQ(mismatches(replace_once(idl, "const long SOLVE_NOT_READY = 7;", "")).size(), 1u);
  EXPECT_EQ(mismatches(replace_once(idl, "SCHEME_EXACT_LIFTED = 1", "SCHEME_EXACT = 1")).size(), 1u);
  EXPECT_EQ(mismatches(replace_once(idl, "SCHEME_EXACT_LIFTED = 1", "SCHEME_EXACT_LIFTED = 5")).size(), 1u);
  EXPECT_EQ(mismatches(replace_once(idl, "MAX_ID_LENGTH = 128", "MAX_ID_LENGTH = 256")).size(), 1u);
  // An annotation the interoperability rules forbid.
  EXPECT_EQ(mismatches(replace_once(idl, "  sequence<double> x_init;", "  @optional sequence<double> x_init;")).size(),
            1u);
}

TEST(Contract, BoundsAndEscapesAreRead) {
  const auto idl = parse_idl(
      "struct A { @key string<128> ocp_id; unsigned long long _sequence; sequence< double , 64 > x; "
      "sequence<string<16>> names; };");
  ASSERT_EQ(idl.structs.count("A"), 1u);
  const auto& a = idl.structs.at("A");
  ASSERT_EQ(a.size(), 4u);
  EXPECT_EQ(a[0], (Member{"string", "ocp_id", true}));
  EXPECT_EQ(a[1], (Member{"unsigned long long", "sequence", false}));
  EXPECT_EQ(a[2], (Member{"sequence<double>", "x", false}));
  EXPECT_EQ(a[3], (Member{"sequence<string>", "names", false}));
}

/// Checks that the visited members tile T exactly, in declaration order: a
/// member left out of the description (or listed twice, or out of order) leaves
/// a gap or an overlap. Returns the problems.
template <class T>
std::vector<std::string> coverage() {
  std::vector<std::string> out;
  T t{};
  const auto* base = reinterpret_cast<const unsigned char*>(&t);
  std::size_t end = 0;  // end of the previous member
  visit_fields(t, [&](const char* name, auto& member, auto) {
    using M = std::remove_cvref_t<decltype(member)>;
    const auto offset = static_cast<std::size_t>(reinterpret_cast<const unsigned char*>(&member) - base);
    const std::size_t expected = (end + alignof(M) - 1) / alignof(M) * alignof(M);
    if (offset != expected)
      out.push_back(struct_name<T>() + "." + name + ": at offset " + std::to_string(offset) + ", expected " +
                    std::to_string(expected) + " (a member before it is not described, or the order differs)");
    end = offset + sizeof(M);
  });
  const std::size_t size = (end + alignof(T) - 1) / alignof(T) * alignof(T);
  if (size != sizeof(T))
    out.push_back(struct_name<T>() + ": described members end at " + std::to_string(size) + ", sizeof is " +
                  std::to_string(sizeof(T)) + " (a trailing member is not described)");
  return out;
}

TEST(Contract, FieldDescriptionsCoverEveryMemberInOrder) {
  std::vector<std::string> m;
  for (auto v : {coverage<Matrix>(), coverage<IntegratorSettings>(), coverage<CostDefinition>(), coverage<Bounds>(),
                 coverage<ConstraintsDefinition>(), coverage<SolverOptions>(), coverage<ModelDefinition>(), coverage<OcpDefinition>(),
                 coverage<StateEstimate>(), coverage<SolveStatistics>(), coverage<RtiSolution>(),
                 coverage<OcpDimensions>(), coverage<OcpStatus>(), coverage<OcpDiagnostics>(),
                 coverage<ServiceDiagnostics>()})
    m.insert(m.end(), v.begin(), v.end());
  EXPECT_TRUE(m.empty()) << join(m);
}

namespace {
// A struct whose description forgets a member: coverage() must say so.
struct Forgetful {
  int32_t a = 0;
  double b = 0;
  int32_t c = 0;
  template <class S, class V>
  static void fields(S& s, V&& v) {
    LIFTMPC_FIELD(a);
    LIFTMPC_FIELD(c);
  }
};
struct ForgetsTheLast {
  double a = 0;
  std::vector<double> b;
  template <class S, class V>
  static void fields(S& s, V&& v) {
    LIFTMPC_FIELD(a);
  }
};
template <>
std::string struct_name<Forgetful>() { return "Forgetful"; }
template <>
std::string struct_name<ForgetsTheLast>() { return "ForgetsTheLast"; }
}  // namespace

TEST(Contract, CoverageFindsAForgottenMember) {
  EXPECT_EQ(coverage<Forgetful>().size(), 1u);
  EXPECT_EQ(coverage<ForgetsTheLast>().size(), 1u);
}
