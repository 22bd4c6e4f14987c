// Where refmapd's spdlog output goes: the systemd journal when running under systemd, the
// terminal otherwise. Under systemd, stderr is usually already a journal stream, but writing
// natively keeps each message's priority (so `journalctl -p warning` works) and its
// identifier, without a timestamp of our own next to the journal's.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <sys/types.h>

#include <spdlog/common.h>

namespace refmap::systemd {

// auto: the journal when stderr is connected to it, else the terminal.
enum class LogTarget { Auto, Journal, Terminal };

// The systemd journal's native socket (sd_journal_send writes there).
inline constexpr std::string_view kJournalSocket = "/run/systemd/journal/socket";
// SYSLOG_IDENTIFIER= of every journal entry.
inline constexpr std::string_view kJournalIdentifier = "refmapd";

struct LoggingOptions {
  std::string level = "info";   // trace | debug | info | warn | error | critical | off
  std::string target = "auto";  // auto | journal | terminal
  // Empty when valid, else one line naming the field, the value and the allowed values.
  std::string validate() const;
};

// spdlog's own level names only (spdlog::level::from_str maps any unknown name to "off",
// which would silence a misspelt configuration).
std::optional<spdlog::level::level_enum> parse_log_level(std::string_view name);
std::optional<LogTarget> parse_log_target(std::string_view name);

// JOURNAL_STREAM ("<device>:<inode>", decimal, set by systemd for a unit whose stdout/stderr
// go to the journal) names the file that is stderr: systemd's documented test for whether
// stderr reaches the journal (a child that redirected stderr must not assume it does).
bool journal_stream_matches(std::string_view journal_stream, dev_t device, ino_t inode);
// The same for this process: $JOURNAL_STREAM against fstat(STDERR_FILENO).
bool stderr_is_journal();
// Auto resolved: Journal when stderr_is_journal(), else Terminal.
LogTarget resolve_log_target(LogTarget target);

// Replaces spdlog's default logger with one for `target` at `level`: the journal through
// spdlog's systemd sink (identifier "refmapd", level mapped to the syslog PRIORITY=), or the
// terminal through a colour stderr sink. Returns an error (and changes nothing) for an unknown
// level or target, or for an explicit journal target when the journal socket is absent (auto
// then uses the terminal); empty on success. Call it before other threads log: spdlog does
// not allow replacing the default logger while another thread uses it (change only the level
// at run time: spdlog::set_level).
std::string configure_logging(std::string_view level, std::string_view target);
inline std::string configure_logging(const LoggingOptions& options) {
  return configure_logging(options.level, options.target);
}

}  // namespace refmap::systemd
