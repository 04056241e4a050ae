// liftmpc-bench SUBCOMMAND [options]: benchmarks that print a table a person
// can read (and JSON with --json). Subcommands are the files bench/bench_*.cpp;
// each parses its own options with CLI11 (bench/cli.hpp): liftmpc-bench
// SUBCOMMAND --help shows them with their defaults.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "liftmpc/version.hpp"

struct BenchCommand {
  const char* name;
  int (*run)(int argc, char** argv);
};
#include "bench_commands.inc"

int main(int argc, char** argv) {
  CLI::App app{"liftmpc-bench: benchmarks (Release; tables for a person, JSON with --json)"};
  app.set_version_flag("--version", liftmpc::version_line("liftmpc-bench"), "print the version and exit");
  app.require_subcommand(1);
  for (const auto& c : kCommands) {
    // The subcommand's own parser handles everything after its name (--help too).
    auto* sub = app.add_subcommand(c.name, std::string("see liftmpc-bench ") + c.name + " --help");
    sub->prefix_command();
    sub->set_help_flag();
  }
  if (argc >= 2) {
    for (const auto& c : kCommands)
      if (std::strcmp(argv[1], c.name) == 0) return c.run(argc - 1, argv + 1);
    // An unknown option before any subcommand is named (CLI11 would first say that a
    // subcommand is required).
    const std::string a = argv[1];
    if (a.size() > 1 && a[0] == '-' && a != "-h" && a != "--help" && a != "--version") {
      std::fprintf(stderr, "liftmpc-bench: unknown option '%s' (see liftmpc-bench --help)\n", argv[1]);
      return 2;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  return 2;  // not reached: a subcommand is required and each returned above
}
