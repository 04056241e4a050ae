// liftmpc::client: the consumer API of liftmpc-service.
//
// A Client owns one Fast DDS participant (loopback-only transports by default,
// see ClientOptions). Its endpoints are created on first use: define() needs the
// definition writer and status reader, remove() the removal writer and status
// reader, solve()/solve_async() the estimate writer and solution reader,
// subscribe() the solution reader (so a participant whose DDS Security
// permissions allow only estimates and solutions can solve). It hides
// every DDS type: its interface uses only the plain structs of
// liftmpc/types.hpp, and it has no solver dependency.
//
//   liftmpc::client::Client c(42);                       // domain 42
//   OcpStatus st = c.define(def);                        // waits for ACCEPTED / REJECTED
//   RtiSolution sol = c.solve("robot", x0);              // one RTI step, blocking
//   auto fut = c.solve_async(estimate);                  // std::future<RtiSolution>
//   auto sub = c.subscribe("robot", [](const RtiSolution& s) { ... });
//   c.remove("robot");
//
// Matching: an estimate is answered by the solution with the same
// (ocp_id, sequence). solve(ocp_id, x0) takes its sequence numbers from a
// per-client, per-OCP counter that starts above the largest sequence this
// client has seen for that OCP; solve(StateEstimate) sends the caller's
// sequence as is. Two clients driving the same OCP must use distinct
// sequence numbers (the service answers every estimate on one topic).
//
// First estimate: before it (and after a new service endpoint matched) the
// client confirms the path in both directions with probe estimates for its
// reserved id "liftmpc/probe/<GUID prefix>" (answered UNKNOWN_OCP, never
// delivered to subscriptions): a fresh client's first solve is always answered.
// Ids starting with "liftmpc/probe/" are reserved.
//
// Targets by cost-row name and fitted parameters on a definition (plain structs,
// no DDS): liftmpc/references.hpp (target liftmpc::references).
//
// Errors: timeouts throw TimeoutError (a liftmpc::client::Error, itself a
// std::runtime_error) with a message that says what was waited for, how long,
// and on which domain. A REJECTED definition is not an error: define()
// returns the status with the service's "field: reason" message.
//
// Thread safety: every public method of Client may be called concurrently
// from any number of threads. Solution and subscription callbacks run on a
// Fast DDS listener thread: keep them short, and do not call blocking Client
// methods (define, solve, remove) from inside a callback (the thread that
// would deliver their answer is the one blocked). Destroying a Subscription
// (or calling cancel()) waits for a callback in progress to return, unless it
// is called from inside that callback. The Client must outlive its
// Subscriptions' cancel() calls (a Subscription left alive after its Client
// is destroyed is inert).
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <future>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "liftmpc/types.hpp"

namespace liftmpc::client {

/// Transports of the client's participant (the same choices as liftmpc-service's
/// --transport). BOTH, SHM and UDP stay on this host: UDP binds 127.0.0.1 only with
/// the initial peer 127.0.0.1 (no multicast), shared memory is host-local.
enum class Transport {
  BOTH,        ///< shared memory + UDPv4 on 127.0.0.1 (default)
  SHM,         ///< shared memory only
  UDP,         ///< UDPv4 on 127.0.0.1 only
  CONFIGURED,  ///< whatever the XML profile / Fast DDS defaults say (may leave loopback!)
};

/// Parses "both", "shm", "udp", "profile" (CONFIGURED), as the command-line flags
/// spell them. Throws std::invalid_argument naming the accepted values otherwise.
Transport parse_transport(const std::string& name);
/// "both", "shm", "udp", "profile".
const char* to_string(Transport t);

struct ClientOptions {
  /// Fast DDS XML profile file; empty = none. Its default participant profile
  /// (and topic/endpoint profiles named as in docs/dds.md) override the QoS.
  std::string profile_file;
  /// Transport choice (ignored for the parts an XML profile sets explicitly).
  Transport transport = Transport::BOTH;
  /// Participant profile in profile_file to use; empty = the file's default one
  /// (e.g. "liftmpc_estimator" of profiles/secure.xml, docs/security.md).
  std::string participant_profile;
  /// Participant name, visible to DDS tools.
  std::string participant_name = "liftmpc-client";
  /// ROS 2 topic and type names ("rt/liftmpc/solution", "liftmpc::msg::dds_::RtiSolution_";
  /// docs/dds.md, "Naming"): only a service started with --ros2-names matches.
  bool ros2_names = false;
};

/// Base of every error this library throws.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Nothing answered in time: no service matched, or no status / solution arrived.
class TimeoutError : public Error {
 public:
  using Error::Error;
};

/// A solve that timed out after its estimate was dropped from the client's DDS
/// writer history before every matched service had acknowledged it: the writer
/// keeps the last 64 estimates per OCP, and 64 later estimates of the same OCP
/// were written while this one was unanswered (docs/client.md, "Overload"). No
/// service may ever have received it. Thrown (once, instead of a plain
/// TimeoutError) at the solve's deadline, unless its answer arrived before.
class DroppedError : public TimeoutError {
 public:
  using TimeoutError::TimeoutError;
};

using Milliseconds = std::chrono::milliseconds;
/// Default for every blocking call.
inline constexpr Milliseconds kDefaultTimeout{5000};

using SolutionCallback = std::function<void(const RtiSolution&)>;
using DiagnosticsCallback = std::function<void(const ServiceDiagnostics&)>;

class Client;

/// Handle of a subscribe() call; the callback stops when it is destroyed or
/// cancel() is called. Movable, not copyable.
class Subscription {
 public:
  Subscription() = default;
  ~Subscription();
  Subscription(Subscription&&) noexcept;
  Subscription& operator=(Subscription&&) noexcept;
  Subscription(const Subscription&) = delete;
  Subscription& operator=(const Subscription&) = delete;
  /// Stops the callback; waits for a running invocation (except from inside it).
  void cancel();
  bool active() const { return static_cast<bool>(state_); }

