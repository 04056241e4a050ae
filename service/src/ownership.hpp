// liftmpc::service::OwnershipTable: which participant owns which OCP id.
//
// Rule (docs/security.md, "Ownership"): an OCP belongs to the participant whose
// definition of the id arrived first while the id had no owner (the service
// claims the id for it on arrival, before the set-up; a definition that ends
// REJECTED while no OCP of the id runs frees the id again). A definition or a
// removal (or a disposal of the definition instance) of an owned id from another
// participant is REJECTED with a status naming both participants. The owner
// itself may redefine and remove; a removal frees the id.
//
// Identity: the owner is the participant that wrote the sample, taken from
// SampleInfo (the GUID prefix of sample_identity.writer_guid(), 12 bytes, as
// "01.0f.78.fd.14.28.c6.a4.02.00.00.00"). Without DDS Security that prefix is
// what the peer claims in its RTPS header: the rule stops careless peers, not a
// hostile one that forges GUIDs (use DDS Security: with builtin.PKI-DH the
// prefix is bound to the authenticated certificate, and access control decides
// who may define at all).
//
// When the owner goes away (its participant leaves discovery: clean shutdown or
// lease expiry) its OCPs keep running, answering every estimate, but they become
// ownerless: the next definition of the id, from any participant, makes
// its writer the owner. A restarted client process (a new GUID) can so take its
// OCPs back, and a restarted service re-learns each owner from the first
// (TRANSIENT_LOCAL) definition it receives.
//
// Thread safety: every method may be called from any thread (one internal mutex).
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace liftmpc::service {

/// A participant: the 12-byte GUID prefix of the writer that sent a sample.
using ParticipantId = std::array<uint8_t, 12>;

/// "01.0f.78.fd.14.28.c6.a4.02.00.00.00" (Fast DDS's own spelling of a prefix).
std::string to_string(const ParticipantId& p);

struct OwnershipDecision {
  bool allowed = true;
  std::string reason;  ///< when !allowed: "ocp_id: 'robot' belongs to participant ... (...)"
};

class OwnershipTable {
 public:
  /// May `who` define `id`? Allowed when the id has no owner or `who` owns it.
  /// Checks only: ownership is taken by claim().
  OwnershipDecision check_define(const std::string& id, const ParticipantId& who) const;

  /// A definition of `id` from `who` arrived: allowed when the id has no owner
  /// (`who` becomes the owner) or `who` owns it; refused (nothing changes) when
  /// another participant owns it (two first definitions racing: the first
  /// claim wins).
  OwnershipDecision claim(const std::string& id, const ParticipantId& who);

  /// May `who` remove `id` (removal request or disposal)? Allowed when the id
  /// has no owner or `who` owns it.
  OwnershipDecision check_remove(const std::string& id, const ParticipantId& who) const;

  /// The id was removed (or never accepted): forget its owner.
  void forget(const std::string& id);

  /// The participant left: its ids become ownerless (they keep running).
  /// Returns those ids (sorted).
  std::vector<std::string> participant_gone(const ParticipantId& who);

  std::optional<ParticipantId> owner(const std::string& id) const;
  std::size_t size() const;

 private:
  OwnershipDecision refuse(const char* verb, const std::string& id, const ParticipantId& owner,
                           const ParticipantId& who) const;
  mutable std::mutex mu_;
  std::map<std::string, ParticipantId> owner_;
};

}  // namespace liftmpc::service
