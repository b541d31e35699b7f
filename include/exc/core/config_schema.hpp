// One schema-driven engine for every strict-YAML file of the project: machine files
// (config/machines/*.yaml), plant files (sim/plants/*.yaml) and the daemon config file
// (config/excavatord.yaml). A file kind is described once, as a *schema*; the engine reads it,
// writes it (commented, units in the keys), checks an in-memory value with the same rules, and
// compares two values field by field. A field cannot be loaded but forgotten when saving, or
// compared but never validated.
//
// A schema is a struct with
//   using Value = T;                       // the plain struct the file fills
//   static constexpr const char* kKind;    // "machine file": used in messages
//   static constexpr const char* kHeader;  // comment block written at the top of a saved file
//   static constexpr int kMaxDepth;        // deepest mapping/list nesting a valid file has
//   template <class V> static void describe(V& v, T& x);  // the fields, in file order
//   static constexpr std::array<Check<T>, N> kChecks;      // cross-field rules, by name
//   static constexpr std::array<Owner, N> kOwners;         // who sets which keys (docs/CONFIG.md)
//
// describe() calls, once per field, one of these (V is the reader, the writer, the checker or
// the comparer; all take the same arguments, so a field is one line):
//   v.section(key, doc, [&] { ...fields... } [, kOptional]);     nested mapping
//   v.real(key, double&, Range, doc [, kOptional]);              number; Range carries the unit
//   v.integer(key, T&, lo, hi, doc [, kOptional]);               decimal integer (any int type)
//   v.address(key, uint8_t&, doc [, kOptional]);                 J1939 address, 0..253, dec or 0x hex
//   v.sign(key, int&, doc [, kOptional]);                        +1 | -1
//   v.text(key, std::string&, TextRule, doc [, kOptional]);      string
//   v.choice(key, E&, kTable, doc [, kOptional]);                enum from a {name, value} table
//   v.list(key, std::array<double*, N>{...}, Range, doc [, kOptional]);  fixed-size number list
//   v.poly(key, Polynomial&, doc);                               1..8 coefficients, ascending
// Adding a key is adding one such line (and, for a cross-field rule, one kChecks entry).
//
// Units: a Range's Unit says how the file's number becomes the struct's SI value
// (struct = file * scale; kDegrees turns `_deg` keys into radians, kMilliseconds `_ms` keys into
// seconds). Keys carry the file's unit as a suffix (`_m`, `_deg`, `_s`, `_ms`, `_pa` ...). Range
// bounds are in the file's unit. Scaled values convert in long double, and saving writes the
// shortest decimal that reads back bit-identical, so save-then-load is exact.
//
// Optional fields keep the struct's in-class default when absent: defaults live in one place, the
// struct. Saving always writes every field.
//
// The reference (docs/CONFIG.md) is one more visitor, the Documenter: every key with its meaning
// (the doc string), unit, range, required or optional, default (the struct's, rendered as a saved
// file would write it) and who sets it (kOwners). The comments a saved file carries are the same
// doc strings and units (the Writer), so the reference and the files cannot disagree.
//
// What every file kind refuses (ConfigError, what() = `FILE:LINE:COL: key.path: rule`, 1-based;
// `FILE: (no position): key.path: rule` when the node has no mark: missing file, directory,
// empty file, an in-memory value):
//   - a missing, unreadable, non-regular or > 1 MiB file; an empty (or comments-only) file;
//   - YAML syntax errors (at the parser's position); a second YAML document;
//   - anchors and aliases, explicit tags (`!!str`), nesting deeper than the schema's kMaxDepth:
//     found by a scan of the parser's events before any tree is built, which never expands an
//     alias (an alias bomb costs one linear scan) and reports the first in document order (a
//     syntax error anywhere wins: it makes the rest meaningless);
//   - duplicate keys (yaml-cpp keeps the first silently; the engine refuses the second);
//   - unknown keys at every level; missing required keys (at their parent mapping, or at an
//     unknown key within edit distance 2, named as the likely typo);
//   - a quoted scalar where a number is wanted (`"5.7"` is a string); .nan / .inf;
//   - integers that are not plain decimal integers: `1.5`, `1e3`, `010` (octal-looking), `--1`
//     (a doubled sign); `0x..` hex only where documented (addresses);
//   - a range rule or a cross-field check broken.
//
// Saving (save_file): validate, render, re-read the text and compare (the text must come back as
// the same value), then write atomically with exc/core/file_output.hpp's atomic_save:
// FILE.tmp.XXXXXX in the same directory, fsync, the old FILE kept as FILE.bak (hard link), rename
// over FILE, fsync of the directory; a FILE that is a device, FIFO, socket or directory is refused,
// a symbolic link written through to its target. On any failure the previous FILE is untouched.
//
// Threading / real time: everything here allocates and throws; start-up and CLI only, never in
// the 100 Hz loop.
#pragma once

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

