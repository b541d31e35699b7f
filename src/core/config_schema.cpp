// The config engine's non-template half: number text, the structural pre-scan of a document,
// the visitors' per-field rules, file reading and the atomic write.
#include "exc/core/config_schema.hpp"
#include "exc/core/decimal.hpp"
#include "exc/core/file_input.hpp"
#include "exc/core/file_output.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/parser.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <system_error>

namespace exc::core {

ConfigError::ConfigError(std::string file, int line, int column, std::string key_path, std::string rule)
    : std::runtime_error(file + ":" +
                         (line > 0 ? std::to_string(line) + ":" + std::to_string(column) + ":"
                                   : std::string(" (no position):")) +
                         " " + key_path + ": " + rule),
      file_(std::move(file)),
      line_(line),
      column_(column),
      key_path_(std::move(key_path)),
      rule_(std::move(rule)) {}

namespace config {

// ---- numbers -----------------------------------------------------------------------------------

namespace {

// Parses sign, digits, decimal and exponent forms and YAML's .inf / .nan spellings. Exactly one
// optional sign: "--1" is not a number (std::from_chars alone would take the second sign).
template <class T>
bool parse_float(std::string_view s, T& out) {
  std::string_view body = s;
  bool negative = false;
  if (!body.empty() && (body.front() == '+' || body.front() == '-')) {
    negative = body.front() == '-';
    body.remove_prefix(1);
  }
  if (body == ".inf" || body == ".Inf" || body == ".INF") {
    out = negative ? -std::numeric_limits<T>::infinity() : std::numeric_limits<T>::infinity();
    return true;
  }
  if (s == ".nan" || s == ".NaN" || s == ".NAN") {
    out = std::numeric_limits<T>::quiet_NaN();
    return true;
  }
  // Otherwise the one number grammar of every reader (exc/core/decimal.hpp): no hex, no
  // subnormals, nothing after the number.
  if (!decimal_syntax(s)) return false;
  T v{};
  const auto r = std::from_chars(body.data(), body.data() + body.size(), v, std::chars_format::general);
  if (r.ec != std::errc() || r.ptr != body.data() + body.size()) return false;
  if (v != 0 && std::abs(v) < static_cast<T>(std::numeric_limits<double>::min())) return false;
  out = negative ? -v : v;
  return true;
}

}  // namespace

namespace {

// A number in exponent form ("4e+01", "1.5e-05") rewritten positionally ("40", "0.000015") when
// its decimal exponent lies in [-6, 15]: the same digits, so the same value when read back, but a
// machine file a person reads (and diffs against the shipped one) keeps 40 as 40. Numbers beyond
// that keep the exponent (positional form would only add zeros).
std::string positional(const std::string& s) {
  const std::size_t e = s.find_first_of("eE");
  if (e == std::string::npos) return s;
  int exp = 0;
  const char* eb = s.data() + e + 1;
  if (*eb == '+') ++eb;
  if (std::from_chars(eb, s.data() + s.size(), exp).ec != std::errc()) return s;
  if (exp < -6 || exp > 15) return s;
  std::string sign, digits;
  std::size_t i = 0;
  if (s[0] == '-') sign = "-", i = 1;
  int point = -1;  // digits before the decimal point in the mantissa
  for (; i < e; ++i) {
    if (s[i] == '.') {
      point = static_cast<int>(digits.size());
    } else {
      digits += s[i];
    }
  }
  if (point < 0) point = static_cast<int>(digits.size());
  const int int_digits = point + exp;  // digits before the point in positional form
  std::string out;
  if (int_digits <= 0) {
    out = "0." + std::string(static_cast<std::size_t>(-int_digits), '0') + digits;
  } else if (int_digits >= static_cast<int>(digits.size())) {
    out = digits + std::string(static_cast<std::size_t>(int_digits) - digits.size(), '0');
  } else {
    out = digits.substr(0, static_cast<std::size_t>(int_digits)) + "." +
          digits.substr(static_cast<std::size_t>(int_digits));
  }
  return sign + out;
}

}  // namespace

std::string format_real(double x) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  return positional(std::string(buf, r.ptr));
}

bool parse_real(std::string_view s, const Unit& u, double& out) {
  if (u.scale == 1.0L) return parse_float(s, out);  // no double rounding through long double
  // Scaled units convert in long double: x87 extended (amd64) or quad (arm64) precision makes
  // file -> struct -> file -> struct land on the same double for every struct value.
  long double v = 0;
  if (!parse_float(s, v)) return false;
  out = static_cast<double>(v * u.scale);
  return true;
}

std::string format_scaled(double x, const Unit& u) {
  if (u.scale == 1.0L || !std::isfinite(x)) return format_real(x);
  const long double file_value = static_cast<long double>(x) / u.scale;
  char buf[64];
  for (int digits = 1; digits <= 24; ++digits) {
    std::snprintf(buf, sizeof buf, "%.*Lg", digits, file_value);
    double back = 0;
    if (parse_real(buf, u, back) && back == x) return positional(buf);
  }
  std::snprintf(buf, sizeof buf, "%.24Lg", file_value);
  return buf;
}

bool parse_integer(std::string_view s, bool allow_hex, long long& out, std::string& why) {
  std::string_view body = s;
  bool negative = false;
  if (!body.empty() && (body.front() == '+' || body.front() == '-')) {
    negative = body.front() == '-';
    body.remove_prefix(1);
  }
  int base = 10;
  if (body.size() > 2 && body[0] == '0' && (body[1] == 'x' || body[1] == 'X')) {
    if (!allow_hex) {
      why = "hexadecimal is not allowed here";
      return false;
    }
    base = 16;
    body.remove_prefix(2);
  } else if (body.size() > 1 && body[0] == '0') {
    why = "a leading zero is not allowed (YAML 1.1 reads 010 as octal 8)";
    return false;
  }
  // After the one sign (and 0x) only digits: "--1", "+-1", "1.5", "1e3" are refused here.
  if (body.empty() || !std::isxdigit(static_cast<unsigned char>(body.front()))) return false;
  unsigned long long mag = 0;
  const auto r = std::from_chars(body.data(), body.data() + body.size(), mag, base);
  if (r.ec == std::errc::result_out_of_range) {
    why = "out of the 64-bit integer range";
    return false;
  }
  if (r.ec != std::errc() || r.ptr != body.data() + body.size()) return false;
  constexpr auto kMax = static_cast<unsigned long long>(std::numeric_limits<long long>::max());
  if (mag > kMax + (negative ? 1ULL : 0ULL)) {
    why = "out of the 64-bit integer range";
    return false;
  }
  out = negative ? static_cast<long long>(0ULL - mag) : static_cast<long long>(mag);
  return true;
}

std::string format_hex(unsigned v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%02X", v);
  return buf;
}

std::string quote(std::string_view s) {
  std::string q = "\"";
  for (const char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    switch (ch) {
      case '"':
        q += "\\\"";
        break;
      case '\\':
        q += "\\\\";
        break;
      case '\n':
        q += "\\n";
        break;
      case '\t':
        q += "\\t";
        break;
      case '\r':
        q += "\\r";
        break;
      default:
        if (c < 0x20 || c == 0x7F) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\x%02X", static_cast<unsigned>(c));
          q += buf;
        } else {
          q += ch;
        }
    }
  }
  return q + "\"";
}

