// liftmpc-client's messages on stderr go through the same logger as liftmpc-service's
// (service/src/logging.hpp, library liftmpc_logging): "<UTC time>Z <level> [liftmpc-client]
// <text>", filtered by --log-level (docs/observability.md). Results stay on stdout.
//
//   LogLine(log, spdlog::level::err) << "define: " << file << ": " << err;
//
// builds one line with << and logs it when the statement ends (trailing newlines and
// std::endl are dropped: the logger ends every line).
#pragma once

#include <ostream>
#include <sstream>
#include <string>

#include <spdlog/spdlog.h>

namespace liftmpc::cli {

class LogLine {
 public:
  LogLine(spdlog::logger& log, spdlog::level::level_enum level) : log_(log), level_(level) {}
  LogLine(const LogLine&) = delete;
  LogLine& operator=(const LogLine&) = delete;
  ~LogLine() {
    std::string t = s_.str();
    while (!t.empty() && t.back() == '\n') t.pop_back();
    log_.log(level_, "{}", t);
  }
  template <class T>
  LogLine& operator<<(const T& v) {
    s_ << v;
    return *this;
  }
  LogLine& operator<<(std::ostream& (*)(std::ostream&)) { return *this; }  // std::endl, std::flush

 private:
  spdlog::logger& log_;
  spdlog::level::level_enum level_;
  std::ostringstream s_;
};

}  // namespace liftmpc::cli
