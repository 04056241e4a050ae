#include "liftmpc/dds/shm_linger.hpp"

#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <string_view>

namespace liftmpc::dds::shm_linger {

namespace {

namespace fs = std::filesystem;

constexpr std::string_view kShmDir = "/dev/shm/";
constexpr std::string_view kSegmentPrefix = "fastrtps_";  // Fast DDS 2.9: "fastrtps_" + 16 hex digits
constexpr std::string_view kLockSuffix = "_el";
constexpr std::string_view kHoldPrefix = "liftmpc_hold_";
// The lock file's replacement points here: /proc refuses to create files, so
// Fast DDS's open(O_CREAT) of the lock fails and it reads "locked".
constexpr std::string_view kMarker = "/proc/liftmpc-shm-linger/";
constexpr long long kMaxLingerMs = 600000;
constexpr long long kDefaultLingerMs = 10000;

bool is_hex16(std::string_view s) {
  if (s.size() != 16) return false;
  for (char c : s)
    if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'))) return false;
  return true;
}

/// "fastrtps_<16 hex>" -> true (a data segment, not a port "fastrtps_port7411").
bool is_segment_name(std::string_view name) {
  return name.size() == kSegmentPrefix.size() + 16 && name.substr(0, kSegmentPrefix.size()) == kSegmentPrefix &&
         is_hex16(name.substr(kSegmentPrefix.size()));
}

std::string shm_path(std::string_view name) { return std::string(kShmDir) + std::string(name); }

long long now_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

bool exists_nofollow(const std::string& path) {
  struct stat st {};
  return ::lstat(path.c_str(), &st) == 0;
}

/// The deadline encoded in a lingering lock link, or -1 when path is not one.
long long lingering_deadline(const std::string& lock_path) {
  struct stat st {};
  if (::lstat(lock_path.c_str(), &st) != 0 || !S_ISLNK(st.st_mode)) return -1;
  char buf[256];
  const ssize_t n = ::readlink(lock_path.c_str(), buf, sizeof(buf) - 1);
  if (n <= 0) return -1;
  const std::string_view target(buf, static_cast<size_t>(n));
  if (target.substr(0, kMarker.size()) != kMarker) return -1;
  const std::string digits(target.substr(kMarker.size()));
  if (digits.empty() || digits.size() > 18) return -1;
  for (char c : digits)
    if (c < '0' || c > '9') return -1;
  return std::stoll(digits);
}

/// Every name in /dev/shm (a snapshot: the caller may unlink while walking it).
std::vector<std::string> shm_names() {
  std::vector<std::string> names;
  std::error_code ec;
  fs::directory_iterator it(std::string(kShmDir), ec), end;
  for (; !ec && it != end; it.increment(ec)) names.push_back(it->path().filename().string());
  return names;
}

/// "fastrtps_<16 hex>_el" -> "fastrtps_<16 hex>" (a data segment's lock file); "" otherwise.
std::string segment_of_lock(const std::string& name) {
  if (name.size() <= kLockSuffix.size() ||
      name.compare(name.size() - kLockSuffix.size(), kLockSuffix.size(), kLockSuffix) != 0)
    return {};
  std::string seg = name.substr(0, name.size() - kLockSuffix.size());
  return is_segment_name(seg) ? seg : std::string{};
}

}  // namespace

std::chrono::milliseconds linger_time() {
  const char* v = std::getenv("LIFTMPC_SHM_LINGER_MS");
  if (v == nullptr || *v == '\0') return std::chrono::milliseconds(kDefaultLingerMs);
  char* end = nullptr;
  errno = 0;
  const long long ms = std::strtoll(v, &end, 10);
  if (errno != 0 || end == v || *end != '\0' || ms < 0) return std::chrono::milliseconds(kDefaultLingerMs);
  return std::chrono::milliseconds(ms > kMaxLingerMs ? kMaxLingerMs : ms);
}

std::vector<std::string> own_segments() {
  std::vector<std::string> out;
  std::error_code ec;
  fs::directory_iterator it("/proc/self/fd", ec), end;
  for (; !ec && it != end; it.increment(ec)) {
    std::error_code ec2;
    const fs::path target = fs::read_symlink(it->path(), ec2);
    if (ec2) continue;
    const std::string t = target.string();
    if (t.size() <= kShmDir.size() + kLockSuffix.size() || t.compare(0, kShmDir.size(), kShmDir) != 0) continue;
    if (t.compare(t.size() - kLockSuffix.size(), kLockSuffix.size(), kLockSuffix) != 0) continue;
    const std::string name = t.substr(kShmDir.size(), t.size() - kShmDir.size() - kLockSuffix.size());
    if (!is_segment_name(name)) continue;
    bool seen = false;
    for (const auto& s : out) seen = seen || s == name;
    if (!seen) out.push_back(name);
  }
  return out;
}

Hold hold_own_segments() {
  Hold h;
  const std::string pid = std::to_string(::getpid());
  for (const std::string& seg : own_segments()) {
    const std::string link = shm_path(std::string(kHoldPrefix) + pid + "_" + seg);
    (void)::unlink(link.c_str());  // a leftover of an earlier hold in this process
    if (::link(shm_path(seg).c_str(), link.c_str()) == 0) {
      h.segments.push_back(seg);
      h.links.push_back(link);
    }
  }
  return h;
}

int release(const Hold& hold, std::chrono::milliseconds linger) {
  int lingering = 0;
  const std::string target = std::string(kMarker) + std::to_string(now_ms() + linger.count());
  for (size_t i = 0; i < hold.segments.size(); ++i) {
    const std::string seg = shm_path(hold.segments[i]);
    const std::string lock = seg + std::string(kLockSuffix);
    // Only a segment whose owner is gone: its name was unlinked by Fast DDS.
    // (A segment of another live participant of this process keeps its name.)
    if (linger.count() > 0 && !exists_nofollow(seg)) {
      // Lock first, then the name: a name without its "lock" would be removed
      // by a peer's liveness check. A peer's check may create a lock file for
      // an instant (and remove it): retry a few times.
      bool locked = false;
      for (int attempt = 0; attempt < 5 && !locked; ++attempt) {
        if (::symlink(target.c_str(), lock.c_str()) == 0) {
          locked = true;
        } else if (errno == EEXIST) {
          struct stat st {};
          if (::lstat(lock.c_str(), &st) == 0 && S_ISREG(st.st_mode) && st.st_size == 0) {
            (void)::unlink(lock.c_str());  // a lock file nobody holds any more (its owner was deleted)
          }
        } else {
          break;
        }
      }
      if (locked) {
        if (::link(hold.links[i].c_str(), seg.c_str()) == 0) {
          ++lingering;
        } else {
          (void)::unlink(lock.c_str());
        }
      }
    }
    (void)::unlink(hold.links[i].c_str());
  }
  return lingering;
}

int sweep_expired() {
  int removed = 0;
  const long long now = now_ms();
  for (const std::string& name : shm_names()) {
    if (const std::string seg = segment_of_lock(name); !seg.empty()) {
      const long long deadline = lingering_deadline(shm_path(name));
      if (deadline < 0 || deadline > now) continue;
      // Name first, then the lock (the reverse of release()).
      if (::unlink(shm_path(seg).c_str()) == 0) ++removed;
      if (::unlink(shm_path(name).c_str()) == 0) ++removed;
    } else if (name.compare(0, kHoldPrefix.size(), kHoldPrefix) == 0) {
      // liftmpc_hold_<pid>_<segment>: only a dead process's hold is a leftover.
      const std::string rest = name.substr(kHoldPrefix.size());
      const size_t us = rest.find('_');
      if (us == std::string::npos || us == 0 || us > 9) continue;
      bool digits = true;
      for (size_t k = 0; k < us; ++k) digits = digits && rest[k] >= '0' && rest[k] <= '9';
      if (!digits) continue;
      const pid_t pid = static_cast<pid_t>(std::stol(rest.substr(0, us)));
      if (::kill(pid, 0) != 0 && errno == ESRCH && ::unlink(shm_path(name).c_str()) == 0) ++removed;
    }
  }
  return removed;
}

std::vector<std::string> lingering_segments() {
  std::vector<std::string> out;
  for (const std::string& name : shm_names()) {
    const std::string seg = segment_of_lock(name);
    if (!seg.empty() && lingering_deadline(shm_path(name)) >= 0 && exists_nofollow(shm_path(seg)))
      out.push_back(seg);
  }
  return out;
}

}  // namespace liftmpc::dds::shm_linger
