// The liftmpc-service core: composes the parts (service.hpp lists them) and
// implements the flow of definitions, removals and estimates.
#include "liftmpc/service/service.hpp"

#include <algorithm>
#include <chrono>
#include <iostream>
#include <mutex>
#include <sstream>
#include <thread>

#include "dds_endpoints.hpp"
#include "diagnostics.hpp"
#include "liftmpc/ocp_validate.hpp"
#include "memory_budget.hpp"
#include "ocp_runner.hpp"
#include "ocp_table.hpp"
#include "ownership.hpp"
#include "statistics.hpp"
#include "worker_pool.hpp"

namespace liftmpc::service {

namespace {

double now_us() {
  using namespace std::chrono;
  return duration<double, std::micro>(steady_clock::now().time_since_epoch()).count();
}

std::string format_dims(const OcpDimensions& d) {
  std::ostringstream s;
  s << "nx=" << d.nx << " nz=" << d.nz << " nu=" << d.nu << " np=" << d.np << " ny=" << d.ny << " ny_N=" << d.ny_N
    << " N=" << d.N;
  return s.str();
}

// Bytes the service itself holds per OCP beyond the solver: the estimate
// queue and the work buffers (doubles), rounded up generously.
double service_buffer_bytes(const OcpDimensions& d, std::size_t queue) {
  const double est = d.nx + static_cast<double>(d.N) * d.ny + d.ny_N + static_cast<double>(d.N + 1) * d.np;
  const double sol = d.nu + static_cast<double>(d.N) * d.nu + static_cast<double>(d.N + 1) * d.nx;
  return 8.0 * ((static_cast<double>(queue) + 2) * est + 2 * sol) + 64.0 * 1024;
}

}  // namespace

struct Service::Impl : Inbox {
  ServiceOptions opts;
  RunnerOptions runner_opts;
  std::mutex log_m;
  std::shared_ptr<MemoryBudget> budget;
  OcpTable<OcpRunner> table;
  // Ownership (docs/security.md): who owns which id. own_m makes each ownership
  // decision atomic with the table operation it guards (claim + begin_setup,
  // a final rejection + forget, check + remove + forget); taken before the
  // table's locks.
  std::mutex own_m;
  OwnershipTable owners;
  std::unique_ptr<WorkerPool> pool;
  std::unique_ptr<SetupQueue> setup;
  std::unique_ptr<DdsEndpoints> dds;  // last member but one: destroyed after the diagnostics
  std::unique_ptr<DiagnosticsPublisher> diagnostics;  // stopped first (it reads the table, writes to dds)

  ~Impl() override { shutdown(); }

  void log(const std::string& line) override {
    try {
      if (opts.log) {
        opts.log(line);
        return;
      }
      std::lock_guard<std::mutex> l(log_m);
      std::cerr << "[liftmpc-service] " << line << std::endl;
    } catch (...) {
    }
  }

  // ------------------------------------------------------------ estimates
  void on_estimate(const StateEstimate& est, double arrival_us) override {
    std::shared_ptr<OcpRunner> r = table.find(est.ocp_id);
    if (!r) {
      std::string rejection;
      switch (table.why_missing(est.ocp_id, &rejection)) {
        case OcpTable<OcpRunner>::Missing::REJECTED:
          dds->publish_error(est.ocp_id, est.sequence, est.stamp_ns, SolveStatus::UNKNOWN_OCP,
                             "ocp_id: '" + est.ocp_id + "' was rejected: " + rejection);
          return;
        case OcpTable<OcpRunner>::Missing::IN_SETUP:
          dds->publish_error(est.ocp_id, est.sequence, est.stamp_ns, SolveStatus::NOT_READY,
                             "ocp_id: '" + est.ocp_id + "' is being set up (wait for its ACCEPTED status)");
          return;
        case OcpTable<OcpRunner>::Missing::UNKNOWN:
          dds->publish_error(est.ocp_id, est.sequence, est.stamp_ns, SolveStatus::UNKNOWN_OCP,
                             "ocp_id: no accepted OCP has the id '" + est.ocp_id + "'");
          return;
      }
    }
    if (r->offer(est, arrival_us)) pool->schedule(r);
  }

  // ------------------------------------------------------------ definitions
  void on_definition(std::shared_ptr<OcpDefinition> def, std::string wire_errors, const ParticipantId& from) override {
    std::lock_guard<std::mutex> own(own_m);
    const OwnershipDecision od = owners.claim(def->id, from);
    if (!od.allowed) {
      const bool active = table.find(def->id) != nullptr;
      log("rejected ocp '" + def->id + "': " + od.reason);
      dds->publish_status(def->id, OcpStatusCode::REJECTED,
                          active ? od.reason + " (the owner's accepted definition stays active)" : od.reason,
                          OcpDimensions{});
      return;
    }
    const uint64_t gen = table.begin_setup(def->id);
    setup->post([this, def, gen, wire_errors] { build(*def, gen, wire_errors); });
  }

