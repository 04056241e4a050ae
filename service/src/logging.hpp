// Logging of liftmpc-service (spdlog): levels, UTC timestamps, one stderr sink.
//
// Every line has the form
//   2026-12-15T04:31:07.123Z warning [liftmpc-service] rejected ocp 'x': N: must be in 1..2000, got 0
// (ISO 8601 UTC with milliseconds, the level name, the process tag, the text).
// The service core reports plain text lines (ServiceOptions::log); log_line()
// gives each its level from its opening word (classify()), so the core needs
// no logging library: "error: ..." -> error, "warning: ..." -> warning,
// "rejected ..." -> warning, "FAILED ..." -> error, "debug: ..." -> debug,
// anything else -> info. The
// "error: " / "warning: " / "debug: " prefix is dropped (the level says it).
// Fast DDS's own log entries (XML parser, transports) go through the same
// logger (install_fastdds_consumer), at their level.
//
// Thread safety: the logger is spdlog's multi-threaded (_mt) kind: log_line()
// may be called from any thread; make_logger() / install_fastdds_consumer()
// once at start-up, from main.
#pragma once

#include <memory>
#include <string>
#include <string_view>

#include <spdlog/spdlog.h>

namespace liftmpc::service {

/// "trace", "debug", "info", "warning" (or "warn"), "error", "critical", "off".
/// False (and *out unchanged) for anything else.
bool parse_log_level(std::string_view name, spdlog::level::level_enum* out);
/// The names parse_log_level accepts, in order of severity.
inline constexpr const char* kLogLevelNames = "trace, debug, info, warning, error, critical, off";

/// A logger writing to stderr (colored when stderr is a terminal) with the
/// pattern above; `tag` is the bracketed process name.
std::shared_ptr<spdlog::logger> make_logger(const std::string& tag, spdlog::level::level_enum level);

/// The level of a core log line and the text without its level prefix.
spdlog::level::level_enum classify(std::string_view line, std::string_view* text);

/// Logs one core line at its level (classify()).
void log_line(spdlog::logger& logger, std::string_view line);

/// Routes Fast DDS's log (Log::Entry) into `logger`: Fast DDS errors as error,
/// warnings as warning, infos as debug, each prefixed with its category. Fast
/// DDS's verbosity follows the logger's level: errors only (Fast DDS's default)
/// unless the level is debug or trace (then also its warnings and infos).
void install_fastdds_consumer(std::shared_ptr<spdlog::logger> logger);
/// Flushes Fast DDS's log thread and stops it (call before exit).
void shutdown_fastdds_log();

}  // namespace liftmpc::service
