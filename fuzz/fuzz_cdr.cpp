// libFuzzer target: raw CDR payloads through the registered type support, as
// Fast DDS hands a received sample to it (encapsulation header + body). The first
// byte picks the topic; the rest is the serialized payload. Each payload goes
// through deserialize() and, for the keyed types, getKey() (what Fast DDS calls
// in its receive thread), then from_msg (and check_ocp for a definition).
//
// The generated type support of Fast DDS 2.9 throws from deserialize() on bad
// input (issue 10: std::terminate in a receive thread); the service's own
// crash-proof type support replaces it (engineer hardening). Until this target
// calls that one, it catches what the generated code throws and fuzzes for memory
// errors and aborts only (build with ASan/UBSan, docs/fuzzing.md).
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <type_traits>

#include <fastdds/rtps/common/SerializedPayload.h>
#include <fastdds/rtps/common/InstanceHandle.h>

#include "liftmpc/dds/convert.hpp"
#include "liftmpc/msg/liftmpcPubSubTypes.h"
#include "liftmpc/ocp_validate.hpp"

namespace {

template <class PubSub, class Msg, class Plain>
void through(const uint8_t* data, size_t size, bool check) {
  PubSub type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<uint32_t>(size));
  if (size > 0) std::memcpy(payload.data, data, size);
  payload.length = static_cast<uint32_t>(size);
  Msg m;
  bool ok = false;
  try {
    ok = type.deserialize(&payload, &m);
  } catch (...) {
    ok = false;  // generated code: throws on bad input (see the header)
  }
  if (!ok) return;
  eprosima::fastrtps::rtps::InstanceHandle_t handle;
  try {
    (void)type.getKey(&m, &handle, false);
    (void)type.getKey(&m, &handle, true);
  } catch (...) {
  }
  Plain plain;
  if constexpr (std::is_same_v<Plain, liftmpc::StateEstimate>) {
    liftmpc::dds::from_msg(m, plain);
  } else {
    std::string err;
    (void)liftmpc::dds::from_msg(m, plain, &err);
  }
  if constexpr (std::is_same_v<Plain, liftmpc::OcpDefinition>) {
    if (check) (void)liftmpc::check_ocp(plain);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const uint8_t* body = data + 1;
  const size_t n = size - 1;
  namespace m = liftmpc::msg;
  switch (data[0] % 5) {
    case 0: through<m::OcpDefinitionPubSubType, m::OcpDefinition, liftmpc::OcpDefinition>(body, n, true); break;
    case 1: through<m::OcpStatusPubSubType, m::OcpStatus, liftmpc::OcpStatus>(body, n, false); break;
    case 2: {  // removal: no plain struct; deserialize + key only
      m::OcpRemovalPubSubType type;
      eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<uint32_t>(n));
      if (n > 0) std::memcpy(payload.data, body, n);
      payload.length = static_cast<uint32_t>(n);
      m::OcpRemoval r;
      try {
        if (type.deserialize(&payload, &r)) {
          eprosima::fastrtps::rtps::InstanceHandle_t handle;
          (void)type.getKey(&r, &handle, false);
        }
      } catch (...) {
      }
      break;
    }
    case 3: through<m::StateEstimatePubSubType, m::StateEstimate, liftmpc::StateEstimate>(body, n, false); break;
    default: through<m::RtiSolutionPubSubType, m::RtiSolution, liftmpc::RtiSolution>(body, n, false); break;
  }
  return 0;
}