#include "exc/core/joint_model.hpp"

namespace exc::core {

/// A refused configuration file (or an invalid in-memory value given to save/validate), for
/// every file kind. what() reads `FILE:LINE:COL: KEY.PATH: RULE`.
class ConfigError : public std::runtime_error {
 public:
  /// line and column are 1-based; 0 means "no position".
  ConfigError(std::string file, int line, int column, std::string key_path, std::string rule);

  [[nodiscard]] const std::string& file() const noexcept { return file_; }
  [[nodiscard]] int line() const noexcept { return line_; }      ///< 1-based, 0 = no position
  [[nodiscard]] int column() const noexcept { return column_; }  ///< 1-based, 0 = no position
  [[nodiscard]] const std::string& key_path() const noexcept { return key_path_; }  ///< e.g. arm.l1_m
  [[nodiscard]] const std::string& rule() const noexcept { return rule_; }

 private:
  std::string file_;
  int line_;
  int column_;
  std::string key_path_;
  std::string rule_;
};

namespace config {

// ---- units and rules -------------------------------------------------------------------------

/// How a file number becomes the struct's value: struct = file * scale. `name` is the unit shown
/// in messages and comments.
struct Unit {
  const char* name = "";
  long double scale = 1.0L;
};
inline constexpr long double kPiL = 3.141592653589793238462643383279502884L;
inline constexpr Unit kNoUnit{"", 1.0L};
inline constexpr Unit kMetres{"m", 1.0L};
inline constexpr Unit kSeconds{"s", 1.0L};
inline constexpr Unit kRadPerS{"rad/s", 1.0L};
inline constexpr Unit kDegrees{"deg", kPiL / 180.0L};  ///< file degrees, struct radians
inline constexpr Unit kMilliseconds{"ms", 1e-3L};      ///< file milliseconds, struct seconds

inline constexpr double kInf = std::numeric_limits<double>::infinity();

/// An interval in the file's unit; open ends exclude the bound, infinite ends are unbounded.
struct Range {
  double lo = -kInf;
  double hi = kInf;
  bool lo_open = false;
  bool hi_open = false;
  Unit unit{};
};
[[nodiscard]] constexpr Range closed(double lo, double hi, Unit u = kNoUnit) {
  return {lo, hi, false, false, u};
}
[[nodiscard]] constexpr Range open_closed(double lo, double hi, Unit u = kNoUnit) {
  return {lo, hi, true, false, u};
}
[[nodiscard]] constexpr Range closed_open(double lo, double hi, Unit u = kNoUnit) {
  return {lo, hi, false, true, u};
}
[[nodiscard]] constexpr Range open(double lo, double hi, Unit u = kNoUnit) {
  return {lo, hi, true, true, u};
}
[[nodiscard]] constexpr Range at_least(double lo, Unit u = kNoUnit) {
  return {lo, kInf, false, false, u};
}

enum class Need : std::uint8_t { kRequired, kOptional };
inline constexpr Need kRequired = Need::kRequired;
inline constexpr Need kOptional = Need::kOptional;

enum class TextRule : std::uint8_t { kAny, kNonEmpty, kDate };

/// One entry of an enum's string table.
template <class E>
struct Choice {
  const char* name;
  E value;
};

/// 1-based position in the file; line 0 = no position.
struct Pos {
  int line = 0;
  int column = 0;
};

/// Raises the errors of one source (a file, or an in-memory value) and remembers where each key
/// path was, so that cross-field checks name a position too.
class Reporter {
 public:
  explicit Reporter(std::string file) : file_(std::move(file)) {}
  [[noreturn]] void fail(Pos p, const std::string& path, const std::string& rule) const;
  /// At the recorded position of `path` (none for in-memory values).
  [[noreturn]] void fail(const std::string& path, const std::string& rule) const;
  void record(const std::string& path, Pos p) { positions_[path] = p; }
  [[nodiscard]] Pos where(const std::string& path) const;
  [[nodiscard]] const std::string& file() const { return file_; }