namespace {
bool in_range(double v, const Range& r) {
  if (r.lo_open ? !(v > r.lo) : !(v >= r.lo)) return false;
  if (r.hi_open ? !(v < r.hi) : !(v <= r.hi)) return false;
  return true;
}
}  // namespace

std::string range_text(const Range& r, bool with_unit) {
  const std::string unit = with_unit && *r.unit.name ? std::string(" ") + r.unit.name : "";
  if (std::isinf(r.lo) && std::isinf(r.hi)) return "any finite number";
  if (std::isinf(r.lo)) return std::string(r.hi_open ? "< " : "<= ") + format_real(r.hi) + unit;
  if (std::isinf(r.hi)) return std::string(r.lo_open ? "> " : ">= ") + format_real(r.lo) + unit;
  return std::string("in ") + (r.lo_open ? "(" : "[") + format_real(r.lo) + ", " + format_real(r.hi) +
         (r.hi_open ? ")" : "]") + unit;
}

std::string range_rule(const Range& r, const std::string& got) {
  const std::string t = range_text(r);
  return (t == "any finite number" ? "must be a finite number" : "must be " + t) + " (got " + got + ")";
}

const char* text_rule_violation(const std::string& s, TextRule rule) {
  if (rule == TextRule::kNonEmpty && s.empty()) return "must not be empty";
  if (rule == TextRule::kDate) {
    auto digits = [&](std::size_t from, std::size_t n) {
      for (std::size_t i = from; i < from + n; ++i) {
        if (i >= s.size() || !std::isdigit(static_cast<unsigned char>(s[i]))) return false;
      }
      return true;
    };
    const bool shape = s.size() >= 10 && digits(0, 4) && s[4] == '-' && digits(5, 2) && s[7] == '-' &&
                       digits(8, 2) && (s.size() == 10 || s[10] == 'T' || s[10] == ' ');
    if (!shape) return "must be an ISO 8601 date, YYYY-MM-DD[Thh:mm:ss...]";
    const int month = (s[5] - '0') * 10 + (s[6] - '0');
    const int day = (s[8] - '0') * 10 + (s[9] - '0');
    if (month < 1 || month > 12 || day < 1 || day > 31)
      return "must be an ISO 8601 date with a valid month and day";
  }
  return nullptr;
}

