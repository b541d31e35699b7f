// The command-line conventions every exc program shares (excavatord, exc-kinematics, exc-teleop,
// exc-sim, exc-bench), on top of CLI11 (Debian's libcli11-dev):
//   - `--help` lists every option with its default, `--version` prints "PROGRAM VERSION";
//   - exit status 0 ok, 1 runtime failure, 2 usage error (each program documents what else);
//   - strict values: a flag takes no value (`--lockstep=no` is an error, not lock-step on), an
//     empty value (`--machine=`) is an error naming the flag, numbers are finite, in range, and
//     integral where they must be (plain decimal: no "1e3", "1.5", "0x10", no octal "010").
// Start-up code only: allocates and throws; never on a real-time path.
#pragma once

#include <CLI/CLI.hpp>

#include <cstdint>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace exc::cli {

inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;  ///< the program could not do what was asked
inline constexpr int kExitUsage = 2;    ///< bad arguments (and, where documented, bad input files)

/// A usage mistake; what() names the flag (or argument) and the rule broken.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// "PROGRAM VERSION" (the project version of CMakeLists.txt).
[[nodiscard]] std::string version_line(const std::string& program);

/// Sets the conventions on a new app (and on subcommands added later, via option defaults): the
/// help formatter that shows "(default: X)", `--version`, and no `=value` on flags.
void configure(CLI::App& app, const std::string& program);

// ---- strict values ---------------------------------------------------------------------------

/// Whole string a finite decimal number ("1.5", "-2", "1e-3") by the one number grammar
/// (exc/core/decimal.hpp); false on "inf", "nan", "", "1x", "0x6", a subnormal.
[[nodiscard]] bool parse_finite(const std::string& text, double& out) noexcept;
/// Whole string a plain decimal integer in [lo, hi] ("+" and "-" allowed, no exponent, no point).
[[nodiscard]] bool parse_integer(const std::string& text, std::int64_t lo, std::int64_t hi,
                                 std::int64_t& out) noexcept;
/// Whole string a plain decimal integer in [0, 2^64 - 1].
[[nodiscard]] bool parse_unsigned(const std::string& text, std::uint64_t& out) noexcept;

/// A closed or half-open interval of allowed values, with its text for messages and help.
struct Range {
  double lo = std::numeric_limits<double>::lowest();  ///< default: every finite number
  double hi = std::numeric_limits<double>::max();
  bool lo_open = false;    ///< lo itself excluded
  std::string text;        ///< e.g. ">= 0", "1..200", "(0, 3600]"
  bool zero_also = false;  ///< 0 is allowed besides [lo, hi] (last: aggregates above stay valid)
};
[[nodiscard]] Range at_least(double lo);
[[nodiscard]] Range between(double lo, double hi);
/// 0 (meaning "none" / "unbounded") or a value in [lo, hi]: a tiny positive value that would
/// round to nothing (a duration of 1e-12 s) is refused rather than taken as 0.
[[nodiscard]] Range zero_or_between(double lo, double hi);

/// Validator: a non-empty value.
[[nodiscard]] CLI::Validator non_empty();

// ---- options ---------------------------------------------------------------------------------
// Every helper binds `target` (which must outlive the parse), shows its current value as the
// default in --help, and refuses what does not fit with "FLAG: rule, got 'VALUE'".

/// A flag without a value: `--name` sets target to true; `--name=anything` is an error.
CLI::Option* add_switch(CLI::App& app, const std::string& name, bool& target, const std::string& help);
/// A non-empty text value (file, URL, name).
CLI::Option* add_text(CLI::App& app, const std::string& name, std::string& target, const std::string& what,
                      const std::string& help);
/// A finite number in `range`.
CLI::Option* add_number(CLI::App& app, const std::string& name, double& target, const Range& range,
                        const std::string& what, const std::string& help);
/// An integer in [lo, hi].
CLI::Option* add_integer(CLI::App& app, const std::string& name, int& target, int lo, int hi,
                         const std::string& help);
/// A non-negative integer of 64 bits (seeds).
CLI::Option* add_unsigned(CLI::App& app, const std::string& name, std::uint64_t& target,
                          const std::string& help);
/// Exactly `count` finite numbers after the flag (negative numbers included: `--phi 20 -70 ...`).
CLI::Option* add_numbers(CLI::App& app, const std::string& name, std::vector<double>& target, int count,
                         const std::string& what, const std::string& help);

// ---- parsing ---------------------------------------------------------------------------------

enum class Parsed {
  kRun,      ///< go on
  kHelp,     ///< --help given: print help_text(app) and exit 0
  kVersion,  ///< --version given: print version_line() and exit 0
};

/// Parses `args` (without the program name). Throws UsageError naming the flag on any mistake.
[[nodiscard]] Parsed parse(CLI::App& app, const std::vector<std::string>& args);
[[nodiscard]] Parsed parse(CLI::App& app, int argc, const char* const* argv);

/// The help to print after Parsed::kHelp: that of the subcommand --help was given to, or the
/// whole program's with every subcommand and its options.
[[nodiscard]] std::string help_text(const CLI::App& app);

// ---- programs that declare options with plain CLI11 ---------------------------------------

/// Makes every numeric option of `app` and of its subcommands strict, whatever declared it
/// (app.add_option(name, variable) with an int, unsigned or double variable): CLI11 2.1 alone
/// takes "1e30" for an integer through an undefined double-to-integer cast, "-1" for an
/// unsigned as 2^64 - 1, "nan" past its Range validator, and "010" as octal. Each value is
/// checked first (plain decimal integers; finite numbers) and handed on in canonical form, so
/// the option's own validators and conversion see a sane number. Flags and text are untouched.
void harden(CLI::App& app);

/// harden(app), then parse() with the conventions: returns -1 to go on, else the exit code
/// after printing the help (0), the version (0) or "PROGRAM: error: ..." (2) as `program`.
/// For a main() written with CLI11_PARSE (which exits 105, 106... on a usage error).
[[nodiscard]] int parse_or_exit(CLI::App& app, int argc, const char* const* argv, const std::string& program);

// ---- main --------------------------------------------------------------------------------------

/// Runs a program's body and keeps the exit-code promise whatever escapes it: a UsageError is
/// "PROGRAM: error: WHAT\n(see PROGRAM --help)" and kExitUsage; any other exception (a
/// std::ios_failure, std::bad_alloc, a library's own type) is "PROGRAM: error: WHAT" and
/// kExitFailure; never std::terminate. Every main() of the tree goes through it or does the same.
int run_main(const std::string& program, const std::function<int()>& body) noexcept;

}  // namespace exc::cli