 private:
  std::string file_;
  std::map<std::string, Pos> positions_;
};

/// A cross-field rule: `run` calls rep.fail(key.path, rule) when the value breaks it.
template <class T>
struct Check {
  const char* name;
  void (*run)(const T& value, const Reporter& rep);
};

/// Who sets the keys a pattern matches: the technician who installs the machine, a named tool,
/// or nobody but an expert (a key whose value follows from tests, not from this machine). A
/// pattern is a key path whose segments may be `*` (any one key); it matches the key paths that
/// start with it. The most specific pattern (most segments) wins; "" matches every key.
struct Owner {
  const char* pattern;
  const char* who;
};

// ---- number text (exact round trip) ------------------------------------------------------------

/// Shortest decimal that parses back to the same double.
[[nodiscard]] std::string format_real(double x);
/// Shortest file text t with double(parse(t) * u.scale) == x (plain format_real for scale 1).
[[nodiscard]] std::string format_scaled(double x, const Unit& u);
[[nodiscard]] std::string format_hex(unsigned v);
/// A double-quoted YAML string with escapes.
[[nodiscard]] std::string quote(std::string_view s);
/// File text -> struct value; false when `s` is not a plain YAML number. Accepts .inf / .nan so
/// that they are refused by name.
[[nodiscard]] bool parse_real(std::string_view s, const Unit& u, double& out);
/// Plain decimal integer: one optional sign, digits, no leading zero; with allow_hex also 0xNN.
/// `why` gets the reason when false.
[[nodiscard]] bool parse_integer(std::string_view s, bool allow_hex, long long& out, std::string& why);
[[nodiscard]] std::string range_rule(const Range& r, const std::string& got);
/// The interval alone, as range_rule words it: "in [0, 1] m", ">= 0 s", "any finite number"
/// (without the unit when with_unit is false).
[[nodiscard]] std::string range_text(const Range& r, bool with_unit = true);
[[nodiscard]] const char* text_rule_violation(const std::string& s, TextRule rule);
[[nodiscard]] std::string join(const std::string& parent, std::string_view key);
[[nodiscard]] std::string describe_node(const YAML::Node& n);
[[nodiscard]] Pos pos_of(const YAML::Mark& m);
[[nodiscard]] Pos pos_of(const YAML::Node& n);

// ---- documents and files -----------------------------------------------------------------------

/// Parses one YAML document with the structural rules above (one document, no anchors/aliases
/// or tags, nesting <= max_depth, non-empty, a mapping at the top). `kind` names the file kind.
[[nodiscard]] YAML::Node load_document(std::string_view text, const Reporter& rep, int max_depth,
                                       const char* kind);
/// The text of a configuration file (missing, directory, non-regular, > 1 MiB refused).
[[nodiscard]] std::string read_file(const std::filesystem::path& file, const char* kind);
/// Atomic replace of `file` by `text` (see the header notes). Throws std::system_error.
void atomic_write(const std::filesystem::path& file, const std::string& text);

// ---- the visitors ------------------------------------------------------------------------------

/// Reads a document into a value. Unknown keys are refused when their mapping closes.
class Reader {
 public:
  Reader(Reporter& rep, const YAML::Node& root);

