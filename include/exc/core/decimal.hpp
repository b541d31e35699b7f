// The one number grammar of every text exc reads: configuration files (after YAML's own .inf /
// .nan spellings), command-line values, calibration CSVs and typed displacements, teleop task
// words, scripts and trajectories. One rule, so that a value one reader takes is never refused
// or read differently by another (`0x6` was 6.0 to exc-teleop and an error everywhere else).
//
//   number   = [sign] mantissa [exponent]      no space anywhere, nothing after it
//   sign     = "+" | "-"                        one at most ("--1", "+-1" are not numbers)
//   mantissa = digits ["." [digits]] | "." digits
//   exponent = ("e" | "E") [sign] digits
//   digits   = one or more of 0-9              (ASCII only; no '_' or ',' separators)
//
// Refused besides: hexadecimal and hex floats (`0x6`, `0x1p3`), inf / infinity / nan in any
// case (kNotFinite), a value that overflows a double (kNotFinite), and one that is nonzero but
// below the smallest normal double, 2.2250738585072014e-308 (kTooSmall: a subnormal, or an
// underflow to 0). No physical quantity exc reads is that small, and a subnormal in a gain or a
// duty is a typing error that would silently act as zero.
//
// Locale-independent (std::from_chars), allocation-free, noexcept; safe on any thread.
#pragma once

#include <cstdint>
#include <string_view>

namespace exc::core {

enum class DecimalStatus : std::uint8_t {
  kOk,
  kNotANumber,  ///< not the grammar above (hex, spaces, separators, a second sign, empty ...)
  kNotFinite,   ///< inf, nan, or too large for a double
  kTooSmall,    ///< nonzero and below the smallest normal double (subnormal or underflow)
};

/// Parses the whole of `text` by the grammar above. On kOk, out = the value; otherwise out is
/// untouched.
[[nodiscard]] DecimalStatus parse_decimal(std::string_view text, double& out) noexcept;

/// parse_decimal(text, out) == DecimalStatus::kOk.
[[nodiscard]] inline bool parse_decimal_ok(std::string_view text, double& out) noexcept {
  return parse_decimal(text, out) == DecimalStatus::kOk;
}

/// Whether `text` matches the grammar above (the value not checked): for readers that convert
/// to another type (long double) themselves.
[[nodiscard]] bool decimal_syntax(std::string_view text) noexcept;

/// "not a number", "not a finite number", "too small (below 2.2e-308)": for messages.
[[nodiscard]] const char* describe(DecimalStatus s) noexcept;

}  // namespace exc::core
