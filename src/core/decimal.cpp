// The one number grammar (decimal.hpp).
#include "exc/core/decimal.hpp"

#include <charconv>
#include <cmath>
#include <system_error>

namespace exc::core {
namespace {

bool digit(char c) noexcept {
  return c >= '0' && c <= '9';
}

bool equals_nocase(std::string_view a, std::string_view b) noexcept {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const char c = a[i] >= 'A' && a[i] <= 'Z' ? static_cast<char>(a[i] - 'A' + 'a') : a[i];
    if (c != b[i]) return false;
  }
  return true;
}

std::string_view unsigned_part(std::string_view text) noexcept {
  if (!text.empty() && (text.front() == '+' || text.front() == '-')) text.remove_prefix(1);
  return text;
}

/// Index of the exponent's 'e' in a syntactically valid body, or npos.
std::size_t exponent_at(std::string_view body) noexcept {
  for (std::size_t i = 0; i < body.size(); ++i)
    if (body[i] == 'e' || body[i] == 'E') return i;
  return std::string_view::npos;
}

}  // namespace

bool decimal_syntax(std::string_view text) noexcept {
  const std::string_view s = unsigned_part(text);
  std::size_t i = 0;
  std::size_t mantissa_digits = 0;
  while (i < s.size() && digit(s[i])) ++i, ++mantissa_digits;
  if (i < s.size() && s[i] == '.') {
    ++i;
    while (i < s.size() && digit(s[i])) ++i, ++mantissa_digits;
  }
  if (mantissa_digits == 0) return false;
  if (i < s.size() && (s[i] == 'e' || s[i] == 'E')) {
    ++i;
    if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
    std::size_t exp_digits = 0;
    while (i < s.size() && digit(s[i])) ++i, ++exp_digits;
    if (exp_digits == 0) return false;
  }
  return i == s.size();
}

DecimalStatus parse_decimal(std::string_view text, double& out) noexcept {
  const std::string_view body = unsigned_part(text);
  if (!decimal_syntax(text)) {
    // Named, so that the message says "finite" for what was meant as infinity.
    if (equals_nocase(body, "inf") || equals_nocase(body, "infinity") || equals_nocase(body, "nan"))
      return DecimalStatus::kNotFinite;
    return DecimalStatus::kNotANumber;
  }
  double v = 0;
  // The body only: std::from_chars takes no '+', and the sign is applied below.
  const auto r = std::from_chars(body.data(), body.data() + body.size(), v, std::chars_format::general);
  if (r.ec == std::errc::result_out_of_range) {
    // Overflow or underflow: the decimal exponent's sign (or a 0. mantissa) says which.
    const std::size_t e = exponent_at(body);
    const bool tiny = (e != std::string_view::npos && e + 1 < body.size() && body[e + 1] == '-') ||
                      (body.size() > 1 && body[0] == '0') || body[0] == '.';
    return tiny ? DecimalStatus::kTooSmall : DecimalStatus::kNotFinite;
  }
  if (r.ec != std::errc() || r.ptr != body.data() + body.size()) return DecimalStatus::kNotANumber;
  if (!std::isfinite(v)) return DecimalStatus::kNotFinite;
  if (std::fpclassify(v) == FP_SUBNORMAL) return DecimalStatus::kTooSmall;
  out = !text.empty() && text.front() == '-' ? -v : v;
  return DecimalStatus::kOk;
}

const char* describe(DecimalStatus s) noexcept {
  switch (s) {
    case DecimalStatus::kOk:
      return "a number";
    case DecimalStatus::kNotANumber:
      return "not a number";
    case DecimalStatus::kNotFinite:
      return "not a finite number";
    case DecimalStatus::kTooSmall:
      return "too small (nonzero and below 2.2e-308)";
  }
  return "not a number";
}

}  // namespace exc::core
