// Group placement of liftmpc-service (docs/scale-out.md): which of the live
// services of a domain serves which OCP, decided by every service on its own
// from the same inputs (no coordinator).
//
// Rule (rendezvous hashing): every live service name m gets the score
// H(m, id) for an OCP id (FNV-1a 64 over m, a 0 byte and id, then the
// splitmix64 finalizer: the same on every host and build); the primary is
// the service with the highest score (ties: the smaller name), the hot standby
// (when the definition asks for one) the second highest. A definition that
// names a service is served by that service alone while it is live (its
// standby: the best other one), and by nobody while it is not.
// Adding or removing one service moves only the OCPs whose primary changes
// (about 1/n of them), so a joining service takes its share and a leaving
// one's OCPs spread over the rest.
//
// GroupView: the sorted set of live names (this service included); thread
// safety: all members from any thread (shared mutex; role() allocates nothing).
#pragma once

#include <algorithm>
#include <cstdint>
#include <mutex>
#include <shared_mutex>
#include <string>
#include <string_view>
#include <vector>

namespace liftmpc::service {

inline uint64_t rendezvous_score(std::string_view member, std::string_view id) {
  uint64_t h = 1469598103934665603ull;  // FNV-1a 64 offset basis
  auto add = [&](unsigned char c) {
    h ^= c;
    h *= 1099511628211ull;
  };
  for (char c : member) add(static_cast<unsigned char>(c));
  add(0);
  for (char c : id) add(static_cast<unsigned char>(c));
  // splitmix64 finalizer: FNV's low bits mix poorly for similar names.
  h ^= h >> 30;
  h *= 0xbf58476d1ce4e5b9ull;
  h ^= h >> 27;
  h *= 0x94d049bb133111ebull;
  h ^= h >> 31;
  return h;
}

enum class Role { NONE, PRIMARY, STANDBY };
inline const char* to_string(Role r) { return r == Role::PRIMARY ? "primary" : r == Role::STANDBY ? "standby" : "none"; }

/// The primary and standby of `id` over `members` (pointers into it; null =
/// none). `required`: the service the definition names (empty = any).
struct Placement {
  const std::string* primary = nullptr;
  const std::string* standby = nullptr;
};
inline Placement place(const std::vector<std::string>& members, std::string_view id, std::string_view required,
                       bool hot_standby) {
  Placement p;
  uint64_t best = 0, second = 0;
  auto better = [](uint64_t s, const std::string& m, uint64_t bs, const std::string* bm) {
    return bm == nullptr || s > bs || (s == bs && m < *bm);
  };
  for (const std::string& m : members) {
    if (!required.empty() && m == required) continue;  // the required one is primary (below)
    const uint64_t s = rendezvous_score(m, id);
    if (better(s, m, best, p.primary)) {
      second = best;
      p.standby = p.primary;
      best = s;
      p.primary = &m;
    } else if (better(s, m, second, p.standby)) {
      second = s;
      p.standby = &m;
    }
  }
  if (!required.empty()) {
    // Served by the named service alone; its standby is the best other one.
    const std::string* req = nullptr;
    for (const std::string& m : members)
      if (m == required) req = &m;
    p.standby = p.primary;
    p.primary = req;
    if (!req) p.standby = nullptr;
  }
  if (!hot_standby) p.standby = nullptr;
  return p;
}

class GroupView {
 public:
  explicit GroupView(std::string self) : self_(std::move(self)), members_{self_} {}
  const std::string& self() const { return self_; }

  /// Replaces the live set (self is always in it). True when it changed.
  bool set_members(std::vector<std::string> live) {
    if (std::find(live.begin(), live.end(), self_) == live.end()) live.push_back(self_);
    std::sort(live.begin(), live.end());
    live.erase(std::unique(live.begin(), live.end()), live.end());
    std::unique_lock<std::shared_mutex> l(m_);
    if (live == members_) return false;
    members_ = std::move(live);
    return true;
  }
  std::vector<std::string> members() const {
    std::shared_lock<std::shared_mutex> l(m_);
    return members_;
  }
  /// This service's role for `id`; *primary gets the primary's name (if asked).
  Role role(std::string_view id, std::string_view required, bool hot_standby, std::string* primary = nullptr) const {
    std::shared_lock<std::shared_mutex> l(m_);
    const Placement p = place(members_, id, required, hot_standby);
    if (primary) *primary = p.primary ? *p.primary : std::string();
    if (p.primary && *p.primary == self_) return Role::PRIMARY;
    if (p.standby && *p.standby == self_) return Role::STANDBY;
    return Role::NONE;
  }

 private:
  const std::string self_;
  mutable std::shared_mutex m_;
  std::vector<std::string> members_;
};

}  // namespace liftmpc::service