  // Runs on the set-up thread.
  void build(const OcpDefinition& def, uint64_t gen, const std::string& wire_errors) {
    const double t0 = now_us();
    std::string err = wire_errors;
    std::shared_ptr<OcpRunner> runner;
    if (err.empty()) {
      try {
        // Validate first (cheap: no solver memory), then the budget, then set up.
        OcpCheck chk = check_ocp(def);
        if (!chk.ok()) {
          err = format_errors(chk.errors);
          if (err.empty()) err = "model: '" + def.model + "' could not be created";
        } else {
          const OcpDimensions& d = chk.dims;
          // check_ocp's estimate of the solver (estimate_memory) + this service's buffers.
          const double bytes = chk.memory_bytes + service_buffer_bytes(d, runner_opts.queue_capacity);
          std::unique_ptr<MemoryBudget::Lease> lease = budget->acquire(bytes, &err);
          if (lease) {
            std::unique_ptr<OcpSolver> solver = OcpSolver::create(def, &err);
            if (solver)
              runner = std::make_shared<OcpRunner>(std::move(solver), runner_opts, *dds, std::move(lease));
            else if (err.empty())
              err = "setup: the solver could not be created";
          }
        }
      } catch (const std::exception& ex) {
        err = std::string("setup: ") + ex.what();
        runner.reset();
      } catch (...) {
        err = "setup: unknown exception";
        runner.reset();
      }
    }
    const double setup_ms = (now_us() - t0) * 1e-3;
    using D = OcpTable<OcpRunner>::Decision;
    bool accepted = false, replaced = false;
    std::unique_lock<std::mutex> own(own_m);
    std::shared_ptr<OcpRunner> old =
        table.finish_setup(def.id, gen, runner, err, [&](const D& d) {
          // Under the table's control lock: statuses of one id keep their order.
          if (d.kind == D::STALE) return;
          if (d.kind == D::ACCEPTED) {
            accepted = true;
            replaced = d.had_old;
            pool->reserve(2 * d.size + 16);
            dds->publish_status(def.id, OcpStatusCode::ACCEPTED, "", runner->dims());
          } else {
            dds->publish_status(def.id, OcpStatusCode::REJECTED,
                                d.had_old ? err + " (the previously accepted definition stays active)" : err,
                                OcpDimensions{});
            if (!d.had_old) owners.forget(def.id);  // nothing of the id runs: it has no owner
          }
        });
    own.unlock();
    if (!accepted && runner) {
      log("definition of ocp '" + def.id + "' superseded by a newer definition or removal; dropped");
    } else if (accepted) {
      std::ostringstream s;
      s << (replaced ? "replaced" : "accepted") << " ocp '" << def.id << "': model " << def.model << ", "
        << format_dims(runner->dims()) << ", Ts=" << def.Ts << ", integrator " << to_string(def.integrator.scheme)
        << " S=" << def.integrator.stages << " Ns=" << def.integrator.steps
        << (runner->sqp() ? ", SQP mode" : ", RTI mode") << " (set-up " << setup_ms << " ms, memory estimate "
        << static_cast<long long>(runner->lease_bytes() / 1048576.0 + 0.5) << " MB)";
      log(s.str());
    } else {
      log("rejected ocp '" + def.id + "': " + err);
    }
    // `old` and a stale `runner` die here, outside the locks (a worker still
    // draining one keeps it alive until done).
  }

  // ------------------------------------------------------------ removals
  bool on_removal(const std::string& id, const char* why, const ParticipantId& from) override {
    using D = OcpTable<OcpRunner>::Decision;
    bool existed = false;
    std::unique_lock<std::mutex> own(own_m);
    const OwnershipDecision od = owners.check_remove(id, from);
    if (!od.allowed) {
      const bool active = table.find(id) != nullptr;
      log("rejected the removal of ocp '" + id + "' (" + why + "): " + od.reason);
      dds->publish_status(id, OcpStatusCode::REJECTED, active ? od.reason + " (the OCP stays active)" : od.reason,
                          OcpDimensions{});
      return false;
    }
    std::shared_ptr<OcpRunner> old = table.remove(id, [&](const D& d) {
      existed = d.had_old;
      dds->publish_status(id, OcpStatusCode::REMOVED, d.had_old ? "" : "ocp_id: '" + id + "' was not defined",
                          OcpDimensions{});
    });
    owners.forget(id);
    own.unlock();
    log(std::string(existed ? "removed" : "removal of unknown") + " ocp '" + id + "' (" + why + ")");
    old.reset();  // the solver is destroyed outside the locks
    return true;
  }

