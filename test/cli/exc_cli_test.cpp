// exc_cli, the command-line conventions every exc program shares: strict numbers, flags without
// values, empty values refused, defaults in --help, the subcommands a command needs.
#include "exc_cli.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <ios>
#include <limits>
#include <string>
#include <vector>

namespace exc::cli {
namespace {

std::string error_of(CLI::App& app, const std::vector<std::string>& args) {
  try {
    (void)parse(app, args);
  } catch (const UsageError& e) {
    return e.what();
  }
  return "";
}

TEST(ExcCli, FiniteNumbersOnly) {
  double v = 0;
  EXPECT_TRUE(parse_finite("1.5", v));
  EXPECT_EQ(v, 1.5);
  EXPECT_TRUE(parse_finite("-2e-3", v));
  EXPECT_EQ(v, -2e-3);
  EXPECT_TRUE(parse_finite("+7", v));
  EXPECT_EQ(v, 7.0);
  for (const char* bad :
       {"", "inf", "-inf", "nan", "NaN", "1e999", "0x10", "1,5", "1.5s", " 1", "1 ", "+-1", "--1"}) {
    v = 42;
    EXPECT_FALSE(parse_finite(bad, v)) << bad;
    EXPECT_EQ(v, 42) << bad;  // untouched on failure
  }
}

TEST(ExcCli, IntegersArePlainDecimal) {
  std::int64_t i = 0;
  EXPECT_TRUE(parse_integer("80", 1, 99, i));
  EXPECT_EQ(i, 80);
  EXPECT_TRUE(parse_integer("010", 1, 99, i));  // decimal, never octal
  EXPECT_EQ(i, 10);
  for (const char* bad : {"", "0", "100", "1.5", "1e1", "0x10", "inf", "-", "5 "})
    EXPECT_FALSE(parse_integer(bad, 1, 99, i)) << bad;
  std::uint64_t u = 0;
  EXPECT_TRUE(parse_unsigned("18446744073709551615", u));
  EXPECT_EQ(u, std::numeric_limits<std::uint64_t>::max());
  for (const char* bad : {"", "-1", "18446744073709551616", "1e30", "1.5", "inf", "0x1"})
    EXPECT_FALSE(parse_unsigned(bad, u)) << bad;
}

struct Fixture {
  CLI::App app;
  bool flag = false;
  std::string text = "dflt";
  double number = 2.5;
  int integer = 80;
  std::uint64_t seed = 1;
  std::vector<double> pair;
  Fixture() {
    configure(app, "prog");
    add_switch(app, "--flag", flag, "a flag");
    add_text(app, "--text", text, "T", "a text");
    add_number(app, "--number", number, at_least(0), "X", "a number");
    add_integer(app, "--integer", integer, 1, 99, "an integer");
    add_unsigned(app, "--seed", seed, "a seed");
    add_numbers(app, "--pair", pair, 2, "A B", "two numbers");
  }
};

TEST(ExcCli, ValuesReachTheirTargets) {
  Fixture f;
  EXPECT_EQ(parse(f.app, {"--flag", "--text", "t", "--number=3", "--integer", "7", "--seed", "9", "--pair",
                          "-1", "-2"}),
            Parsed::kRun);
  EXPECT_TRUE(f.flag);
  EXPECT_EQ(f.text, "t");
  EXPECT_EQ(f.number, 3.0);
  EXPECT_EQ(f.integer, 7);
  EXPECT_EQ(f.seed, 9u);
  EXPECT_EQ(f.pair, (std::vector<double>{-1, -2}));
}

TEST(ExcCli, NothingGivenKeepsTheDefaults) {
  Fixture f;
  EXPECT_EQ(parse(f.app, std::vector<std::string>{}), Parsed::kRun);
  EXPECT_FALSE(f.flag);
  EXPECT_EQ(f.text, "dflt");
  EXPECT_EQ(f.number, 2.5);
  EXPECT_EQ(f.integer, 80);
}

TEST(ExcCli, FlagsTakeNoValue) {
  for (const char* bad : {"--flag=no", "--flag=false", "--flag=0", "--flag=true", "--flag="}) {
    Fixture f;
    EXPECT_EQ(error_of(f.app, {bad}).rfind("--flag: is a flag and takes no value", 0), 0u) << bad;
    EXPECT_FALSE(f.flag) << bad;
  }
}

TEST(ExcCli, EmptyValuesAreRefusedNamingTheFlag) {
  for (const std::vector<std::string>& args : {std::vector<std::string>{"--text="},
                                               {"--text", ""},
                                               {"--text=", "--flag"},
                                               {"--number="},
                                               {"--seed="}}) {
    Fixture f;
    const std::string e = error_of(f.app, args);
    EXPECT_EQ(e.rfind(args[0].substr(0, args[0].find('=')) + ": ", 0), 0u) << args[0] << ": " << e;
    EXPECT_FALSE(f.flag);  // "--text= --flag" must not take --flag as the text
  }
}

TEST(ExcCli, NumbersOutOfRuleNameTheFlagAndTheValue) {
  Fixture f;
  EXPECT_EQ(error_of(f.app, {"--number", "-1"}), "--number: must be >= 0, got '-1'");
  EXPECT_EQ(error_of(f.app, {"--number", "inf"}), "--number: not a finite number, got 'inf'");
  EXPECT_EQ(error_of(f.app, {"--integer", "1.5"}), "--integer: must be an integer in 1..99, got '1.5'");
  EXPECT_EQ(error_of(f.app, {"--pair", "1", "nan"}), "--pair: not a finite number, got 'nan'");
  EXPECT_EQ(error_of(f.app, {"--seed", "-1"}).rfind("--seed: must be an integer in 0..", 0), 0u);
  EXPECT_NE(error_of(f.app, {"--bogus"}).find("--bogus"), std::string::npos);
}

TEST(ExcCli, HelpShowsEveryOptionWithItsDefaultAndVersionIsAnAnswer) {
  Fixture f;
  EXPECT_EQ(parse(f.app, {"--help"}), Parsed::kHelp);
  const std::string help = help_text(f.app);
  for (const char* s :
       {"--flag", "--text T", "(default: dflt)", "--number X", "(default: 2.5)", "--integer N",
        "(default: 80)", "--seed N", "(default: 1)", "--pair A B", "--version", "Usage: prog"})
    EXPECT_NE(help.find(s), std::string::npos) << s << " not in\n" << help;
  Fixture g;
  EXPECT_EQ(parse(g.app, {"--version"}), Parsed::kVersion);
  EXPECT_EQ(version_line("prog").rfind("prog ", 0), 0u);
}

TEST(ExcCli, AMissingSubcommandIsNamedWithTheChoices) {
  CLI::App app;
  configure(app, "prog");
  app.require_subcommand(1, 1);
  CLI::App* task = app.add_subcommand("task", "t");
  task->require_subcommand(1, 1);
  task->add_subcommand("enable", "e");
  task->add_subcommand("cancel", "c");
  app.add_subcommand("keygen", "k");
  EXPECT_EQ(error_of(app, {}), "needs a subcommand: task | keygen");
  EXPECT_EQ(error_of(app, {"task"}), "task: needs a subcommand: enable | cancel");
}

// ---- plain CLI11 options, zero-or-range, and whatever escapes a main ---------------------------

TEST(ExcCliHarden, PlainCli11NumericOptionsBecomeStrict) {
  // As exc-calibrate-arm and exc-calib-sim-data declare them: plain add_option on variables.
  CLI::App app;
  std::uint64_t seed = 1;
  int poses = 10;
  double sigma = 0.002;
  std::string name = "x";
  CLI::App* sub = app.add_subcommand("solve", "");
  sub->add_option("--seed", seed, "");
  sub->add_option("--poses", poses, "")->check(CLI::Range(3, 100));
  sub->add_option("--sigma-m", sigma, "")->check(CLI::PositiveNumber);
  sub->add_option("--name", name, "");
  harden(app);
  // Before: "1e30" went through an undefined cast, "-1" wrapped, "nan" passed PositiveNumber,
  // "010" was octal 8.
  const std::vector<std::vector<std::string>> bad = {
      {"solve", "--seed", "1e30"},   {"solve", "--seed", "-1"},     {"solve", "--seed", "1.5"},
      {"solve", "--seed", "inf"},    {"solve", "--poses", "1e1"},   {"solve", "--poses", "0x10"},
      {"solve", "--sigma-m", "nan"}, {"solve", "--sigma-m", "inf"}, {"solve", "--sigma-m", "1e999"}};
  for (const auto& args : bad) {
    CLI::App a;
    std::uint64_t s2 = 1;
    int p2 = 10;
    double g2 = 0.002;
    CLI::App* b = a.add_subcommand("solve", "");
    b->add_option("--seed", s2, "");
    b->add_option("--poses", p2, "")->check(CLI::Range(3, 100));
    b->add_option("--sigma-m", g2, "")->check(CLI::PositiveNumber);
    harden(a);
    const std::string e = error_of(a, args);
    EXPECT_NE(e.find(args[1]), std::string::npos) << args[1] << " " << args[2] << ": '" << e << "'";
    EXPECT_NE(e.find(args[2]), std::string::npos) << args[1] << " " << args[2] << ": '" << e << "'";
  }
  EXPECT_EQ(error_of(app, {"solve", "--seed", "18446744073709551615", "--poses", "010", "--sigma-m", "1e-3",
                           "--name", "1e30"}),
            "");
  EXPECT_EQ(seed, 18446744073709551615ULL);
  EXPECT_EQ(poses, 10);  // decimal, never octal
  EXPECT_EQ(sigma, 1e-3);
  EXPECT_EQ(name, "1e30");  // text is not a number
}

TEST(ExcCliHarden, TheOptionsOwnRangeStillApplies) {
  CLI::App app;
  int poses = 10;
  app.add_option("--poses", poses, "")->check(CLI::Range(3, 100));
  harden(app);
  EXPECT_NE(error_of(app, {"--poses", "101"}), "");
  EXPECT_EQ(error_of(app, {"--poses", "+7"}), "");
  EXPECT_EQ(poses, 7);
}

TEST(ExcCliZeroOrBetween, ZeroOrTheRangeNothingInBetween) {
  CLI::App app;
  double d = 0;
  add_number(app, "--duration", d, zero_or_between(1e-3, 10), "S", "");
  EXPECT_EQ(error_of(app, {"--duration", "0"}), "");
  EXPECT_EQ(d, 0.0);
  EXPECT_EQ(error_of(app, {"--duration", "0.001"}), "");
  EXPECT_EQ(d, 1e-3);
  for (const char* bad : {"1e-12", "0.0009", "-0.5", "10.5", "1e300"}) {
    EXPECT_EQ(error_of(app, {"--duration", bad}),
              std::string("--duration: must be 0 or in [0.001, 10], got '") + bad + "'")
        << bad;
  }
}

TEST(ExcCliRunMain, WhateverEscapesIsReportedAndIsExitOneOrTwo) {
  testing::internal::CaptureStderr();
  EXPECT_EQ(run_main("prog", [] { return 7; }), 7);
  EXPECT_EQ(run_main("prog", []() -> int { throw UsageError("--x: bad"); }), kExitUsage);
  EXPECT_EQ(run_main("prog", []() -> int { throw std::ios_base::failure("basic_filebuf::underflow"); }),
            kExitFailure);
  EXPECT_EQ(run_main("prog", []() -> int { throw 42; }), kExitFailure);
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_NE(err.find("prog: error: --x: bad\n(see prog --help)\n"), std::string::npos) << err;
  EXPECT_NE(err.find("prog: error: basic_filebuf::underflow"), std::string::npos) << err;
  EXPECT_NE(err.find("prog: error: unexpected failure (an exception of unknown type)"), std::string::npos)
      << err;
}

}  // namespace
}  // namespace exc::cli
