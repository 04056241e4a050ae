// The liftmpc-service core: composes the parts (service.hpp lists them) and
// implements the flow of definitions, removals and estimates.
#include "liftmpc/service/service.hpp"

#include <pthread.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <iostream>
#include <map>
#include <mutex>
#include <shared_mutex>
#include <sstream>
#include <thread>
#include <unordered_map>
#include <utility>

#include "dds_endpoints.hpp"
#include "diagnostics.hpp"
#include "group.hpp"
#include "group_membership.hpp"
#include "liftmpc/expression/expression.hpp"
#include "liftmpc/ocp_validate.hpp"
#include "liftmpc/version.hpp"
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

double thread_cpu_us() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e6 + static_cast<double>(ts.tv_nsec) * 1e-3;
}

// The admission's prediction (docs/dds.md, "Admission"): the CPU time of one
// RTI step (feedback + the preparation after it) of `def`, on a solver of its
// own that is destroyed before the OCP's solver is created (that one starts
// from the state it would have without the trial; the peak memory stays one
// solver). The estimate is x_init (or 0); up to five steps, the first (cold:
// the initial preparation, first touch of the buffers) not counted, the
// smallest of the others (at least two; no more once the trial took 200 ms of
// CPU). The set-up thread's CPU time: what a worker would spend, whatever else
// runs on the machine (a loaded machine still inflates it by the cache and
// memory contention: the smallest of several is the steadiest). -1 and *error
// when the solver cannot be created.
double measure_step_cpu_us(const OcpDefinition& def, const ExecutionOptions& exec, int nx, std::string* error) {
  std::unique_ptr<OcpSolver> s = OcpSolver::create(def, exec, error);
  if (!s) return -1;
  RtiSolution sol = s->make_solution();
  StateEstimate est;
  est.ocp_id = def.id;
  est.x0 = def.x_init.empty() ? std::vector<double>(static_cast<std::size_t>(nx), 0.0) : def.x_init;
  double best = 0, total = 0;
  for (int i = 0; i < 5; ++i) {
    const double c0 = thread_cpu_us();
    s->feedback(est, sol);
    s->prepare(true);
    const double c = thread_cpu_us() - c0;
    total += c;
    if (i == 1 || (i > 1 && c < best)) best = c;
    if (i >= 2 && total > 2e5) break;
  }
  return std::max(best, 1e-3);
}

std::string default_group_name() {
  char host[256] = {};
  if (gethostname(host, sizeof host - 1) != 0 || host[0] == 0) std::snprintf(host, sizeof host, "host");
  return std::string(host) + "-" + std::to_string(getpid());
}

}  // namespace

const char* to_string(AdmissionMode m) {
  switch (m) {
    case AdmissionMode::OFF:
      return "off";
    case AdmissionMode::WARN:
      return "warn";
    case AdmissionMode::REJECT:
      return "reject";
  }
  return "reject";
}

