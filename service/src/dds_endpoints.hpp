// The DDS side of liftmpc-service: the participant, the three writers (status,
// solution, diagnostics), the three readers (definition, removal, estimate) with their
// listeners, and the conversion between the wire types and the plain structs.
// Nothing else in the service sees a Fast DDS or liftmpc::msg type.
//
// Incoming samples are converted and handed to an Inbox (the service core);
// outgoing answers come in through the SolutionSink interface (the runners)
// and publish_status (the core). After a sample larger than the buffers keep
// for normal traffic, the conversion buffers are released and the heap is
// trimmed, so an oversized sample does not keep its memory.
//
// Retired ids: Fast DDS keeps state per instance in every keyed writer (the
// instance entry with a copy of its first serialized sample, and for the
// TRANSIENT_LOCAL status writer the last sample itself) until the instance is
// unregistered and that is acknowledged by every reader. Once an id has no OCP
// (its REMOVED status, a REJECTED status while no OCP of the id runs, or an
// UNKNOWN_OCP answer: probes, hostile ids) and no other status of it was
// published for `retire_after_us`, the retirement thread unregisters (and so
// disposes) its solution instance, and its status instance when the last
// status was REMOVED or such a REJECTED. The delay lets clients take the
// final status before the unregistration replaces it in a KEEP_LAST 1 reader,
// and lets a worker finish the answers of a removed OCP's queue.
//
// Readers: at most `max_ids` instances each (reader resource limits): Fast DDS
// keeps an entry per id while a live remote writer has it registered; at the
// limit samples of new ids are dropped (logged) until writers unregister ids
// or leave (docs/dds.md "Removed ids").
//
// Solutions go out on three writers of liftmpc/solution (docs/scale-out.md,
// "Hot standby"): the SHARED writer (what every reader with the default QoS
// matches: raw DDS, Cyclone, older clients) and two EXCLUSIVE writers with
// liveliness MANUAL_BY_TOPIC (lease `solution_lease_ms`): the primary stream
// (strength kPrimaryStrength) and the hot standby's (kStandbyStrength). A
// reader matches the writers of its own ownership kind only (the kind is
// request/offered), so each reader sees one stream. The primary's answers are
// written on the SHARED and the primary EXCLUSIVE writer, each only while it
// has a matched reader; a standby's only on the standby writer. The assertion
// thread asserts the liveliness of each EXCLUSIVE writer with matched readers
// every lease / 4 unless it wrote meanwhile (a write asserts it too).
//
// Overload (docs/dds.md, "Overload"): the estimate listener runs in Fast DDS's
// receive thread, which also takes every other sample and sends the
// acknowledgements; a writer whose samples are not acknowledged in time
// replaces them (KEEP_LAST) or refuses new ones (KEEP_ALL). So the listener
// writes nothing but an inline solution while it keeps up: the error answers it
// produces (UNKNOWN_OCP, INVALID_INPUT, NOT_READY for a full queue) go to a
// bounded ring served by the answer thread, and it tells the Inbox that it is
// behind (no inline feedback) when more samples wait in the reader, the sample
// was written more than kBehindLagUs ago (source timestamp; on one host the
// clocks agree, across hosts a skewed clock only changes whether feedback runs
// inline), or error answers wait for the answer thread.
//
// Thread safety: Fast DDS calls the listeners from its threads (one per
// reader at a time); the publish_* members may be called from any thread
// (one mutex per outgoing topic guards its conversion buffer).
// Lifetime: stop() detaches the listeners (no callback runs after it returns);
// the destructor deletes the participant.
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <string>

#include "liftmpc/dds/participant_options.hpp"
#include "liftmpc/types.hpp"
#include "ocp_runner.hpp"
#include "ownership.hpp"

namespace liftmpc::dds {
class Participant;
}