std::string join(const std::string& parent, std::string_view key) {
  return parent.empty() ? std::string(key) : parent + "." + std::string(key);
}

std::string describe_node(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Null:
      return "an empty value";
    case YAML::NodeType::Sequence:
      return "a sequence";
    case YAML::NodeType::Map:
      return "a mapping";
    case YAML::NodeType::Scalar: {
      std::string s = n.Scalar();
      if (s.size() > 40) s = s.substr(0, 40) + "...";
      return (n.Tag() == "!" ? "the quoted string " : "") + quote(s);
    }
    default:
      return "an undefined value";
  }
}

Pos pos_of(const YAML::Mark& m) {
  if (m.is_null() || m.line < 0 || m.column < 0) return {};
  return {m.line + 1, m.column + 1};
}

Pos pos_of(const YAML::Node& n) {
  return n.IsDefined() ? pos_of(n.Mark()) : Pos{};
}

void Reporter::fail(Pos p, const std::string& path, const std::string& rule) const {
  throw ConfigError(file_, p.line, p.column, path, rule);
}
void Reporter::fail(const std::string& path, const std::string& rule) const {
  fail(where(path), path, rule);
}
Pos Reporter::where(const std::string& path) const {
  // The key itself, else its nearest recorded ancestor (a list element, an absent optional key).
  std::string p = path;
  while (!p.empty()) {
    const auto it = positions_.find(p);
    if (it != positions_.end()) return it->second;
    const std::size_t cut = p.find_last_of(".[");
    if (cut == std::string::npos) break;
    p.resize(cut);
  }
  return {};
}

// ---- documents ---------------------------------------------------------------------------------

namespace {

// Walks the parser's events before any tree exists: counts documents, notes anchors, aliases,
// explicit tags and nesting beyond the schema. Linear in the text and it never expands an alias,
// so an alias bomb or a deeply nested file costs one scan. The first rule broken (in document
// order) is raised once the scan has finished, so that a syntax error, which makes everything
// after it meaningless, is reported in preference.
class Prescan : public YAML::EventHandler {
 public:
  Prescan(int max_depth, const char* kind) : max_depth_(max_depth), kind_(kind) {}

