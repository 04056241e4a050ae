// The OCP table of liftmpc-service: which id maps to which running OCP, and
// the control state around it (set-ups in flight, the newest request per id,
// the reasons of recent rejections).
//
// Ordering rule ("latest wins"): every definition or removal of an id gets a
// new generation; a set-up that finishes when a newer request of its id was
// made meanwhile is STALE (its result is dropped). The table forgets an id
// completely once it is removed and no set-up of it is in flight (nothing per
// id stays behind); rejections are remembered (bounded, oldest forgotten
// first) only to explain UNKNOWN_OCP answers.
//
// Every decision runs a callback under the table's control lock so that the
// statuses of one id are published in the order of the decisions.
// Thread safety: all members from any thread. find() / snapshot() take a
// shared lock (the estimate hot path); the control calls an exclusive one.
// Template over the entry type (the service uses OcpRunner; the unit test a
// plain struct).
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <shared_mutex>
#include <string>
#include <unordered_map>
#include <vector>

namespace liftmpc::service {

template <class Entry>
class OcpTable {
 public:
  using Ptr = std::shared_ptr<Entry>;
  static constexpr std::size_t kMaxRememberedRejections = 1024;

  struct Decision {
    enum Kind { STALE, ACCEPTED, REJECTED, REMOVED } kind = STALE;
    bool had_old = false;  ///< ACCEPTED: replaced an OCP; REJECTED: an OCP stays active; REMOVED: existed
    std::size_t size = 0;  ///< OCPs in the table after the decision
  };
  using OnDecision = std::function<void(const Decision&)>;

  /// A definition of `id` arrived: its generation (pass it to finish_setup).
  uint64_t begin_setup(const std::string& id) {
    std::lock_guard<std::mutex> l(control_m_);
    Pending& p = pending_[id];
    p.generation = ++generation_;
    ++p.in_flight;
    return p.generation;
  }

  /// The set-up of generation `gen` finished: `entry` (accepted) or `error`
  /// (rejected). Returns the replaced entry (if any) so that the caller
  /// destroys it outside the lock.
  Ptr finish_setup(const std::string& id, uint64_t gen, Ptr entry, const std::string& error,
                   const OnDecision& on_decision) {
    Ptr old;
    std::lock_guard<std::mutex> l(control_m_);
    Decision d;
    auto it = pending_.find(id);
    const bool current = it != pending_.end() && it->second.generation == gen;
    if (it != pending_.end() && --it->second.in_flight <= 0) pending_.erase(it);
    if (!current) {
      d.kind = Decision::STALE;
    } else if (entry) {
      forget_rejection(id);
      std::unique_lock<std::shared_mutex> tl(table_m_);
      Ptr& slot = table_[id];
      old = std::move(slot);
      slot = std::move(entry);
      d.kind = Decision::ACCEPTED;
      d.had_old = old != nullptr;
      d.size = table_.size();
    } else {
      std::shared_lock<std::shared_mutex> tl(table_m_);
      d.kind = Decision::REJECTED;
      d.had_old = table_.count(id) > 0;
      d.size = table_.size();
      if (!d.had_old) remember_rejection(id, error);
    }
    if (on_decision) on_decision(d);
    return old;
  }

  /// Removes `id` (any set-up in flight becomes stale). Returns the entry.
  Ptr remove(const std::string& id, const OnDecision& on_decision) {
    Ptr old;
    std::lock_guard<std::mutex> l(control_m_);
    if (auto it = pending_.find(id); it != pending_.end()) it->second.generation = ++generation_;
    forget_rejection(id);
    Decision d;
    {
      std::unique_lock<std::shared_mutex> tl(table_m_);
      auto it = table_.find(id);
      if (it != table_.end()) {
        old = std::move(it->second);
        table_.erase(it);
      }
      d.size = table_.size();
    }
    d.kind = Decision::REMOVED;
    d.had_old = old != nullptr;
    if (on_decision) on_decision(d);
    return old;
  }

  Ptr find(const std::string& id) const {
    std::shared_lock<std::shared_mutex> l(table_m_);
    auto it = table_.find(id);
    return it == table_.end() ? nullptr : it->second;
  }

  enum class Missing { REJECTED, IN_SETUP, UNKNOWN };
  /// Why `id` has no entry; *rejection gets the reason of a remembered rejection.
  Missing why_missing(const std::string& id, std::string* rejection) const {
    std::lock_guard<std::mutex> l(control_m_);
    if (auto rj = rejected_.find(id); rj != rejected_.end()) {
      if (rejection) *rejection = rj->second;
      return Missing::REJECTED;
    }
    if (auto p = pending_.find(id); p != pending_.end() && p->second.in_flight > 0) return Missing::IN_SETUP;
    return Missing::UNKNOWN;
  }

  std::vector<Ptr> snapshot() const {
    std::shared_lock<std::shared_mutex> l(table_m_);
    std::vector<Ptr> out;
    out.reserve(table_.size());
    for (auto& kv : table_) out.push_back(kv.second);
    return out;
  }
  /// The same into `out` (cleared; its capacity reused: no allocation once
  /// it held as many entries).
  void snapshot(std::vector<Ptr>& out) const {
    out.clear();
    std::shared_lock<std::shared_mutex> l(table_m_);
    for (auto& kv : table_) out.push_back(kv.second);
  }
  std::size_t size() const {
    std::shared_lock<std::shared_mutex> l(table_m_);
    return table_.size();
  }
  /// Ids the control state still remembers (set-ups in flight + rejections):
  /// 0 once every id was removed and every set-up finished.
  std::size_t remembered_ids() const {
    std::lock_guard<std::mutex> l(control_m_);
    return pending_.size() + rejected_.size();
  }

 private:
  struct Pending {
    uint64_t generation = 0;
    int in_flight = 0;
  };
  void remember_rejection(const std::string& id, const std::string& why) {
    if (rejected_.count(id) == 0) {
      if (rejected_.size() >= kMaxRememberedRejections) {
        rejected_.erase(rejection_order_.front());
        rejection_order_.pop_front();
      }
      rejection_order_.push_back(id);
    }
    rejected_[id] = why;
  }
  void forget_rejection(const std::string& id) {
    if (rejected_.erase(id) == 0) return;
    for (auto it = rejection_order_.begin(); it != rejection_order_.end(); ++it)
      if (*it == id) {
        rejection_order_.erase(it);
        break;
      }
  }

  mutable std::mutex control_m_;  // before table_m_ when both are taken
  uint64_t generation_ = 0;
  std::unordered_map<std::string, Pending> pending_;
  std::unordered_map<std::string, std::string> rejected_;
  std::deque<std::string> rejection_order_;
  mutable std::shared_mutex table_m_;
  std::unordered_map<std::string, Ptr> table_;
};

}  // namespace liftmpc::service
