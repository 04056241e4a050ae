#include "liftmpc/service/service.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <exception>
#include <iostream>
#include <map>
#include <mutex>
#include <shared_mutex>
#include <sstream>
#include <thread>
#include <unordered_map>

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include "liftmpc/dds/convert.hpp"
#include "liftmpc/msg/liftmpc.h"
#include "liftmpc/ocp_solver.hpp"

namespace liftmpc::service {

namespace fdds = eprosima::fastdds::dds;
using dds::TopicId;

namespace {

double now_us() {
  using namespace std::chrono;
  return duration<double, std::micro>(steady_clock::now().time_since_epoch()).count();
}

constexpr std::size_t kStatsWindow = 1024;
constexpr std::size_t kMaxRememberedRejections = 4096;

double median_of(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::string format_dims(const OcpDimensions& d) {
  std::ostringstream s;
  s << "nx=" << d.nx << " nz=" << d.nz << " nu=" << d.nu << " np=" << d.np << " ny=" << d.ny << " ny_N=" << d.ny_N
    << " N=" << d.N;
  return s.str();
}

}  // namespace

// One accepted OCP. `busy` (under m) means a thread owns solver, est, sol, out.
struct OcpEntry {
  std::string id;
  std::string model;
  std::unique_ptr<OcpSolver> solver;
  OcpDimensions dims;
  bool sqp = false;

  std::mutex m;
  bool busy = false;
  bool need_prepare = false;
  bool failed = false;
  std::string failure;
  std::vector<StateEstimate> ring;  // pending estimates (preallocated)
  std::size_t head = 0, count = 0;

  // Owned by the busy thread.
  StateEstimate est;
  RtiSolution sol;
  msg::RtiSolution out;

  // Statistics (stats_m).
  mutable std::mutex stats_m;
  uint64_t samples = 0, errors = 0, inline_count = 0;
  std::vector<double> fb_us, prep_us;  // rings of kStatsWindow
  std::size_t fb_pos = 0, prep_pos = 0;
  std::atomic<double> last_feedback_us{0};

  void record(std::vector<double>& ring_v, std::size_t& pos, double v) {
    if (ring_v.size() < kStatsWindow) {
      ring_v.push_back(v);  // capacity reserved at set-up
    } else {
      ring_v[pos] = v;
      pos = (pos + 1) % kStatsWindow;
    }
  }
};

struct Service::Impl {
  ServiceOptions opts;
  int n_threads = 1;
  std::unique_ptr<dds::Participant> participant;
  fdds::DataWriter* status_writer = nullptr;
  fdds::DataWriter* solution_writer = nullptr;
  fdds::DataReader* definition_reader = nullptr;
  fdds::DataReader* removal_reader = nullptr;
  fdds::DataReader* estimate_reader = nullptr;

  // --- OCP table -------------------------------------------------------------
  mutable std::shared_mutex table_m;
  std::unordered_map<std::string, std::shared_ptr<OcpEntry>> table;

  // --- control state (definitions / removals) ---------------------------------
  std::mutex control_m;
  uint64_t generation = 0;
  std::unordered_map<std::string, uint64_t> latest;     // id -> newest generation
  std::map<std::string, std::string> rejected;          // id -> message (bounded)
  std::unordered_map<std::string, int> in_setup;        // id -> set-ups in flight

  // --- worker pool -------------------------------------------------------------
  std::mutex pool_m;
  std::condition_variable pool_cv;
  std::vector<std::shared_ptr<OcpEntry>> ready;  // ring; each entry at most once
  std::size_t ready_head = 0, ready_count = 0;
  std::deque<std::function<void()>> control_jobs;
  bool stopping = false;
  std::vector<std::thread> workers;

  // --- listener-side buffers ----------------------------------------------------
  std::mutex estimate_take_m;
  msg::StateEstimate estimate_in;
  std::mutex error_m;
  msg::RtiSolution error_out;
  std::mutex status_m;
  msg::OcpStatus status_out;