  void OnDocumentStart(const YAML::Mark& mark) override {
    // A second document is reported at its first node (or at its start when it has none).
    if (++documents_ > 1) second_start_ = mark;
  }
  void OnDocumentEnd() override {
    if (documents_ > 1) note(second_start_, "more than one YAML document");
  }
  void OnNull(const YAML::Mark& mark, YAML::anchor_t anchor) override {
    node(mark, "", anchor);
    if (depth_ == 0 && documents_ == 1) null_root_ = true;
  }
  void OnAlias(const YAML::Mark& mark, YAML::anchor_t) override { anchor_found(mark); }
  void OnScalar(const YAML::Mark& mark, const std::string& tag, YAML::anchor_t anchor,
                const std::string&) override {
    node(mark, tag, anchor);
  }
  void OnSequenceStart(const YAML::Mark& mark, const std::string& tag, YAML::anchor_t anchor,
                       YAML::EmitterStyle::value) override {
    node(mark, tag, anchor);
    enter(mark);
  }
  void OnSequenceEnd() override { --depth_; }
  void OnMapStart(const YAML::Mark& mark, const std::string& tag, YAML::anchor_t anchor,
                  YAML::EmitterStyle::value) override {
    node(mark, tag, anchor);
    enter(mark);
  }
  void OnMapEnd() override { --depth_; }
  void OnAnchor(const YAML::Mark& mark, const std::string&) override { anchor_found(mark); }

  [[nodiscard]] int documents() const { return documents_; }
  [[nodiscard]] bool null_root() const { return null_root_; }
  /// Raises the first rule broken, if any.
  void raise(const Reporter& rep) const {
    if (broken_) rep.fail(first_pos_, "(document)", first_rule_);
  }

 private:
  void note(const YAML::Mark& mark, const std::string& rule) {
    if (broken_) return;
    broken_ = true;
    first_pos_ = pos_of(mark);
    first_rule_ = rule;
  }
  void node(const YAML::Mark& mark, const std::string& tag, YAML::anchor_t anchor) {
    if (documents_ > 1) note(mark, "more than one YAML document");
    if (anchor != YAML::NullAnchor) anchor_found(mark);
    // "?" is a plain scalar / untagged collection, "!" a quoted scalar; anything else was written.
    if (!tag.empty() && tag != "?" && tag != "!") note(mark, "YAML tags (" + tag + ") are not allowed");
  }
  void enter(const YAML::Mark& mark) {
    if (++depth_ > max_depth_ && depth_ == max_depth_ + 1) {
      note(mark, "nested " + std::to_string(depth_) + " levels deep; the schema never nests more than " +
                     std::to_string(max_depth_));
    }
  }
  void anchor_found(const YAML::Mark& mark) {
    note(mark, std::string("anchors and aliases (&, *) are not allowed in a ") + kind_);
  }

  int max_depth_;
  const char* kind_;
  int documents_ = 0;
  int depth_ = 0;
  bool null_root_ = false;
  YAML::Mark second_start_;
  bool broken_ = false;
  Pos first_pos_;
  std::string first_rule_;
};

}  // namespace

YAML::Node load_document(std::string_view text, const Reporter& rep, int max_depth, const char* kind) {
  Prescan scan(max_depth, kind);
  YAML::Node root;
  try {
    {
      std::istringstream in{std::string(text)};
      YAML::Parser parser(in);
      // Two documents are enough to know the file has more than one (refused); and yaml-cpp 0.7
      // can return true forever without consuming input (",&\x18" hung excavatord --config:
      // found by fuzz_daemon_yaml), so the loop is bounded rather than run until false.
      for (int i = 0; i < 2 && parser.HandleNextDocument(scan); ++i) {
      }
    }
    scan.raise(rep);
    if (scan.documents() == 0 || scan.null_root())
      rep.fail(Pos{}, "(document)",
               std::string("file is empty (expected a mapping of ") + kind + " settings)");
    root = YAML::Load(std::string(text));
  } catch (const YAML::DeepRecursion& e) {
    rep.fail(pos_of(e.mark), "(document)",
             "nested deeper than the YAML parser allows (" + std::to_string(e.depth()) + " levels)");
  } catch (const YAML::Exception& e) {
    rep.fail(pos_of(e.mark), "(syntax)", "not valid YAML: " + e.msg);
  }
  if (!root.IsMap())
    rep.fail(pos_of(root), "(document)", "expected a mapping at the top level, got " + describe_node(root));
  return root;
}

namespace {
constexpr std::uintmax_t kMaxFileBytes = 1U << 20;
}

std::string read_file(const std::filesystem::path& file, const char* kind) {
  // One way to open outside input (file_input.hpp): without blocking (a FIFO named as a machine
  // file hung start-up), checked on the descriptor, bounded while it is read.
  try {
    return read_input_file(file.string(), kMaxFileBytes, kind);
  } catch (const FileInputError& e) {
    throw ConfigError(file.string(), 0, 0, "(file)", e.rule());
  }
}

