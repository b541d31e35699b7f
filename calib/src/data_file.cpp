#include "exc/calib/data_file.hpp"

#include "exc/core/decimal.hpp"
#include "exc/core/file_input.hpp"

#include <sodium.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <ctime>
#include <fstream>
#include <sstream>

namespace exc::calib {
namespace {

std::string position(const std::string& file, int line, int column) {
  std::string s = file;
  if (line > 0) s += ":" + std::to_string(line);
  if (line > 0 && column > 0) s += ":" + std::to_string(column);
  return s;
}

}  // namespace

DataError::DataError(std::string file, int line, int column, const std::string& rule)
    : std::runtime_error(position(file, line, column) + ": " + rule),
      file_(std::move(file)),
      line_(line),
      column_(column) {}

CsvFile parse_csv(std::string_view text, const std::string& label) {
  CsvFile f;
  f.label = label;
  f.sha256_hex = sha256_hex(text);
  int line_no = 0;
  std::size_t pos = 0;
  while (pos < text.size()) {
    const std::size_t eol = text.find('\n', pos);
    std::string_view line =
        text.substr(pos, eol == std::string_view::npos ? std::string_view::npos : eol - pos);
    pos = eol == std::string_view::npos ? text.size() : eol + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    const std::size_t first = line.find_first_not_of(" \t");
    if (first == std::string_view::npos || line[first] == '#') continue;
    CsvRow row;
    row.line = line_no;
    std::size_t start = 0;
    while (true) {
      const std::size_t comma = line.find(',', start);
      const std::string_view raw =
          line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start);
      const std::size_t b = raw.find_first_not_of(" \t");
      const std::size_t e = raw.find_last_not_of(" \t");
      CsvField fld;
      fld.column = static_cast<int>(start + (b == std::string_view::npos ? 0 : b)) + 1;
      if (b != std::string_view::npos) fld.text = std::string(raw.substr(b, e - b + 1));
      row.fields.push_back(std::move(fld));
      if (comma == std::string_view::npos) break;
      start = comma + 1;
    }
    f.rows.push_back(std::move(row));
  }
  f.last_line = line_no;
  return f;
}

CsvFile read_csv(const std::filesystem::path& file) {
  const std::string label = file.string();
  // Opened without blocking (a FIFO), checked on the descriptor, bounded (file_input.hpp): 64 MiB
  // is far beyond any calibration run (a 100 Hz sweep of every joint is a few MB).
  std::string text;
  try {
    text = core::read_input_file(label, std::uint64_t{64} << 20, "calibration data file");
  } catch (const core::FileInputError& e) {
    throw DataError(label, 0, 0, e.rule());
  }
  // Excel's "CSV UTF-8" byte-order mark is skipped; the hash stays that of the file as it is.
  CsvFile f = parse_csv(core::without_utf8_bom(text), label);
  f.sha256_hex = sha256_hex(text);
  if (f.rows.empty()) throw DataError(label, 1, 0, "empty data file (no data lines)");
  return f;
}

std::string sha256_hex(std::string_view bytes) {
  if (sodium_init() < 0) throw std::runtime_error("libsodium could not be initialised");
  unsigned char out[crypto_hash_sha256_BYTES];
  crypto_hash_sha256(out, reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size());
  static constexpr char kHex[] = "0123456789abcdef";
  std::string hex;
  for (unsigned char c : out) {
    hex += kHex[c >> 4];
    hex += kHex[c & 0xF];
  }
  return hex;
}

double field_real(const CsvFile& f, const CsvRow& row, std::size_t i, std::string_view what) {
  if (i >= row.fields.size()) {
    throw DataError(
        f.label, row.line, 0,
        std::string(what) + ": missing (line has only " + std::to_string(row.fields.size()) + " fields)");
  }
  const CsvField& fld = row.fields[i];
  double v = 0.0;
  // The one number grammar (exc/core/decimal.hpp), as exc-teleop and the YAML files read.
  switch (core::parse_decimal(fld.text, v)) {
    case core::DecimalStatus::kOk:
      return v;
    case core::DecimalStatus::kNotFinite:
      throw DataError(f.label, row.line, fld.column,
                      std::string(what) + ": must be finite (is " + fld.text + ")");
    case core::DecimalStatus::kTooSmall:
      throw DataError(
          f.label, row.line, fld.column,
          std::string(what) + ": '" + fld.text + "' is " + core::describe(core::DecimalStatus::kTooSmall));
    case core::DecimalStatus::kNotANumber:
      break;
  }
  throw DataError(f.label, row.line, fld.column, std::string(what) + ": '" + fld.text + "' is not a number");
}

void expect_format(const CsvFile& f, std::string_view name, int version) {
  const std::string want = "format," + std::string(name) + "," + std::to_string(version);
  if (f.rows.empty()) throw DataError(f.label, 1, 0, "empty data file: expected the header '" + want + "'");
  const CsvRow& r = f.rows.front();
  const bool ok = r.fields.size() == 3 && r.fields[0].text == "format" && r.fields[1].text == name &&
                  r.fields[2].text == std::to_string(version);
  if (!ok) {
    throw DataError(f.label, r.line, 1, "wrong header: expected '" + want + "' as the first data line");
  }
}

std::string utc_date_today() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[16];
  std::strftime(buf, sizeof buf, "%Y-%m-%d", &tm);
  return buf;
}

void note_calibration(core::MachineConfig& m, const std::string& section, const std::string& date) {
  constexpr const char* kNoDate = "1970-01-01";  // SectionProvenance's default: "never dated"
  for (core::SectionProvenance* p : {&m.provenance.arm, &m.provenance.joint_model})
    if (p->source == "nominal" && p->date == kNoDate) p->date = m.provenance.date;
  std::string d = m.description;
  auto erase_all = [&d](const std::string& what) {
    for (std::size_t at = d.find(what); at != std::string::npos; at = d.find(what)) {
      std::size_t from = at, to = at + what.size();
      // With the separator before it (", " or "; "), or else the one after it.
      if (from >= 2 && (d.compare(from - 2, 2, ", ") == 0 || d.compare(from - 2, 2, "; ") == 0))
        from -= 2;
      else if (to + 2 <= d.size() && (d.compare(to, 2, ", ") == 0 || d.compare(to, 2, "; ") == 0))
        to += 2;
      d.erase(from, to - from);
    }
  };
  erase_all("not yet calibrated");
  // This section's previous note (same words followed by a date).
  for (std::size_t at = d.find(section + " "); at != std::string::npos; at = d.find(section + " ", at + 1)) {
    const std::size_t dt = at + section.size() + 1;
    if (dt + 10 <= d.size() && d[dt + 4] == '-' && d[dt + 7] == '-') {
      erase_all(d.substr(at, dt + 10 - at));
      break;
    }
  }
  while (!d.empty() && (d.back() == ' ' || d.back() == ',' || d.back() == ';' || d.back() == ':'))
    d.pop_back();
  m.description = (d.empty() ? std::string() : d + "; ") + section + " " + date;
}

}  // namespace exc::calib