  std::mutex log_m;

  // --- listeners -------------------------------------------------------------------
  struct EstimateListener : fdds::DataReaderListener {
    Impl* s;
    explicit EstimateListener(Impl* i) : s(i) {}
    void on_data_available(fdds::DataReader* r) override { s->on_estimates(r); }
  } estimate_listener{this};
  struct DefinitionListener : fdds::DataReaderListener {
    Impl* s;
    explicit DefinitionListener(Impl* i) : s(i) {}
    void on_data_available(fdds::DataReader* r) override { s->on_definitions(r); }
  } definition_listener{this};
  struct RemovalListener : fdds::DataReaderListener {
    Impl* s;
    explicit RemovalListener(Impl* i) : s(i) {}
    void on_data_available(fdds::DataReader* r) override { s->on_removals(r); }
  } removal_listener{this};

  // ================================================================== logging
  void log(const std::string& line) {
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

  // ================================================================== publishing
  void publish_status(const std::string& id, OcpStatusCode code, const std::string& message,
                      const OcpDimensions& dims) {
    std::lock_guard<std::mutex> l(status_m);
    OcpStatus st;
    st.ocp_id = id;
    st.code = code;
    st.message = message;
    st.dims = dims;
    dds::to_msg(st, status_out);
    if (!participant->write(status_writer, &status_out)) log("warning: could not publish the status of ocp '" + id + "'");
  }

  void answer_error(const std::string& ocp_id, uint64_t sequence, int64_t stamp, SolveStatus status,
                    const std::string& message) {
    std::lock_guard<std::mutex> l(error_m);
    error_out.ocp_id().assign(ocp_id);
    error_out.sequence(sequence);
    error_out.stamp_ns(stamp);
    error_out.status(static_cast<int32_t>(status));
    error_out.message().assign(message);
    error_out.u0().clear();
    error_out.U().clear();
    error_out.X().clear();
    dds::to_msg(SolveStatistics{}, error_out.stats());
    participant->write(solution_writer, &error_out);
  }

  // ================================================================== pool
  void schedule(const std::shared_ptr<OcpEntry>& e) {
    {
      std::lock_guard<std::mutex> l(pool_m);
      if (ready_count == ready.size()) {  // grow (rare: only beyond the reserved size)
        std::vector<std::shared_ptr<OcpEntry>> bigger(std::max<std::size_t>(16, 2 * ready.size()));
        for (std::size_t i = 0; i < ready_count; ++i) bigger[i] = std::move(ready[(ready_head + i) % ready.size()]);
        ready.swap(bigger);
        ready_head = 0;
      }
      ready[(ready_head + ready_count) % ready.size()] = e;
      ++ready_count;
    }
    pool_cv.notify_one();
  }

  void post_control(std::function<void()> job) {
    {
      std::lock_guard<std::mutex> l(pool_m);
      control_jobs.push_back(std::move(job));
    }
    pool_cv.notify_one();
  }

  void reserve_ready(std::size_t n) {
    std::lock_guard<std::mutex> l(pool_m);
    if (ready.size() >= n) return;
    std::vector<std::shared_ptr<OcpEntry>> bigger(n);
    for (std::size_t i = 0; i < ready_count; ++i) bigger[i] = std::move(ready[(ready_head + i) % ready.size()]);
    ready.swap(bigger);
    ready_head = 0;
  }

  void worker_loop() {
    // Preparation is background work: a higher nice value lets the latency-
    // critical threads (DDS receive/listener threads, here and in the clients)
    // preempt it on a small machine. Raising one's own nice value is always allowed.
    if (opts.worker_nice > 0) setpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)), opts.worker_nice);
    for (;;) {
      std::shared_ptr<OcpEntry> e;
      std::function<void()> job;
      {
        std::unique_lock<std::mutex> l(pool_m);
        pool_cv.wait(l, [&] { return stopping || ready_count > 0 || !control_jobs.empty(); });
        if (stopping) return;
        if (ready_count > 0) {  // solving first: set-up work must not delay samples
          e = std::move(ready[ready_head]);
          ready_head = (ready_head + 1) % ready.size();
          --ready_count;
        } else {
          job = std::move(control_jobs.front());
          control_jobs.pop_front();
        }
      }
      if (e) {
        drain(e);
      } else {
        try {
          job();
        } catch (const std::exception& ex) {
          log(std::string("error: control job failed: ") + ex.what());
        } catch (...) {
          log("error: control job failed (unknown exception)");
        }
      }
    }
  }

