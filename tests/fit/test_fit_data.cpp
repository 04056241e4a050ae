// The experiment CSV and the parameter file: round trip and clear errors for bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "liftmpc/fit/data.hpp"
#include "liftmpc/fit/identify.hpp"

using namespace liftmpc::fit;

namespace {

Experiment small_experiment(int n) {
  Experiment e;
  e.t.resize(n);
  e.y.resize(6, n);
  e.T.resize(3, n);
  e.u.resize(3, n);
  for (int i = 0; i < n; ++i) {
    e.t[i] = 0.01 * i;
    for (int j = 0; j < 6; ++j) e.y(j, i) = std::sin(0.1 * i + j) / 3.0;
    for (int j = 0; j < 3; ++j) e.T(j, i) = 0.03 + 1e-3 * i * (j + 1);
    for (int j = 0; j < 3; ++j) e.u(j, i) = std::cos(0.2 * i + j);
  }
  return e;
}

// Replaces the first occurrence of `from` after the header with `to`.
std::string replace_in_row(std::string text, int row, int col, const std::string& to) {
  std::size_t pos = 0;
  // skip comment lines and header: rows start after the header line
  int line = 0;
  std::size_t start = 0;
  const int target_line = 3 + row;  // 2 comment lines + header
  while (line < target_line) {
    start = text.find('\n', start) + 1;
    ++line;
  }
  pos = start;
  for (int c = 0; c < col; ++c) pos = text.find(',', pos) + 1;
  const std::size_t end = text.find_first_of(",\n", pos);
  return text.replace(pos, end - pos, to);
}

std::string csv(int n) { return format_experiment_csv(small_experiment(n), {"test", "second comment"}); }

}  // namespace