  template <class F>
  void section(const char* key, const char* /*doc*/, F&& body, Need need = kRequired) {
    const std::string path = join(top().path, key);
    const YAML::Node n = take(key, need);
    if (!n.IsDefined()) return;
    if (!n.IsMap()) rep_.fail(pos_of(n), path, "expected a mapping, got " + describe_node(n));
    push(path, n);
    body();
    pop();
  }
  void real(const char* key, double& x, const Range& r, const char* doc, Need need = kRequired);
  template <class T>
  void integer(const char* key, T& x, long long lo, long long hi, const char* /*doc*/,
               Need need = kRequired) {
    static_assert(std::is_integral_v<T>);
    const std::string path = join(top().path, key);
    const YAML::Node n = take(key, need);
    if (!n.IsDefined()) return;
    const long long v = whole_number(n, path, false);
    if (v < lo || v > hi) rep_.fail(pos_of(n), path, range_rule(closed(double(lo), double(hi)), n.Scalar()));
    x = static_cast<T>(v);
  }
  void address(const char* key, std::uint8_t& x, const char* doc, Need need = kRequired);
  void sign(const char* key, int& x, const char* doc, Need need = kRequired);
  void text(const char* key, std::string& x, TextRule rule, const char* doc, Need need = kRequired);
  template <class E, std::size_t N>
  void choice(const char* key, E& x, const std::array<Choice<E>, N>& choices, const char* /*doc*/,
              Need need = kRequired) {
    const std::string path = join(top().path, key);
    const YAML::Node n = take(key, need);
    if (!n.IsDefined()) return;
    std::string names;
    for (const auto& c : choices) {
      if (n.IsScalar() && n.Tag() != "!" && n.Scalar() == c.name) {
        x = c.value;
        return;
      }
      names += names.empty() ? c.name : std::string(", ") + c.name;
    }
    rep_.fail(pos_of(n), path, "must be one of: " + names + " (got " + describe_node(n) + ")");
  }
  template <std::size_t N>
  void list(const char* key, const std::array<double*, N>& xs, const Range& r, const char* /*doc*/,
            Need need = kRequired) {
    const std::string path = join(top().path, key);
    const YAML::Node n = take(key, need);
    if (!n.IsDefined()) return;
    if (!n.IsSequence() || n.size() != N) {
      rep_.fail(pos_of(n), path,
                "expected a list of " + std::to_string(N) + " numbers, got " +
                    (n.IsSequence() ? std::to_string(n.size()) + " items" : describe_node(n)));
    }
    std::array<double, N> v{};
    for (std::size_t i = 0; i < N; ++i) v[i] = number(n[i], path + "[" + std::to_string(i) + "]", r);
    for (std::size_t i = 0; i < N; ++i) *xs[i] = v[i];
  }
  void poly(const char* key, Polynomial& p, const char* doc, Need need = kRequired);

  /// Refuses the keys nobody asked for at the root (sections check their own when they close).
  void finish() { pop(); }

 private:
  struct Entry {
    std::string key;
    YAML::Node key_node;
    YAML::Node value;
    bool used = false;
  };
  struct Frame {
    std::string path;
    YAML::Node node;
    std::vector<Entry> entries;
    std::vector<std::string> expected;
  };
  Frame& top() { return frames_.back(); }
  void push(const std::string& path, const YAML::Node& map);
  void pop();
  YAML::Node take(const char* key, Need need);
  double number(const YAML::Node& n, const std::string& path, const Range& r);
  long long whole_number(const YAML::Node& n, const std::string& path, bool allow_hex);

