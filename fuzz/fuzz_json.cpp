// libFuzzer target: the JSON reader (liftmpc_json). The first byte picks the
// type (definition, estimate, solution, status), the rest is the JSON text.
// Property checked beyond "no crash, no hang": whatever from_json accepts is
// written by to_json into text that from_json accepts again with the same result.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstdio>
#include <string>

#include "liftmpc/json.hpp"

namespace {

template <class T>
void round_trip(const std::string& text) {
  T v;
  std::string err;
  if (!liftmpc::from_json(text, v, &err)) {
    if (err.empty()) {  // a rejection must say why
      std::fprintf(stderr, "from_json rejected without a message\n");
      std::abort();
    }
    return;
  }
  const std::string again = liftmpc::to_json(v);
  T w;
  std::string err2;
  if (!liftmpc::from_json(again, w, &err2)) {
    std::fprintf(stderr, "to_json wrote what from_json refuses: %s\n%s\n", err2.c_str(), again.c_str());
    std::abort();
  }
  if (liftmpc::to_json(w) != again) {
    std::fprintf(stderr, "JSON round trip is not stable:\n%s\n", again.c_str());
    std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const std::string text(reinterpret_cast<const char*>(data) + 1, size - 1);
  switch (data[0] % 4) {
    case 0: round_trip<liftmpc::OcpDefinition>(text); break;
    case 1: round_trip<liftmpc::StateEstimate>(text); break;
    case 2: round_trip<liftmpc::RtiSolution>(text); break;
    default: round_trip<liftmpc::OcpStatus>(text); break;
  }
  return 0;
}
