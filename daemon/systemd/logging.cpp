#include "daemon/systemd/logging.hpp"

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/sinks/systemd_sink.h>
#include <spdlog/spdlog.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <charconv>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <utility>

namespace refmap::systemd {
namespace {

constexpr std::array<std::pair<std::string_view, spdlog::level::level_enum>, 7> kLevels{{
    {"trace", spdlog::level::trace},
    {"debug", spdlog::level::debug},
    {"info", spdlog::level::info},
    {"warn", spdlog::level::warn},
    {"error", spdlog::level::err},
    {"critical", spdlog::level::critical},
    {"off", spdlog::level::off},
}};

template <typename T>
bool parse_decimal(std::string_view text, T& out) {
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), out);
  return error == std::errc() && end == text.data() + text.size() && !text.empty();
}

std::string level_error(std::string_view level) {
  return "logging.level = '" + std::string(level) +
         "': must be one of trace, debug, info, warn, error, critical, off";
}

std::string target_error(std::string_view target) {
  return "logging.target = '" + std::string(target) + "': must be one of auto, journal, terminal";
}

}  // namespace

std::optional<spdlog::level::level_enum> parse_log_level(std::string_view name) {
  for (const auto& [text, level] : kLevels)
    if (text == name) return level;
  return std::nullopt;
}

std::optional<LogTarget> parse_log_target(std::string_view name) {
  if (name == "auto") return LogTarget::Auto;
  if (name == "journal") return LogTarget::Journal;
  if (name == "terminal") return LogTarget::Terminal;
  return std::nullopt;
}

std::string LoggingOptions::validate() const {
  if (!parse_log_level(level)) return level_error(level);
  if (!parse_log_target(target)) return target_error(target);
  return {};
}

bool journal_stream_matches(std::string_view journal_stream, dev_t device, ino_t inode) {
  const auto colon = journal_stream.find(':');
  if (colon == std::string_view::npos) return false;
  std::uintmax_t dev = 0, ino = 0;
  if (!parse_decimal(journal_stream.substr(0, colon), dev)) return false;
  if (!parse_decimal(journal_stream.substr(colon + 1), ino)) return false;
  return dev == static_cast<std::uintmax_t>(device) && ino == static_cast<std::uintmax_t>(inode);
}

bool stderr_is_journal() {
  const char* stream = std::getenv("JOURNAL_STREAM");
  if (stream == nullptr) return false;
  struct stat st {};
  if (fstat(STDERR_FILENO, &st) != 0) return false;
  return journal_stream_matches(stream, st.st_dev, st.st_ino);
}

LogTarget resolve_log_target(LogTarget target) {
  if (target != LogTarget::Auto) return target;
  return stderr_is_journal() ? LogTarget::Journal : LogTarget::Terminal;
}

std::string configure_logging(std::string_view level_name, std::string_view target_name) {
  const auto level = parse_log_level(level_name);
  if (!level) return level_error(level_name);
  const auto target = parse_log_target(target_name);
  if (!target) return target_error(target_name);

  // A journal stream without the journal's native socket (a container that forwards stderr
  // only): auto falls back to stderr, which still reaches the journal; an explicit journal is
  // an error, because every message would be lost.
  std::error_code ignored;
  const bool journal_socket = std::filesystem::exists(std::filesystem::path(kJournalSocket), ignored);
  LogTarget resolved = resolve_log_target(*target);
  if (resolved == LogTarget::Journal && !journal_socket) {
    if (*target == LogTarget::Journal) {
      return "logging.target = 'journal': no systemd journal here (" + std::string(kJournalSocket) +
             " is missing)";
    }
    resolved = LogTarget::Terminal;
  }

  std::shared_ptr<spdlog::logger> logger;
  if (resolved == LogTarget::Journal) {
    // Unformatted: the journal stores time, priority and identifier as fields of its own.
    auto sink = std::make_shared<spdlog::sinks::systemd_sink_mt>(std::string(kJournalIdentifier),
                                                                 false);
    logger = std::make_shared<spdlog::logger>(std::string(kJournalIdentifier), std::move(sink));
  } else {
    logger = std::make_shared<spdlog::logger>(
        std::string(kJournalIdentifier), std::make_shared<spdlog::sinks::stderr_color_sink_mt>());
  }
  logger->set_level(*level);
  spdlog::set_default_logger(std::move(logger));
  return {};
}

}  // namespace refmap::systemd