  // Runs the OCP's pending work (preparation, queued estimates) until idle.
  void drain(const std::shared_ptr<OcpEntry>& e) {
    for (;;) {
      std::unique_lock<std::mutex> l(e->m);
      if (e->failed) {  // answer what is queued, then stop
        while (e->count > 0) {
          StateEstimate& q = e->ring[e->head];
          const std::string msg = "ocp '" + e->id + "' failed: " + e->failure;
          const uint64_t seq = q.sequence;
          const int64_t stamp = q.stamp_ns;
          e->head = (e->head + 1) % e->ring.size();
          --e->count;
          l.unlock();
          answer_error(e->id, seq, stamp, SolveStatus::NOT_READY, msg);
          l.lock();
        }
        e->busy = false;
        return;
      }
      if (e->need_prepare) {
        e->need_prepare = false;
        l.unlock();
        run_prepare(*e);
        continue;
      }
      if (e->count > 0) {
        std::swap(e->est, e->ring[e->head]);
        e->head = (e->head + 1) % e->ring.size();
        --e->count;
        l.unlock();
        run_feedback(*e, false);
        l.lock();
        e->need_prepare = true;
        continue;
      }
      e->busy = false;
      return;
    }
  }

  // Caller owns e (busy). Publishes the solution; never throws.
  void run_feedback(OcpEntry& e, bool in_listener) {
    SolveStatus st = SolveStatus::SUCCESS;
    double fb = 0;
    try {
      const double t0 = now_us();
      st = e.solver->feedback(e.est, e.sol);
      fb = now_us() - t0;
      dds::to_msg(e.sol, e.out);
      participant->write(solution_writer, &e.out);
    } catch (const std::exception& ex) {
      answer_error(e.id, e.est.sequence, e.est.stamp_ns, SolveStatus::NUMERICAL_ERROR,
                   std::string("internal error in feedback: ") + ex.what());
      st = SolveStatus::NUMERICAL_ERROR;
    } catch (...) {
      answer_error(e.id, e.est.sequence, e.est.stamp_ns, SolveStatus::NUMERICAL_ERROR,
                   "internal error in feedback (unknown exception)");
      st = SolveStatus::NUMERICAL_ERROR;
    }
    e.last_feedback_us.store(fb, std::memory_order_relaxed);
    std::lock_guard<std::mutex> l(e.stats_m);
    if (st == SolveStatus::INVALID_INPUT || st == SolveStatus::NUMERICAL_ERROR) {
      ++e.errors;
    } else {
      ++e.samples;
      if (in_listener) ++e.inline_count;
      e.record(e.fb_us, e.fb_pos, fb);
    }
  }

  void run_prepare(OcpEntry& e) {
    try {
      const double t0 = now_us();
      e.solver->prepare(true);
      const double dt = now_us() - t0;
      std::lock_guard<std::mutex> l(e.stats_m);
      e.record(e.prep_us, e.prep_pos, dt);
    } catch (const std::exception& ex) {
      fail(e, std::string("prepare: ") + ex.what());
    } catch (...) {
      fail(e, "prepare: unknown exception");
    }
  }

  void fail(OcpEntry& e, const std::string& why) {
    {
      std::lock_guard<std::mutex> l(e.m);
      e.failed = true;
      e.failure = why;
    }
    log("FAILED ocp '" + e.id + "': " + why);
    publish_status(e.id, OcpStatusCode::FAILED, why, e.dims);
  }

