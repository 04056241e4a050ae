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
#include <map>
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

/// Capacity-bounded placement of a set of OCPs (docs/scale-out.md, "Capacity").
/// `capacity[m]` = the most OCPs member m serves as primary (0 or absent: no
/// limit). The OCPs are taken in the order of their ids; each goes to the
/// best-scoring member (rendezvous order) that still has capacity left, its
/// standby to the next such member (standbys are not counted); when every
/// member is full, the plain rendezvous primary (the group is over capacity).
/// A definition that names its service is placed as in place() and counted.
/// With no capacities this equals place() for every id. Every member computes
/// the same from the same live set, capacities and held ids.
///
/// Load (docs/scale-out.md, "Load"): `worker_capacity[m]` = the workers member
/// m can run at once (announced; 0 or absent: no limit) and `PlannedOcp::workers`
/// = the OCP's predicted demand (its step measured at set-up, which its ACCEPTED
/// status carries to every member, per sample period; 0 = not known yet). A
/// member has room for an OCP when its planned demand plus the OCP's stays
/// within its workers (an OCP of unknown demand: while its planned demand is
/// below them). When no member has room the OCP goes to the member with the most
/// spare workers (ties: rendezvous order). Without worker capacities or demands
/// this is the rule above.
struct PlannedOcp {
  std::string id, required;
  bool hot_standby = false;
  double workers = 0;
};
struct PlannedPlacement {
  std::string primary, standby;
  bool over_capacity = false;
};
inline std::map<std::string, PlannedPlacement> plan_placement(const std::vector<std::string>& members,
                                                              const std::map<std::string, int>& capacity,
                                                              std::vector<PlannedOcp> ocps,
                                                              const std::map<std::string, double>& worker_capacity = {}) {
  std::map<std::string, PlannedPlacement> out;
  std::map<std::string, int> load;
  std::map<std::string, double> demand;  // planned workers per member
  auto cap = [&](const std::string& m) {
    auto it = capacity.find(m);
    return it == capacity.end() ? 0 : it->second;
  };
  auto wcap = [&](const std::string& m) {
    auto it = worker_capacity.find(m);
    return it == worker_capacity.end() ? 0.0 : it->second;
  };
  auto count_room = [&](const std::string& m) { return cap(m) <= 0 || load[m] < cap(m); };
  auto fits = [&](const std::string& m, double w) {
    if (wcap(m) <= 0) return true;
    return w > 0 ? demand[m] + w <= wcap(m) * (1 + 1e-12) : demand[m] < wcap(m);
  };
  auto spare = [&](const std::string& m) { return wcap(m) - demand[m]; };
  bool any_wcap = false;
  for (const std::string& m : members) any_wcap = any_wcap || wcap(m) > 0;
  std::sort(ocps.begin(), ocps.end(), [](const PlannedOcp& a, const PlannedOcp& b) { return a.id < b.id; });
  // Named services first (they do not move), then the rest in id order.
  for (const PlannedOcp& o : ocps) {
    if (o.required.empty()) continue;
    const Placement p = place(members, o.id, o.required, o.hot_standby);
    PlannedPlacement& pp = out[o.id];
    if (p.primary) {
      pp.primary = *p.primary;
      ++load[pp.primary];
      demand[pp.primary] += o.workers;
    }
    if (p.standby) pp.standby = *p.standby;
  }
  std::vector<std::pair<uint64_t, const std::string*>> order;
  for (const PlannedOcp& o : ocps) {
    if (!o.required.empty()) continue;
    order.clear();
    for (const std::string& m : members) order.push_back({rendezvous_score(m, o.id), &m});
    std::sort(order.begin(), order.end(), [](const auto& a, const auto& b) {
      return a.first > b.first || (a.first == b.first && *a.second < *b.second);
    });
    PlannedPlacement& pp = out[o.id];
    for (const auto& [score, m] : order)
      if (count_room(*m) && fits(*m, o.workers)) {
        pp.primary = *m;
        break;
      }
    if (pp.primary.empty() && !order.empty()) {
      pp.over_capacity = true;
      // No room anywhere: by OCP counts, the rendezvous primary; by workers, the
      // member with the most spare workers (among those with count room, if any).
      const std::string* best = nullptr;
      if (any_wcap) {
        for (int pass = 0; pass < 2 && !best; ++pass)
          for (const auto& [score, m] : order)
            if ((pass == 1 || count_room(*m)) && (!best || spare(*m) > spare(*best))) best = m;
      }
      pp.primary = best ? *best : *order.front().second;
    }
    if (!pp.primary.empty()) {
      ++load[pp.primary];
      demand[pp.primary] += o.workers;
    }
    if (o.hot_standby) {
      for (const auto& [score, m] : order)
        if (*m != pp.primary && count_room(*m) && fits(*m, o.workers)) {
          pp.standby = *m;
          break;
        }
      if (pp.standby.empty())
        for (const auto& [score, m] : order)
          if (*m != pp.primary) {
            pp.standby = *m;
            break;
          }
    }
  }
  return out;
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
  /// The announced capacities (OCPs as primary; 0 = no limit). True when changed.
  bool set_capacities(std::map<std::string, int> c) {
    std::unique_lock<std::shared_mutex> l(m_);
    if (c == capacity_) return false;
    capacity_ = std::move(c);
    return true;
  }
  std::map<std::string, int> capacities() const {
    std::shared_lock<std::shared_mutex> l(m_);
    return capacity_;
  }
  bool any_capacity() const {
    std::shared_lock<std::shared_mutex> l(m_);
    for (const auto& [m, c] : capacity_)
      if (c > 0) return true;
    return false;
  }
  /// The announced worker capacities (workers that can solve at once; 0 = not
  /// announced). True when changed.
  bool set_worker_capacities(std::map<std::string, double> c) {
    std::unique_lock<std::shared_mutex> l(m_);
    if (c == worker_capacity_) return false;
    worker_capacity_ = std::move(c);
    return true;
  }
  std::map<std::string, double> worker_capacities() const {
    std::shared_lock<std::shared_mutex> l(m_);
    return worker_capacity_;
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
  std::map<std::string, int> capacity_;
  std::map<std::string, double> worker_capacity_;
};

}  // namespace liftmpc::service
