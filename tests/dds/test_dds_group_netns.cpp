// Services on two "hosts": two network namespaces joined by a veth pair
// (addresses given here), UDPv4 only, whitelisted to the veth addresses (no
// shared memory, no loopback, no multicast). A partition (link down) that
// heals leaves no OCP served twice; SIGKILL of one host's service hands its
// OCPs to the other. Needs root (skipped with a message otherwise); the test
// removes the namespaces it created. Nothing leaves the machine: each
// namespace has only its end of the veth pair (10.213.90.0/24), and the
// participants use UDPv4 on that address alone (no shared memory, no
// built-in transports). Domains 90 (10.213.90.0/24) and 91 (10.213.91.0/24:
// the hot standby across the hosts).
#include <fcntl.h>
#include <sched.h>

#include <sys/wait.h>

#include <fstream>

#include "group_harness.hpp"

using namespace liftmpc;
using namespace liftmpc::grouptest;
using namespace std::chrono_literals;

namespace {

int sh(const std::string& cmd) {
  const int rc = std::system((cmd + " 2>&1").c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

// A Fast DDS profile: UDPv4 bound to `addr` only, initial peers addr and peer.
std::string write_profile(const std::string& path, const std::string& addr, const std::string& peer) {
  std::ofstream f(path);
  f << R"(<?xml version="1.0" encoding="UTF-8" ?>
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
<profiles>
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>veth_udp</transport_id>
      <type>UDPv4</type>
      <interfaceWhiteList><address>)" << addr << R"(</address></interfaceWhiteList>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="veth" is_default_profile="true">
    <rtps>
      <userTransports><transport_id>veth_udp</transport_id></userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
      <defaultUnicastLocatorList><locator><udpv4><address>)" << addr << R"(</address></udpv4></locator></defaultUnicastLocatorList>
      <builtin>
        <metatrafficUnicastLocatorList><locator><udpv4><address>)" << addr << R"(</address></udpv4></locator></metatrafficUnicastLocatorList>
        <initialPeersList>
          <locator><udpv4><address>)" << addr << R"(</address></udpv4></locator>
          <locator><udpv4><address>)" << peer << R"(</address></udpv4></locator>
        </initialPeersList>
      </builtin>
    </rtps>
  </participant>
</profiles>
</dds>
)";
  return path;
}

// A service process started inside a named network namespace.
class NsService {
 public:
  NsService(const std::string& ns, const std::vector<std::string>& args) {
    char tmpl[] = "/tmp/liftmpc-netns-test-XXXXXX";
    const int lfd = mkstemp(tmpl);
    if (lfd < 0) throw std::runtime_error("mkstemp");
    close(lfd);
    log_ = tmpl;
    const std::string nspath = "/var/run/netns/" + ns;
    pid_ = fork();
    if (pid_ == 0) {
      const int nfd = open(nspath.c_str(), O_RDONLY);
      if (nfd < 0 || setns(nfd, CLONE_NEWNET) != 0) _exit(126);
      const int fd = open(log_.c_str(), O_WRONLY | O_APPEND);
      if (fd >= 0) {
        dup2(fd, 1);
        dup2(fd, 2);
      }
      std::vector<std::string> a = {kService};
      a.insert(a.end(), args.begin(), args.end());
      std::vector<char*> argv;
      for (auto& s : a) argv.push_back(s.data());
      argv.push_back(nullptr);
      execv(kService.c_str(), argv.data());
      _exit(127);
    }
  }
  ~NsService() {
    kill9();
    if (!keep_) unlink(log_.c_str());
  }
  void kill9() {
    if (pid_ <= 0) return;
    kill(pid_, SIGKILL);
    waitpid(pid_, nullptr, 0);
    pid_ = -1;
  }
  int stop() {
    if (pid_ <= 0) return -1;
    kill(pid_, SIGTERM);
    int st = 0;
    for (int i = 0; i < 1000; ++i) {
      if (waitpid(pid_, &st, WNOHANG) == pid_) {
        pid_ = -1;
        return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
      }
      std::this_thread::sleep_for(10ms);
    }
    kill9();
    return -1;
  }
  std::string log() const {
    std::ifstream f(log_);
    std::stringstream s;
    s << f.rdbuf();
    return s.str();
  }
  void keep() { keep_ = true; }
  /// The latest "group: N live service(s): ..." line equals `line`.
  bool view_is(const std::string& line) const {
    const std::string l = log();
    const auto pos = l.rfind("live service(s): ");
    if (pos == std::string::npos) return false;
    const auto start = l.rfind("group: ", pos);
    return l.compare(start, line.size(), line) == 0 && (l.size() == start + line.size() || l[start + line.size()] == '\n');
  }

 private:
  pid_t pid_ = -1;
  bool keep_ = false;
  std::string log_;
};

bool wait_until(const std::function<bool()>& f, std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (!f()) {
    if (Clock::now() > deadline) return false;
    std::this_thread::sleep_for(50ms);
  }
  return true;
}

// Two "hosts": network namespaces joined by a veth pair with the addresses
// <net>.1 (A) and <net>.2 (B), lo up in each (the kernel delivers a
// namespace's packets to its own veth address over lo: the client and service
// 'a' share namespace A). Removed by the destructor.
struct VethHosts {
  std::string nsa, nsb, va, vb, ipa, ipb;
  explicit VethHosts(const std::string& net) {
    const std::string tag = std::to_string(getpid());
    nsa = "lmpc_a_" + tag;
    nsb = "lmpc_b_" + tag;
    va = "lmpa" + tag.substr(0, 8);
    vb = "lmpb" + tag.substr(0, 8);
    ipa = net + ".1";
    ipb = net + ".2";
  }
  ~VethHosts() {
    sh("ip netns del " + nsa);
    sh("ip netns del " + nsb);
  }
  /// Creates both; "" or the command that failed.
  std::string create() const {
    for (const std::string& c : {"ip netns add " + nsa, "ip netns add " + nsb,
                                 "ip link add " + va + " type veth peer name " + vb, "ip link set " + va + " netns " + nsa,
                                 "ip link set " + vb + " netns " + nsb, "ip -n " + nsa + " addr add " + ipa + "/24 dev " + va,
                                 "ip -n " + nsb + " addr add " + ipb + "/24 dev " + vb, "ip -n " + nsa + " link set " + va + " up",
                                 "ip -n " + nsb + " link set " + vb + " up", "ip -n " + nsa + " link set lo up",
                                 "ip -n " + nsb + " link set lo up"})
      if (sh(c) != 0) return c;
    return {};
  }
  /// This process (its later sockets) joins namespace A.
  bool join_a() const {
    const int nfd = open(("/var/run/netns/" + nsa).c_str(), O_RDONLY);
    if (nfd < 0) return false;
    const bool ok = setns(nfd, CLONE_NEWNET) == 0;
    close(nfd);
    return ok;
  }
};

// Each estimate of the round answered exactly once, SUCCESS, by the expected primary.
void check_round(GroupClient& c, const std::vector<std::string>& ids, const std::vector<std::string>& members,
                 uint64_t seq) {
  const Round r = answer_round(
      c, ids, seq, SolveStatus::SUCCESS, [&](const std::string& id) { return expected_primary(members, id); }, 20s,
      "", 500ms);
  EXPECT_TRUE(r.answered) << "round " << seq;
}

}  // namespace

TEST(GroupNetns, PartitionThatHealsLeavesNoOcpServedTwiceAndAKilledHostIsReplaced) {
  if (geteuid() != 0) GTEST_SKIP() << "needs root: creates network namespaces and a veth pair";
  if (sh("ip -V > /dev/null") != 0) GTEST_SKIP() << "needs iproute2 (ip)";
  const VethHosts hosts("10.213.90");
  ASSERT_EQ(hosts.create(), "");
  const std::string &nsa = hosts.nsa, &va = hosts.va, &ipa = hosts.ipa, &ipb = hosts.ipb;
  const std::string tag = std::to_string(getpid());

  const std::string pa = write_profile("/tmp/liftmpc-netns-" + tag + "-a.xml", ipa, ipb);
  const std::string pb = write_profile("/tmp/liftmpc-netns-" + tag + "-b.xml", ipb, ipa);
  const int domain = 90;
  auto args = [&](const std::string& name, const std::string& prof) {
    return std::vector<std::string>{"--domain", std::to_string(domain), "--name", name, "--threads", "1",
                                    "--transport", "profile", "--profile", prof, "--stats-period", "0"};
  };
  NsService a(nsa, args("a", pa));
  NsService b(hosts.nsb, args("b", pb));
  auto dump = [&] {
    std::cerr << "---- a ----\n" << a.log() << "---- b ----\n" << b.log() << "----\n";
  };

  // The client lives in namespace A (this process joins it).
  ASSERT_TRUE(hosts.join_a());
  const std::string both_a = "group: 2 live service(s): a, b";
  ASSERT_TRUE(wait_until([&] { return a.view_is(both_a) && b.view_is(both_a); }, 30s)) << (dump(), "no group");
  GroupClient c(domain, pa, liftmpc::dds::Transport::CONFIGURED);
  ASSERT_TRUE(c.ping("__ping__")) << (dump(), "no answer across the veth");
  std::vector<std::string> ids;
  for (int i = 0; i < 8; ++i) ids.push_back("arm" + std::to_string(i));
  for (const auto& id : ids) c.define(robot(id));
  auto placed = [&](const std::vector<std::string>& members) {
    return c.wait_statuses(
        ids,
        [&](const OcpStatus& s) {
          return s.code == OcpStatusCode::ACCEPTED && s.service == expected_primary(members, s.ocp_id);
        },
        30s);
  };
  ASSERT_TRUE(placed({"a", "b"})) << (dump(), "placement") << [&] {
    std::string w;
    for (const auto& id : ids) w += " " + id + "=" + c.latest(id).service + "/" + std::to_string(static_cast<int>(c.latest(id).code));
    return w;
  }();
  check_round(c, ids, {"a", "b"}, 1);

  // Partition: each side sees the other's lease lapse and serves everything.
  ASSERT_EQ(sh("ip -n " + nsa + " link set " + va + " down"), 0);
  ASSERT_TRUE(wait_until([&] { return a.view_is("group: 1 live service(s): a") && b.view_is("group: 1 live service(s): b"); },
                         30s))
      << (dump(), "the partition was not seen");
  ASSERT_TRUE(placed({"a"})) << (dump(), "a did not take over during the partition");
  check_round(c, ids, {"a"}, 2);  // only a is reachable from here
  // Heal: the announcements bring both back; the placement is unique again.
  ASSERT_EQ(sh("ip -n " + nsa + " link set " + va + " up"), 0);
  ASSERT_TRUE(wait_until([&] { return a.view_is(both_a) && b.view_is(both_a); }, 30s)) << (dump(), "no heal");
  ASSERT_TRUE(placed({"a", "b"})) << (dump(), "placement after the heal");
  check_round(c, ids, {"a", "b"}, 3);

  // Host b's service killed: a takes its OCPs after the lease.
  b.kill9();
  ASSERT_TRUE(wait_until([&] { return a.view_is("group: 1 live service(s): a"); }, 30s)) << (dump(), "kill");
  ASSERT_TRUE(placed({"a"})) << (dump(), "takeover");
  check_round(c, ids, {"a"}, 4);
  if (HasFailure()) {
    dump();
    a.keep();
    b.keep();
  }
  EXPECT_EQ(a.stop(), 0);
  unlink(pa.c_str());
  unlink(pb.c_str());
}

// Hot standby across "hosts" (docs/scale-out.md, "Hot standby"): an OCP with
// `hot_standby = 1` whose primary is the service in namespace B and whose
// standby is the one in namespace A, next to the client; estimates at 50 Hz
// from namespace A, SIGKILL of B's service after 1 s. The client's EXCLUSIVE
// solution reader (the client library's QoS: MANUAL_BY_TOPIC, 25 ms) takes
// the standby's answers once the primary's writer lapsed: at most 3 estimates
// without an answer (the goal: 2, i.e. 60 ms), the first standby answer within
// 100 ms of the kill, then the standby answers the stream; after the group
// lease (500 ms) it is the primary (ACCEPTED "taken over from 'b' (hot standby").
// Domain 91, 10.213.91.0/24.
TEST(GroupNetns, HotStandbyAcrossHostsTakesOverWithinTheSolutionLease) {
  if (geteuid() != 0) GTEST_SKIP() << "needs root: creates network namespaces and a veth pair";
  if (sh("ip -V > /dev/null") != 0) GTEST_SKIP() << "needs iproute2 (ip)";
  const VethHosts hosts("10.213.91");
  ASSERT_EQ(hosts.create(), "");
  const std::string tag = std::to_string(getpid());
  const std::string pa = write_profile("/tmp/liftmpc-netns-" + tag + "-hs-a.xml", hosts.ipa, hosts.ipb);
  const std::string pb = write_profile("/tmp/liftmpc-netns-" + tag + "-hs-b.xml", hosts.ipb, hosts.ipa);
  const int domain = 91;
  auto args = [&](const std::string& name, const std::string& prof) {
    return std::vector<std::string>{"--domain", std::to_string(domain), "--name", name, "--threads", "1",
                                    "--transport", "profile", "--profile", prof, "--stats-period", "0",
                                    "--group-lease-ms", "500"};
  };
  NsService a(hosts.nsa, args("a", pa));
  NsService b(hosts.nsb, args("b", pb));
  auto dump = [&] {
    std::cerr << "---- a ----\n" << a.log() << "---- b ----\n" << b.log() << "----\n";
    a.keep();
    b.keep();
  };
  ASSERT_TRUE(hosts.join_a());
  const std::string both = "group: 2 live service(s): a, b";
  ASSERT_TRUE(wait_until([&] { return a.view_is(both) && b.view_is(both); }, 30s)) << (dump(), "no group");
  GroupClient c(domain, pa, liftmpc::dds::Transport::CONFIGURED, /*exclusive=*/true);
  ASSERT_TRUE(c.ping("__ping__")) << (dump(), "no answer across the veth");
  std::string id;  // an id whose rendezvous primary is b (the host the client is not on)
  for (int i = 0; i < 64 && id.empty(); ++i)
    if (expected_primary({"a", "b"}, "arm" + std::to_string(i)) == "b") id = "arm" + std::to_string(i);
  ASSERT_FALSE(id.empty());
  OcpDefinition def = robot(id);
  def.hot_standby = 1;
  c.define(def);
  ASSERT_TRUE(c.wait_statuses(
      {id}, [](const OcpStatus& s) { return s.code == OcpStatusCode::ACCEPTED && s.service == "b"; }, 30s))
      << (dump(), "not accepted by b");
  ASSERT_TRUE(wait_until([&] { return a.log().find("standby of ocp '" + id + "' warm") != std::string::npos; }, 20s))
      << (dump(), "no warm standby on a");

  const int kill_at = 50, samples = 150;  // 1 s before the kill, 2 s after
  Clock::time_point killed;
  const auto t0 = Clock::now();
  for (int k = 0; k < samples; ++k) {
    std::this_thread::sleep_until(t0 + std::chrono::milliseconds(20 * k));
    if (k == kill_at) {
      b.kill9();
      killed = Clock::now();
    }
    c.send(ddstest::delta_robot_estimate(id, 100 + static_cast<uint64_t>(k)));
  }
  std::this_thread::sleep_for(300ms);
  const auto answers = c.answers();
  auto answer = [&](int k) -> const Answer* {
    auto it = answers.find({id, 100 + static_cast<uint64_t>(k)});
    return it == answers.end() || it->second.status != SolveStatus::SUCCESS ? nullptr : &it->second;
  };
  int last_b = -1, first_a = -1, before = 0, after = 0, by_b_after = 0;
  for (int k = 0; k < samples; ++k) {
    const Answer* an = answer(k);
    if (an == nullptr) continue;
    if (k < kill_at) {
      ++before;
      if (an->services.count("b")) last_b = k;
    } else {
      ++after;
      by_b_after += an->services.count("b") > 0 && an->services.size() == 1 && k > kill_at;
      if (first_a < 0 && an->services.count("a")) first_a = k;
    }
  }
  ASSERT_GE(last_b, 0) << (dump(), "b never answered");
  ASSERT_GE(first_a, 0) << (dump(), "the standby never answered after the kill");
  const int missed = first_a - last_b - 1;
  const double gap_ms = std::chrono::duration<double, std::milli>(answer(first_a)->first - answer(last_b)->first).count();
  const double first_ms = std::chrono::duration<double, std::milli>(answer(first_a)->first - killed).count();
  std::printf("hot standby across namespaces (veth, UDPv4; solution lease 20/25 ms, group lease 500 ms): gap %.1f ms "
              "between the last answer of 'b' and the first of 'a' (%d estimates without one; first %.1f ms after "
              "the SIGKILL), answered before/after the kill %d/%d, raw liveliness losses %d\n",
              gap_ms, missed, first_ms, before, after, c.liveliness_lost());
  EXPECT_GE(before, kill_at * 9 / 10) << "the stream did not run before the kill";
  EXPECT_LE(missed, 3) << "gap " << gap_ms << " ms";
  EXPECT_LT(first_ms, 100) << "the standby's stream was not taken within the solution lease";
  EXPECT_GE(after, (samples - first_a) * 9 / 10) << "the standby did not answer steadily";
  EXPECT_EQ(by_b_after, 0) << "answers of the killed service after the kill";
  EXPECT_TRUE(c.wait_statuses(
      {id},
      [](const OcpStatus& s) {
        return s.code == OcpStatusCode::ACCEPTED && s.service == "a" &&
               s.message.find("taken over from 'b' (hot standby") != std::string::npos;
      },
      10s))
      << "latest status: " << c.latest(id).service << ": " << c.latest(id).message;
  if (HasFailure()) dump();
  EXPECT_EQ(a.stop(), 0);
  unlink(pa.c_str());
  unlink(pb.c_str());
}
