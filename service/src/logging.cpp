#include "logging.hpp"

#include <fastdds/dds/log/Log.hpp>
#include <spdlog/pattern_formatter.h>
#include <spdlog/sinks/stdout_color_sinks.h>

namespace liftmpc::service {

bool parse_log_level(std::string_view name, spdlog::level::level_enum* out) {
  using spdlog::level::level_enum;
  struct Entry {
    std::string_view name;
    level_enum level;
  };
  static constexpr Entry kLevels[] = {{"trace", level_enum::trace},   {"debug", level_enum::debug},
                                      {"info", level_enum::info},     {"warning", level_enum::warn},
                                      {"warn", level_enum::warn},     {"error", level_enum::err},
                                      {"critical", level_enum::critical}, {"off", level_enum::off}};
  for (const Entry& e : kLevels)
    if (e.name == name) {
      *out = e.level;
      return true;
    }
  return false;
}

std::shared_ptr<spdlog::logger> make_logger(const std::string& tag, spdlog::level::level_enum level) {
  auto sink = std::make_shared<spdlog::sinks::stderr_color_sink_mt>(spdlog::color_mode::automatic);
  auto logger = std::make_shared<spdlog::logger>(tag, sink);
  // %^...%$ colors the level (terminal only); %n is the logger's name.
  logger->set_formatter(std::make_unique<spdlog::pattern_formatter>("%Y-%m-%dT%H:%M:%S.%eZ %^%l%$ [%n] %v",
                                                                    spdlog::pattern_time_type::utc));
  logger->set_level(level);
  logger->flush_on(spdlog::level::trace);  // every line at once (tests and journald read it live)
  return logger;
}

spdlog::level::level_enum classify(std::string_view line, std::string_view* text) {
  using spdlog::level::level_enum;
  struct Prefix {
    std::string_view word;
    level_enum level;
    bool strip;
  };
  static constexpr Prefix kPrefixes[] = {{"error: ", level_enum::err, true},
                                         {"warning: ", level_enum::warn, true},
                                         {"debug: ", level_enum::debug, true},
                                         {"rejected ", level_enum::warn, false},
                                         {"FAILED ", level_enum::err, false}};
  for (const Prefix& p : kPrefixes)
    if (line.substr(0, p.word.size()) == p.word) {
      if (text) *text = p.strip ? line.substr(p.word.size()) : line;
      return p.level;
    }
  if (text) *text = line;
  return level_enum::info;
}

void log_line(spdlog::logger& logger, std::string_view line) {
  std::string_view text;
  const auto level = classify(line, &text);
  logger.log(level, "{}", text);
}

namespace {

class SpdlogConsumer : public eprosima::fastdds::dds::LogConsumer {
 public:
  explicit SpdlogConsumer(std::shared_ptr<spdlog::logger> l) : logger_(std::move(l)) {}
  void Consume(const eprosima::fastdds::dds::Log::Entry& e) override {
    using eprosima::fastdds::dds::Log;
    const auto level = e.kind == Log::Kind::Error     ? spdlog::level::err
                       : e.kind == Log::Kind::Warning ? spdlog::level::warn
                                                      : spdlog::level::debug;
    try {
      logger_->log(level, "Fast DDS {}: {}", e.context.category ? e.context.category : "", e.message);
    } catch (...) {
    }
  }

 private:
  std::shared_ptr<spdlog::logger> logger_;
};

}  // namespace

void install_fastdds_consumer(std::shared_ptr<spdlog::logger> logger) {
  using eprosima::fastdds::dds::Log;
  const auto level = logger->level();
  Log::ClearConsumers();
  Log::RegisterConsumer(std::make_unique<SpdlogConsumer>(std::move(logger)));
  // Fast DDS's default is errors only; its warnings (e.g. "Cannot get MAC
  // addresses" in a container) are noise to an operator, so they show with debug.
  Log::SetVerbosity(level <= spdlog::level::debug ? Log::Kind::Info : Log::Kind::Error);
}

void shutdown_fastdds_log() {
  using eprosima::fastdds::dds::Log;
  Log::Flush();
  Log::KillThread();
}

}  // namespace liftmpc::service