// ---- atomic write ------------------------------------------------------------------------------

void atomic_write(const std::filesystem::path& file, const std::string& text) {
  // The one atomic save (file_output.hpp): unique temporary, fsync, non-regular targets refused,
  // a symbolic link written through, the previous file kept as FILE.bak.
  atomic_save(file, text, SaveOptions{.keep_backup = true});
}

// ---- Reader ----------------------------------------------------------------------------------

namespace {
std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}
}  // namespace

// ---- Reader (continued) ------------------------------------------------------------------------

Reader::Reader(Reporter& rep, const YAML::Node& root) : rep_(rep) {
  push("", root);
}

void Reader::push(const std::string& path, const YAML::Node& map) {
  Frame f{path, map, {}, {}};
  for (auto it = map.begin(); it != map.end(); ++it) {
    const YAML::Node k = it->first;
    if (!k.IsScalar() || k.Tag() == "!")
      rep_.fail(pos_of(k), join(path, "?"), "a key must be a plain string, got " + describe_node(k));
    // yaml-cpp keeps both entries of a doubled key but finds only the first: refuse the second.
    for (const Entry& e : f.entries) {
      if (e.key == k.Scalar()) {
        const Pos first = pos_of(e.key_node);
        rep_.fail(pos_of(k), join(path, k.Scalar()),
                  "duplicate key (first at line " + std::to_string(first.line) + ")");
      }
    }
    f.entries.push_back({k.Scalar(), k, it->second, false});
  }
  rep_.record(path, pos_of(map));
  frames_.push_back(std::move(f));
}

void Reader::pop() {
  const Frame& f = top();
  for (const Entry& e : f.entries) {
    if (e.used) continue;
    std::string expected;
    for (const std::string& k : f.expected) expected += (expected.empty() ? "" : ", ") + k;
    rep_.fail(pos_of(e.key_node), join(f.path, e.key), "unknown key (expected one of: " + expected + ")");
  }
  frames_.pop_back();
}

YAML::Node Reader::take(const char* key, Need need) {
  Frame& f = top();
  f.expected.emplace_back(key);
  for (Entry& e : f.entries) {
    if (e.key == key) {
      e.used = true;
      rep_.record(join(f.path, key), pos_of(e.value));
      return e.value;
    }
  }
  if (need == kOptional) return YAML::Node(YAML::NodeType::Undefined);
  // A typo shows up as a missing key first: point at the unused key that looks like it.
  const std::string want = key;
  for (const Entry& e : f.entries) {
    if (!e.used && edit_distance(e.key, want) <= 2) {
      rep_.fail(pos_of(e.key_node), join(f.path, key),
                "required key missing (is the unknown key '" + e.key + "' a typo of it?)");
    }
  }
  rep_.fail(pos_of(f.node), join(f.path, key), "required key missing");
}

double Reader::number(const YAML::Node& n, const std::string& path, const Range& r) {
  double v = 0;
  if (!n.IsScalar() || n.Tag() == "!" || !parse_real(n.Scalar(), r.unit, v))
    rep_.fail(pos_of(n), path, "expected a number, got " + describe_node(n));
  if (!std::isfinite(v)) rep_.fail(pos_of(n), path, "must be a finite number (got " + n.Scalar() + ")");
  // The range is in the file's unit: check the file's number, not the converted one.
  bool inside = in_range(v, r);
  if (r.unit.scale != 1.0L) {
    long double file_value = 0;
    (void)parse_float(n.Scalar(), file_value);
    inside = (r.lo_open ? file_value > r.lo : file_value >= r.lo) &&
             (r.hi_open ? file_value < r.hi : file_value <= r.hi);
  }
  if (!inside) rep_.fail(pos_of(n), path, range_rule(r, n.Scalar()));
  return v;
}

long long Reader::whole_number(const YAML::Node& n, const std::string& path, bool allow_hex) {
  long long v = 0;
  std::string why;
  if (!n.IsScalar() || n.Tag() == "!" || !parse_integer(n.Scalar(), allow_hex, v, why)) {
    rep_.fail(pos_of(n), path,
              "expected an integer, got " + describe_node(n) + (why.empty() ? "" : ": " + why));
  }
  return v;
}

