// Smallest liftmpc::client consumer: sends one state estimate and prints what
// came back (a solution, or the timeout when no liftmpc-service runs).
//   liftmpc-example [domain] [ocp_id] [timeout_ms]
#include <cstdlib>
#include <iostream>
#include <string>

#include <liftmpc/client.hpp>

int main(int argc, char** argv) {
  const int domain = argc > 1 ? std::atoi(argv[1]) : 0;
  const std::string ocp = argc > 2 ? argv[2] : "example";
  const int timeout_ms = argc > 3 ? std::atoi(argv[3]) : 1000;
  try {
    liftmpc::client::Client client(domain);
    const liftmpc::RtiSolution sol =
        client.solve(ocp, {0.0}, liftmpc::client::Milliseconds(timeout_ms));
    std::cout << "solution for " << sol.ocp_id << " #" << sol.sequence << ": "
              << liftmpc::to_string(sol.status) << " " << sol.message << "\n";
    return 0;
  } catch (const liftmpc::client::TimeoutError& e) {
    std::cout << "timeout: " << e.what() << "\n";
    return 3;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
}
