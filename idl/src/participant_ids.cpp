#include "liftmpc/dds/participant_ids.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <filesystem>

namespace liftmpc::dds {

ParticipantIdClaim& ParticipantIdClaim::operator=(ParticipantIdClaim&& o) noexcept {
  if (this != &o) {
    release();
    id_ = o.id_;
    fd_ = o.fd_;
    o.id_ = -1;
    o.fd_ = -1;
  }
  return *this;
}

std::string ParticipantIdClaim::lock_path(int domain, int id) {
  return "/dev/shm/liftmpc_participant_" + std::to_string(domain) + "_" + std::to_string(id);
}

bool ParticipantIdClaim::port_files_exist(int domain, int id) {
  const int meta = 7400 + 250 * domain + 10 + 2 * id;
  std::error_code ec;
  for (int port : {meta, meta + 1}) {
    if (std::filesystem::exists("/dev/shm/fastrtps_port" + std::to_string(port), ec)) return true;
    if (std::filesystem::exists("/dev/shm/fastrtps_port" + std::to_string(port) + "_el", ec)) return true;
  }
  return false;
}

ParticipantIdClaim ParticipantIdClaim::claim(int domain, int first, int last) {
  ParticipantIdClaim c;
  std::error_code ec;
  if (!std::filesystem::is_directory("/dev/shm", ec)) return c;
  for (int id = first; id <= last; ++id) {
    if (port_files_exist(domain, id)) continue;
    const std::string path = lock_path(domain, id);
    const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
    if (fd < 0) continue;
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      ::close(fd);
      continue;
    }
    // Locked: no other liftmpc participant has this id now. The port files may
    // have appeared between the check and the lock (a process that took the id
    // just before and released it): check again under the lock.
    if (port_files_exist(domain, id)) {
      ::close(fd);
      continue;
    }
    c.id_ = id;
    c.fd_ = fd;
    return c;
  }
  return c;
}

void ParticipantIdClaim::release() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  id_ = -1;
}

}  // namespace liftmpc::dds
