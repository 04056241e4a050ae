#pragma once
// Participant ids for shared-memory participants, claimed atomically among the
// liftmpc processes of a host.
//
// Why: the participant id fixes a participant's shared-memory port numbers
// (RTPS: 7400 + 250 domain + 10 + 2 id for metatraffic, + 11 for user data).
// Fast DDS 2.9's automatic choice lets fresh processes started together race
// for the same port, and its port code then can reset a port in use as a
// "zombie" (SharedMemGlobal: is_zombie's probe lock against init_port's lock:
// "Port 14912 Zombie. Reset the port", "Failed init_port ...: open_and_lock_file
// failed"); the peers that had opened the old port keep writing into the
// removed segment, so every later participant on that id is deaf to them (seen:
// 8 and 19 of 50 fresh clients never matched the service). A SIGKILLed process
// also leaves its port files behind, and a new participant on that id meets
// the same "zombie" handling (a restarted service stayed deaf to its clients).
//
// The rule: an id is taken only when this process holds the flock of
// /dev/shm/liftmpc_participant_<domain>_<id> (created if needed, never removed,
// so that two processes can never lock two different files of one name) and
// the id's port files do not exist. The lock is released when the Participant
// is deleted or the process dies. Services take ids 0..15 (the initial-peer
// range a UDP participant announces itself to), clients 16..119, so that a
// service started after many clients still finds a low id.
//
// Thread safety: claim() may be called from any thread; a Claim is owned by one object.
#include <string>

namespace liftmpc::dds {

class ParticipantIdClaim {
 public:
  ParticipantIdClaim() = default;
  ~ParticipantIdClaim() { release(); }
  ParticipantIdClaim(const ParticipantIdClaim&) = delete;
  ParticipantIdClaim& operator=(const ParticipantIdClaim&) = delete;
  ParticipantIdClaim(ParticipantIdClaim&& o) noexcept : id_(o.id_), fd_(o.fd_) { o.id_ = -1, o.fd_ = -1; }
  ParticipantIdClaim& operator=(ParticipantIdClaim&& o) noexcept;

  /// The lowest id in [first, last] that is free (lock taken, port files absent)
  /// for `domain`; an empty claim (id() < 0) when there is none or /dev/shm is missing.
  static ParticipantIdClaim claim(int domain, int first, int last);

  int id() const { return id_; }
  explicit operator bool() const { return id_ >= 0; }
  /// Gives the id back (closes the lock).
  void release();

  /// The lock file of (domain, id).
  static std::string lock_path(int domain, int id);
  /// True when the id's shared-memory port files exist.
  static bool port_files_exist(int domain, int id);

 private:
  int id_ = -1;
  int fd_ = -1;
};

inline constexpr int kServiceParticipantIdFirst = 0;
inline constexpr int kServiceParticipantIdLast = 15;
inline constexpr int kClientParticipantIdFirst = 16;
inline constexpr int kClientParticipantIdLast = 119;  // 10 + 2 * 119 + 1 < 250: inside the domain's port range

}  // namespace liftmpc::dds
