#include "memory_budget.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <string>

#include <unistd.h>

namespace liftmpc::service {

namespace {
std::string mb(double bytes) { return std::to_string(static_cast<long long>(std::ceil(bytes / 1048576.0))) + " MB"; }
}  // namespace

MemoryBudget::Lease::~Lease() {
  if (budget_) budget_->release(bytes_);
}

std::shared_ptr<MemoryBudget> MemoryBudget::create(double bytes) {
  return std::shared_ptr<MemoryBudget>(new MemoryBudget(bytes));
}

std::unique_ptr<MemoryBudget::Lease> MemoryBudget::acquire(double bytes, std::string* why) {
  bytes = std::max(0.0, bytes);
  {
    std::lock_guard<std::mutex> l(m_);
    if (total_ > 0 && used_ + bytes > total_) {
      if (why)
        *why = "memory budget: this OCP needs an estimated " + mb(bytes) + ", " + mb(std::max(0.0, total_ - used_)) +
               " of the service's budget of " + mb(total_) + " are left (option --memory-budget-mb)";
      return nullptr;
    }
    used_ += bytes;
  }
  return std::unique_ptr<Lease>(new Lease(shared_from_this(), bytes));
}

double MemoryBudget::used() const {
  std::lock_guard<std::mutex> l(m_);
  return used_;
}

void MemoryBudget::release(double bytes) {
  std::lock_guard<std::mutex> l(m_);
  used_ = std::max(0.0, used_ - bytes);
}

double default_budget_bytes() {
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
  double limit = pages > 0 && page > 0 ? static_cast<double>(pages) * static_cast<double>(page) : 4.0e9;
  for (const char* f : {"/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory/memory.limit_in_bytes"}) {
    std::ifstream in(f);
    std::string v;
    if (in >> v && !v.empty() && v != "max") {
      try {
        const double c = std::stod(v);
        if (c > 0) limit = std::min(limit, c);
      } catch (...) {
      }
    }
  }
  return 0.5 * limit;
}

}  // namespace liftmpc::service
