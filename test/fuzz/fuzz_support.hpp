// Shared by the input fuzzers (config files, teleop scripts, LCM commands, calibration data):
// a trap on a violated invariant (libFuzzer reports it as a crash and keeps the input) and the
// one rule every parser of outside input keeps: it refuses with its own error type, whose message
// names the input first ("LABEL:..."), and never with anything else (an uncaught exception of
// another type aborts, which libFuzzer reports as a crash too).
#pragma once

#include <string_view>

namespace exc::fuzz {

inline void check(bool ok) {
  if (!ok) __builtin_trap();
}

/// True when message starts with "label:" (the FILE:LINE:COL: key: rule convention).
inline bool names_input(std::string_view message, std::string_view label) {
  return message.size() > label.size() && message.substr(0, label.size()) == label &&
         message[label.size()] == ':';
}

inline std::string_view as_text(const unsigned char* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

}  // namespace exc::fuzz