  void on_participant_gone(const ParticipantId& who) override {
    std::vector<std::string> ids;
    {
      std::lock_guard<std::mutex> own(own_m);
      ids = owners.participant_gone(who);
    }
    if (ids.empty()) return;
    std::string list;
    for (const auto& id : ids) list += (list.empty() ? "'" : ", '") + id + "'";
    log("participant " + to_string(who) + " left: its OCPs " + list + " keep running, now without an owner");
  }

  // ------------------------------------------------------------ stats
  std::vector<OcpStatistics> statistics() const {
    std::vector<OcpStatistics> out;
    for (const auto& r : table.snapshot()) out.push_back(r->statistics());
    std::sort(out.begin(), out.end(), [](const OcpStatistics& a, const OcpStatistics& b) { return a.ocp_id < b.ocp_id; });
    return out;
  }

  void shutdown() {
    // The diagnostics thread, then the listeners (no new work), then the set-up
    // thread and the workers, then the table (solvers), then the participant.
    diagnostics.reset();
    if (dds) dds->stop();
    if (setup) setup->stop();
    if (pool) pool->stop();
    for (const auto& r : table.snapshot()) table.remove(r->id(), nullptr);
    dds.reset();
  }
};

Service::Service(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

Service::~Service() = default;

std::unique_ptr<Service> Service::create(const ServiceOptions& options, std::string* error) {
  auto fail = [&](const std::string& m) -> std::unique_ptr<Service> {
    if (error) *error = m;
    return nullptr;
  };
  if (options.queue_capacity < 1)
    return fail("queue_capacity: " + std::to_string(options.queue_capacity) + " must be >= 1");
  if (options.threads < 0 || options.threads > 256)
    return fail("threads: " + std::to_string(options.threads) + " is outside 0..256");
  auto impl = std::make_unique<Impl>();
  impl->opts = options;
  impl->runner_opts.queue_capacity = static_cast<std::size_t>(options.queue_capacity);
  impl->runner_opts.inline_limit_us = options.inline_feedback_limit_us;
  impl->runner_opts.max_wait_us = options.max_wait_ms * 1e3;
  impl->budget =
      MemoryBudget::create(options.memory_budget_bytes < 0 ? default_budget_bytes() : options.memory_budget_bytes);
  const int n_threads =
      options.threads > 0 ? options.threads : std::max(2, static_cast<int>(std::thread::hardware_concurrency()));
  EndpointOptions eo;
  eo.participant = options.participant;
  eo.retire_after_us = options.retire_after_ms * 1e3;
  impl->dds = DdsEndpoints::create(eo, *impl, error);
  if (!impl->dds) return nullptr;
  impl->pool = std::make_unique<WorkerPool>(n_threads, options.worker_nice);
  Impl* p = impl.get();
  impl->setup = std::make_unique<SetupQueue>([p](const std::string& l) { p->log(l); });
  if (!impl->dds->start(error)) return nullptr;  // ~Impl cleans up
  if (options.diagnostics_period_s > 0 && impl->dds->has_diagnostics()) {
    DiagnosticsPublisher::Sources src;
    src.statistics = [p] { return p->statistics(); };
    src.service_fields = [p](ServiceDiagnostics& d) {
      d.threads = p->pool->threads();
      d.memory_budget_mb = p->budget->total() / 1048576.0;
      d.memory_used_mb = p->budget->used() / 1048576.0;
    };
    src.publish = [p](const ServiceDiagnostics& d) { p->dds->publish_diagnostics(d); };
    impl->diagnostics = std::make_unique<DiagnosticsPublisher>(
        options.diagnostics_period_s,
        options.service_name.empty() ? default_service_name() : options.service_name, std::move(src));
  }
  return std::unique_ptr<Service>(new Service(std::move(impl)));
}

std::vector<OcpStatistics> Service::statistics() const { return impl_->statistics(); }

std::string Service::statistics_report(const std::vector<OcpStatistics>* previous, double interval_s) const {
  std::string s = format_report(statistics(), previous, interval_s, threads());
  const double total = impl_->budget->total();
  if (total > 0) {
    s += ", memory " + std::to_string(static_cast<long long>(impl_->budget->used() / 1048576.0 + 0.5)) + " of " +
         std::to_string(static_cast<long long>(total / 1048576.0 + 0.5)) + " MB budget";
  }
  return s;
}

std::size_t Service::ocp_count() const { return impl_->table.size(); }

int Service::threads() const { return impl_->pool->threads(); }

double Service::memory_budget() const { return impl_->budget->total(); }
double Service::memory_used() const { return impl_->budget->used(); }

std::string Service::describe() const {
  std::string s = impl_->dds->describe() + ", " + std::to_string(threads()) + " worker threads";
  const double total = impl_->budget->total();
  s += total > 0 ? ", memory budget " + std::to_string(static_cast<long long>(total / 1048576.0 + 0.5)) + " MB"
                 : ", no memory budget";
  return s;
}

}  // namespace liftmpc::service
