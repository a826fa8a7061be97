#include "mvpd/base/log.hpp"

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <spdlog/pattern_formatter.h>

#include <cstdlib>
#include <memory>

namespace mvpd {
namespace {

class SdPriorityFlag final : public spdlog::custom_flag_formatter {
 public:
  void format(const spdlog::details::log_msg& msg, const std::tm&,
              spdlog::memory_buf_t& dest) override {
    // trace/debug -> 7, info -> 6, warn -> 4, error -> 3, critical -> 2.
    static constexpr char kPriority[] = {'7', '7', '6', '4', '3', '2', '6'};
    const char text[3] = {'<', kPriority[static_cast<int>(msg.level)], '>'};
    dest.append(text, text + 3);
  }
  std::unique_ptr<custom_flag_formatter> clone() const override {
    return std::make_unique<SdPriorityFlag>();
  }
};

}  // namespace

Result<int> parse_log_level(std::string_view name) {
  static constexpr std::string_view kNames[] = {"trace", "debug",    "info", "warn",
                                                "error", "critical", "off"};
  for (int i = 0; i < 7; ++i) {
    if (name == kNames[i]) return i;
  }
  if (name == "warning") return static_cast<int>(spdlog::level::warn);
  return make_error(ErrorCode::kInvalidInput,
                    "unknown log level '" + std::string(name) +
                        "' (expected trace, debug, info, warn, error, critical or off)");
}

Status setup_logging(std::string_view level_name) {
  MVPD_ASSIGN_OR_RETURN(int level, parse_log_level(level_name));
  auto logger = spdlog::stderr_color_mt("mvpd");
  if (std::getenv("JOURNAL_STREAM") != nullptr) {
    // journald stamps time itself; "<N>" is the sd-daemon(3) priority prefix it parses.
    auto formatter = std::make_unique<spdlog::pattern_formatter>();
    formatter->add_flag<SdPriorityFlag>('*').set_pattern("%*%v");
    logger->set_formatter(std::move(formatter));
  } else {
    logger->set_pattern("%Y-%m-%d %H:%M:%S.%e [%^%l%$] %v");
  }
  logger->set_level(static_cast<spdlog::level::level_enum>(level));
  spdlog::set_default_logger(logger);
  return {};
}

Status set_log_level(std::string_view level_name) {
  MVPD_ASSIGN_OR_RETURN(int level, parse_log_level(level_name));
  spdlog::set_level(static_cast<spdlog::level::level_enum>(level));
  return {};
}

}  // namespace mvpd
