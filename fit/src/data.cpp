#include "liftmpc/fit/data.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace liftmpc::fit {
namespace {

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> f;
  std::string cur;
  for (char ch : line) {
    if (ch == ',') {
      f.push_back(cur);
      cur.clear();
    } else {
      cur += ch;
    }
  }
  f.push_back(cur);
  for (auto& s : f) {
    const auto b = s.find_first_not_of(" \t\r");
    const auto e = s.find_last_not_of(" \t\r");
    s = b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
  }
  return f;
}

std::string fmt(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

}  // namespace

const std::vector<std::string>& experiment_columns() {
  static const std::vector<std::string> cols = {"t",  "theta1", "theta2", "theta3", "px", "py", "pz",
                                                "T1", "T2",     "T3",     "u1",     "u2", "u3"};
  return cols;
}

bool parse_named_csv(const std::string& text, const std::string& source, int min_samples, NamedTable* out,
                     std::string* error) {
  auto fail = [&](const std::string& msg) {
    if (error) *error = msg;
    return false;
  };
  std::istringstream in(text);
  std::string line;
  int lineno = 0;
  NamedTable tab;
  int t_col = -1;
  while (std::getline(in, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const auto first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;
    const std::vector<std::string> fields = split(line);
    const std::string where = source + ":" + std::to_string(lineno);
    if (tab.names.empty()) {
      tab.names = fields;
      for (std::size_t j = 0; j < fields.size(); ++j) {
        if (fields[j].empty()) return fail(where + ": header: column " + std::to_string(j + 1) + " has no name");
        for (std::size_t k = 0; k < j; ++k)
          if (fields[k] == fields[j]) return fail(where + ": header: duplicate column '" + fields[j] + "'");
        if (fields[j] == "t") t_col = static_cast<int>(j);
      }
      if (t_col < 0) return fail(source + ": header: missing column 't'");
      continue;
    }
    if (fields.size() != tab.names.size())
      return fail(where + ": expected " + std::to_string(tab.names.size()) + " fields (as in the header), got " +
                  std::to_string(fields.size()));
    std::vector<double> row(fields.size());
    for (std::size_t r = 0; r < fields.size(); ++r) {
      const std::string& f = fields[r];
      const std::string col = "column '" + tab.names[r] + "'";
      if (f.empty()) return fail(where + ": " + col + ": empty value");
      char* end = nullptr;
      errno = 0;
      const double v = std::strtod(f.c_str(), &end);
      if (end != f.c_str() + f.size()) return fail(where + ": " + col + ": not a number ('" + f + "')");
      if (!std::isfinite(v)) return fail(where + ": " + col + ": not a finite number ('" + f + "')");
      row[r] = v;
    }
    const double t = row[static_cast<std::size_t>(t_col)];
    if (!tab.rows.empty() && !(t > tab.rows.back()[static_cast<std::size_t>(t_col)]))
      return fail(where + ": column 't': " + fmt(t) + " is not greater than the previous time " +
                  fmt(tab.rows.back()[static_cast<std::size_t>(t_col)]) + " (times must be strictly increasing)");
    tab.rows.push_back(std::move(row));
  }
  if (tab.names.empty()) return fail(source + ": no header line (expected column names, 't' among them)");
  if (static_cast<int>(tab.rows.size()) < min_samples)
    return fail(source + ": too few samples: " + std::to_string(tab.rows.size()) + " (at least " +
                std::to_string(min_samples) + " needed)");
  *out = std::move(tab);
  return true;
}

int NamedTable::column(const std::string& name) const {
  for (std::size_t j = 0; j < names.size(); ++j)
    if (names[j] == name) return static_cast<int>(j);
  return -1;
}

bool parse_experiment_csv(const std::string& text, const std::string& source, int min_samples,
                          Experiment* out, std::string* error) {
  NamedTable tab;
  if (!parse_named_csv(text, source, min_samples, &tab, error)) {
    if (error && error->find("no header line") != std::string::npos)
      *error = source + ": no header line (expected: t,theta1,...,u3)";
    return false;
  }
  const auto& req = experiment_columns();
  std::vector<std::size_t> col_of(req.size());
  for (std::size_t r = 0; r < req.size(); ++r) {
    const int c = tab.column(req[r]);
    if (c < 0) {
      if (error) *error = source + ": header: missing column '" + req[r] + "'";
      return false;
    }
    col_of[r] = static_cast<std::size_t>(c);
  }
  const int n = tab.samples();
  out->t.resize(n);
  out->y.resize(6, n);
  out->T.resize(3, n);
  out->u.resize(3, n);
  for (int i = 0; i < n; ++i) {
    const auto& row = tab.rows[static_cast<std::size_t>(i)];
    out->t[i] = row[col_of[0]];
    for (int j = 0; j < 6; ++j) out->y(j, i) = row[col_of[1 + j]];
    for (int j = 0; j < 3; ++j) out->T(j, i) = row[col_of[7 + j]];
    for (int j = 0; j < 3; ++j) out->u(j, i) = row[col_of[10 + j]];
  }
  return true;
}

bool read_text_file(const std::string& path, std::string* text, std::string* error) {
  std::ifstream f(path, std::ios::binary);
  if (!f) {
    if (error) *error = path + ": cannot open file";
    return false;
  }
  std::ostringstream ss;
  ss << f.rdbuf();
  *text = ss.str();
  return true;
}

bool load_experiment_csv(const std::string& path, int min_samples, Experiment* out, std::string* error) {
  std::string text;
  return read_text_file(path, &text, error) && parse_experiment_csv(text, path, min_samples, out, error);
}

std::string format_experiment_csv(const Experiment& e, const std::vector<std::string>& comments) {
  std::string s;
  for (const auto& c : comments) s += "# " + c + "\n";
  const auto& cols = experiment_columns();
  for (std::size_t j = 0; j < cols.size(); ++j) s += (j ? "," : "") + cols[j];
  s += "\n";
  for (int i = 0; i < e.samples(); ++i) {
    s += fmt(e.t[i]);
    for (int j = 0; j < 6; ++j) s += "," + fmt(e.y(j, i));
    for (int j = 0; j < 3; ++j) s += "," + fmt(e.T(j, i));
    for (int j = 0; j < 3; ++j) s += "," + fmt(e.u(j, i));
    s += "\n";
  }
  return s;
}

}  // namespace liftmpc::fit
