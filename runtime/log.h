#pragma once
// One logger with levels and a replaceable sink. The default sink writes "machtex: warning: ..."
// lines to stderr for warnings and errors and drops debug/info unless the level is lowered.

#include <functional>
#include <string>

namespace machtex {

enum class LogLevel { debug = 0, info = 1, warning = 2, error = 3 };

using LogSink = std::function<void(LogLevel, const std::string& message)>;

// Replaces the sink (nullptr restores the default stderr sink). Not thread-safe against
// concurrent logging; set it up before starting work.
void set_log_sink(LogSink sink);
// Messages below this level are dropped before reaching the sink. Default: warning.
void set_log_level(LogLevel level);
LogLevel log_level();

void log_message(LogLevel level, const std::string& message);
inline void log_debug(const std::string& m) { log_message(LogLevel::debug, m); }
inline void log_info(const std::string& m) { log_message(LogLevel::info, m); }
inline void log_warning(const std::string& m) { log_message(LogLevel::warning, m); }
inline void log_error(const std::string& m) { log_message(LogLevel::error, m); }

const char* to_string(LogLevel level);

}  // namespace machtex
