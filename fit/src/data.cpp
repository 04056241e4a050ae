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

bool parse_experiment_csv(const std::string& text, const std::string& source, int min_samples,
                          Experiment* out, std::string* error) {
  auto fail = [&](const std::string& msg) {
    if (error) *error = msg;
    return false;
  };
  const auto& req = experiment_columns();
  std::istringstream in(text);
  std::string line;
  int lineno = 0;
  std::vector<std::string> header;
  std::vector<int> col_of(req.size(), -1);  // required column -> field index
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const auto first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;
    const std::vector<std::string> fields = split(line);
    const std::string where = source + ":" + std::to_string(lineno);
    if (header.empty()) {
      header = fields;
      for (std::size_t j = 0; j < header.size(); ++j) {
        for (std::size_t k = 0; k < j; ++k)
          if (header[k] == header[j]) return fail(where + ": header: duplicate column '" + header[j] + "'");
        for (std::size_t r = 0; r < req.size(); ++r)
          if (header[j] == req[r]) col_of[r] = static_cast<int>(j);
      }
      for (std::size_t r = 0; r < req.size(); ++r)
        if (col_of[r] < 0) return fail(source + ": header: missing column '" + req[r] + "'");
      continue;
    }
    if (fields.size() != header.size())
      return fail(where + ": expected " + std::to_string(header.size()) + " fields (as in the header), got " +
                  std::to_string(fields.size()));
    std::vector<double> row(req.size());
    for (std::size_t r = 0; r < req.size(); ++r) {
      const std::string& s = fields[static_cast<std::size_t>(col_of[r])];
      const std::string col = "column '" + req[r] + "'";
      if (s.empty()) return fail(where + ": " + col + ": empty value");
      char* end = nullptr;
      errno = 0;
      const double v = std::strtod(s.c_str(), &end);
      if (end != s.c_str() + s.size()) return fail(where + ": " + col + ": not a number ('" + s + "')");
      if (!std::isfinite(v)) return fail(where + ": " + col + ": not a finite number ('" + s + "')");
      row[r] = v;
    }
    if (!rows.empty() && !(row[0] > rows.back()[0]))
      return fail(where + ": column 't': " + fmt(row[0]) + " is not greater than the previous time " +
                  fmt(rows.back()[0]) + " (times must be strictly increasing)");
    rows.push_back(std::move(row));
  }
  if (header.empty()) return fail(source + ": no header line (expected: t,theta1,...,u3)");
  if (static_cast<int>(rows.size()) < min_samples)
    return fail(source + ": too few samples: " + std::to_string(rows.size()) + " (at least " +
                std::to_string(min_samples) + " needed)");
  const int n = static_cast<int>(rows.size());
  out->t.resize(n);
  out->y.resize(6, n);
  out->T.resize(3, n);
  out->u.resize(3, n);
  for (int i = 0; i < n; ++i) {
    out->t[i] = rows[i][0];
    for (int j = 0; j < 6; ++j) out->y(j, i) = rows[i][1 + j];
    for (int j = 0; j < 3; ++j) out->T(j, i) = rows[i][7 + j];
    for (int j = 0; j < 3; ++j) out->u(j, i) = rows[i][10 + j];
  }
  return true;
}

bool load_experiment_csv(const std::string& path, int min_samples, Experiment* out, std::string* error) {
  std::ifstream f(path, std::ios::binary);
  if (!f) {
    if (error) *error = path + ": cannot open file";
    return false;
  }
  std::ostringstream ss;
  ss << f.rdbuf();
  return parse_experiment_csv(ss.str(), path, min_samples, out, error);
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