 private:
  friend class Client;
  struct State;
  explicit Subscription(std::shared_ptr<State> s) : state_(std::move(s)) {}
  std::shared_ptr<State> state_;
};

class Client {
 public:
  /// Creates the participant and the endpoints on `domain_id` (0..232).
  /// Throws Error (naming the domain, profile or transport) on failure.
  explicit Client(int domain_id, ClientOptions options = {});
  ~Client();
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;

  int domain_id() const;

  /// Waits until a service answers on the solve path (estimate writer and
  /// solution reader matched in both directions: a probe estimate was answered)
  /// and the control endpoints this client has already used (define / remove)
  /// are matched. Creates the estimate writer and solution reader if needed.
  /// False on timeout.
  bool wait_for_service(Milliseconds timeout = kDefaultTimeout);

  /// Non-blocking: true when this client has created at least one endpoint and a
  /// service's endpoint is matched on each of them. Sends nothing and creates
  /// nothing (unlike wait_for_service).
  bool service_matched() const;

  /// Publishes the definition and waits for the service's status for def.id
  /// published after it: ACCEPTED (with the dimensions) or REJECTED / FAILED
  /// (with the message). Throws TimeoutError when none arrives in time.
  OcpStatus define(const OcpDefinition& def, Milliseconds timeout = kDefaultTimeout);

  /// Asks the service to drop the OCP and waits for its status: REMOVED (for an id
  /// that was not defined also REMOVED, with the message "ocp_id: 'ID' was not
  /// defined"). Throws TimeoutError when none arrives.
  OcpStatus remove(const std::string& ocp_id, Milliseconds timeout = kDefaultTimeout);

  /// One RTI step: sends the estimate and waits for the solution with the same
  /// (ocp_id, sequence). The solution's status tells solver failures apart
  /// (INVALID_INPUT, UNKNOWN_OCP, ...). Throws TimeoutError when no service is
  /// matched or no solution arrives within `timeout`; Error if est.ocp_id is empty.
  RtiSolution solve(const StateEstimate& est, Milliseconds timeout = kDefaultTimeout);

  /// Convenience: an estimate with x0 only (references and parameters kept),
  /// the next automatic sequence number and the current time as stamp.
  RtiSolution solve(const std::string& ocp_id, const std::vector<double>& x0,
                    Milliseconds timeout = kDefaultTimeout);

  /// Asynchronous form of solve(): returns once the estimate is written (at once
  /// when a service is matched; otherwise after waiting for one, at most
  /// `timeout`). The future holds the solution, or a TimeoutError when none
  /// arrived within `timeout` of the call (the client expires pending requests
  /// itself, so the future always becomes ready), or an Error for a bad request.
  std::future<RtiSolution> solve_async(const StateEstimate& est,
                                       Milliseconds timeout = kDefaultTimeout);

  /// The next automatic sequence number for `ocp_id` (what solve(id, x0) uses).
  uint64_t next_sequence(const std::string& ocp_id);

  /// Calls `cb` for every solution of `ocp_id` on the solution topic (from any
  /// client's estimates); an empty ocp_id means every OCP.
  Subscription subscribe(const std::string& ocp_id, SolutionCallback cb);

  /// Calls `cb` for every ServiceDiagnostics sample (topic liftmpc/diagnostics,
  /// every service's, one per --diagnostics-period; the latest one of each
  /// running service at once when it matches). Same threading rules as subscribe().
  Subscription subscribe_diagnostics(DiagnosticsCallback cb);

  /// The latest diagnostics of every running service this client sees, sorted by
  /// service name: waits until the first sample arrived (at most `timeout`),
  /// then `settle` longer for other services' samples. Empty when no service
  /// published within `timeout` (not an error: there may be none). A service
  /// that stopped cleanly disposes its sample and is dropped at once; one whose
  /// last sample is older than max(3 s, 3 periods) (crashed, unreachable) is
  /// not listed.
  std::vector<ServiceDiagnostics> diagnostics(Milliseconds timeout = kDefaultTimeout,
                                              Milliseconds settle = Milliseconds(300));

  struct Impl;

 private:
  std::shared_ptr<Impl> impl_;
};

}  // namespace liftmpc::client
