// The DDS conversions, driven by the plain structs' field descriptions
// (liftmpc/types.hpp): every field is copied to / from the generated member of
// the same name, recursively. Nothing here names a field.
#include "liftmpc/dds/convert.hpp"

#include <string>
#include <type_traits>
#include <vector>

namespace liftmpc::dds {
namespace {

template <class T>
struct IsVector : std::false_type {};
template <class T>
struct IsVector<std::vector<T>> : std::true_type {};

/// A sequence of described structs (ServiceDiagnostics::ocps).
template <class T>
constexpr bool kDescribedVector = [] {
  if constexpr (IsVector<T>::value) return Described<typename T::value_type>;
  else return false;
}();

/// The dotted field path of a value being converted, kept on the stack and
/// spelled out only for an error (conversions on the hot path do not allocate).
struct Path {
  const char* name;    ///< nullptr for the root
  const Path* parent;  ///< nullptr for the root
};

std::string spell(const Path& p) {
  if (p.parent == nullptr || p.name == nullptr) return "";
  const std::string up = spell(*p.parent);
  return up.empty() ? std::string(p.name) : up + "." + p.name;
}

template <class E>
void append_enum_error(std::string* error, const Path& path, int32_t value) {
  if (error == nullptr) return;
  if (!error->empty()) *error += "; ";
  *error += spell(path) + ": unknown value " + std::to_string(value) + " (known: " + enum_values_text<E>() + ")";
}

/// Plain -> generated: field by field through the description; enums as int32.
template <class P, class M>
void put(const P& in, M& out) {
  if constexpr (Described<P>) {
    visit_fields(in, [&](const char*, const auto& member, auto get) { put(member, get(out)); });
  } else if constexpr (std::is_enum_v<P>) {
    out = static_cast<int32_t>(in);
  } else if constexpr (kDescribedVector<P>) {
    out.resize(in.size());
    for (std::size_t i = 0; i < in.size(); ++i) put(in[i], out[i]);
  } else {
    out = in;  // scalars, strings, sequences (copy assignment reuses capacity)
  }
}

/// Generated -> plain. Returns false when an enum value is not a named value
/// (appending "path: unknown value ..." to *error); every field is still copied.
template <class P, class M>
bool take(const M& in, P& out, const Path& path, std::string* error) {
  if constexpr (Described<P>) {
    bool ok = true;
    visit_fields(out, [&](const char* name, auto& member, auto get) {
      ok = take(get(in), member, Path{name, &path}, error) && ok;
    });
    return ok;
  } else if constexpr (std::is_enum_v<P>) {
    const int32_t raw = in;
    out = static_cast<P>(raw);
    if (is_named(out)) return true;
    append_enum_error<P>(error, path, raw);
    return false;
  } else if constexpr (kDescribedVector<P>) {
    out.resize(in.size());
    bool ok = true;
    for (std::size_t i = 0; i < in.size(); ++i) ok = take(in[i], out[i], path, error) && ok;
    return ok;
  } else {
    out = in;
    return true;
  }
}

template <class P, class M>
bool take_root(const M& in, P& out, std::string* error) {
  return take(in, out, Path{nullptr, nullptr}, error);
}

}  // namespace

void to_msg(const OcpDefinition& in, msg::OcpDefinition& out) { put(in, out); }
bool from_msg(const msg::OcpDefinition& in, OcpDefinition& out, std::string* error) {
  return take_root(in, out, error);
}

void to_msg(const OcpStatus& in, msg::OcpStatus& out) { put(in, out); }
bool from_msg(const msg::OcpStatus& in, OcpStatus& out, std::string* error) { return take_root(in, out, error); }

void to_msg(const StateEstimate& in, msg::StateEstimate& out) { put(in, out); }
void from_msg(const msg::StateEstimate& in, StateEstimate& out) {
  take_root(in, out, nullptr);  // no enum fields: cannot fail
}

void to_msg(const RtiSolution& in, msg::RtiSolution& out) { put(in, out); }
bool from_msg(const msg::RtiSolution& in, RtiSolution& out, std::string* error) {
  return take_root(in, out, error);
}

void to_msg(const ServiceDiagnostics& in, msg::ServiceDiagnostics& out) { put(in, out); }
void from_msg(const msg::ServiceDiagnostics& in, ServiceDiagnostics& out) { take_root(in, out, nullptr); }

void to_removal_msg(const std::string& ocp_id, msg::OcpRemoval& out) { out.ocp_id(ocp_id); }

void to_msg(const Matrix& in, msg::Matrix& out) { put(in, out); }
void from_msg(const msg::Matrix& in, Matrix& out) { take_root(in, out, nullptr); }
void to_msg(const OcpDimensions& in, msg::OcpDimensions& out) { put(in, out); }
void from_msg(const msg::OcpDimensions& in, OcpDimensions& out) { take_root(in, out, nullptr); }
void to_msg(const SolveStatistics& in, msg::SolveStatistics& out) { put(in, out); }
void from_msg(const msg::SolveStatistics& in, SolveStatistics& out) { take_root(in, out, nullptr); }

}  // namespace liftmpc::dds
