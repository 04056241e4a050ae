// The recorded-experiment CSV of liftmpc-fit (format: docs/fit.md, "Data format").
//
//   # comment lines start with '#', anywhere
//   t,theta1,theta2,theta3,px,py,pz,T1,T2,T3,u1,u2,u3
//   0,0.0001,...
//
// One row per sample. t [s] strictly increasing; theta (rad) and p (m) are the
// measured (noisy) outputs at t; T (N m) are the commanded motor torques at t
// (known exactly to the controller, no noise); u (N m/s) is the torque rate
// applied on [t, t_next) (zero-order hold; the last row's u is not used).
// Columns are found by name (any order); extra columns are ignored.
//
// All functions are pure and thread-safe.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace liftmpc::fit {

struct Experiment {
  std::vector<double> t;  ///< n sample times
  Eigen::MatrixXd y;      ///< 6 x n: theta1..3, px, py, pz (measured)
  Eigen::MatrixXd T;      ///< 3 x n: commanded torques
  Eigen::MatrixXd u;      ///< 3 x n: torque rates (zero-order hold)
  int samples() const { return static_cast<int>(t.size()); }
};

/// A CSV of named numeric columns: '#' comment lines anywhere, one header line
/// of distinct names with a time column "t", then rows of finite numbers with t
/// strictly increasing (the same rules and messages as the experiment format).
struct NamedTable {
  std::vector<std::string> names;         ///< header, in file order
  std::vector<std::vector<double>> rows;  ///< one per sample, names.size() values
  int samples() const { return static_cast<int>(rows.size()); }
  /// Index of a column, -1 when absent.
  int column(const std::string& name) const;
};
bool parse_named_csv(const std::string& text, const std::string& source, int min_samples, NamedTable* out,
                     std::string* error);
/// The whole file; false and "PATH: cannot open file".
bool read_text_file(const std::string& path, std::string* text, std::string* error);

/// The required columns, in the order written.
const std::vector<std::string>& experiment_columns();

/// Parses CSV text. `source` names the input in messages (e.g. the file name).
/// Errors name the line and column: "data.csv:17: column 'px': not a finite
/// number ('nan')", "data.csv: header: missing column 'pz'", "data.csv:18:
/// column 't': 0.17 is not greater than the previous time 0.17", "data.csv: too
/// few samples: 4 (at least 10 needed)".
bool parse_experiment_csv(const std::string& text, const std::string& source, int min_samples,
                          Experiment* out, std::string* error);

/// Reads and parses a file.
bool load_experiment_csv(const std::string& path, int min_samples, Experiment* out, std::string* error);

/// CSV text (17 significant digits) with the given comment lines (without '#').
std::string format_experiment_csv(const Experiment& e, const std::vector<std::string>& comments);

}  // namespace liftmpc::fit
