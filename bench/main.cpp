// liftmpc-bench SUBCOMMAND [options]: benchmarks that print a table a person
// can read (and JSON with --json). Subcommands are the files bench/bench_*.cpp.
#include <cstdio>
#include <cstring>

#include "liftmpc/version.hpp"

struct BenchCommand {
  const char* name;
  int (*run)(int argc, char** argv);
};
#include "bench_commands.inc"

int main(int argc, char** argv) {
  if (argc == 2 && std::strcmp(argv[1], "--version") == 0) {  // the project's one version
    std::printf("%s\n", liftmpc::version_line("liftmpc-bench").c_str());
    return 0;
  }
  if (argc >= 2) {
    for (const auto& c : kCommands) {
      if (std::strcmp(argv[1], c.name) == 0) return c.run(argc - 1, argv + 1);
    }
  }
  std::fprintf(stderr, "usage: liftmpc-bench SUBCOMMAND [options]\nsubcommands:");
  for (const auto& c : kCommands) std::fprintf(stderr, " %s", c.name);
  std::fprintf(stderr, "\n");
  return argc >= 2 ? 2 : 1;
}