bool parse_admission(const std::string& s, AdmissionMode* m) {
  for (AdmissionMode v : {AdmissionMode::OFF, AdmissionMode::WARN, AdmissionMode::REJECT})
    if (s == to_string(v)) {
      *m = v;
      return true;
    }
  return false;
}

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

  // The deadline thread (docs/dds.md, "Overload"): every `deadline_tick_us`
  // it answers OVERLOADED each queued estimate that waited longer than
  // --max-wait-ms (OcpRunner::expire), so an estimate that cannot be solved
  // in time is answered within about max-wait + one tick whatever the workers
  // are doing; every kLoadCheckUs it measures the load (check_load). Normal
  // priority (not the workers' nice value). Runs also without --max-wait-ms
  // (then only the load).
  std::thread deadline_thread;
  std::mutex deadline_m;
  std::condition_variable deadline_cv;
  bool deadline_quit = false;
  double deadline_tick_us = 0;
  void deadline_loop() {
    pthread_setname_np(pthread_self(), "liftmpc-deadline");
    std::vector<std::shared_ptr<OcpRunner>> runners;  // reused: no allocation once sized
    check_load(now_us());  // starts the first interval
    std::unique_lock<std::mutex> l(deadline_m);
    while (!deadline_quit) {
      deadline_cv.wait_for(l, std::chrono::microseconds(static_cast<long long>(deadline_tick_us)));
      if (deadline_quit) break;
      l.unlock();
      table.snapshot(runners);
      const double now = now_us();
      for (const auto& r : runners) r->expire(now);
      runners.clear();  // no reference kept between ticks (a removed OCP is freed)
      if (now - load_checked_us >= kLoadCheckUs) check_load(now);
      l.lock();
    }
  }

  // Admission (docs/dds.md, "Admission"): every kLoadCheckUs the measured load
  // (LoadMonitor: rate x median solver time per OCP) against the workers that
  // can run at once. The admission of new definitions (build) and the
  // diagnostics read the latest measurement; logged when the OCPs need more
  // than the capacity or estimates were answered OVERLOADED for it (at most
  // every 10 s while it lasts), and when it ends.
  static constexpr double kLoadCheckUs = 1e6;
  // A measurement older than this (the deadline thread starved) is not used
  // to reject a definition.
  static constexpr double kLoadStaleUs = 5e6;
  std::unique_ptr<LoadMonitor> load_monitor;
  std::atomic<uint64_t> admission_rejections{0};
  double load_checked_us = 0, overload_logged_us = -1e300;  // deadline thread
  bool overloaded = false;                                   // deadline thread
  void check_load(double now) {
    try {
      load_checked_us = now;
      const LoadState st = load_monitor->update(statistics(), now);
      if (!st.measured) return;
      if (st.overloaded && now - overload_logged_us >= 10e6) {
        log("warning: overloaded: " + describe_load(st) +
            " (option --threads, more services, lower rates or shorter horizons; new definitions: --admission " +
            to_string(opts.admission) + "; docs/dds.md, \"Admission\")");
        overload_logged_us = now;
      } else if (!st.overloaded && overloaded) {
        char buf[160];
        std::snprintf(buf, sizeof buf, "no longer overloaded: the OCPs need about %.2f of %g workers",
                      st.load.demand_workers, st.capacity_workers);
        log(buf);
        overload_logged_us = -1e300;
      }
      overloaded = st.overloaded;
    } catch (...) {
    }
  }

  // The admission of a new definition (build, set-up thread): empty when it
  // may be set up; else why not (REJECT) or the warning (WARN).
  std::string admission_problem() const {
    if (opts.admission == AdmissionMode::OFF) return {};
    const LoadState st = load_monitor->latest();
    if (!st.measured || !st.overloaded || now_us() - st.at_us > kLoadStaleUs) return {};
    return "the service is overloaded: " + describe_load(st) + " (option --admission; docs/dds.md, \"Admission\")";
  }

  // Group placement (docs/scale-out.md). group_m guards held and orders every
  // placement decision; it is taken before own_m and the table's locks, and it
  // is held around DDS writes (statuses: their order per id is the order of the
  // decisions).
  //
  // Lock rule (the hang of the first increment, docs/scale-out.md): Fast DDS
  // 2.9 calls a reader's listener with that reader's lock held, and a write
  // delivers to the readers of the same process on the writing thread (taking
  // their locks). A listener that waited for group_m while a thread holding
  // group_m wrote a status to a local status reader deadlocked both. So the
  // listeners of the status topic (on_foreign_status) and of the estimates
  // (on_estimate) never take group_m: they use roles_m and group_thread_m,
  // which are leaf locks (nothing is called while they are held).
  std::unique_ptr<GroupView> view;
  struct Held {
    std::shared_ptr<OcpDefinition> def;
    std::string wire_errors;
    // Received while this service was joining the group (not settled yet): its
    // first set-up here is a definition's set-up (admission, measured step)
    // when the service turns out to be alone, not a takeover.
    bool while_joining = false;
  };
  std::mutex group_m;
  std::unordered_map<std::string, Held> held;   // every definition received (latest per id)
  // The role acted on, per held id: written under group_m + roles_m (unique),
  // read under group_m or roles_m (shared).
  mutable std::shared_mutex roles_m;
  std::unordered_map<std::string, Role> roles;
  std::atomic<bool> settled{false};
  // OCPs this service took over from a member that left (clean stop, SIGKILL,
  // lost liveliness): reported in the ACCEPTED status, and the time to the
  // first SUCCESS answer is logged (docs/scale-out.md, Failover). group_m.
  struct Takeover {
    std::string from;             // the previous primary
    double seen_us = 0;           // when this service saw the group change
    std::shared_ptr<OcpRunner> runner;  // once accepted: watched for its first answer
  };
  std::unordered_map<std::string, Takeover> takeovers;
  // Removals this service took while another member was the id's primary
  // (group_m): if that member is found gone (it died before or while the
  // removal arrived, so perhaps never answered it), the id's new primary
  // publishes the REMOVED status, so the removal is answered. Kept for three
  // group leases; at most kMaxRemovedElsewhere (the oldest dropped).
  struct RemovedElsewhere {
    std::string id, primary, required;
    bool hot_standby = false;
    double at_us = 0;
  };
  std::deque<RemovedElsewhere> removed_elsewhere;
  // Capacity-bounded placement (group.hpp plan_placement), used when some
  // member announced a capacity; recomputed when the held ids, the live set or
  // the capacities changed (group_m).
  std::map<std::string, PlannedPlacement> plan;
  bool plan_dirty = true;
  // Load-aware placement (docs/scale-out.md, "Load"): the step of every OCP of
  // the group as its ACCEPTED status carries it (this service's own and the
  // others', read by the membership's status listener), so that every member
  // plans with the same demands. weights_m is a leaf lock (the status listener
  // takes it: lock rule above); weights_changed tells the planner (group_m).
  std::mutex weights_m;
  std::unordered_map<std::string, double> steps;  // id -> step_cpu_us (weights_m)
  std::atomic<bool> weights_changed{false};
  static constexpr std::size_t kMaxSteps = 65536;
  // A step from the wire is used when finite and in (0, 1e9] us.
  static bool usable_step(double us) { return us > 0 && us <= 1e9; }
  void record_step(const std::string& id, double us) {
    if (!usable_step(us)) return;
    {
      std::lock_guard<std::mutex> l(weights_m);
      auto it = steps.find(id);
      if (it != steps.end() && it->second == us) return;
      if (it == steps.end() && steps.size() >= kMaxSteps) return;
      steps[id] = us;
    }
    weights_changed = true;
    request_recompute();
  }
  void forget_step(const std::string& id) {
    {
      std::lock_guard<std::mutex> l(weights_m);
      if (steps.erase(id) == 0) return;
    }
    weights_changed = true;
  }
  double known_step(const std::string& id) {
    std::lock_guard<std::mutex> l(weights_m);
    auto it = steps.find(id);
    return it == steps.end() ? 0 : it->second;
  }
  // The demand the plan gives a held OCP: its step per declared sample period;
  // 0 = unknown (no period declared, or no step known).
  static double planned_workers(const OcpDefinition& d, double step_us) {
    return predicted_workers(step_us, d.sample_period);
  }
  // The plan is used when a member announced an OCP capacity, or when the
  // group (more than one member, worker capacities announced) knows a step.
  bool use_plan() {
    if (view->any_capacity()) return true;
    if (view->members().size() < 2) return false;
    {
      std::lock_guard<std::mutex> l(weights_m);
      if (steps.empty()) return false;
    }
    for (const auto& [m, w] : view->worker_capacities())
      if (w > 0) return true;
    return false;
  }
  // The plan over the held definitions (group_m); `extra_id` gets the demand
  // `extra_workers` instead of its known one (the admission's what-if).
  std::map<std::string, PlannedPlacement> make_plan(const std::string& extra_id = {}, double extra_workers = 0) {
    std::vector<PlannedOcp> ocps;
    ocps.reserve(held.size());
    {
      std::lock_guard<std::mutex> l(weights_m);
      for (const auto& [hid, hh] : held) {
        auto it = steps.find(hid);
        const double w = hid == extra_id ? extra_workers
                                         : planned_workers(*hh.def, it == steps.end() ? 0 : it->second);
        ocps.push_back({hid, hh.def->service, hh.def->hot_standby == 1, w});
      }
    }
    return plan_placement(view->members(), view->capacities(), std::move(ocps), view->worker_capacities());
  }
  std::string last_load_line;
  static constexpr std::size_t kMaxRemovedElsewhere = 1024;
  std::mutex group_thread_m;
  std::condition_variable group_cv;
  bool group_dirty = false, group_quit = false;
  std::vector<std::string> to_assert;  // ids another service claimed (group_thread_m)
  bool assert_all = false;             // to_assert overflowed: re-assert every id served (group_thread_m)
  static constexpr std::size_t kMaxToAssert = 4096;
  std::thread group_thread;
  std::unique_ptr<GroupMembership> membership;  // uses dds's participant
  std::unique_ptr<DdsEndpoints> dds;  // last member but one: destroyed after the diagnostics
  std::unique_ptr<DiagnosticsPublisher> diagnostics;  // stopped first (it reads the table, writes to dds)

  ~Impl() override { shutdown(); }

  // ------------------------------------------------------------ group
  Role role_of(const OcpDefinition& d) const {
    return settled ? view->role(d.id, d.service, d.hot_standby == 1) : Role::NONE;
  }
  // For an id without a held definition (estimates/removals of unknown ids).
  Role role_of_unknown(const std::string& id) const {
    return settled ? view->role(id, {}, false) : Role::NONE;
  }

  // This service's role for a held id under group_m: the capacity plan when
  // a member announced a capacity, else plain rendezvous.
  Role planned_role(const std::string& id, const Held& h, std::string* primary) {
    if (!settled) return Role::NONE;
    if (weights_changed.exchange(false)) plan_dirty = true;
    if (!use_plan()) return view->role(id, h.def->service, h.def->hot_standby == 1, primary);
    if (plan_dirty) {
      plan = make_plan();
      plan_dirty = false;
      log_group_load();
    }
    auto it = plan.find(id);
    if (it == plan.end()) return view->role(id, h.def->service, h.def->hot_standby == 1, primary);
    if (primary) *primary = it->second.primary;
    if (it->second.primary == view->self()) return Role::PRIMARY;
    if (!it->second.standby.empty() && it->second.standby == view->self()) return Role::STANDBY;
    return Role::NONE;
  }
  // "group load: a 2/2, b 4/10 OCPs as primary" when it changed (group_m).
  void log_group_load() {
    std::map<std::string, int> load;
    int over = 0;
    for (const auto& [id, p] : plan) {
      ++load[p.primary];
      over += p.over_capacity;
    }
    const auto caps = view->capacities();
    std::string line = "group load:";
    int total = 0, total_cap = 0;
    bool unlimited = false;
    for (const std::string& m : view->members()) {
      auto c = caps.find(m);
      const int cap = c == caps.end() ? 0 : c->second;
      line += " " + m + " " + std::to_string(load[m]) + "/" + (cap > 0 ? std::to_string(cap) : std::string("-")) + ",";
      total += load[m];
      total_cap += cap;
      unlimited = unlimited || cap <= 0;
    }
    line += " total " + std::to_string(total) + "/" + (unlimited ? std::string("-") : std::to_string(total_cap)) +
            " OCPs as primary";
    if (over > 0) line += "; " + std::to_string(over) + " beyond every member's capacity";
    // The planned demand in workers, where the steps are known (docs/scale-out.md, "Load").
    const auto wcaps = view->worker_capacities();
    std::map<std::string, double> demand;
    bool any_step = false;
    {
      std::lock_guard<std::mutex> l(weights_m);
      for (const auto& [id, p] : plan) {
        auto h = held.find(id);
        auto s = steps.find(id);
        if (h == held.end() || s == steps.end()) continue;
        demand[p.primary] += planned_workers(*h->second.def, s->second);
        any_step = true;
      }
    }
    if (any_step) {
      line += "; workers:";
      for (const std::string& m : view->members()) {
        auto c = wcaps.find(m);
        char buf[96];
        std::snprintf(buf, sizeof buf, " %.2f/%g,", demand[m], c == wcaps.end() ? 0.0 : c->second);
        line += " " + m + buf;
      }
      line.pop_back();
    }
    if (line != last_load_line) {
      last_load_line = line;
      log(line);
    }
  }

  void request_recompute() {
    {
      std::lock_guard<std::mutex> l(group_thread_m);
      group_dirty = true;
    }
    group_cv.notify_all();
  }

  // The group thread: the announcements, the settle delay, then one recompute per
  // membership change.
  void group_loop() {
    // The announcement asserts this member's liveliness (MANUAL_BY_TOPIC): it is
    // re-written every lease / 4 whatever else wakes this thread, from the start
    // (also while settling).
    using SteadyClock = std::chrono::steady_clock;
    const auto period = std::chrono::duration_cast<SteadyClock::duration>(
        std::chrono::duration<double, std::milli>(opts.group_lease_ms / 4));
    const auto settle_at = SteadyClock::now() + std::chrono::duration_cast<SteadyClock::duration>(
                                                    std::chrono::duration<double, std::milli>(opts.group_settle_ms));
    auto next_announce = SteadyClock::now() + period;
    for (;;) {
      const auto now = SteadyClock::now();
      if (now >= next_announce) {
        membership->announce();
        next_announce = std::max(next_announce + period, now);
      }
      if (!settled && now >= settle_at) settled = true;
      if (settled) {
        recompute();
        report_takeovers();
      }
      std::vector<std::string> claims;
      bool all = false;
      {
        std::unique_lock<std::mutex> l(group_thread_m);
        const auto until = settled ? next_announce : std::min(next_announce, settle_at);
        const bool woken = group_cv.wait_until(
            l, until, [&] { return group_dirty || group_quit || !to_assert.empty() || assert_all; });
        if (group_quit) return;
        if (!settled) {
          group_dirty = false;  // the recompute when settled covers it
          continue;
        }
        if (!woken) continue;  // announce; recompute() is cheap when nothing changed
        if (!to_assert.empty() || assert_all) {
          // Coalesce for 50 ms: at most ~20 re-assertions per second and id
          // while two services disagree (bounded by the liveliness lease).
          group_cv.wait_for(l, std::chrono::milliseconds(50), [&] { return group_quit; });
          if (group_quit) return;
          claims.swap(to_assert);
          all = assert_all;
          assert_all = false;
        }
        group_dirty = false;
      }
      reassert(claims, all);
    }
  }

  // Another service published a status for `id`: re-assert ours if we serve it.
  // Called from the status reader's listener (Fast DDS holds that reader's
  // lock): leaf locks only, the group thread decides (lock rule above).
  void on_foreign_status(const std::string& id, int32_t code, double step_cpu_us) {
    if (code == static_cast<int32_t>(OcpStatusCode::ACCEPTED)) record_step(id, step_cpu_us);
    if (code == static_cast<int32_t>(OcpStatusCode::REMOVED)) {
      forget_step(id);
      return;
    }
    {
      std::shared_lock<std::shared_mutex> r(roles_m);
      auto it = roles.find(id);
      if (it == roles.end() || it->second != Role::PRIMARY) return;
    }
    {
      std::lock_guard<std::mutex> l(group_thread_m);
      if (std::find(to_assert.begin(), to_assert.end(), id) == to_assert.end()) {
        if (to_assert.size() < kMaxToAssert)
          to_assert.push_back(id);
        else
          assert_all = true;
      }
    }
    group_cv.notify_all();
  }

  // Logs the first SUCCESS answer of each OCP taken over (group thread).
  void report_takeovers() {
    std::lock_guard<std::mutex> g(group_m);
    for (auto it = takeovers.begin(); it != takeovers.end();) {
      const Takeover& t = it->second;
      if (!t.runner) {
        ++it;
        continue;
      }
      const double first = t.runner->first_success_us();
      if (table.find(it->first) != t.runner) {
        it = takeovers.erase(it);  // removed or redefined meanwhile
      } else if (first > 0) {
        char buf[200];
        std::snprintf(buf, sizeof buf, "': %.1f ms after the group change was seen",
                      (first - t.seen_us) * 1e-3);
        log("first solution of ocp '" + it->first + "' after the takeover from '" + t.from + buf);
        it = takeovers.erase(it);
      } else {
        ++it;
      }
    }
  }

  void set_role(const std::string& id, Role r) {  // under group_m
    std::unique_lock<std::shared_mutex> l(roles_m);
    roles[id] = r;
  }
  void erase_role(const std::string& id) {  // under group_m
    std::unique_lock<std::shared_mutex> l(roles_m);
    roles.erase(id);
  }

  void reassert(std::vector<std::string>& ids, bool all) {
    std::lock_guard<std::mutex> g(group_m);
    if (all)
      for (const auto& [id, r] : roles)
        if (r == Role::PRIMARY) ids.push_back(id);
    std::sort(ids.begin(), ids.end());
    ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
    for (const std::string& id : ids) {
      auto it = roles.find(id);
      if (it == roles.end() || it->second != Role::PRIMARY) continue;
      if (auto r = table.find(id)) {
        dds->publish_status(id, OcpStatusCode::ACCEPTED, "", r->dims(), false, known_step(id));
        log("re-asserted ocp '" + id + "' (another service had claimed it)");
      } else {
        std::string rejection;
        if (table.why_missing(id, &rejection) == OcpTable<OcpRunner>::Missing::REJECTED)
          dds->publish_status(id, OcpStatusCode::REJECTED, rejection, OcpDimensions{}, /*no_ocp=*/true);
      }
    }
  }

  void recompute() {
    try {
      const double seen_us = now_us();
      const std::vector<std::string> before = view->members();
      const bool changed = view->set_members(membership->live());
      bool caps_changed = view->set_capacities(membership->capacities());
      caps_changed = view->set_worker_capacities(membership->worker_capacities()) || caps_changed;
      if (changed) {
        std::string names;
        for (const std::string& m : view->members()) names += (names.empty() ? "" : ", ") + m;
        log("group: " + std::to_string(view->members().size()) + " live service(s): " + names);
      }
      std::vector<std::shared_ptr<OcpRunner>> dropped;  // destroyed outside the locks
      std::lock_guard<std::mutex> g(group_m);
      if (changed || caps_changed) plan_dirty = true;
      for (auto& [id, h] : held) {
        std::string primary;
        const Role r = planned_role(id, h, &primary);
        const bool joined = std::exchange(h.while_joining, false);  // one first placement only
        auto rit = roles.find(id);
        const Role was = rit != roles.end() ? rit->second : Role::NONE;
        if (rit != roles.end() && r == was) continue;
        set_role(id, r);
        if (r == was) continue;
        if (r == Role::NONE) {
          dropped.push_back(table.remove(id, nullptr));
          dds->release_status(id);
          dds->release_solution(id, true, true);
          log("handed over ocp '" + id + "' to " +
              (primary.empty() ? "nobody (service '" + h.def->service + "' is not live)" : "'" + primary + "'"));
        } else if (was == Role::NONE) {
          // Whose was it? The primary under the previous live set, if that
          // member is gone now (a join moves OCPs too: not a takeover).
          const Placement prev = place(before, id, h.def->service, false);
          std::string from;
          if (changed && prev.primary && *prev.primary != view->self()) {
            const auto now_members = view->members();
            if (std::find(now_members.begin(), now_members.end(), *prev.primary) == now_members.end())
              from = *prev.primary;
          }
          if (!from.empty()) {
            takeovers[id] = Takeover{from, seen_us, nullptr};
            log("taking over ocp '" + id + "' (" + to_string(r) + ") from '" + from + "', which left the group");
          } else {
            takeovers.erase(id);
            log("taking over ocp '" + id + "' (" + to_string(r) + ")");
          }
          // A definition held while joining, and this service alone: a new
          // definition (admission, measured step), like one received settled.
          const bool fresh = joined && from.empty() && r == Role::PRIMARY;
          start_build(h, /*admit=*/fresh && view->members().size() == 1 && !table.find(id), /*measure=*/fresh);
        } else if (auto runner = table.find(id)) {
          // PRIMARY <-> STANDBY with the solver installed: it stays warm, only
          // the stream its answers go to changes (docs/scale-out.md).
          if (r == Role::PRIMARY) {
            runner->set_sink(*dds);
            dds->release_solution(id, false, true);
            const Placement prev = place(before, id, h.def->service, true);
            const std::string from = prev.primary && *prev.primary != view->self() ? *prev.primary : std::string();
            const std::string note =
                (from.empty() ? std::string("standby promoted") : "taken over from '" + from + "'") +
                " (hot standby, warm solver: no set-up)";
            dds->publish_status(id, OcpStatusCode::ACCEPTED, note, runner->dims());
            takeovers.erase(id);
            log("ocp '" + id + "': " + note);
          } else {
            runner->set_sink(dds->standby_sink());
            dds->release_solution(id, true, false);
            dds->release_status(id);
            log("ocp '" + id + "': standby now (primary '" + primary + "')");
          }
        }
        // (PRIMARY <-> STANDBY while the set-up runs: build() picks the sink.)
      }
      answer_removals_of_gone_primaries();
    } catch (const std::exception& ex) {
      log(std::string("error: group recompute: ") + ex.what());
    } catch (...) {
      log("error: group recompute: unknown exception");
    }
  }

  // Under group_m (recompute): see removed_elsewhere.
  void answer_removals_of_gone_primaries() {
    if (removed_elsewhere.empty()) return;
    const double now = now_us();
    const std::vector<std::string> live = view->members();
    for (auto it = removed_elsewhere.begin(); it != removed_elsewhere.end();) {
      if (now - it->at_us > 3e3 * opts.group_lease_ms) {
        it = removed_elsewhere.erase(it);
        continue;
      }
      if (std::find(live.begin(), live.end(), it->primary) != live.end() || held.count(it->id)) {
        ++it;  // its primary is live (it answers), or the id was defined again
        continue;
      }
      std::string primary;
      if (view->role(it->id, it->required, it->hot_standby, &primary) == Role::PRIMARY) {
        dds->publish_status(it->id, OcpStatusCode::REMOVED,
                            "removed while its primary '" + it->primary + "' left the group; answered by '" +
                                view->self() + "'",
                            OcpDimensions{});
        log("answered the removal of ocp '" + it->id + "' for '" + it->primary + "', which left the group");
      }
      it = removed_elsewhere.erase(it);  // answered here, or by the new primary
    }
  }

  // Under group_m.
  // `admit`: the definition goes through the admission (a new id). `measure`:
  // a definition this service serves as primary (not a takeover or a standby):
  // its step is measured when it declares a sample_period and the admission
  // predicts it or the group places by it (more than one member). Not for an
  // undeclared one: the trial doubles a set-up, and the set-up thread's queue
  // delays takeovers and redefinitions behind it.
  void start_build(const Held& h, bool admit = false, bool measure = false) {
    const uint64_t gen = table.begin_setup(h.def->id);
    auto def = h.def;
    auto wire_errors = h.wire_errors;
    measure = measure && def->sample_period > 0 &&
              (opts.admission != AdmissionMode::OFF || view->members().size() > 1);
    setup->post([this, def, gen, wire_errors, admit, measure] { build(*def, gen, wire_errors, admit, measure); });
  }

  // The admission's what-if in a group (build, set-up thread): the plan with
  // `def` at its measured step; true when it has room somewhere (*to: where).
  bool group_has_room(const OcpDefinition& def, double step_us, std::string* to) {
    std::lock_guard<std::mutex> g(group_m);
    if (!settled || view->members().size() < 2 || held.count(def.id) == 0) return false;
    bool any_wcap = false;
    for (const auto& [m, w] : view->worker_capacities()) any_wcap = any_wcap || w > 0;
    if (!any_wcap) return false;
    const auto what_if = make_plan(def.id, planned_workers(def, step_us));
    auto it = what_if.find(def.id);
    if (it == what_if.end() || it->second.over_capacity) return false;
    *to = it->second.primary;
    return true;
  }

  // The prediction of a new id that declared its sample period (build): ""
  // or why it cannot be served next to the OCPs running.
  std::string predicted_problem(const OcpDefinition& def, double step_cpu_us) const {
    LoadState st = load_monitor->latest();
    if (st.measured && now_us() - st.at_us > kLoadStaleUs) st.measured = false;  // stale: predictions only
    const std::vector<OcpStatistics> running = statistics();
    return predicted_admission_problem(def.id, step_cpu_us, def.sample_period, committed_workers(running, st),
                                       running.size(), load_monitor->capacity());
  }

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
  void on_estimate(const StateEstimate& est, double arrival_us, bool may_inline) override {
    std::shared_ptr<OcpRunner> r = table.find(est.ocp_id);
    if (!r) {
      {
        // Only the id's primary answers (another service serves it, or will).
        // roles_m, not group_m: this runs in the estimate reader's listener.
        std::shared_lock<std::shared_mutex> rl(roles_m);
        auto it = roles.find(est.ocp_id);
        const Role role = it != roles.end() ? it->second : role_of_unknown(est.ocp_id);
        if (role != Role::PRIMARY) return;
      }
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
    // No inline feedback while the listener is behind (may_inline false) or
    // every worker is busy and runners wait for one (pending > 0): the
    // receive thread then only queues (docs/dds.md, "Overload").
    if (r->offer(est, arrival_us, may_inline && pool->pending() == 0)) pool->schedule(r);
  }

  // ------------------------------------------------------------ definitions
  void on_definition(std::shared_ptr<OcpDefinition> def, std::string wire_errors, const ParticipantId& from) override {
    std::vector<std::shared_ptr<OcpRunner>> dropped;  // destroyed outside the locks
    // Every service of the group receives every definition and keeps the same
    // ownership record; the id's primary answers (docs/scale-out.md).
    std::lock_guard<std::mutex> g(group_m);
    std::lock_guard<std::mutex> own(own_m);
    const OwnershipDecision od = owners.claim(def->id, from);
    if (!od.allowed) {
      auto rit = roles.find(def->id);
      const Role role = rit != roles.end() ? rit->second : role_of(*def);
      if (role != Role::PRIMARY) return;
      const bool active = table.find(def->id) != nullptr;
      log("rejected ocp '" + def->id + "': " + od.reason);
      dds->publish_status(def->id, OcpStatusCode::REJECTED,
                          active ? od.reason + " (the owner's accepted definition stays active)" : od.reason,
                          OcpDimensions{}, /*no_ocp=*/!active);
      return;
    }
    const std::string id = def->id;
    takeovers.erase(id);  // a new definition: a set-up of its own, not a takeover
    Held& h = held[id];
    h.def = std::move(def);
    h.wire_errors = std::move(wire_errors);
    h.while_joining = !settled;
    std::string primary;
    plan_dirty = true;
    const Role r = planned_role(id, h, &primary);
    if (use_plan()) request_recompute();  // the plan may move other OCPs too
    auto rit = roles.find(id);
    const Role was = rit != roles.end() ? rit->second : Role::NONE;
    set_role(id, r);
    if (was == Role::PRIMARY && r == Role::STANDBY) {
      // A redefinition moved the primary elsewhere: the old solver answers on
      // the standby stream until the new one is installed.
      if (auto runner = table.find(id)) runner->set_sink(dds->standby_sink());
      dds->release_solution(id, true, false);
      dds->release_status(id);
    }
    if (r != Role::NONE) {
      // Admission applies to a new id this service serves as primary (not to a
      // redefinition, which replaces an OCP it runs, nor to a standby).
      start_build(h, /*admit=*/r == Role::PRIMARY && !table.find(id), /*measure=*/r == Role::PRIMARY);
    } else {
      if (was != Role::NONE) {  // the new definition names another service
        dropped.push_back(table.remove(id, nullptr));
        dds->release_status(id);
        dds->release_solution(id, true, true);
      }
      log("holding ocp '" + id + "' (" +
          (!settled ? std::string("joining the group")
                    : primary.empty() ? "service '" + h.def->service + "' is not live"
                                      : "served by '" + primary + "'") +
          ")");
    }
  }

  // Runs on the set-up thread.
  void build(const OcpDefinition& def, uint64_t gen, const std::string& wire_errors, bool admit, bool measure) {
    const double t0 = now_us();
    std::string err = wire_errors;
    std::shared_ptr<OcpRunner> runner;
    std::string admission_warning;
    if (err.empty() && admit) {
      std::string why = admission_problem();
      if (!why.empty() && opts.admission == AdmissionMode::REJECT) {
        err = "admission: " + why;
        admission_rejections.fetch_add(1, std::memory_order_relaxed);
      } else if (!why.empty()) {
        admission_warning = "accepted while " + why;
      }
    }
    if (err.empty()) {
      try {
        // Validate first (cheap: no solver memory), then the budget, then set up.
        ExpressionLimits limits;
        limits.native_code = opts.native_code;
        OcpCheck chk = check_ocp(def, limits);
        if (!chk.ok()) {
          err = format_errors(chk.errors);
          if (err.empty()) err = "model: '" + def.model + "' could not be created";
        } else {
          const OcpDimensions& d = chk.dims;
          // check_ocp's estimate of the solver (estimate_memory) + this service's buffers.
          const double bytes = chk.memory_bytes + service_buffer_bytes(d, runner_opts.queue_capacity);
          std::unique_ptr<MemoryBudget::Lease> lease = budget->acquire(bytes, &err);
          if (lease) {
            ExecutionOptions exec;
            exec.native_code = opts.native_code;
            double step_us = 0;
            if (measure) {
              step_us = measure_step_cpu_us(def, exec, d.nx, &err);
              if (step_us < 0 && err.empty()) err = "setup: the solver could not be created";
            }
            if (step_us <= 0 && err.empty()) {
              // Not measured here (a takeover, a standby): the step the group knows
              // (its ACCEPTED status), so that the next ACCEPTED carries it on.
              const double known = known_step(def.id);
              if (known > 0) step_us = known;
            }
            if (err.empty() && admit && measure && opts.admission != AdmissionMode::OFF) {
              std::string why = predicted_problem(def, step_us);
              if (!why.empty() && step_us <= def.sample_period * 1e6) {
                // In a group the plan may place it (or an OCP it displaces) on a
                // member with room: accepted here, its ACCEPTED status carries the
                // step, and every member moves it by the plan (docs/scale-out.md, "Load").
                std::string to;
                if (group_has_room(def, step_us, &to)) {
                  log("admission: ocp '" + def.id + "' does not fit on this service alone, the group's plan places "
                      "it on '" + to + "' (accepted for the hand-over)");
                  why.clear();
                }
              }
              if (!why.empty() && opts.admission == AdmissionMode::REJECT) {
                err = "admission: " + why;
                admission_rejections.fetch_add(1, std::memory_order_relaxed);
              } else if (!why.empty()) {
                const std::string w = "accepted although " + why;
                admission_warning = admission_warning.empty() ? w : admission_warning + "; " + w;
              }
            }
            if (err.empty()) {
              std::unique_ptr<OcpSolver> solver = OcpSolver::create(def, exec, &err);
              if (solver) {
                runner = std::make_shared<OcpRunner>(std::move(solver), runner_opts, *dds, std::move(lease));
                runner->set_prediction(std::max(step_us, 0.0), def.sample_period);
              } else if (err.empty()) {
                err = "setup: the solver could not be created";
              }
            }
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
    std::string takeover_note;
    std::unique_lock<std::mutex> g(group_m);  // placement decisions are ordered by group_m
    std::unique_lock<std::mutex> own(own_m);
    auto rit = roles.find(def.id);
    const bool primary = rit != roles.end() && rit->second == Role::PRIMARY;
    if (runner && !primary) runner->set_sink(dds->standby_sink());  // a hot standby answers on its stream
    std::shared_ptr<OcpRunner> old =
        table.finish_setup(def.id, gen, runner, err, [&](const D& d) {
          // Under the table's control lock: statuses of one id keep their order.
          // Only the primary publishes (a standby installs quietly).
          if (d.kind == D::STALE) return;
          if (d.kind == D::ACCEPTED) {
            accepted = true;
            replaced = d.had_old;
            pool->reserve(2 * d.size + 16);
            std::string note;
            auto tk = takeovers.find(def.id);
            if (tk != takeovers.end() && primary) {
              char buf[160];
              std::snprintf(buf, sizeof buf, "' (set-up %.1f ms, ACCEPTED %.1f ms after the group change was seen)",
                            setup_ms, (now_us() - tk->second.seen_us) * 1e-3);
              note = "taken over from '" + tk->second.from + buf;
              tk->second.runner = runner;
            } else if (tk != takeovers.end()) {
              takeovers.erase(tk);
            }
            if (!note.empty()) takeover_note = note;
            if (!admission_warning.empty()) note = note.empty() ? admission_warning : note + "; " + admission_warning;
            if (primary)
              dds->publish_status(def.id, OcpStatusCode::ACCEPTED, note, runner->dims(), false,
                                  runner->step_cpu_us());
            if (primary && runner->step_cpu_us() > 0) record_step(def.id, runner->step_cpu_us());
          } else {
            if (primary)
              dds->publish_status(def.id, OcpStatusCode::REJECTED,
                                  d.had_old ? err + " (the previously accepted definition stays active)" : err,
                                  OcpDimensions{}, /*no_ocp=*/!d.had_old);
            if (!d.had_old) {
              // Nothing of the id runs: it has no owner, and the service keeps
              // nothing of it (the table remembers the reason, bounded; the
              // REJECTED status is retired like a REMOVED one).
              owners.forget(def.id);
              held.erase(def.id);
              forget_step(def.id);
              if (roles.count(def.id) > 0) erase_role(def.id);
            }
            takeovers.erase(def.id);
          }
        });
    own.unlock();
    g.unlock();
    if (!accepted && runner) {
      log("definition of ocp '" + def.id + "' superseded by a newer definition or removal; dropped");
    } else if (accepted) {
      std::ostringstream s;
 if (!primary) s << "standby of ocp '" << def.id << "' warm, ";
      s << (replaced ? "replaced" : "accepted") << " ocp '" << def.id << "': model " << def.model << ", "
        << format_dims(runner->dims()) << ", Ts=" << def.Ts << ", integrator " << to_string(def.integrator.scheme)
        << " S=" << def.integrator.stages << " Ns=" << def.integrator.steps
        << (runner->sqp() ? ", SQP mode" : ", RTI mode");
      if (!runner->model_code().empty()) s << ", tapes: " << runner->model_code();
      s << " (set-up " << setup_ms << " ms, memory estimate "
        << static_cast<long long>(runner->lease_bytes() / 1048576.0 + 0.5) << " MB";
      if (runner->step_cpu_us() > 0) {
        char buf[160];
        std::snprintf(buf, sizeof buf, ", step %.0f us CPU", runner->step_cpu_us());
        s << buf;
        if (def.sample_period > 0) {
          std::snprintf(buf, sizeof buf, " every %g ms: %.2f workers", def.sample_period * 1e3,
                        predicted_workers(runner->step_cpu_us(), def.sample_period));
          s << buf;
        }
      }
      s << ")";
      if (!takeover_note.empty()) s << ", " << takeover_note;
      log(s.str());
      if (!admission_warning.empty()) log("warning: ocp '" + def.id + "' " + admission_warning);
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
    std::shared_ptr<OcpRunner> old;
    std::unique_lock<std::mutex> g(group_m);
    std::unique_lock<std::mutex> own(own_m);
    // Every service of the group receives the removal and forgets the definition;
    // the id's primary answers it.
    auto rit = roles.find(id);
    const Role role = rit != roles.end() ? rit->second : role_of_unknown(id);
    const OwnershipDecision od = owners.check_remove(id, from);
    if (!od.allowed) {
      if (role != Role::PRIMARY) return false;
      const bool active = table.find(id) != nullptr;
      log("rejected the removal of ocp '" + id + "' (" + why + "): " + od.reason);
      dds->publish_status(id, OcpStatusCode::REJECTED, active ? od.reason + " (the OCP stays active)" : od.reason,
                          OcpDimensions{}, /*no_ocp=*/!active);
      return false;
    }
    if (role != Role::PRIMARY && settled) {
      // Remember who should answer it (docs/scale-out.md, "Definitions and removals during a handover").
      RemovedElsewhere r;
      r.id = id;
      auto hit = held.find(id);
      if (hit != held.end()) {
        r.required = hit->second.def->service;
        r.hot_standby = hit->second.def->hot_standby == 1;
      }
      view->role(id, r.required, r.hot_standby, &r.primary);
      r.at_us = now_us();
      if (!r.primary.empty()) {
        if (removed_elsewhere.size() >= kMaxRemovedElsewhere) removed_elsewhere.pop_front();
        removed_elsewhere.push_back(std::move(r));
      }
    }
    const bool was_held = held.erase(id) > 0;
    forget_step(id);
    if (was_held) {
      plan_dirty = true;
      if (use_plan()) request_recompute();  // freed capacity: OCPs may move back
    }
    takeovers.erase(id);
    if (rit != roles.end()) erase_role(id);
    // Before the REMOVED status: the id's later (UNKNOWN_OCP) answers may come
    // from another service, which the readers must not drop for this one.
    dds->release_solution(id, true, true);
    old = table.remove(id, [&](const D& d) {
      existed = d.had_old;
      if (role != Role::PRIMARY) return;
      dds->publish_status(id, OcpStatusCode::REMOVED, d.had_old ? "" : "ocp_id: '" + id + "' was not defined",
                          OcpDimensions{});
    });
    owners.forget(id);
    own.unlock();
    g.unlock();
    if (role == Role::PRIMARY || existed)
      log(std::string(existed ? "removed" : "removal of unknown") + " ocp '" + id + "' (" + why + ")");
    else if (was_held)
      log("forgot held ocp '" + id + "' (" + why + ")");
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
    {
      std::lock_guard<std::mutex> l(deadline_m);
      deadline_quit = true;
    }
    deadline_cv.notify_all();
    if (deadline_thread.joinable()) deadline_thread.join();
    {
      std::lock_guard<std::mutex> l(group_thread_m);
      group_quit = true;
    }
    group_cv.notify_all();
    if (group_thread.joinable()) group_thread.join();
    if (membership) membership->stop();  // the others take over at once
    if (setup) setup->stop();
    if (pool) pool->stop();
    for (const auto& r : table.snapshot()) table.remove(r->id(), nullptr);
    // The participant before the membership: Fast DDS 2.9's set_listener(nullptr)
    // does not wait for a callback in flight, deleting the participant does;
    // the membership's listener object must outlive its readers.
    dds.reset();
    membership.reset();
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
  if (impl->opts.name.empty()) impl->opts.name = default_group_name();
  if (impl->opts.name.size() > 255) return fail("name: at most 255 characters");
  if (!(options.group_settle_ms >= 0 && options.group_settle_ms <= 600000))
    return fail("group_settle_ms: " + std::to_string(options.group_settle_ms) + " is outside 0..600000");
  impl->view = std::make_unique<GroupView>(impl->opts.name);
  EndpointOptions eo;
  eo.participant = options.participant;
  eo.retire_after_us = options.retire_after_ms * 1e3;
  eo.max_ids = options.max_ids;
  eo.service_name = impl->opts.name;
  if (options.capacity < 0) return fail("capacity: " + std::to_string(options.capacity) + " must be >= 0");
  if (!(options.solution_lease_ms >= 1 && options.solution_lease_ms <= 3.6e6))
    return fail("solution_lease_ms: " + std::to_string(options.solution_lease_ms) + " is outside 1..3600000");
  eo.solution_lease_ms = options.solution_lease_ms;
  // A burst of answers for one OCP (a full queue expired at once, NOT_READY
  // answers while a client's reader is starved) must not replace answers its
  // reader has not acknowledged yet (docs/dds.md, "Overload").
  eo.solution_depth = std::max(options.participant.history_depth, 2 * options.queue_capacity);
  impl->dds = DdsEndpoints::create(eo, *impl, error);
  if (!impl->dds) return nullptr;
  impl->pool = std::make_unique<WorkerPool>(n_threads, options.worker_nice);
  impl->load_monitor = std::make_unique<LoadMonitor>(capacity_workers(n_threads));
  Impl* p = impl.get();
  impl->setup = std::make_unique<SetupQueue>([p](const std::string& l) { p->log(l); });
  {
    MembershipOptions mo;
    mo.name = impl->opts.name;
    mo.lease_ms = options.group_lease_ms;
    mo.info = std::string("liftmpc-service ") + liftmpc::kVersion + ", " + std::to_string(n_threads) + " workers";
    if (options.capacity > 0) mo.info += ", capacity " + std::to_string(options.capacity) + " OCPs";
    char solves[64];
    std::snprintf(solves, sizeof solves, ", solves %g at once", capacity_workers(n_threads));
    mo.info += solves;
    impl->membership = GroupMembership::create(
        impl->dds->participant(), mo, [p] { p->request_recompute(); }, [p](const std::string& l) { p->log(l); },
        [p](const std::string& id, int32_t code, double step) { p->on_foreign_status(id, code, step); }, error);
    if (!impl->membership) return nullptr;
  }
  if (!impl->dds->start(error)) return nullptr;  // ~Impl cleans up
  if (options.diagnostics_period_s > 0 && impl->dds->has_diagnostics()) {
    DiagnosticsPublisher::Sources src;
    src.statistics = [p] { return p->statistics(); };
    src.service_fields = [p](ServiceDiagnostics& d) {
      d.threads = p->pool->threads();
      d.memory_budget_mb = p->budget->total() / 1048576.0;
      d.memory_used_mb = p->budget->used() / 1048576.0;
      d.admission = to_string(p->opts.admission);
      d.admission_rejections = p->admission_rejections.load(std::memory_order_relaxed);
      apply_load(d, p->load_monitor->latest());
    };
    src.publish = [p](const ServiceDiagnostics& d) { p->dds->publish_diagnostics(d); };
    impl->diagnostics = std::make_unique<DiagnosticsPublisher>(
        options.diagnostics_period_s,
        options.service_name.empty() ? default_service_name() : options.service_name, std::move(src));
  }
  impl->group_thread = std::thread([p] { p->group_loop(); });
  impl->deadline_tick_us =
      impl->runner_opts.max_wait_us > 0 ? std::clamp(impl->runner_opts.max_wait_us / 10, 2e3, 50e3) : 100e3;
  impl->deadline_thread = std::thread([p] { p->deadline_loop(); });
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

const std::string& Service::name() const { return impl_->opts.name; }

std::vector<std::string> Service::group_members() const { return impl_->view->members(); }

int Service::threads() const { return impl_->pool->threads(); }

double Service::memory_budget() const { return impl_->budget->total(); }
double Service::memory_used() const { return impl_->budget->used(); }

std::string Service::describe() const {
  std::string s = "service '" + impl_->opts.name + "', " + impl_->dds->describe() + ", " +
                  std::to_string(threads()) + " worker threads, group lease " +
                  std::to_string(static_cast<long long>(impl_->opts.group_lease_ms)) + " ms";
  const double total = impl_->budget->total();
  s += total > 0 ? ", memory budget " + std::to_string(static_cast<long long>(total / 1048576.0 + 0.5)) + " MB"
                 : ", no memory budget";
  char buf[96];
  std::snprintf(buf, sizeof buf, ", admission %s (capacity %g workers)", to_string(impl_->opts.admission),
                impl_->load_monitor->capacity());
  return s + buf + (impl_->opts.native_code ? ", carried models as machine code" : ", carried models interpreted (--native-code off)");
}

}  // namespace liftmpc::service
