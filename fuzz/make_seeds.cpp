// Writes the seed corpus of the fuzz targets (fuzz/corpus/{json,ocp,cdr}) from
// the benchmark problems, plus the hostile samples of issue 10. Run by hand when
// the wire types change:  build/fuzz/fuzz_make_seeds fuzz/corpus
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>
#include <fastdds/rtps/common/SerializedPayload.h>

#include "liftmpc/dds/convert.hpp"
#include "liftmpc/json.hpp"
#include "liftmpc/msg/liftmpcPubSubTypes.h"
#include "liftmpc/problems.hpp"

namespace fs = std::filesystem;

namespace {

void write(const fs::path& p, const std::string& bytes) {
  std::ofstream(p, std::ios::binary) << bytes;
}

template <class PubSub, class Msg>
std::string payload(const Msg& m) {
  PubSub type;
  eprosima::fastrtps::rtps::SerializedPayload_t p(type.getSerializedSizeProvider(const_cast<Msg*>(&m))());
  type.serialize(const_cast<Msg*>(&m), &p);
  return std::string(reinterpret_cast<const char*>(p.data), p.length);
}

std::string plain_cdr(const liftmpc::msg::OcpDefinition& m) {
  std::vector<char> buf(1 << 20);
  eprosima::fastcdr::FastBuffer fb(buf.data(), buf.size());
  eprosima::fastcdr::Cdr cdr(fb, eprosima::fastcdr::Cdr::LITTLE_ENDIANNESS, eprosima::fastcdr::Cdr::DDS_CDR);
  m.serialize(cdr);
  return std::string(buf.data(), cdr.getSerializedDataLength());
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: fuzz_make_seeds CORPUS_DIR\n");
    return 2;
  }
  const fs::path root = argv[1];
  for (const char* d : {"json", "ocp", "cdr"}) fs::create_directories(root / d);
  using namespace liftmpc;
  auto robot = problems::delta_robot(IntegratorScheme::SINGLE_NEWTON, 4, 1);
  robot.id = "robot";
  auto exact = problems::delta_robot(IntegratorScheme::EXACT_LIFTED, 2, 1);
  exact.id = "exact";
  StateEstimate est;
  est.ocp_id = "robot";
  est.sequence = 7;
  est.x0 = problems::delta_robot_equilibrium_state();
  RtiSolution sol;
  sol.ocp_id = "robot";
  sol.sequence = 7;
  sol.u0 = {0.1, 0.2, 0.3};
  OcpStatus st;
  st.ocp_id = "robot";
  st.code = OcpStatusCode::REJECTED;
  st.message = "N: must be in 1..2000, got 0";

  // JSON: first byte = type (0 definition, 1 estimate, 2 solution, 3 status).
  write(root / "json/definition_robot", std::string(1, '\0') + to_json(robot));
  write(root / "json/definition_exact", std::string(1, '\0') + to_json(exact));
  write(root / "json/estimate", std::string(1, '\1') + to_json(est));
  write(root / "json/solution", std::string(1, '\2') + to_json(sol));
  write(root / "json/status", std::string(1, '\3') + to_json(st));
  write(root / "json/number_out_of_range", std::string(1, '\0') + "{\"id\":\"x\",\"N\":1e999}");
  write(root / "json/truncated", std::string(1, '\0') + to_json(robot).substr(0, 200));
  write(root / "json/deep_nesting", std::string(1, '\1') + std::string(5000, '[') + std::string(5000, ']'));

  // from_msg + check_ocp: plain little-endian CDR of an OcpDefinition.
  msg::OcpDefinition dm;
  dds::to_msg(robot, dm);
  write(root / "ocp/robot", plain_cdr(dm));
  dds::to_msg(exact, dm);
  write(root / "ocp/exact", plain_cdr(dm));
  auto bad = robot;
  bad.N = 0;
  bad.integrator.stages = 7;
  dds::to_msg(bad, dm);
  write(root / "ocp/bad_fields", plain_cdr(dm));
  msg::OcpDefinition big;
  dds::to_msg(robot, big);
  big.N(2000000000);
  big.integrator().scheme(9);
  write(root / "ocp/huge_N_bad_scheme", plain_cdr(big));

  // CDR through the type support: first byte = topic (0 definition, 1 status,
  // 2 removal, 3 estimate, 4 solution), then encapsulation + body.
  dds::to_msg(robot, dm);
  const std::string def_payload = payload<msg::OcpDefinitionPubSubType>(dm);
  write(root / "cdr/definition", std::string(1, '\0') + def_payload);
  msg::OcpStatus sm;
  dds::to_msg(st, sm);
  write(root / "cdr/status", std::string(1, '\1') + payload<msg::OcpStatusPubSubType>(sm));
  msg::OcpRemoval rm;
  dds::to_removal_msg("robot", rm);
  write(root / "cdr/removal", std::string(1, '\2') + payload<msg::OcpRemovalPubSubType>(rm));
  msg::StateEstimate em;
  dds::to_msg(est, em);
  const std::string est_payload = payload<msg::StateEstimatePubSubType>(em);
  write(root / "cdr/estimate", std::string(1, '\3') + est_payload);
  msg::RtiSolution so;
  dds::to_msg(sol, so);
  write(root / "cdr/solution", std::string(1, '\4') + payload<msg::RtiSolutionPubSubType>(so));
  // Issue 10's crash samples: a bad encapsulation, a truncated body, a sequence
  // length far beyond the payload, 256- and 300-character keys.
  std::string bad_encap = def_payload;
  bad_encap[0] = '\x7f';
  bad_encap[1] = '\x7f';
  write(root / "cdr/definition_bad_encapsulation", std::string(1, '\0') + bad_encap);
  write(root / "cdr/definition_truncated", std::string(1, '\0') + def_payload.substr(0, def_payload.size() / 3));
  std::string long_seq = est_payload;  // x0's length field (18, little endian) -> 2^31 - 1
  const std::size_t at = long_seq.find(std::string("\x12\0\0\0", 4), 4 + 4 + 6);
  if (at != std::string::npos) long_seq.replace(at, 4, std::string("\xff\xff\xff\x7f", 4));
  write(root / "cdr/estimate_sequence_length_huge", std::string(1, '\3') + long_seq);
  for (int n : {256, 300}) {
    StateEstimate k = est;
    k.ocp_id.assign(static_cast<std::size_t>(n), 'k');
    dds::to_msg(k, em);
    write(root / ("cdr/estimate_key_" + std::to_string(n)), std::string(1, '\3') + payload<msg::StateEstimatePubSubType>(em));
  }
  std::printf("seeds written to %s\n", root.c_str());
  return 0;
}
