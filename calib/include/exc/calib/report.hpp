// Reports of the calibration tools: the JSON statistics written next to the machine file, and
// the PNGs drawn by calib/plot_calibration.py (python3-matplotlib; skipped with a note when it
// is missing). Offline: allocates and throws.
#pragma once

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "exc/calib/arm_calibration.hpp"
#include "exc/calib/joint_fit.hpp"

namespace exc::calib {

/// Every statistic of an arm calibration (exc-bench's metric names where it reports the same figure).
[[nodiscard]] nlohmann::json to_json(const ArmCalibrationResult& r, const std::string& data_label,
                                     const std::string& data_sha256_hex);
[[nodiscard]] nlohmann::json to_json(const JointFitResult& r, const std::string& data_label,
                                     const std::string& data_sha256_hex);

/// Writes text atomically (exc::core::atomic_save: a unique temporary beside FILE, renamed over
/// it; a FILE that is a device, FIFO or directory is refused). Throws std::system_error.
void write_file_atomically(const std::filesystem::path& file, const std::string& text);

/// Draws the PNGs of a JSON report (kind "arm" or "joints") into out_dir. Returns a line for the
/// terminal: the files written, or why the plots were skipped (never throws for a missing
/// python3 or matplotlib).
[[nodiscard]] std::string draw_plots(const std::string& kind, const std::filesystem::path& report_json,
                                     const std::filesystem::path& out_dir);

}  // namespace exc::calib