  // ================================================================== estimates
  void on_estimates(fdds::DataReader* r) {
    try {
      std::lock_guard<std::mutex> l(estimate_take_m);
      fdds::SampleInfo info;
      while (dds::ok(r->take_next_sample(&estimate_in, &info))) {
        if (!info.valid_data) continue;
        handle_estimate(estimate_in);
      }
    } catch (const std::exception& ex) {
      log(std::string("error: estimate listener: ") + ex.what());
    } catch (...) {
      log("error: estimate listener: unknown exception");
    }
  }

  std::shared_ptr<OcpEntry> find(const std::string& id) const {
    std::shared_lock<std::shared_mutex> l(table_m);
    auto it = table.find(id);
    return it == table.end() ? nullptr : it->second;
  }

  void handle_estimate(const msg::StateEstimate& in) {
    std::shared_ptr<OcpEntry> e = find(in.ocp_id());
    if (!e) {
      std::string why;
      {
        std::lock_guard<std::mutex> l(control_m);
        auto rj = rejected.find(in.ocp_id());
        if (rj != rejected.end()) {
          why = "ocp_id: '" + in.ocp_id() + "' was rejected: " + rj->second;
        } else if (auto su = in_setup.find(in.ocp_id()); su != in_setup.end() && su->second > 0) {
          answer_error(in.ocp_id(), in.sequence(), in.stamp_ns(), SolveStatus::NOT_READY,
                       "ocp_id: '" + in.ocp_id() + "' is being set up (wait for its ACCEPTED status)");
          return;
        } else {
          why = "ocp_id: no accepted OCP has the id '" + in.ocp_id() + "'";
        }
      }
      answer_error(in.ocp_id(), in.sequence(), in.stamp_ns(), SolveStatus::UNKNOWN_OCP, why);
      return;
    }
    std::unique_lock<std::mutex> l(e->m);
    if (e->failed) {
      const std::string why = "ocp '" + e->id + "' failed: " + e->failure;
      l.unlock();
      answer_error(in.ocp_id(), in.sequence(), in.stamp_ns(), SolveStatus::NOT_READY, why);
      return;
    }
    const bool inline_ok = !e->sqp && opts.inline_feedback_limit_us > 0 &&
                           e->last_feedback_us.load(std::memory_order_relaxed) < opts.inline_feedback_limit_us;
    if (!e->busy && e->count == 0 && inline_ok) {
      e->busy = true;
      l.unlock();
      dds::from_msg(in, e->est);
      run_feedback(*e, true);
      l.lock();
      e->need_prepare = true;
      l.unlock();
      schedule(e);  // the worker prepares (and drains anything queued meanwhile)
      return;
    }
    if (e->count == e->ring.size()) {
      const std::string why = "ocp '" + e->id + "': " + std::to_string(e->ring.size()) +
                              " estimates already pending (the solver is slower than the estimate rate)";
      l.unlock();
      answer_error(in.ocp_id(), in.sequence(), in.stamp_ns(), SolveStatus::NOT_READY, why);
      std::lock_guard<std::mutex> sl(e->stats_m);
      ++e->errors;
      return;
    }
    dds::from_msg(in, e->ring[(e->head + e->count) % e->ring.size()]);
    ++e->count;
    if (!e->busy) {
      e->busy = true;
      l.unlock();
      schedule(e);
    }
  }

  // ================================================================== definitions
  void on_definitions(fdds::DataReader* r) {
    try {
      msg::OcpDefinition m;
      fdds::SampleInfo info;
      while (dds::ok(r->take_next_sample(&m, &info))) {
        if (info.valid_data) {
          auto def = std::make_shared<OcpDefinition>();
          std::string enum_errors;
          const bool enums_ok = dds::from_msg(m, *def, &enum_errors);
          uint64_t gen;
          {
            std::lock_guard<std::mutex> l(control_m);
            gen = ++generation;
            latest[def->id] = gen;
            ++in_setup[def->id];
          }
          post_control([this, def, gen, enums_ok, enum_errors] { build(*def, gen, enums_ok ? "" : enum_errors); });
        } else if (info.instance_state == fdds::NOT_ALIVE_DISPOSED_INSTANCE_STATE) {
          msg::OcpDefinition key;
          if (dds::ok(r->get_key_value(&key, info.instance_handle))) remove(key.id(), "definition disposed");
        }
      }
    } catch (const std::exception& ex) {
      log(std::string("error: definition listener: ") + ex.what());
    } catch (...) {
      log("error: definition listener: unknown exception");
    }
  }

