#include "ownership.hpp"

#include <cstdio>

namespace liftmpc::service {

std::string to_string(const ParticipantId& p) {
  std::string s;
  char b[4];
  for (std::size_t i = 0; i < p.size(); ++i) {
    std::snprintf(b, sizeof b, "%02x", static_cast<unsigned>(p[i]));
    if (i) s += '.';
    s += b;
  }
  return s;
}

OwnershipDecision OwnershipTable::refuse(const char* verb, const std::string& id, const ParticipantId& owner,
                                         const ParticipantId& who) const {
  OwnershipDecision d;
  d.allowed = false;
  d.reason = "ocp_id: '" + id + "' belongs to participant " + to_string(owner) +
             " (it defined it); a " + verb + " from participant " + to_string(who) +
             " is not accepted (only the owner may redefine or remove an OCP; docs/security.md)";
  return d;
}

OwnershipDecision OwnershipTable::check_define(const std::string& id, const ParticipantId& who) const {
  std::lock_guard<std::mutex> l(mu_);
  auto it = owner_.find(id);
  if (it == owner_.end() || it->second == who) return {};
  return refuse("definition", id, it->second, who);
}

OwnershipDecision OwnershipTable::claim(const std::string& id, const ParticipantId& who) {
  std::lock_guard<std::mutex> l(mu_);
  auto [it, inserted] = owner_.emplace(id, who);
  if (inserted || it->second == who) return {};
  return refuse("definition", id, it->second, who);
}

OwnershipDecision OwnershipTable::check_remove(const std::string& id, const ParticipantId& who) const {
  std::lock_guard<std::mutex> l(mu_);
  auto it = owner_.find(id);
  if (it == owner_.end() || it->second == who) return {};
  return refuse("removal", id, it->second, who);
}

void OwnershipTable::forget(const std::string& id) {
  std::lock_guard<std::mutex> l(mu_);
  owner_.erase(id);
}

std::vector<std::string> OwnershipTable::participant_gone(const ParticipantId& who) {
  std::lock_guard<std::mutex> l(mu_);
  std::vector<std::string> ids;
  for (auto it = owner_.begin(); it != owner_.end();) {
    if (it->second == who) {
      ids.push_back(it->first);
      it = owner_.erase(it);
    } else {
      ++it;
    }
  }
  return ids;
}

std::optional<ParticipantId> OwnershipTable::owner(const std::string& id) const {
  std::lock_guard<std::mutex> l(mu_);
  auto it = owner_.find(id);
  if (it == owner_.end()) return std::nullopt;
  return it->second;
}

std::size_t OwnershipTable::size() const {
  std::lock_guard<std::mutex> l(mu_);
  return owner_.size();
}

}  // namespace liftmpc::service
