// The shared command-line conventions (exc_cli.hpp). CLI11 does the parsing; what is here is
// what CLI11 2.1 is too lenient about: its numbers go through strtold / strtoull(base 0) (so
// "inf", "nan", "0x10" and octal "010" pass, and Range lets NaN through), `--flag=no` is taken
// as a value for a flag, and `--name=` with nothing after the '=' takes the next argument as the
// value. So numbers are read here, from the text, with std::from_chars, and arguments of the
// shapes `--flag=...` and `--name=` are refused before CLI11 sees them.
#include "exc_cli.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <memory>
#include <system_error>

#include "exc/core/decimal.hpp"
#include "exc/core/version.hpp"

namespace exc::cli {
namespace {

/// A flag: takes no value (CLI11 gives flags expected(0)).
bool is_flag(const CLI::Option* opt) {
  return opt->get_expected_max() == 0;
}

/// Help with "(default: X)" after the description instead of CLI11's terse "TYPE=X".
class Formatter : public CLI::Formatter {
 public:
  std::string make_option_opts(const CLI::Option* opt) const override {
    if (!opt->get_option_text().empty()) return " " + opt->get_option_text();
    std::string s;
    if (!is_flag(opt)) {
      if (!opt->get_type_name().empty()) s += " " + opt->get_type_name();  // names every value
      if (opt->get_required()) s += " (required)";
    }
    if (!opt->get_excludes().empty()) {
      s += " (not with";
      for (const CLI::Option* other : opt->get_excludes()) s += " " + other->get_name();
      s += ")";
    }
    return s;
  }
  std::string make_option_desc(const CLI::Option* opt) const override {
    std::string d = opt->get_description();
    // The unit separator glues "(default:" to its value so that a line never breaks between them.
    if (!is_flag(opt) && !opt->get_required() && !opt->get_default_str().empty())
      d += " (default:\x1f" + opt->get_default_str() + ")";
    std::string w = wrap(d, kLineWidth > get_column_width() + 30 ? kLineWidth - get_column_width() : 30);
    std::replace(w.begin(), w.end(), '\x1f', ' ');
    return w;
  }

 private:
  static constexpr std::size_t kLineWidth = 100;

