// exc-teleop's status view: an 80x24 text frame (fits the smallest terminal an operator station
// has) and the ANSI output that redraws only the rows that changed, so the view never flickers
// (no clear-screen after the first frame, the cursor hidden while drawing).
//
// Rows: 0 station (client, session, link health and age, commands sent), 1 daemon (mode, enabled,
// bucket lock, PLC, who holds control), 2-3 joints, tip, bucket angle, duty, 4 operator input
// (mode, pattern, deadman, speed, axes), 5 task (kind, seq, state, progress, message), 6 fault
// (code and reason), 7-20 a side view of the arm in S0 (boom, stick, bucket, the tip's trail, the
// soil surface where the simulator reports it; its first row names the input), 21 the newest
// message or the open command line, 22-23 the keys. ASCII only: one byte is one column.
//
// Not thread-safe; not real-time code.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "command_stream.hpp"
#include "station.hpp"
#include "status_model.hpp"

namespace exc::teleop {

inline constexpr int kScreenCols = 80;
inline constexpr int kScreenRows = 24;

/// Everything one frame shows.
struct FrameInput {
  const StatusModel& model;
  const Station& station;
  const CommandStream& stream;
  std::string client_id;
  std::string input_name;  ///< "keyboard", the joystick's name, "script FILE"
  std::int64_t now_ns = 0;
};

/// One frame: exactly kScreenRows rows of exactly kScreenCols characters.
[[nodiscard]] std::vector<std::string> render_frame(const FrameInput& in);

/// The side view alone, rows x cols characters: the arm from EXC_STATE (boom foot at S0's origin,
/// elbow, stick end, tip), the tip's trail, the soil surface. World window x in [-2, 11] m,
/// z in [-5, 7] m (a character is about twice as tall as wide, and the rows are few: the view is
/// compressed vertically; the scale is printed in its corner).
[[nodiscard]] std::vector<std::string> render_side_view(const StatusModel& model, int rows, int cols);

/// The elbow (boom/stick pin) in S0 from the stick end and the joint angles alone (Eq. (2) solved
/// for the boom length): EXC_STATE does not carry it. False if the arm is stretched or folded
/// (|sin theta_2| too small to solve).
bool elbow_from_state(double theta1, double theta2, double stick_end_x, double stick_end_z, double& x,
                      double& z);

/// Turns frames into terminal output: the first update clears the screen and draws every row;
/// later ones rewrite only the rows that changed (cursor positioned with CSI row;1H).
class TerminalScreen {
 public:
  [[nodiscard]] std::string update(const std::vector<std::string>& frame);
  /// Shows the cursor again and moves it below the frame.
  [[nodiscard]] std::string leave() const;

 private:
  std::vector<std::string> shown_;
};

}  // namespace exc::teleop