  void build(const OcpDefinition& def, uint64_t gen, const std::string& pre_errors) {
    const double t0 = now_us();
    std::string err = pre_errors;
    std::unique_ptr<OcpSolver> solver;
    if (err.empty()) {
      try {
        solver = OcpSolver::create(def, &err);
      } catch (const std::exception& ex) {
        err = std::string("setup: ") + ex.what();
      } catch (...) {
        err = "setup: unknown exception";
      }
      if (!solver && err.empty()) err = "setup: the solver could not be created";
    }
    const double setup_ms = (now_us() - t0) * 1e-3;

    std::shared_ptr<OcpEntry> e;
    if (solver) {
      e = std::make_shared<OcpEntry>();
      e->id = def.id;
      e->model = def.model;
      e->dims = solver->dims();
      e->sqp = def.options.mode == SolverMode::SQP;
      e->solver = std::move(solver);
      const OcpDimensions& d = e->dims;
      const std::size_t cap = static_cast<std::size_t>(std::max(1, opts.queue_capacity));
      e->ring.resize(cap);
      auto reserve_est = [&](StateEstimate& s) {
        s.ocp_id.reserve(def.id.size());
        s.x0.reserve(d.nx);
        s.yref.reserve(static_cast<std::size_t>(d.N) * d.ny);
        s.yref_N.reserve(d.ny_N);
        s.parameters.reserve(static_cast<std::size_t>(d.N + 1) * d.np);
      };
      for (auto& s : e->ring) reserve_est(s);
      reserve_est(e->est);
      e->sol.ocp_id.reserve(def.id.size());
      e->sol.message.reserve(256);
      e->sol.u0.reserve(d.nu);
      e->sol.U.reserve(static_cast<std::size_t>(d.N) * d.nu);
      e->sol.X.reserve(static_cast<std::size_t>(d.N + 1) * d.nx);
      e->out.ocp_id().reserve(def.id.size());
      e->out.message().reserve(256);
      e->out.u0().reserve(d.nu);
      e->out.U().reserve(static_cast<std::size_t>(d.N) * d.nu);
      e->out.X().reserve(static_cast<std::size_t>(d.N + 1) * d.nx);
      e->fb_us.reserve(kStatsWindow);
      e->prep_us.reserve(kStatsWindow);
    }

    std::shared_ptr<OcpEntry> old;
    bool had_old = false;
    {
      std::lock_guard<std::mutex> l(control_m);
      if (auto su = in_setup.find(def.id); su != in_setup.end() && --su->second <= 0) in_setup.erase(su);
      auto it = latest.find(def.id);
      if (it == latest.end() || it->second != gen) {
        log("definition of ocp '" + def.id + "' superseded by a newer definition or removal; dropped");
        return;  // `e` (and its solver) die here, outside the table
      }
      std::size_t table_size = 0;
      if (e) {
        rejected.erase(def.id);
        std::unique_lock<std::shared_mutex> tl(table_m);
        auto& slot = table[def.id];
        old = std::move(slot);
        slot = e;
        had_old = old != nullptr;
        table_size = table.size();
      } else {
        if (rejected.size() >= kMaxRememberedRejections) rejected.erase(rejected.begin());
        std::shared_lock<std::shared_mutex> tl(table_m);
        had_old = table.count(def.id) > 0;
        if (!had_old) rejected[def.id] = err;
      }
      // Publish under control_m so that statuses of one id keep their order.
      if (e) {
        reserve_ready(2 * table_size + 16);
        publish_status(def.id, OcpStatusCode::ACCEPTED, "", e->dims);
      } else {
        publish_status(def.id, OcpStatusCode::REJECTED,
                       had_old ? err + " (the previously accepted definition stays active)" : err, OcpDimensions{});
      }
    }
    if (e) {
      std::ostringstream s;
      s << (had_old ? "replaced" : "accepted") << " ocp '" << def.id << "': model " << def.model << ", "
        << format_dims(e->dims) << ", Ts=" << def.Ts << ", integrator " << to_string(def.integrator.scheme)
        << " S=" << def.integrator.stages << " Ns=" << def.integrator.steps
        << (e->sqp ? ", SQP mode" : ", RTI mode") << " (set-up " << setup_ms << " ms)";
      log(s.str());
    } else {
      log("rejected ocp '" + def.id + "': " + err);
    }
    // `old` is released here; a worker still draining it keeps it alive until done.
  }

