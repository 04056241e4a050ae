#pragma once
// Keeps an exiting participant's shared-memory segment readable for a while.
//
// Why (a Fast DDS 2.9 bug, fixed upstream in eProsima/Fast-DDS PR #3992, "SHM
// transport: ignore non-existing segment on pop", not in Debian 12's 2.9.1):
// a shared-memory listener that pops a buffer descriptor whose source segment
// no longer exists throws BEFORE it removes the descriptor from its port, so
// it pops the same descriptor again, forever ("Error receiving data: No such
// file or directory" ~20 000 times a second). That listener then never
// delivers another message on that port. It happens whenever a participant
// sends its first message to a listener and is deleted (its segment unlinked)
// before that listener read it: a short-lived process (the CLI) exiting while
// another one is starting or starved of CPU. A fresh liftmpc-client then never
// discovered the service (ClientFresh: 1 of 50 processes in about 1 run of 4).
//
// The remedy, on the sending side, for every liftmpc participant:
// - before the Fast DDS participant is deleted, each of this process's own
//   segments (/dev/shm/fastrtps_<16 hex>, found through the lock file
//   fastrtps_<16 hex>_el that its creator keeps open) gets a second hard link;
// - after the deletion (which unlinked the segment's name), the name is linked
//   back to the same memory, and its lock file is replaced by a symbolic link
//   to "/proc/liftmpc-shm-linger/<deadline in ms since the epoch>": Fast DDS's
//   liveness check of a segment (RobustExclusiveLock::is_locked) then cannot
//   open or create it and reads "locked", so peers keep the name as well;
// - the names are removed after the deadline by the next sweep (any liftmpc
//   participant created or deleted on the host, or sweep_expired()).
// A late reader thus finds the segment, reads the (discarded) buffer and moves
// on. Not covered: a participant killed by a signal (its segment is removed
// by a peer's watchdog within ~5 s, with the same risk); the microseconds
// between Fast DDS unlinking the name and this code linking it back.
// Without /proc/self/fd or /dev/shm nothing is done.
//
// Thread safety: all functions may be called from any thread; they only touch
// files under /dev/shm, with races resolved by the file system (a name that
// another process removed first is skipped).
#include <chrono>
#include <string>
#include <vector>

namespace liftmpc::dds::shm_linger {

/// How long a deleted participant's segment stays readable: the environment
/// variable LIFTMPC_SHM_LINGER_MS (0 = off, at most 600000), default 10000.
std::chrono::milliseconds linger_time();

/// This process's own Fast DDS segment names ("fastrtps_0123456789abcdef").
std::vector<std::string> own_segments();

/// Taken before deleting a Fast DDS participant: a hard link to each own segment.
struct Hold {
  std::vector<std::string> segments;  ///< segment names
  std::vector<std::string> links;     ///< "/dev/shm/liftmpc_hold_<pid>_<segment>", same order
};
Hold hold_own_segments();

/// After the deletion: every held segment whose name has gone is linked back
/// and marked alive until now + linger; the hold links are removed. Returns
/// the number of segments made to linger.
int release(const Hold& hold, std::chrono::milliseconds linger);

/// Removes lingering segments whose deadline has passed, and hold links of
/// processes that no longer exist. Returns the number of names removed.
int sweep_expired();

/// Names of segments currently lingering (for tests and diagnostics).
std::vector<std::string> lingering_segments();

}  // namespace liftmpc::dds::shm_linger
