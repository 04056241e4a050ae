// libFuzzer target: raw CDR payloads through liftmpc's registered type support
// (liftmpc::ld::make_safe_type, safe_type_support.hpp), as Fast DDS hands a
// received sample to it (encapsulation header + body). The first byte picks the
// topic; the rest is the serialized payload. Each payload goes through
// deserialize() and, for a sample that reads, getKey() (both forms, as the
// receive thread calls them), then from_msg (and check_ocp for a definition).
// Nothing is caught here: an exception escaping the type support is a finding
// (it would terminate a Fast DDS receive thread), as is any sanitizer report.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

#include <fastdds/rtps/common/InstanceHandle.h>
#include <fastdds/rtps/common/SerializedPayload.h>

#include "liftmpc/dds/convert.hpp"
#include "liftmpc/dds/safe_type_support.hpp"
#include "liftmpc/msg/liftmpc.h"
#include "liftmpc/ocp_validate.hpp"

namespace {

namespace ld = liftmpc::dds;
namespace lm = liftmpc::msg;

template <class Msg>
bool read(ld::TopicId t, const uint8_t* data, size_t size, Msg& m) {
  static const eprosima::fastdds::dds::TypeSupport type = ld::make_safe_type(t);  // immutable after creation
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<uint32_t>(size));
  if (size > 0) std::memcpy(payload.data, data, size);
  payload.length = static_cast<uint32_t>(size);
  if (!type->deserialize(&payload, &m)) return false;
  eprosima::fastrtps::rtps::InstanceHandle_t handle;
  (void)type->getKey(&m, &handle, false);
  (void)type->getKey(&m, &handle, true);
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const uint8_t* body = data + 1;
  const size_t n = size - 1;
  std::string err;
  switch (data[0] % 5) {
    case 0: {
      lm::OcpDefinition m;
      if (!read(ld::TopicId::DEFINITION, body, n, m)) break;
      liftmpc::OcpDefinition def;
      if (ld::from_msg(m, def, &err)) (void)liftmpc::check_ocp(def);
      break;
    }
    case 1: {
      lm::OcpStatus m;
      if (!read(ld::TopicId::STATUS, body, n, m)) break;
      liftmpc::OcpStatus st;
      (void)ld::from_msg(m, st, &err);
      break;
    }
    case 2: {
      lm::OcpRemoval m;
      (void)read(ld::TopicId::REMOVAL, body, n, m);
      break;
    }
    case 3: {
      lm::StateEstimate m;
      if (!read(ld::TopicId::ESTIMATE, body, n, m)) break;
      liftmpc::StateEstimate e;
      ld::from_msg(m, e);
      break;
    }
    default: {
      lm::RtiSolution m;
      if (!read(ld::TopicId::SOLUTION, body, n, m)) break;
      liftmpc::RtiSolution s;
      (void)ld::from_msg(m, s, &err);
      break;
    }
  }
  return 0;
}