void Reader::real(const char* key, double& x, const Range& r, const char*, Need need) {
  const YAML::Node n = take(key, need);
  if (n.IsDefined()) x = number(n, join(top().path, key), r);
}

void Reader::address(const char* key, std::uint8_t& x, const char*, Need need) {
  const std::string path = join(top().path, key);
  const YAML::Node n = take(key, need);
  if (!n.IsDefined()) return;
  const long long v = whole_number(n, path, true);
  // 254 is J1939's null address and 255 the global address: neither names one device.
  if (v < 0 || v > 253)
    rep_.fail(pos_of(n), path, "must be a J1939 source address in [0, 253] (got " + n.Scalar() + ")");
  x = static_cast<std::uint8_t>(v);
}

void Reader::sign(const char* key, int& x, const char*, Need need) {
  const std::string path = join(top().path, key);
  const YAML::Node n = take(key, need);
  if (!n.IsDefined()) return;
  const long long v = whole_number(n, path, false);
  if (v != 1 && v != -1) rep_.fail(pos_of(n), path, "must be +1 or -1 (got " + n.Scalar() + ")");
  x = static_cast<int>(v);
}

void Reader::text(const char* key, std::string& x, TextRule rule, const char*, Need need) {
  const std::string path = join(top().path, key);
  const YAML::Node n = take(key, need);
  if (!n.IsDefined()) return;
  if (!n.IsScalar()) rep_.fail(pos_of(n), path, "expected a string, got " + describe_node(n));
  if (const char* broken = text_rule_violation(n.Scalar(), rule)) rep_.fail(pos_of(n), path, broken);
  x = n.Scalar();
}

void Reader::poly(const char* key, Polynomial& p, const char*, Need need) {
  const std::string path = join(top().path, key);
  const YAML::Node n = take(key, need);
  if (!n.IsDefined()) return;
  if (!n.IsSequence()) rep_.fail(pos_of(n), path, "expected a list of coefficients, got " + describe_node(n));
  constexpr std::size_t kMax = Polynomial::kMaxDegree + 1;
  if (n.size() < 1 || n.size() > kMax) {
    rep_.fail(
        pos_of(n), path,
        "must list 1 to " + std::to_string(kMax) + " coefficients (got " + std::to_string(n.size()) + ")");
  }
  Polynomial out;
  for (std::size_t i = 0; i < n.size(); ++i)
    out.c[i] = number(n[i], path + "[" + std::to_string(i) + "]", Range{});
  out.degree = static_cast<int>(n.size()) - 1;
  p = out;
}

// ---- Writer ------------------------------------------------------------------------------------

std::string Writer::with_unit(const char* doc, const Unit& u) {
  std::string d = doc ? doc : "";
  if (*u.name && !d.empty()) d += std::string(" [") + u.name + "]";
  return d;
}

void Writer::line(const std::string& text, const std::string& doc) {
  out_ += std::string(2 * static_cast<std::size_t>(depth_), ' ') + text;
  if (!doc.empty()) out_ += "  # " + doc;
  out_ += '\n';
}

void Writer::real(const char* key, const double& x, const Range& r, const char* doc, Need) {
  // A scaled key already names its unit (alpha_deg); plain ones get it in the comment.
  line(std::string(key) + ": " + format_scaled(x, r.unit), r.unit.scale == 1.0L ? with_unit(doc, r.unit)
                                                           : doc                ? doc
                                                                                : "");
}
void Writer::address(const char* key, const std::uint8_t& x, const char* doc, Need) {
  line(std::string(key) + ": " + format_hex(x), doc ? doc : "");
}
void Writer::sign(const char* key, const int& x, const char* doc, Need) {
  line(std::string(key) + ": " + (x < 0 ? "-1" : "+1"), doc ? doc : "");
}
void Writer::text(const char* key, const std::string& x, TextRule rule, const char* doc, Need need) {
  // An empty optional text whose rule refuses "" is written as absent (which keeps the default on
  // load): `key: ""` would not read back (fuzz_daemon_yaml: a daemon config without machine).
  if (x.empty() && rule == TextRule::kNonEmpty && need == Need::kOptional) return;
  line(std::string(key) + ": " + quote(x), doc ? doc : "");
}
void Writer::poly(const char* key, const Polynomial& p, const char* doc, Need) {
  std::string s = std::string(key) + ": [";
  for (int i = 0; i <= p.degree; ++i) s += (i ? ", " : "") + format_real(p.c[static_cast<std::size_t>(i)]);
  line(s + "]", doc ? doc : "");
}

