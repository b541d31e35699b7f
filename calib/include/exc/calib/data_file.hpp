// Reading the calibration CSV files: a small tokenizer that keeps line and column, the error type
// every calibration input error is reported with, and the data file's SHA-256 digest.
//
// Errors read FILE:LINE:COL: rule (1-based; COL omitted when the rule concerns a whole line,
// LINE and COL omitted when it concerns the whole file), like the machine file's.
// Offline tools only: everything here allocates and throws; never call it from the 100 Hz loop.
#pragma once

#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "exc/core/machine_config.hpp"

namespace exc::calib {

/// A refused calibration input (data file, plan, option).
class DataError : public std::runtime_error {
 public:
  DataError(std::string file, int line, int column, const std::string& rule);
  [[nodiscard]] const std::string& file() const noexcept { return file_; }
  [[nodiscard]] int line() const noexcept { return line_; }      ///< 1-based, 0 = whole file
  [[nodiscard]] int column() const noexcept { return column_; }  ///< 1-based, 0 = whole line

 private:
  std::string file_;
  int line_;
  int column_;
};

/// One comma-separated field: its text (surrounding blanks removed) and 1-based column.
struct CsvField {
  std::string text;
  int column = 1;
};

/// One data line: blank lines and lines whose first non-blank character is '#' are skipped.
struct CsvRow {
  int line = 0;  ///< 1-based line number in the file
  std::vector<CsvField> fields;
};

/// A whole data file: its rows and the SHA-256 of its bytes (the digest written to provenance).
struct CsvFile {
  std::string label;  ///< the path as given, for error messages
  std::vector<CsvRow> rows;
  std::string sha256_hex;  ///< 64 lowercase hex digits of the file's bytes
  int last_line = 0;       ///< number of lines in the file
};

/// Splits CSV text (no quoting: fields are numbers and identifiers).
[[nodiscard]] CsvFile parse_csv(std::string_view text, const std::string& label);

/// Reads and splits a file. Throws DataError for a missing, unreadable or empty file.
[[nodiscard]] CsvFile read_csv(const std::filesystem::path& file);

/// SHA-256 of bytes as 64 lowercase hex digits (libsodium's crypto_hash_sha256).
[[nodiscard]] std::string sha256_hex(std::string_view bytes);

/// Parses field i of row as a finite real; throws DataError naming the column otherwise.
[[nodiscard]] double field_real(const CsvFile& f, const CsvRow& row, std::size_t i, std::string_view what);

/// Throws DataError unless the first row is exactly `format,<name>,<version>`.
void expect_format(const CsvFile& f, std::string_view name, int version);

/// Today's date in UTC as YYYY-MM-DD (for provenance).
[[nodiscard]] std::string utc_date_today();

/// What a calibration tool changes besides the numbers, in the machine file it writes: the
/// description says which section was calibrated when (`"...; arm calibrated 2026-12-24"`, the
/// phrase "not yet calibrated" and the section's previous such note removed), and a section still
/// carrying the nominal record with no date of its own gets the file's date (the day its nominal
/// numbers were written, not 1970-01-01). Call before provenance.date is overwritten. `section`:
/// "arm calibrated" or "joint model fitted".
void note_calibration(core::MachineConfig& machine, const std::string& section, const std::string& date);

}  // namespace exc::calib