  Reporter& rep_;
  std::vector<Frame> frames_;
};

/// Writes a value as commented YAML (block style, every field, units in the keys and comments).
class Writer {
 public:
  template <class F>
  void section(const char* key, const char* doc, F&& body, Need = kRequired) {
    line(std::string(key) + ":", doc ? doc : "");
    ++depth_;
    body();
    --depth_;
  }
  void real(const char* key, const double& x, const Range& r, const char* doc, Need = kRequired);
  template <class T>
  void integer(const char* key, const T& x, long long, long long, const char* doc, Need = kRequired) {
    line(std::string(key) + ": " + std::to_string(x), doc ? doc : "");
  }
  void address(const char* key, const std::uint8_t& x, const char* doc, Need = kRequired);
  void sign(const char* key, const int& x, const char* doc, Need = kRequired);
  void text(const char* key, const std::string& x, TextRule, const char* doc, Need = kRequired);
  template <class E, std::size_t N>
  void choice(const char* key, const E& x, const std::array<Choice<E>, N>& choices, const char* doc,
              Need = kRequired) {
    for (const auto& c : choices) {
      if (c.value == x) line(std::string(key) + ": " + c.name, doc ? doc : "");
    }
  }
  template <std::size_t N>
  void list(const char* key, const std::array<double*, N>& xs, const Range& r, const char* doc,
            Need = kRequired) {
    std::string s = std::string(key) + ": [";
    for (std::size_t i = 0; i < N; ++i) s += (i ? ", " : "") + format_scaled(*xs[i], r.unit);
    line(s + "]", with_unit(doc, r.unit));
  }
  void poly(const char* key, const Polynomial& p, const char* doc, Need = kRequired);
  [[nodiscard]] const std::string& str() const { return out_; }

 private:
  static std::string with_unit(const char* doc, const Unit& u);
  void line(const std::string& text, const std::string& doc);
  std::string out_;
  int depth_ = 0;
};

/// Checks an in-memory value with the per-field rules of a file (errors have no position).
class Checker {
 public:
  explicit Checker(const Reporter& rep) : rep_(rep) {}
  template <class F>
  void section(const char* key, const char*, F&& body, Need = kRequired) {
    path_.push_back(key);
    body();
    path_.pop_back();
  }
  void real(const char* key, const double& x, const Range& r, const char*, Need = kRequired);
  template <class T>
  void integer(const char* key, const T& x, long long lo, long long hi, const char*, Need = kRequired) {
    const auto v = static_cast<long double>(x);
    if (v < static_cast<long double>(lo) || v > static_cast<long double>(hi))
      rep_.fail(at(key), range_rule(closed(double(lo), double(hi)), std::to_string(x)));
  }
  void address(const char* key, const std::uint8_t& x, const char*, Need = kRequired);
  void sign(const char* key, const int& x, const char*, Need = kRequired);
  void text(const char* key, const std::string& x, TextRule rule, const char*, Need = kRequired);
  template <class E, std::size_t N>
  void choice(const char* key, const E& x, const std::array<Choice<E>, N>& choices, const char*,
              Need = kRequired) {
    for (const auto& c : choices) {
      if (c.value == x) return;
    }
    rep_.fail(at(key), "not one of the allowed values (" + std::to_string(static_cast<int>(x)) + ")");
  }
  template <std::size_t N>
  void list(const char* key, const std::array<double*, N>& xs, const Range& r, const char*,
            Need = kRequired) {
    for (std::size_t i = 0; i < N; ++i) element(at(key) + "[" + std::to_string(i) + "]", *xs[i], r);
  }
  void poly(const char* key, const Polynomial& p, const char*, Need = kRequired);

 private:
  void element(const std::string& path, double x, const Range& r);
  [[nodiscard]] std::string at(const char* key) const;
  const Reporter& rep_;
  std::vector<const char*> path_;
};

/// Flattens a value to (key path, value) pairs, for first_difference().
class Flattener {
 public:
  using Value = std::variant<double, long long, std::string, std::vector<double>>;
  template <class F>
  void section(const char* key, const char*, F&& body, Need = kRequired) {
    path_.push_back(key);
    body();
    path_.pop_back();
  }
  void real(const char* key, const double& x, const Range&, const char*, Need = kRequired) { add(key, x); }
  template <class T>
  void integer(const char* key, const T& x, long long, long long, const char*, Need = kRequired) {
    // Bit pattern, so that uint64 values above LLONG_MAX still compare exactly.
    add(key, static_cast<long long>(x));
  }
  void address(const char* key, const std::uint8_t& x, const char*, Need = kRequired) {
    add(key, static_cast<long long>(x));
  }
  void sign(const char* key, const int& x, const char*, Need = kRequired) {
    add(key, static_cast<long long>(x));
  }
  void text(const char* key, const std::string& x, TextRule, const char*, Need = kRequired) { add(key, x); }
  template <class E, std::size_t N>
  void choice(const char* key, const E& x, const std::array<Choice<E>, N>&, const char*, Need = kRequired) {
    add(key, static_cast<long long>(x));
  }
  template <std::size_t N>
  void list(const char* key, const std::array<double*, N>& xs, const Range&, const char*, Need = kRequired) {
    std::vector<double> v;
    for (double* x : xs) v.push_back(*x);
    add(key, std::move(v));
  }
  void poly(const char* key, const Polynomial& p, const char*, Need = kRequired);
  std::vector<std::pair<std::string, Value>> fields;