// ---- Checker -----------------------------------------------------------------------------------

std::string Checker::at(const char* key) const {
  std::string p;
  for (const char* k : path_) p = join(p, k);
  return join(p, key);
}

void Checker::element(const std::string& path, double x, const Range& r) {
  if (!std::isfinite(x)) rep_.fail(path, "must be a finite number (got " + format_real(x) + ")");
  // Bounds converted like file values are, so a value loaded from a valid file stays valid.
  double lo = r.lo;
  double hi = r.hi;
  if (r.unit.scale != 1.0L) {
    lo = std::isinf(lo) ? lo : static_cast<double>(static_cast<long double>(lo) * r.unit.scale);
    hi = std::isinf(hi) ? hi : static_cast<double>(static_cast<long double>(hi) * r.unit.scale);
  }
  const Range in_struct{lo, hi, r.lo_open, r.hi_open, r.unit};
  if (!in_range(x, in_struct)) rep_.fail(path, range_rule(r, format_scaled(x, r.unit)));
}

void Checker::real(const char* key, const double& x, const Range& r, const char*, Need) {
  element(at(key), x, r);
}
void Checker::address(const char* key, const std::uint8_t& x, const char*, Need) {
  if (x > 253)
    rep_.fail(at(key), "must be a J1939 source address in [0, 253] (got " + std::to_string(x) + ")");
}
void Checker::sign(const char* key, const int& x, const char*, Need) {
  if (x != 1 && x != -1) rep_.fail(at(key), "must be +1 or -1 (got " + std::to_string(x) + ")");
}
void Checker::text(const char* key, const std::string& x, TextRule rule, const char*, Need) {
  if (const char* broken = text_rule_violation(x, rule)) rep_.fail(at(key), broken);
}
void Checker::poly(const char* key, const Polynomial& p, const char*, Need) {
  if (p.degree < 0 || p.degree > Polynomial::kMaxDegree) {
    rep_.fail(at(key), "degree must be in [0, " + std::to_string(Polynomial::kMaxDegree) + "] (got " +
                           std::to_string(p.degree) + ")");
  }
  for (int i = 0; i <= p.degree; ++i) {
    if (!std::isfinite(p.c[static_cast<std::size_t>(i)]))
      rep_.fail(at(key) + "[" + std::to_string(i) + "]", "must be a finite number");
  }
}

// ---- Flattener ---------------------------------------------------------------------------------

void Flattener::add(const char* key, Value v) {
  std::string p;
  for (const char* k : path_) p = join(p, k);
  fields.emplace_back(join(p, key), std::move(v));
}

void Flattener::poly(const char* key, const Polynomial& p, const char*, Need) {
  std::vector<double> v;
  for (int i = 0; i <= std::clamp(p.degree, 0, Polynomial::kMaxDegree); ++i)
    v.push_back(p.c[static_cast<std::size_t>(i)]);
  add(key, static_cast<long long>(p.degree));
  add(key, std::move(v));
}

// ---- Documenter --------------------------------------------------------------------------------

Documenter::Row Documenter::row(std::string type, std::string unit, std::string range, std::string value) {
  Row r;
  r.type = std::move(type);
  r.unit = std::move(unit);
  r.range = std::move(range);
  r.value = std::move(value);
  return r;
}

Documenter::Row Documenter::section_row() {
  Row r;
  r.section = true;
  r.type = "section";
  return r;
}

void Documenter::add(const char* key, const char* doc, Need need, Row row) {
  std::string p;
  for (const char* k : path_) p = join(p, k);
  row.path = join(p, key);
  row.doc = doc ? doc : "";
  const bool in_optional = std::find(optional_.begin(), optional_.end(), true) != optional_.end();
  if (need == kOptional) {
    row.need = "optional";
  } else if (in_optional) {
    row.need = "with its section";  // absent with an optional section: keeps the default too
  } else {
    row.need = "required";
  }
  if (row.section || row.need == "required") row.value.clear();
  rows.push_back(std::move(row));
}

