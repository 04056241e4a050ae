// Command-line parsing of the liftmpc-bench subcommands (CLI11): every subcommand
// declares its options on its own CLI::App (defaults shown by --help) and parses
// its arguments with parse_subcommand(). The subcommand table itself is generated
// from the files bench/bench_<name>.cpp present (bench/CMakeLists.txt).
#pragma once

#include <CLI/CLI.hpp>

#include <string>

#include "liftmpc/version.hpp"

namespace liftmpc::bench {

/// The subcommand's CLI::App, named "liftmpc-bench <name>" in its usage line.
inline CLI::App make_subcommand(const std::string& name, const std::string& description) {
  return CLI::App(description, "liftmpc-bench " + name);
}

/// Parses argv (argv[0] is the subcommand's name). Returns -1 to go on, or the
/// exit code: 0 after --help / --version, 2 for a usage error (message printed).
inline int parse_subcommand(CLI::App& app, int argc, char** argv) {
  app.set_version_flag("--version", liftmpc::version_line("liftmpc-bench"), "print the version and exit");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  return -1;
}

/// --json [FILE|-]: FILE, or "-" (also with no value) for stdout; "" when not given.
inline CLI::Option* add_json_option(CLI::App& app, std::string& path) {
  return app.add_option("--json", path, "also write JSON: FILE, or - (or no value) for stdout; default: none")
      ->expected(0, 1);
}
/// After parsing: a --json given without a value means stdout.
inline void finish_json_option(const CLI::Option* opt, std::string& path) {
  if (opt->count() > 0 && path.empty()) path = "-";
}

}  // namespace liftmpc::bench