  // ================================================================== removals
  void on_removals(fdds::DataReader* r) {
    try {
      msg::OcpRemoval m;
      fdds::SampleInfo info;
      while (dds::ok(r->take_next_sample(&m, &info))) {
        if (info.valid_data) remove(m.ocp_id(), "removal requested");
      }
    } catch (const std::exception& ex) {
      log(std::string("error: removal listener: ") + ex.what());
    } catch (...) {
      log("error: removal listener: unknown exception");
    }
  }

  void remove(const std::string& id, const char* why) {
    std::shared_ptr<OcpEntry> old;
    {
      std::lock_guard<std::mutex> l(control_m);
      latest[id] = ++generation;  // any set-up in flight for this id is now stale
      rejected.erase(id);
      {
        std::unique_lock<std::shared_mutex> tl(table_m);
        auto it = table.find(id);
        if (it != table.end()) {
          old = std::move(it->second);
          table.erase(it);
        }
      }
      publish_status(id, OcpStatusCode::REMOVED, old ? "" : "ocp_id: '" + id + "' was not defined", OcpDimensions{});
    }
    log(std::string(old ? "removed" : "removal of unknown") + " ocp '" + id + "' (" + why + ")");
    // Destroy a solver outside the locks (a busy worker keeps its own reference).
    old.reset();
  }

  // ================================================================== stats
  std::vector<OcpStatistics> statistics() const {
    std::vector<std::shared_ptr<OcpEntry>> entries;
    {
      std::shared_lock<std::shared_mutex> l(table_m);
      for (auto& kv : table) entries.push_back(kv.second);
    }
    std::vector<OcpStatistics> out;
    for (auto& e : entries) {
      OcpStatistics s;
      s.ocp_id = e->id;
      s.model = e->model;
      std::vector<double> fb, prep;
      {
        std::lock_guard<std::mutex> l(e->stats_m);
        s.samples = e->samples;
        s.errors = e->errors;
        s.inline_feedbacks = e->inline_count;
        fb = e->fb_us;
        prep = e->prep_us;
      }
      s.max_feedback_us = fb.empty() ? 0 : *std::max_element(fb.begin(), fb.end());
      s.median_feedback_us = median_of(std::move(fb));
      s.median_preparation_us = median_of(std::move(prep));
      out.push_back(std::move(s));
    }
    std::sort(out.begin(), out.end(), [](const OcpStatistics& a, const OcpStatistics& b) { return a.ocp_id < b.ocp_id; });
    return out;
  }

  void shutdown() {
    // Listeners first (no new work), then the workers.
    if (participant) {
      for (auto* r : {estimate_reader, definition_reader, removal_reader})
        if (r) r->set_listener(nullptr);
    }
    {
      std::lock_guard<std::mutex> l(pool_m);
      stopping = true;
    }
    pool_cv.notify_all();
    for (auto& t : workers)
      if (t.joinable()) t.join();
    workers.clear();
    participant.reset();
  }
};