  /// Word-wraps to `width` columns; CLI11 indents the lines after a '\n' to the column.
  static std::string wrap(const std::string& text, std::size_t width) {
    std::string out;
    std::size_t line = 0;
    std::size_t i = 0;
    while (i < text.size()) {
      const std::size_t end = std::min(text.find(' ', i), text.size());
      const std::string word = text.substr(i, end - i);
      if (line > 0 && line + 1 + word.size() > width) {
        out += '\n';
        line = 0;
      } else if (line > 0) {
        out += ' ';
        ++line;
      }
      out += word;
      line += word.size();
      i = end + 1;
    }
    return out;
  }
};

std::string shortest(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

bool inside(const Range& r, double v) {
  if (r.zero_also && v == 0.0) return true;
  return (r.lo_open ? v > r.lo : v >= r.lo) && v <= r.hi;
}

const CLI::Option* find_option(const CLI::App& app, const std::string& name) {
  if (const CLI::Option* o = app.get_option_no_throw(name)) return o;
  for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) {
    if (const CLI::Option* o = find_option(*sub, name)) return o;
  }
  return nullptr;
}

/// The shapes CLI11 would misread: `--flag=VALUE` (a flag takes no value) and `--name=`.
void precheck(const CLI::App& app, const std::vector<std::string>& args) {
  for (const std::string& a : args) {
    if (a == "--") break;
    if (a.rfind("--", 0) != 0) continue;
    const std::size_t eq = a.find('=');
    if (eq == std::string::npos) continue;
    const std::string name = a.substr(0, eq);
    const CLI::Option* opt = find_option(app, name);
    if (opt == nullptr) continue;  // CLI11 reports it as not expected
    if (is_flag(opt))
      throw UsageError(name + ": is a flag and takes no value (got '" + a + "'; give " + name + " alone)");
    if (eq + 1 == a.size()) throw UsageError(name + ": empty value (give " + name + " VALUE)");
  }
}

CLI::Validator make_validator(std::function<std::string(const std::string&)> rule, const char* name) {
  // An empty description keeps CLI11 from appending it to the type name in --help.
  return CLI::Validator([rule = std::move(rule)](std::string& s) { return rule(s); }, "", name);
}

}  // namespace

std::string version_line(const std::string& program) {
  return program + " " + exc::kVersion;
}

void configure(CLI::App& app, const std::string& program) {
  app.name(program);
  auto fmt = std::make_shared<Formatter>();
  fmt->column_width(32);
  app.formatter(fmt);
  app.set_help_flag("-h,--help", "print this help and exit");
  app.set_version_flag("--version", version_line(program), "print the version and exit");
  app.option_defaults()->disable_flag_override();
}

bool parse_finite(const std::string& text, double& out) noexcept {
  return exc::core::parse_decimal_ok(text, out);  // the one number grammar (exc/core/decimal.hpp)
}

bool parse_integer(const std::string& text, std::int64_t lo, std::int64_t hi, std::int64_t& out) noexcept {
  const char* first = text.data();
  const char* last = text.data() + text.size();
  if (first != last && *first == '+' && first + 1 != last && first[1] != '-') ++first;  // "+-1" stays bad
  std::int64_t v = 0;
  const auto r = std::from_chars(first, last, v, 10);
  if (first == last || r.ec != std::errc() || r.ptr != last || v < lo || v > hi) return false;
  out = v;
  return true;
}

bool parse_unsigned(const std::string& text, std::uint64_t& out) noexcept {
  const char* first = text.data();
  const char* last = text.data() + text.size();
  if (first != last && *first == '+' && first + 1 != last && first[1] != '-') ++first;  // "+-1" stays bad
  std::uint64_t v = 0;
  // from_chars for an unsigned type refuses a leading '-' (it does not wrap "-1" around).
  const auto r = std::from_chars(first, last, v, 10);
  if (first == last || r.ec != std::errc() || r.ptr != last) return false;
  out = v;
  return true;
}

Range at_least(double lo) {
  return Range{lo, std::numeric_limits<double>::max(), false, ">= " + shortest(lo)};
}

Range between(double lo, double hi) {
  return Range{lo, hi, false, "in [" + shortest(lo) + ", " + shortest(hi) + "]"};
}

Range zero_or_between(double lo, double hi) {
  Range r = between(lo, hi);
  r.zero_also = true;
  r.text = "0 or " + r.text;
  return r;
}

CLI::Validator non_empty() {
  return make_validator([](const std::string& s) { return s.empty() ? std::string("empty value") : ""; },
                        "NONEMPTY");
}

CLI::Option* add_switch(CLI::App& app, const std::string& name, bool& target, const std::string& help) {
  return app.add_flag(name, target, help)->disable_flag_override();
}

CLI::Option* add_text(CLI::App& app, const std::string& name, std::string& target, const std::string& what,
                      const std::string& help) {
  return app.add_option(name, target, help)->type_name(what)->capture_default_str()->check(non_empty());
}

CLI::Option* add_number(CLI::App& app, const std::string& name, double& target, const Range& range,
                        const std::string& what, const std::string& help) {
  CLI::Option* opt = app.add_option_function<std::string>(
      name,
      [&target](const std::string& s) {
        double v = 0;
        if (parse_finite(s, v)) target = v;
      },
      help);
  opt->type_name(what)->default_str(shortest(target));
  opt->check(make_validator(
      [range](const std::string& s) -> std::string {
        double v = 0;
        if (!parse_finite(s, v)) return "not a finite number, got '" + s + "'";
        if (!inside(range, v)) return "must be " + range.text + ", got '" + s + "'";
        return "";
      },
      "NUMBER"));
  return opt;
}

CLI::Option* add_integer(CLI::App& app, const std::string& name, int& target, int lo, int hi,
                         const std::string& help) {
  CLI::Option* opt = app.add_option_function<std::string>(
      name,
      [&target, lo, hi](const std::string& s) {
        std::int64_t v = 0;
        if (parse_integer(s, lo, hi, v)) target = static_cast<int>(v);
      },
      help);
  opt->type_name("N")->default_str(std::to_string(target));
  opt->check(make_validator(
      [lo, hi](const std::string& s) -> std::string {
        std::int64_t v = 0;
        if (!parse_integer(s, lo, hi, v))
          return "must be an integer in " + std::to_string(lo) + ".." + std::to_string(hi) + ", got '" + s +
                 "'";
        return "";
      },
      "INTEGER"));
  return opt;
}

CLI::Option* add_unsigned(CLI::App& app, const std::string& name, std::uint64_t& target,
                          const std::string& help) {
  CLI::Option* opt = app.add_option_function<std::string>(
      name,
      [&target](const std::string& s) {
        std::uint64_t v = 0;
        if (parse_unsigned(s, v)) target = v;
      },
      help);
  opt->type_name("N")->default_str(std::to_string(target));
  opt->check(make_validator(
      [](const std::string& s) -> std::string {
        std::uint64_t v = 0;
        if (!parse_unsigned(s, v))
          return "must be an integer in 0..18446744073709551615 (plain decimal), got '" + s + "'";
        return "";
      },
      "UNSIGNED"));
  return opt;
}

CLI::Option* add_numbers(CLI::App& app, const std::string& name, std::vector<double>& target, int count,
                         const std::string& what, const std::string& help) {
  CLI::Option* opt = app.add_option_function<std::vector<std::string>>(
      name,
      [&target](const std::vector<std::string>& values) {
        target.clear();
        for (const std::string& s : values) {
          double v = 0;
          if (parse_finite(s, v)) target.push_back(v);
        }
      },
      help);
  opt->type_name(what)->expected(count)->allow_extra_args(false);
  opt->check(make_validator(
      [](const std::string& s) -> std::string {
        double v = 0;
        return parse_finite(s, v) ? "" : "not a finite number, got '" + s + "'";
      },
      "NUMBER"));
  return opt;
}

Parsed parse(CLI::App& app, const std::vector<std::string>& args) {
  precheck(app, args);
  std::vector<std::string> reversed(args.rbegin(), args.rend());  // CLI11 pops from the back
  try {
    app.parse(reversed);
  } catch (const CLI::CallForHelp&) {
    return Parsed::kHelp;
  } catch (const CLI::CallForAllHelp&) {
    return Parsed::kHelp;
  } catch (const CLI::CallForVersion&) {
    return Parsed::kVersion;
  } catch (const CLI::RequiredError& e) {
    // CLI11 says only "A subcommand is required": name the command and its subcommands.
    const CLI::App* at = &app;
    while (!at->get_subcommands().empty()) at = at->get_subcommands().front();
    std::string msg = e.what();
    if (msg.rfind("A subcommand is required", 0) == 0 && !at->get_subcommands({}).empty()) {
      msg = (at == &app ? std::string() : at->get_name() + ": ") + "needs a subcommand:";
      std::string sep = " ";
      for (const CLI::App* sub : at->get_subcommands({})) {
        msg += sep + sub->get_name();
        sep = " | ";
      }
    }
    throw UsageError(msg);
  } catch (const CLI::ParseError& e) {
    throw UsageError(e.what());
  }
  return Parsed::kRun;
}

Parsed parse(CLI::App& app, int argc, const char* const* argv) {
  return parse(app, std::vector<std::string>(argv + (argc > 0 ? 1 : 0), argv + argc));
}

std::string help_text(const CLI::App& app) {
  if (!app.get_subcommands().empty()) return app.help();  // CLI11 delegates to the one selected
  return app.help("", CLI::AppFormatMode::All);
}

namespace {

/// The kind of number a plain CLI11 option converts to, from its type name ("INT", "UINT",
/// "FLOAT", and in containers e.g. "[FLOAT,FLOAT]"); 0 for anything else.
char numeric_kind(const std::string& type_name) {
  if (type_name.find("UINT") != std::string::npos) return 'u';
  if (type_name.find("INT") != std::string::npos) return 'i';
  if (type_name.find("FLOAT") != std::string::npos) return 'f';
  return 0;
}

void harden_options(CLI::App& app) {
  for (CLI::Option* opt : app.get_options()) {
    if (is_flag(opt)) continue;
    const char kind = numeric_kind(opt->get_type_name());
    if (kind == 0) continue;
    // transform() puts the check in front of the option's own validators (CLI11 runs them in
    // order), and rewriting the text means CLI11's conversion reads exactly what was checked.
    opt->transform(CLI::Validator(
        [kind](std::string& s) -> std::string {
          if (kind == 'u') {
            std::uint64_t v = 0;
            if (!parse_unsigned(s, v))
              return "must be an integer in 0..18446744073709551615 (plain decimal), got '" + s + "'";
            s = std::to_string(v);
          } else if (kind == 'i') {
            std::int64_t v = 0;
            if (!parse_integer(s, std::numeric_limits<std::int64_t>::min(),
                               std::numeric_limits<std::int64_t>::max(), v))
              return "must be an integer (plain decimal), got '" + s + "'";
            s = std::to_string(v);
          } else {
            double v = 0;
            if (!parse_finite(s, v)) return "not a finite number, got '" + s + "'";
            s = shortest(v);
          }
          return "";
        },
        "", "STRICT"));
  }
  for (CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) harden_options(*sub);
}

}  // namespace

void harden(CLI::App& app) {
  harden_options(app);
}

int parse_or_exit(CLI::App& app, int argc, const char* const* argv, const std::string& program) {
  harden(app);
  try {
    switch (parse(app, argc, argv)) {
      case Parsed::kHelp:
        std::fputs(help_text(app).c_str(), stdout);
        return kExitOk;
      case Parsed::kVersion:
        std::printf("%s\n", version_line(program).c_str());
        return kExitOk;
      case Parsed::kRun:
        break;
    }
  } catch (const UsageError& e) {
    std::fprintf(stderr, "%s: error: %s\n(see %s --help)\n", program.c_str(), e.what(), program.c_str());
    return kExitUsage;
  }
  return -1;
}

int run_main(const std::string& program, const std::function<int()>& body) noexcept {
  // Every write here is to stderr through stdio: nothing that could throw again.
  try {
    return body();
  } catch (const UsageError& e) {
    std::fprintf(stderr, "%s: error: %s\n(see %s --help)\n", program.c_str(), e.what(), program.c_str());
    return kExitUsage;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: error: %s\n", program.c_str(), e.what());
    return kExitFailure;
  } catch (...) {
    std::fprintf(stderr, "%s: error: unexpected failure (an exception of unknown type)\n", program.c_str());
    return kExitFailure;
  }
}

}  // namespace exc::cli