 private:
  void add(const char* key, Value v);
  std::vector<const char*> path_;
};

/// Lists every key of a schema for the reference (docs/CONFIG.md): key path, what it is, unit,
/// range, required or optional, default, meaning. Given a default-constructed value, the default
/// column is what an absent optional key keeps.
class Documenter {
 public:
  struct Row {
    std::string path;
    bool section = false;
    std::string type;   ///< "number", "integer", "one of: a, b", ...
    std::string unit;   ///< the file's unit ("" dimensionless or not a number)
    std::string range;  ///< allowed values, in the file's unit
    std::string need;   ///< "required", "optional", "required in PARENT"
    std::string value;  ///< the struct's default, as a saved file writes it
    std::string doc;
  };
  template <class F>
  void section(const char* key, const char* doc, F&& body, Need need = kRequired) {
    add(key, doc, need, section_row());
    path_.push_back(key);
    optional_.push_back(need == kOptional);
    body();
    optional_.pop_back();
    path_.pop_back();
  }
  void real(const char* key, const double& x, const Range& r, const char* doc, Need need = kRequired) {
    add(key, doc, need, row("number", r.unit.name, range_text(r, false), format_scaled(x, r.unit)));
  }
  template <class T>
  void integer(const char* key, const T& x, long long lo, long long hi, const char* doc,
               Need need = kRequired) {
    add(key, doc, need,
        row("integer", "", "in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]", std::to_string(x)));
  }
  void address(const char* key, const std::uint8_t& x, const char* doc, Need need = kRequired) {
    add(key, doc, need, row("J1939 address (decimal or 0x hex)", "", "in [0, 253]", format_hex(x)));
  }
  void sign(const char* key, const int& x, const char* doc, Need need = kRequired) {
    add(key, doc, need, row("sign", "", "+1 or -1", x < 0 ? "-1" : "+1"));
  }
  void text(const char* key, const std::string& x, TextRule rule, const char* doc, Need need = kRequired);
  template <class E, std::size_t N>
  void choice(const char* key, const E& x, const std::array<Choice<E>, N>& choices, const char* doc,
              Need need = kRequired) {
    std::string names;
    std::string value;
    for (const auto& c : choices) {
      names += (names.empty() ? "" : ", ") + std::string(c.name);
      if (c.value == x) value = c.name;
    }
    add(key, doc, need, row("choice", "", "one of: " + names, value));
  }
  template <std::size_t N>
  void list(const char* key, const std::array<double*, N>& xs, const Range& r, const char* doc,
            Need need = kRequired) {
    std::string v = "[";
    for (std::size_t i = 0; i < N; ++i) v += (i ? ", " : "") + format_scaled(*xs[i], r.unit);
    add(key, doc, need,
        row("list of " + std::to_string(N) + " numbers", r.unit.name, "each " + range_text(r, false),
            v + "]"));
  }
  void poly(const char* key, const Polynomial& p, const char* doc, Need need = kRequired);
  std::vector<Row> rows;

