// The service's memory budget: every accepted OCP holds a lease of its
// estimated solver memory (check_ocp's estimate_memory (OcpCheck::memory_bytes) plus the
// service's per-OCP buffers); a definition whose lease does not fit in what is
// left is REJECTED, naming the budget. A lease is given back when its owner
// (the OcpRunner) is destroyed, i.e. after a removal or replacement once the
// last worker let go of it. During a replacement both the old and the new
// OCP hold leases (both exist at that moment).
//
// default_budget_bytes(): half of the memory this process may use (physical
// RAM, or the cgroup limit when lower), so that a few large definitions
// cannot exhaust the machine.
// Thread safety: all members may be called from any thread.
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <string>

namespace liftmpc::service {

class MemoryBudget : public std::enable_shared_from_this<MemoryBudget> {
 public:
  class Lease {
   public:
    ~Lease();
    double bytes() const { return bytes_; }
    Lease(const Lease&) = delete;
    Lease& operator=(const Lease&) = delete;

   private:
    friend class MemoryBudget;
    Lease(std::shared_ptr<MemoryBudget> b, double bytes) : budget_(std::move(b)), bytes_(bytes) {}
    std::shared_ptr<MemoryBudget> budget_;
    double bytes_;
  };

  /// `bytes` <= 0: no budget (every lease fits).
  static std::shared_ptr<MemoryBudget> create(double bytes);

  /// A lease of `bytes`, or null and *why ("memory budget: ... needs 512 MB,
  /// 100 MB of the service's budget of 2048 MB are left (option
  /// --memory-budget-mb)").
  std::unique_ptr<Lease> acquire(double bytes, std::string* why);

  double total() const { return total_; }
  double used() const;

 private:
  explicit MemoryBudget(double bytes) : total_(bytes) {}
  void release(double bytes);
  const double total_;
  mutable std::mutex m_;
  double used_ = 0;
};

/// Half of min(physical memory, cgroup memory.max) in bytes.
double default_budget_bytes();

}  // namespace liftmpc::service