namespace liftmpc::service {

/// What the endpoints deliver to the service core (called from DDS threads).
/// `from` is the participant that wrote the sample: the GUID prefix of its
/// writer (SampleInfo::sample_identity, else publication_handle).
class Inbox {
 public:
  virtual ~Inbox() = default;
  /// A definition sample; `wire_errors` is non-empty when the wire values could
  /// not be represented (e.g. an unknown enum value): reject with it.
  virtual void on_definition(std::shared_ptr<OcpDefinition> def, std::string wire_errors,
                             const ParticipantId& from) = 0;
  /// A removal request or a disposal of the definition instance. True when the
  /// id is removed (false: refused, e.g. by ownership).
  virtual bool on_removal(const std::string& id, const char* why, const ParticipantId& from) = 0;
  /// A remote participant left discovery (clean shutdown, or its lease expired).
  virtual void on_participant_gone(const ParticipantId& who) = 0;
  /// An estimate (valid for the duration of the call); `arrival_us` on the
  /// steady clock. `may_inline` false: the listener is behind (more samples
  /// are waiting, the sample is late, or error answers are waiting to be
  /// written): do not solve in this thread. Error answers published from
  /// this call are written by the endpoints' answer thread (header comment).
  virtual void on_estimate(const StateEstimate& est, double arrival_us, bool may_inline) = 0;
  virtual void log(const std::string& line) = 0;
};

struct EndpointOptions {
  dds::ParticipantOptions participant;
  /// Conversion buffers holding more than this many bytes after a sample are
  /// released (and the heap trimmed).
  std::size_t keep_buffer_bytes = 1 << 20;
  /// Writer instances of an id without an OCP are unregistered this long after
  /// its last REMOVED status / UNKNOWN_OCP answer (see the header comment).
  double retire_after_us = 10e6;
  /// Instances (ids) per reader (estimate, definition, removal); 0 = unlimited.
  int max_ids = 0;
  /// This service's name: the `service` field of every status and solution.
  std::string service_name;
  /// Liveliness lease (MANUAL_BY_TOPIC) offered by the EXCLUSIVE solution
  /// writers; readers must request at least this much (docs/scale-out.md).
  double solution_lease_ms = 20;
  /// KEEP_LAST depth per OCP of the solution writers (0 or less than the
  /// participant's history_depth: that depth). Sized for the answers of one
  /// OCP a starved reader may not have acknowledged yet (docs/dds.md, "Overload").
  int solution_depth = 0;
  /// Error answers of the estimate listener waiting for the answer thread;
  /// beyond, the listener writes them itself (back-pressure).
  std::size_t answer_queue = 8192;
};

class DdsEndpoints : public SolutionSink {
 public:
  /// Creates the participant and the writers; readers come with start().
  static std::unique_ptr<DdsEndpoints> create(const EndpointOptions& options, Inbox& inbox, std::string* error);
  ~DdsEndpoints() override;
  DdsEndpoints(const DdsEndpoints&) = delete;
  DdsEndpoints& operator=(const DdsEndpoints&) = delete;

  /// Creates the readers (samples start to flow into the Inbox).
  bool start(std::string* error);
  /// Detaches the listeners; no Inbox call runs after it returns.
  void stop();

  /// `no_ocp`: no OCP of the id runs after this status (a final REJECTED):
  /// its status instance is retired like a REMOVED one. `step_cpu_us`: the
  /// OcpStatus field (ACCEPTED: one RTI step's CPU time measured at set-up).
  void publish_status(const std::string& id, OcpStatusCode code, const std::string& message,
                      const OcpDimensions& dims, bool no_ocp = false, double step_cpu_us = 0);
  /// One sample on liftmpc/diagnostics (the diagnostics thread); a no-op when
  /// the writer could not be created (has_diagnostics() false, logged once).
  void publish_diagnostics(const ServiceDiagnostics& d);
  bool has_diagnostics() const;
  // SolutionSink
  void publish_solution(const RtiSolution& s) override;
  void publish_solution_in_place(RtiSolution& s) override;
  void publish_error(const std::string& ocp_id, uint64_t sequence, int64_t stamp_ns, SolveStatus status,
                     const std::string& message) override;
  void publish_failure(const std::string& ocp_id, const std::string& why, const OcpDimensions& dims) override;
  void log(const std::string& line) override;

  /// The hot standby's stream (docs/scale-out.md): solutions and error
  /// answers on the standby EXCLUSIVE writer only; failures are only logged
  /// (a standby publishes no status).
  SolutionSink& standby_sink();
  static constexpr int32_t kPrimaryStrength = 100, kStandbyStrength = 10;
  /// Unregisters `id` on the primary and/or standby EXCLUSIVE writer (without
  /// disposing): the readers' ownership of the instance passes at once to the
  /// next writer that writes it (a handover, a removal).
  void release_solution(const std::string& id, bool primary, bool standby);
  /// Unregisters `id` on the status writer (this service no longer serves it:
  /// a consumer started later sees only the serving service's status).
  void release_status(const std::string& id);
  /// The participant (for the group announcement endpoints, group_membership.hpp).
  dds::Participant& participant();

  std::string describe() const;
  /// Ids waiting for their writer instances to be unregistered (tests, diagnostics).
  std::size_t retiring_ids() const;

  struct Impl;

 private:
  explicit DdsEndpoints(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace liftmpc::service
