// The one number grammar (exc/core/decimal.hpp) and its use by the configuration files and the
// command line: the same text is the same number, or refused, in every reader.
#include "exc/core/decimal.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "exc/core/config_schema.hpp"
#include "exc/core/file_input.hpp"

namespace exc::core {
namespace {

TEST(Decimal, TheGrammarsNumbers) {
  const std::pair<const char*, double> good[] = {
      {"0", 0.0},
      {"-0", -0.0},
      {"+1", 1.0},
      {"1.5", 1.5},
      {"-2", -2.0},
      {".5", 0.5},
      {"5.", 5.0},
      {"1e3", 1000.0},
      {"1E-3", 1e-3},
      {"-1.25e+2", -125.0},
      {"2.2250738585072014e-308", std::numeric_limits<double>::min()},
      {"1.7976931348623157e308", 1.7976931348623157e308},
      {"0e-400", 0.0},
      {"0.000", 0.0}};
  for (const auto& [text, want] : good) {
    double v = 42;
    EXPECT_EQ(parse_decimal(text, v), DecimalStatus::kOk) << text;
    EXPECT_EQ(v, want) << text;
    EXPECT_EQ(std::signbit(v), std::signbit(want)) << text;
  }
}

TEST(Decimal, HexSpacesSeparatorsAndSecondSignsAreNotNumbers) {
  for (const char* bad :
       {"",        "+",     "-",     ".",  "e3",    "1e",  "1e+", "0x6",  "0X6",     "0x1p3",
        "0x1.8p1", "1p3",   " 1",    "1 ", "1_000", "1,5", "--1", "+-1",  "-+1",     "++1",
        "1..2",    "1.2.3", "1e3.5", "١",  "0b1",   "1f",  "1d",  "NaN%", "infinite"}) {
    double v = 42;
    EXPECT_EQ(parse_decimal(bad, v), DecimalStatus::kNotANumber) << "'" << bad << "'";
    EXPECT_EQ(v, 42) << bad;  // untouched
  }
}

TEST(Decimal, InfinityNanOverflowAndSubnormalsAreRefusedByName) {
  for (const char* bad :
       {"inf", "-inf", "+INF", "Infinity", "nan", "-NaN", "1e309", "-1e400", "1e99999999999"}) {
    double v = 42;
    EXPECT_EQ(parse_decimal(bad, v), DecimalStatus::kNotFinite) << bad;
  }
  for (const char* bad : {"1e-310", "4.9e-324", "-2.2250738585072009e-308", "1e-400", "0.0000001e-320"}) {
    double v = 42;
    EXPECT_EQ(parse_decimal(bad, v), DecimalStatus::kTooSmall) << bad;
  }
  EXPECT_STREQ(describe(DecimalStatus::kTooSmall), "too small (nonzero and below 2.2e-308)");
}

TEST(Decimal, TheConfigFilesAndTheCommandLineReadTheSameGrammar) {
  // The YAML reader keeps its own .inf / .nan spellings (range rules refuse them where they
  // matter) and otherwise takes exactly the grammar.
  double v = 0;
  EXPECT_TRUE(config::parse_real("+1.5", config::kNoUnit, v));
  EXPECT_EQ(v, 1.5);
  EXPECT_TRUE(config::parse_real("250", config::kMilliseconds, v));
  EXPECT_DOUBLE_EQ(v, 0.25);
  EXPECT_TRUE(config::parse_real(".inf", config::kNoUnit, v));
  for (const char* bad : {"0x6", "1e-310", "4.9e-324", "1_0", "--1", "1e"}) {
    EXPECT_FALSE(config::parse_real(bad, config::kNoUnit, v)) << bad;
    EXPECT_FALSE(config::parse_real(bad, config::kMilliseconds, v)) << bad;
  }
}

TEST(Utf8Bom, OneLeadingMarkIsSkipped) {
  EXPECT_EQ(without_utf8_bom("\xEF\xBB\xBFx,y"), "x,y");
  EXPECT_EQ(without_utf8_bom("\xEF\xBB\xBF\xEF\xBB\xBFx"), "\xEF\xBB\xBFx");  // one only
  EXPECT_EQ(without_utf8_bom("x\xEF\xBB\xBF"), "x\xEF\xBB\xBF");              // at the start only
  EXPECT_EQ(without_utf8_bom("\xEF\xBB"), "\xEF\xBB");
}

}  // namespace
}  // namespace exc::core