TEST(FitData, RoundTripIsExact) {
  const Experiment e = small_experiment(20);
  Experiment back;
  std::string err;
  ASSERT_TRUE(parse_experiment_csv(format_experiment_csv(e, {"c"}), "x.csv", 10, &back, &err)) << err;
  ASSERT_EQ(back.samples(), 20);
  for (int i = 0; i < 20; ++i) EXPECT_EQ(back.t[i], e.t[i]);
  EXPECT_EQ((back.y - e.y).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((back.T - e.T).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((back.u - e.u).cwiseAbs().maxCoeff(), 0.0);
}

TEST(FitData, ColumnsByNameInAnyOrderExtraIgnored) {
  std::string text = "extra,u3,u2,u1,T3,T2,T1,pz,py,px,theta3,theta2,theta1,t\n";
  for (int i = 0; i < 12; ++i) {
    text += "7";
    for (int j = 0; j < 12; ++j) text += "," + std::to_string(j + 1);
    text += "," + std::to_string(0.5 * i) + "\n";
  }
  Experiment e;
  std::string err;
  ASSERT_TRUE(parse_experiment_csv(text, "o.csv", 10, &e, &err)) << err;
  EXPECT_EQ(e.t[3], 1.5);
  EXPECT_EQ(e.u(2, 0), 1.0);   // u3 is the first data column
  EXPECT_EQ(e.y(0, 0), 12.0);  // theta1 the last but one
}

TEST(FitData, MissingColumnIsNamed) {
  std::string text = csv(20);
  const auto p = text.find(",pz,");
  text.replace(p, 4, ",pZ,");
  Experiment e;
  std::string err;
  EXPECT_FALSE(parse_experiment_csv(text, "d.csv", 10, &e, &err));
  EXPECT_NE(err.find("missing column 'pz'"), std::string::npos) << err;
  EXPECT_NE(err.find("d.csv"), std::string::npos) << err;
}

TEST(FitData, NanNamesLineAndColumn) {
  const std::string text = replace_in_row(csv(20), 4, 5, "nan");  // sample 4, column py
  Experiment e;
  std::string err;
  EXPECT_FALSE(parse_experiment_csv(text, "d.csv", 10, &e, &err));
  EXPECT_NE(err.find("d.csv:8:"), std::string::npos) << err;  // 2 comments + header + 5th row
  EXPECT_NE(err.find("column 'py'"), std::string::npos) << err;
  EXPECT_NE(err.find("not a finite number"), std::string::npos) << err;
}

TEST(FitData, GarbageAndEmptyValues) {
  Experiment e;
  std::string err;
  EXPECT_FALSE(parse_experiment_csv(replace_in_row(csv(20), 2, 11, "1.0abc"), "d.csv", 10, &e, &err));
  EXPECT_NE(err.find("column 'u2'"), std::string::npos) << err;
  EXPECT_NE(err.find("not a number ('1.0abc')"), std::string::npos) << err;
  EXPECT_FALSE(parse_experiment_csv(replace_in_row(csv(20), 2, 7, ""), "d.csv", 10, &e, &err));
  EXPECT_NE(err.find("column 'T1': empty value"), std::string::npos) << err;
}

TEST(FitData, TimesMustIncrease) {
  const std::string text = replace_in_row(csv(20), 6, 0, "0.05");  // equals sample 5's time
  Experiment e;
  std::string err;
  EXPECT_FALSE(parse_experiment_csv(text, "d.csv", 10, &e, &err));
  EXPECT_NE(err.find("d.csv:10:"), std::string::npos) << err;
  EXPECT_NE(err.find("column 't'"), std::string::npos) << err;
  EXPECT_NE(err.find("not greater than the previous time"), std::string::npos) << err;
}

TEST(FitData, WrongFieldCountAndTooFewSamples) {
  Experiment e;
  std::string err;
  std::string text = csv(20);
  const auto p = text.find('\n', text.find("\n0.01") + 1);  // end of the row of t = 0.01
  text.insert(p, ",3");
  EXPECT_FALSE(parse_experiment_csv(text, "d.csv", 10, &e, &err));
  EXPECT_NE(err.find("d.csv:5: expected 13 fields"), std::string::npos) << err;
  EXPECT_FALSE(parse_experiment_csv(csv(5), "d.csv", 10, &e, &err));
  EXPECT_NE(err.find("too few samples: 5"), std::string::npos) << err;
  EXPECT_FALSE(parse_experiment_csv("# only a comment\n", "d.csv", 10, &e, &err));
  EXPECT_NE(err.find("no header"), std::string::npos) << err;
  EXPECT_FALSE(load_experiment_csv("/nonexistent/dir/d.csv", 10, &e, &err));
  EXPECT_NE(err.find("cannot open"), std::string::npos) << err;
}

TEST(FitParameters, NamesAndErrors) {
  ParameterSet ps;
  std::string err;
  ASSERT_TRUE(parse_parameter_json(R"({"model": "delta_robot", "parameters": {"m": 0.06, "l": 0.61}})", "t.json",
                                   &ps, &err))
      << err;
  ASSERT_EQ(ps.values.size(), 8u);
  EXPECT_EQ(ps.values[0], 0.61);
  EXPECT_EQ(ps.values[2], 0.06);
  EXPECT_EQ(ps.values[1], 0.2);  // default kept
  EXPECT_FALSE(parse_parameter_json(R"({"parameters": {"mass": 0.06}})", "t.json", &ps, &err));
  EXPECT_NE(err.find("parameters.mass: unknown parameter"), std::string::npos) << err;
  EXPECT_FALSE(parse_parameter_json(R"({"parameters": {"m": "heavy"}})", "t.json", &ps, &err));
  EXPECT_NE(err.find("parameters.m: expected a number"), std::string::npos) << err;
  EXPECT_FALSE(parse_parameter_json(R"({"parameters": {"m": -1}})", "t.json", &ps, &err));
  EXPECT_NE(err.find("parameters.m"), std::string::npos) << err;
  EXPECT_FALSE(parse_parameter_json(R"({"model_parameters": [1, 2]})", "t.json", &ps, &err));
  EXPECT_NE(err.find("model_parameters: expected an array of 8"), std::string::npos) << err;
  EXPECT_FALSE(parse_parameter_json("{", "t.json", &ps, &err));
  EXPECT_NE(err.find("t.json: json"), std::string::npos) << err;
}