 private:
  static Row row(std::string type, std::string unit, std::string range, std::string value);
  static Row section_row();
  void add(const char* key, const char* doc, Need need, Row row);
  std::vector<const char*> path_;
  std::vector<bool> optional_;
};

/// The owner of `path` among `owners` (the most specific pattern that matches; "" if none does).
[[nodiscard]] std::string owner_of(const std::string& path, const Owner* owners, std::size_t n);

/// A Markdown reference of a file kind: a table of every key (see Documenter), with who sets it.
[[nodiscard]] std::string reference_table(const std::vector<Documenter::Row>& rows, const Owner* owners,
                                          std::size_t n);

// ---- the operations, for any schema S -------------------------------------------------------------

template <class S>
void run_checks(const typename S::Value& x, const Reporter& rep) {
  for (const auto& c : S::kChecks) c.run(x, rep);
}

/// Like parse_text, but optional keys keep the values `x` already has. `x` is only changed
/// when the whole text is valid.
template <class S>
void parse_into(std::string_view text, const std::string& label, typename S::Value& x) {
  Reporter rep(label);
  const YAML::Node root = load_document(text, rep, S::kMaxDepth, S::kKind);
  typename S::Value y = x;
  Reader reader(rep, root);
  S::describe(reader, y);
  reader.finish();
  run_checks<S>(y, rep);
  x = std::move(y);
}

/// Parses and validates YAML text; `label` names it in messages. The value starts from the
/// struct's defaults (optional keys keep them).
template <class S>
[[nodiscard]] typename S::Value parse_text(std::string_view text, const std::string& label) {
  typename S::Value x{};
  parse_into<S>(text, label, x);
  return x;
}

template <class S>
[[nodiscard]] typename S::Value load_file(const std::filesystem::path& file) {
  return parse_text<S>(read_file(file, S::kKind), file.string());
}

/// The per-field rules and cross-field checks on an in-memory value.
template <class S>
void validate(const typename S::Value& x) {
  const Reporter rep("<in-memory configuration>");
  typename S::Value copy = x;  // describe() takes mutable references; the checker only reads
  Checker checker(rep);
  S::describe(checker, copy);
  run_checks<S>(x, rep);
}

/// The file's text: `header` (a comment block; empty: the schema's kHeader) then every field.
template <class S>
[[nodiscard]] std::string to_yaml(const typename S::Value& x, std::string_view header = {}) {
  typename S::Value copy = x;
  Writer w;
  S::describe(w, copy);
  return std::string(header.empty() ? std::string_view(S::kHeader) : header) + w.str();
}

/// Key path of the first field where a and b differ, "" when every field is equal.
template <class S>
[[nodiscard]] std::string first_difference(const typename S::Value& a, const typename S::Value& b) {
  auto flat = [](const typename S::Value& x) {
    typename S::Value copy = x;
    Flattener f;
    S::describe(f, copy);
    return std::move(f.fields);
  };
  const auto fa = flat(a);
  const auto fb = flat(b);
  for (std::size_t i = 0; i < fa.size() && i < fb.size(); ++i) {
    if (fa[i].first != fb[i].first || fa[i].second != fb[i].second) return fa[i].first;
  }
  return fa.size() == fb.size() ? std::string() : std::string("(field count)");
}

/// Validates x, proves `text` (x rendered, perhaps with other comments) reads back as x, then
/// writes it atomically.
template <class S>
void save_text(const typename S::Value& x, const std::string& text, const std::filesystem::path& file) {
  validate<S>(x);
  const std::string diff =
      first_difference<S>(parse_text<S>(text, file.string() + " (about to be saved)"), x);
  if (!diff.empty()) {
    throw ConfigError(file.string(), 0, 0, diff,
                      "internal error: the saved text would not read back identically");
  }
  atomic_write(file, text);
}

/// Validates, renders, proves the text reads back identically, then writes atomically.
template <class S>
void save_file(const typename S::Value& x, const std::filesystem::path& file) {
  save_text<S>(x, to_yaml<S>(x), file);
}

/// The Markdown reference of the schema's keys (docs/CONFIG.md): defaults from a value-initialised
/// S::Value, owners from S::kOwners.
template <class S>
[[nodiscard]] std::string reference(const typename S::Value& defaults = typename S::Value{}) {
  typename S::Value copy = defaults;
  Documenter d;
  S::describe(d, copy);
  return reference_table(d.rows, S::kOwners.data(), S::kOwners.size());
}

}  // namespace config
}  // namespace exc::core