void Documenter::text(const char* key, const std::string& x, TextRule rule, const char* doc, Need need) {
  const char* range = rule == TextRule::kNonEmpty ? "not empty"
                      : rule == TextRule::kDate   ? "ISO 8601 date, YYYY-MM-DD[Thh:mm:ss...]"
                                                  : "any";
  // An empty optional text is written as absent (Writer::text): its default is "none".
  add(key, doc, need,
      row("string", "", range, x.empty() && rule == TextRule::kNonEmpty ? std::string("(none)") : quote(x)));
}

void Documenter::poly(const char* key, const Polynomial& p, const char* doc, Need need) {
  std::string v = "[";
  for (int i = 0; i <= p.degree; ++i) v += (i ? ", " : "") + format_real(p.c[static_cast<std::size_t>(i)]);
  add(key, doc, need,
      row("polynomial", "",
          "1 to " + std::to_string(Polynomial::kMaxDegree + 1) + " coefficients, ascending powers", v + "]"));
}

std::string owner_of(const std::string& path, const Owner* owners, std::size_t n) {
  auto split = [](const std::string& s) {
    std::vector<std::string> out;
    std::size_t at = 0;
    while (!s.empty() && at <= s.size()) {
      const std::size_t dot = s.find('.', at);
      out.push_back(s.substr(at, dot == std::string::npos ? std::string::npos : dot - at));
      if (dot == std::string::npos) break;
      at = dot + 1;
    }
    return out;
  };
  const std::vector<std::string> keys = split(path);
  std::string best;
  std::size_t best_len = 0;
  bool found = false;
  for (std::size_t i = 0; i < n; ++i) {
    const std::vector<std::string> pat = split(owners[i].pattern);
    if (pat.size() > keys.size() || (found && pat.size() < best_len)) continue;
    bool match = true;
    for (std::size_t k = 0; k < pat.size() && match; ++k) match = pat[k] == "*" || pat[k] == keys[k];
    if (match) {
      best = owners[i].who;
      best_len = pat.size();
      found = true;
    }
  }
  return best;
}

namespace {
// A Markdown table cell: '|' would end it, a newline would end the row.
std::string cell(const std::string& s) {
  std::string out;
  for (const char c : s) {
    if (c == '|') {
      out += "\\|";
    } else if (c == '\n') {
      out += ' ';
    } else {
      out += c;
    }
  }
  return out;
}
}  // namespace

std::string reference_table(const std::vector<Documenter::Row>& rows, const Owner* owners, std::size_t n) {
  std::size_t keys = 0;
  std::size_t optional = 0;
  std::size_t with_section = 0;
  for (const Documenter::Row& r : rows) {
    if (r.section) continue;
    ++keys;
    optional += r.need == "optional" ? 1 : 0;
    with_section += r.need == "with its section" ? 1 : 0;
  }
  std::string md = std::to_string(keys) + " keys: " + std::to_string(keys - optional - with_section) +
                   " required, " + std::to_string(optional) + " optional, " + std::to_string(with_section) +
                   " required only when their optional section is present.\n\n";
  md += "| Key | Type | Unit | Allowed | Need | Default | Set by | Meaning |\n";
  md += "|---|---|---|---|---|---|---|---|\n";
  for (const Documenter::Row& r : rows) {
    const std::string who = owner_of(r.path, owners, n);
    if (r.section) {
      md += "| **`" + r.path + "`** | section | | | " + r.need + " | | " + cell(who) + " | " + cell(r.doc) +
            " |\n";
      continue;
    }
    md += "| `" + r.path + "` | " + cell(r.type) + " | " + cell(r.unit) + " | " + cell(r.range) + " | " +
          r.need + " | " + (r.value.empty() ? std::string() : "`" + cell(r.value) + "`") + " | " + cell(who) +
          " | " + cell(r.doc) + " |\n";
  }
  return md;
}

}  // namespace config
}  // namespace exc::core
