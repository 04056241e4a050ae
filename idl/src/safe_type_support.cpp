#include "liftmpc/dds/safe_type_support.hpp"

#include <atomic>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

#include <sys/mman.h>
#include <unistd.h>

#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>
#include <fastrtps/utils/md5.h>

#include "liftmpc/msg/liftmpcPubSubTypes.h"

namespace liftmpc::dds {

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::rtps::InstanceHandle_t;
using eprosima::fastrtps::rtps::SerializedPayload_t;

namespace {

// The key string of each message type (every liftmpc key is one string).
const std::string& key_of(const msg::OcpDefinition& m) { return m.id(); }
const std::string& key_of(const msg::OcpStatus& m) { return m.ocp_id(); }
const std::string& key_of(const msg::OcpRemoval& m) { return m.ocp_id(); }
const std::string& key_of(const msg::StateEstimate& m) { return m.ocp_id(); }
const std::string& key_of(const msg::RtiSolution& m) { return m.ocp_id(); }
const std::string& key_of(const msg::ServiceDiagnostics& m) { return m.service_name(); }

// Returns the resident pages strictly inside [data, data + size) to the kernel.
void release_pages(void* data, std::size_t size) {
  static const std::size_t page = static_cast<std::size_t>(sysconf(_SC_PAGESIZE));
  const auto begin = reinterpret_cast<std::uintptr_t>(data);
  const std::uintptr_t first = (begin + page - 1) / page * page;
  const std::uintptr_t last = (begin + size) / page * page;
  if (last > first) madvise(reinterpret_cast<void*>(first), last - first, MADV_DONTNEED);
}

template <class Msg, class Generated>
class SafeTypeSupport : public SafeTypeBase {
 public:
  SafeTypeSupport(uint32_t max_bytes, bool release_large) : release_large_(release_large) {
    setName(generated_.getName());
    m_typeSize = max_bytes > 0 ? max_bytes : generated_.m_typeSize;
    m_isGetKeyDefined = true;
  }

  bool serialize(void* data, SerializedPayload_t* payload) override {
    try {
      return generated_.serialize(data, payload);
    } catch (...) {
      return false;
    }
  }

  bool deserialize(SerializedPayload_t* payload, void* data) override {
    bool ok = false;
    try {
      ok = generated_.deserialize(payload, data);
    } catch (...) {
      ok = false;
    }
    if (release_large_ && payload->length > kReleaseAboveBytes && payload->data != nullptr)
      release_pages(payload->data, payload->max_size);
    if (!ok) rejected_.fetch_add(1, std::memory_order_relaxed);
    return ok;
  }

  std::function<uint32_t()> getSerializedSizeProvider(void* data) override {
    auto inner = generated_.getSerializedSizeProvider(data);
    return [inner]() -> uint32_t {
      try {
        return inner();
      } catch (...) {
        return 0;
      }
    };
  }

  void* createData() override { return generated_.createData(); }
  void deleteData(void* data) override { generated_.deleteData(data); }

  bool getKey(void* data, InstanceHandle_t* handle, bool /*force_md5*/) override {
    try {
      const std::string& key = key_of(*static_cast<const Msg*>(data));
      // CDR (big endian) of a string: uint32 length including the NUL, the
      // characters, the NUL. Small keys on the stack, long ones on the heap.
      const std::size_t n = 4 + key.size() + 1;
      char stack[512];
      std::vector<char> heap;
      char* buf = stack;
      if (n > sizeof stack) {
        heap.resize(n);
        buf = heap.data();
      }
      eprosima::fastcdr::FastBuffer fb(buf, n);
      eprosima::fastcdr::Cdr ser(fb, eprosima::fastcdr::Cdr::BIG_ENDIANNESS);
      ser << key;
      // Every liftmpc key can be longer than 16 bytes: always MD5 (as the
      // generated code and other vendors do for such keys).
      ::MD5 md5;
      md5.init();
      md5.update(reinterpret_cast<unsigned char*>(buf), static_cast<unsigned int>(ser.getSerializedDataLength()));
      md5.finalize();
      for (int i = 0; i < 16; ++i) handle->value[i] = md5.digest[i];
      return true;
    } catch (...) {
      return false;
    }
  }

  uint64_t rejected() const override { return rejected_.load(std::memory_order_relaxed); }

 private:
  std::atomic<uint64_t> rejected_{0};
  const bool release_large_;
  Generated generated_;
};

}  // namespace

uint32_t max_sample_bytes(TopicId t) {
  switch (t) {
    case TopicId::DEFINITION: return 64u << 20;
    case TopicId::STATUS: return 1u << 20;
    case TopicId::REMOVAL: return 64u << 10;
    case TopicId::ESTIMATE: return 4u << 20;
    case TopicId::SOLUTION: return 16u << 20;
    case TopicId::DIAGNOSTICS: return 4u << 20;
  }
  return 1u << 20;
}

fdds::TypeSupport make_safe_type(TopicId t, bool service_limits, uint32_t max_bytes) {
  // Without the service's limits (or for the topics the service only writes)
  // the generated size stays: it is the initial payload size of writers and
  // default readers, which grow as needed.
  const bool read_by_service = t == TopicId::DEFINITION || t == TopicId::REMOVAL || t == TopicId::ESTIMATE;
  const uint32_t m = max_bytes > 0 ? max_bytes : (service_limits && read_by_service ? max_sample_bytes(t) : 0);
  const bool r = service_limits;
  switch (t) {
    case TopicId::DEFINITION: return fdds::TypeSupport(new SafeTypeSupport<msg::OcpDefinition, msg::OcpDefinitionPubSubType>(m, r));
    case TopicId::STATUS: return fdds::TypeSupport(new SafeTypeSupport<msg::OcpStatus, msg::OcpStatusPubSubType>(m, r));
    case TopicId::REMOVAL: return fdds::TypeSupport(new SafeTypeSupport<msg::OcpRemoval, msg::OcpRemovalPubSubType>(m, r));
    case TopicId::ESTIMATE: return fdds::TypeSupport(new SafeTypeSupport<msg::StateEstimate, msg::StateEstimatePubSubType>(m, r));
    case TopicId::SOLUTION: return fdds::TypeSupport(new SafeTypeSupport<msg::RtiSolution, msg::RtiSolutionPubSubType>(m, r));
    case TopicId::DIAGNOSTICS:
      return fdds::TypeSupport(new SafeTypeSupport<msg::ServiceDiagnostics, msg::ServiceDiagnosticsPubSubType>(m, r));
  }
  return fdds::TypeSupport();
}

uint64_t rejected_samples(const fdds::TypeSupport& type) {
  const auto* safe = dynamic_cast<const SafeTypeBase*>(type.get());
  return safe ? safe->rejected() : 0;
}

}  // namespace liftmpc::dds
