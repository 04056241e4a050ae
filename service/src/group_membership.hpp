// Group membership of liftmpc-service over DDS (docs/scale-out.md): every
// service announces itself on the topic liftmpc/group/member and learns the
// others from it. No protocol of its own: the announcement is one sample per
// service (type liftmpc::msg::OcpStatus, key ocp_id = the service name,
// service = the name, message = "liftmpc-service <version>, <threads>
// workers"), RELIABLE, TRANSIENT_LOCAL (a service started later receives every
// announcement at once), KEEP_LAST 1, liveliness MANUAL_BY_TOPIC with the lease
// `lease_ms`: each announcement asserts it, and the service re-writes it every
// lease / 4 (AUTOMATIC does not detect a dead writer in Fast DDS 2.9 while
// another one lives: group_membership.cpp).
//
// A member is live while its announcement writer is matched and alive:
// - clean stop: the service disposes its announcement (stop()) and its
//   writer goes away: the others drop it at once;
// - SIGKILL / host gone / link down: the writer's liveliness lapses after
//   the lease: dropped then; its next announcement (re-written every
//   lease / 3, e.g. after a healed partition) brings it back.
// Every change calls `on_change` (from a Fast DDS thread: keep it short).
//
// Callbacks (on_change, on_foreign_status, log) run in Fast DDS listeners,
// which Fast DDS 2.9 calls with the reader's lock held; a write of the same
// process delivers to that reader on the writing thread and takes the same
// lock. So a callback must never wait for a lock that anyone holds around a
// DDS write (the service's group_m, own_m, the OCP table's locks): that is
// the deadlock that hung the first increment (docs/scale-out.md).
//
// Status correction: the group also reads liftmpc/ocp/status; every status
// of another service (ACCEPTED / REJECTED / REMOVED) calls
// `on_foreign_status(id, code, step_cpu_us)`, so that the OCP's primary can
// re-assert its own status when another service claimed the OCP for a while
// (a service that started before it knew the group, a partition that healed):
// the newest status names the server; and so that every member learns each
// OCP's measured step (ACCEPTED) for the load-aware placement.
//
// Thread safety: live() from any thread; create/stop/destructor from one.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace liftmpc::dds {
class Participant;
}

namespace liftmpc::service {

struct MembershipOptions {
  std::string name;        ///< this service's name (the announcement's key)
  /// free text in the announcement (version, workers, ", capacity N OCPs",
  /// ", solves W at once": the workers that can solve at once, for the load-aware placement)
  std::string info;
  double lease_ms = 1000;  ///< liveliness lease of the announcement writer
};

class GroupMembership {
 public:
  /// Creates the announcement writer and reader on `participant` (which must
  /// outlive this object). nullptr + *error on failure.
  static std::unique_ptr<GroupMembership> create(dds::Participant& participant, const MembershipOptions& options,
                                                 std::function<void()> on_change,
                                                 std::function<void(const std::string&)> log,
                                                 std::function<void(const std::string&, int32_t, double)> on_foreign_status,
                                                 std::string* error);
  ~GroupMembership();
  GroupMembership(const GroupMembership&) = delete;
  GroupMembership& operator=(const GroupMembership&) = delete;

  /// Names of the live members, this service included (unsorted).
  std::vector<std::string> live() const;
  /// The capacity each live member announced (", capacity N OCPs" in its
  /// announcement's message; absent = 0 = no limit), this service included.
  std::map<std::string, int> capacities() const;
  /// The workers each live member can run at once (", solves W at once" in its
  /// announcement; absent = 0 = not announced), this service included.
  std::map<std::string, double> worker_capacities() const;
  /// Writes the announcement again (every lease / 4 from the service's group
  /// thread): asserts this member's liveliness; a member whose liveliness
  /// lapsed (a starved or partitioned host) is live again with it.
  void announce();
  /// Disposes the announcement and detaches the listener (the others drop
  /// this service at once); no on_change call runs after it returns.
  void stop();

  struct Impl;

 private:
  explicit GroupMembership(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace liftmpc::service
