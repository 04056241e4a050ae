// Prints the JSON of a benchmark problem: liftmpc_ocp_examples delta_robot | chain4 | chain3 | chain5
// (regenerates examples/*.json; test_ocp_json checks that those files match problems::*).
#include <cstdio>
#include <string>

#include "liftmpc/json.hpp"
#include "liftmpc/problems.hpp"

int main(int argc, char** argv) {
  const std::string which = argc > 1 ? argv[1] : "";
  liftmpc::OcpDefinition d;
  if (which == "delta_robot") d = liftmpc::problems::delta_robot(liftmpc::IntegratorScheme::EXACT_LIFTED, 4, 1);
  else if (which == "chain3") d = liftmpc::problems::chain(3);
  else if (which == "chain4") d = liftmpc::problems::chain(4);
  else if (which == "chain5") d = liftmpc::problems::chain(5);
  else {
    std::fprintf(stderr, "usage: liftmpc_ocp_examples delta_robot|chain3|chain4|chain5\n");
    return 2;
  }
  std::fputs(liftmpc::to_json(d).c_str(), stdout);
  return 0;
}
