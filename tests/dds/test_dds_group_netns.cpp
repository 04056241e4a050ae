// Services on two "hosts": two network namespaces joined by a veth pair
// (addresses given here), UDPv4 only, whitelisted to the veth addresses (no
// shared memory, no loopback, no multicast). A partition (link down) that
// heals leaves no OCP served twice; SIGKILL of one host's service hands its
// OCPs to the other. Needs root (skipped with a message otherwise); the test
// removes the namespaces it created. Nothing leaves the machine: each
// namespace has only its end of the veth pair (10.213.90.0/24), and the
// participants use UDPv4 on that address alone (no shared memory, no
// built-in transports). Domain 90.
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

std::vector<std::pair<std::string, uint64_t>> send_round(GroupClient& c, const std::vector<std::string>& ids,
                                                         uint64_t seq) {
  std::vector<std::pair<std::string, uint64_t>> keys;
  for (const auto& id : ids) {
    c.send(ddstest::delta_robot_estimate(id, seq));
    keys.push_back({id, seq});
  }
  return keys;
}

// Each estimate of the round answered exactly once, SUCCESS, by the expected primary.
void check_round(GroupClient& c, const std::vector<std::string>& ids, const std::vector<std::string>& members,
                 uint64_t seq) {
  const auto keys = send_round(c, ids, seq);
  EXPECT_TRUE(c.wait_answers(keys, 20s)) << "round " << seq;
  std::this_thread::sleep_for(500ms);
  const auto answers = c.answers();
  for (const auto& k : keys) {
    auto it = answers.find(k);
    if (it == answers.end()) {
      ADD_FAILURE() << k.first << " #" << seq << " unanswered";
      continue;
    }
    EXPECT_EQ(it->second.count, 1) << k.first << " #" << seq << " answered by " << it->second.services.size()
                                   << " service(s)";
    EXPECT_EQ(it->second.status, SolveStatus::SUCCESS) << k.first;
    EXPECT_EQ(it->second.service, expected_primary(members, k.first)) << k.first << " #" << seq;
  }
}

}  // namespace

TEST(GroupNetns, PartitionThatHealsLeavesNoOcpServedTwiceAndAKilledHostIsReplaced) {
  if (geteuid() != 0) GTEST_SKIP() << "needs root: creates network namespaces and a veth pair";
  if (sh("ip -V > /dev/null") != 0) GTEST_SKIP() << "needs iproute2 (ip)";
  const std::string tag = std::to_string(getpid());
  const std::string nsa = "lmpc_a_" + tag, nsb = "lmpc_b_" + tag;
  const std::string va = "lmpa" + tag.substr(0, 8), vb = "lmpb" + tag.substr(0, 8);
  const std::string ipa = "10.213.90.1", ipb = "10.213.90.2";
  struct Cleanup {
    std::string a, b;
    ~Cleanup() {
      sh("ip netns del " + a);
      sh("ip netns del " + b);
    }
  } cleanup{nsa, nsb};
  ASSERT_EQ(sh("ip netns add " + nsa), 0);
  ASSERT_EQ(sh("ip netns add " + nsb), 0);
  ASSERT_EQ(sh("ip link add " + va + " type veth peer name " + vb), 0);
  ASSERT_EQ(sh("ip link set " + va + " netns " + nsa), 0);
  ASSERT_EQ(sh("ip link set " + vb + " netns " + nsb), 0);
  ASSERT_EQ(sh("ip -n " + nsa + " addr add " + ipa + "/24 dev " + va), 0);
  ASSERT_EQ(sh("ip -n " + nsb + " addr add " + ipb + "/24 dev " + vb), 0);
  ASSERT_EQ(sh("ip -n " + nsa + " link set " + va + " up"), 0);
  ASSERT_EQ(sh("ip -n " + nsb + " link set " + vb + " up"), 0);
  // lo up: the kernel delivers a namespace's packets to its own veth address
  // over lo (the client and service 'a' share namespace A).
  ASSERT_EQ(sh("ip -n " + nsa + " link set lo up"), 0);
  ASSERT_EQ(sh("ip -n " + nsb + " link set lo up"), 0);

  const std::string pa = write_profile("/tmp/liftmpc-netns-" + tag + "-a.xml", ipa, ipb);
  const std::string pb = write_profile("/tmp/liftmpc-netns-" + tag + "-b.xml", ipb, ipa);
  const int domain = 90;
  auto args = [&](const std::string& name, const std::string& prof) {
    return std::vector<std::string>{"--domain", std::to_string(domain), "--name", name, "--threads", "1",
                                    "--transport", "profile", "--profile", prof, "--stats-period", "0"};
  };
  NsService a(nsa, args("a", pa));
  NsService b(nsb, args("b", pb));
  auto dump = [&] {
    std::cerr << "---- a ----\n" << a.log() << "---- b ----\n" << b.log() << "----\n";
  };

  // The client lives in namespace A (this process joins it).
  {
    const int nfd = open(("/var/run/netns/" + nsa).c_str(), O_RDONLY);
    ASSERT_GE(nfd, 0);
    ASSERT_EQ(setns(nfd, CLONE_NEWNET), 0);
    close(nfd);
  }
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