Service::Service(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

Service::~Service() {
  if (impl_) impl_->shutdown();
}

std::unique_ptr<Service> Service::create(const ServiceOptions& options, std::string* error) {
  auto impl = std::make_unique<Impl>();
  impl->opts = options;
  if (options.queue_capacity < 1) {
    if (error) *error = "queue_capacity: " + std::to_string(options.queue_capacity) + " must be >= 1";
    return nullptr;
  }
  if (options.threads < 0 || options.threads > 256) {
    if (error) *error = "threads: " + std::to_string(options.threads) + " is outside 0..256";
    return nullptr;
  }
  impl->n_threads = options.threads > 0 ? options.threads
                                        : std::max(2, static_cast<int>(std::thread::hardware_concurrency()));
  dds::ParticipantOptions po = options.participant;
  if (po.name.empty() || po.name == "liftmpc") po.name = "liftmpc-service";
  impl->participant = dds::Participant::create(po, error);
  if (!impl->participant) return nullptr;
  impl->ready.resize(64);
  // Writers before readers: a definition received at once can be answered.
  impl->status_writer = impl->participant->create_writer(TopicId::STATUS, nullptr, fdds::StatusMask::none(), error);
  impl->solution_writer = impl->participant->create_writer(TopicId::SOLUTION, nullptr, fdds::StatusMask::none(), error);
  if (!impl->status_writer || !impl->solution_writer) return nullptr;
  for (int i = 0; i < impl->n_threads; ++i) impl->workers.emplace_back([p = impl.get()] { p->worker_loop(); });
  std::unique_ptr<Service> s(new Service(std::move(impl)));
  Impl& m = *s->impl_;
  m.estimate_reader = m.participant->create_reader(TopicId::ESTIMATE, &m.estimate_listener,
                                                   fdds::StatusMask::data_available(), error);
  m.removal_reader = m.participant->create_reader(TopicId::REMOVAL, &m.removal_listener,
                                                  fdds::StatusMask::data_available(), error);
  m.definition_reader = m.participant->create_reader(TopicId::DEFINITION, &m.definition_listener,
                                                     fdds::StatusMask::data_available(), error);
  if (!m.estimate_reader || !m.removal_reader || !m.definition_reader) return nullptr;  // ~Service cleans up
  return s;
}

std::vector<OcpStatistics> Service::statistics() const { return impl_->statistics(); }

std::string Service::statistics_report(const std::vector<OcpStatistics>* previous) const {
  const std::vector<OcpStatistics> now = statistics();
  std::ostringstream s;
  uint64_t total = 0, total_err = 0;
  for (const auto& o : now) {
    uint64_t before = 0;
    if (previous) {
      for (const auto& p : *previous)
        if (p.ocp_id == o.ocp_id) before = p.samples;
    }
    total += o.samples;
    total_err += o.errors;
    char buf[512];
    std::snprintf(buf, sizeof buf,
                  "stats ocp '%s' (%s): samples %llu (+%llu), errors %llu, median feedback %.1f us (max %.1f), "
                  "median preparation %.1f us, inline %llu\n",
                  o.ocp_id.c_str(), o.model.c_str(), static_cast<unsigned long long>(o.samples),
                  static_cast<unsigned long long>(o.samples >= before ? o.samples - before : o.samples),
                  static_cast<unsigned long long>(o.errors), o.median_feedback_us, o.max_feedback_us,
                  o.median_preparation_us, static_cast<unsigned long long>(o.inline_feedbacks));
    s << buf;
  }
  s << "stats: " << now.size() << " OCPs, " << total << " samples, " << total_err << " errors";
  return s.str();
}

std::size_t Service::ocp_count() const {
  std::shared_lock<std::shared_mutex> l(impl_->table_m);
  return impl_->table.size();
}

int Service::threads() const { return impl_->n_threads; }

std::string Service::describe() const {
  return impl_->participant->describe() + ", " + std::to_string(impl_->n_threads) + " worker threads";
}

}  // namespace liftmpc::service
