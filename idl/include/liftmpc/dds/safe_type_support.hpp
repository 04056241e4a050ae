// Type support for the six liftmpc topics that no sample can break.
//
// Each topic's type is registered as a SafeTypeSupport wrapping the code that
// fastddsgen generated from idl/liftmpc.idl (same type name, same wire format,
// same key hash, so it interoperates with every other participant):
// - deserialize/serialize/getKey catch EVERYTHING (the generated code only
//   catches fastcdr's NotEnoughMemoryException: a bad CDR encapsulation threw
//   BadParamException out of a Fast DDS receive thread and terminated the
//   process). A sample that cannot be read is dropped by Fast DDS (take()
//   skips it) and counted (rejected_samples()).
// - getKey hashes a key string of ANY length (DDS key hash: MD5 of the
//   big-endian CDR serialization of the key, as the generated code does for
//   keys that fit its 255-character buffer); the generated getKey threw on 256
//   characters or more. It uses no shared buffer, so concurrent writers of one
//   type do not race either.
// - With service_limits (ParticipantOptions; liftmpc-service), m_typeSize of
//   the topics the service reads is the topic's maximum sample size
//   (max_sample_bytes below). A reader with history_memory_policy
//   PREALLOCATED_MEMORY_MODE (the service's readers) gets payload buffers of
//   exactly that size (calloc: pages become resident only when written), and
//   Fast DDS drops any larger sample (also a fragmented one whose announced
//   size is larger) before allocating for it, marking it irrelevant (no
//   resend loop): a hostile peer cannot make it allocate without limit.
//   Otherwise the generated size stays (the initial payload size of writers
//   and default readers, which grow as needed).
// - After deserializing a sample larger than kReleaseAboveBytes, the pages
//   inside its payload buffer are returned to the kernel (madvise DONTNEED;
//   the buffer stays allocated for reuse, its contents are not needed after
//   the deserialization), so an oversized sample does not keep its memory.
//   Only with service_limits (ParticipantOptions): a process that
//   writes and reads one topic may share payload buffers between its writer
//   and reader (intraprocess delivery), and the writer still needs them.
//
// Thread safety: every member may be called from several threads at once.
#pragma once

#include <cstdint>

#include <fastdds/dds/topic/TypeSupport.hpp>

#include "liftmpc/dds/participant.hpp"

namespace liftmpc::dds {

/// Largest sample (serialized bytes) a PREALLOCATED reader of topic `t`
/// accepts: definition 64 MiB, status 1 MiB, removal 64 KiB, estimate 4 MiB,
/// solution 16 MiB, diagnostics 4 MiB.
uint32_t max_sample_bytes(TopicId t);

/// Payloads above this size are given back to the kernel after deserialization.
inline constexpr uint32_t kReleaseAboveBytes = 256 * 1024;

/// What every liftmpc type support is (make_safe_type's result).
class SafeTypeBase : public eprosima::fastdds::dds::TopicDataType {
 public:
  /// Samples deserialize() could not read so far.
  virtual uint64_t rejected() const = 0;
};

/// The type support of topic `t` (type_name(t)); `max_bytes` > 0 overrides m_typeSize.
eprosima::fastdds::dds::TypeSupport make_safe_type(TopicId t, bool service_limits = false, uint32_t max_bytes = 0);

/// Samples rejected by a type support made by make_safe_type (0 for any other).
uint64_t rejected_samples(const eprosima::fastdds::dds::TypeSupport& type);

}  // namespace liftmpc::dds
