// MachineLink over LCM: the running excavatord (exc/calib/machine_link.hpp). Subscribes
// EXC_STATE, EXC_TASK_STATUS and EXC_SIM_TRUTH; sends EXC_TELEOP and EXC_TASK signed with this
// client's key exactly as exc-teleop does (exc::lcm::DaemonSession for the session id, the
// echoed daemon time and seq; exc::lcm::sign for the MAC), so the daemon's command gate treats a
// calibration tool like any operator station: it takes control with an enable, and any stop from
// anyone ends its motion.
//
// Threading: the transport's handlers may run on another thread (an in-process daemon's receiver
// thread pumping a shared memq:// transport) or on the caller's inside advance() (pump = true,
// the normal case: the tool owns its transport). Messages are queued under a mutex either way;
// advance() hands them over. Offline code, not for a real-time loop.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>

#include "exc/calib/machine_link.hpp"
#include "exc/lcm/auth.hpp"
#include "exc/lcm/transport.hpp"
#include "exc/task_status_t.hpp"

namespace exc::calib {

/// The fields of an EXC_TASK_STATUS message a procedure sees (also used by the in-process link, so
/// both links read the daemon's status the same way). EXC_STATE decodes by exc::lcm::from_lcm.
[[nodiscard]] TaskStatus task_status_from(const exc::task_status_t& m);

struct LcmLinkOptions {
  std::string client_id = "exc-calibrate";  ///< 1..31 printable characters: the key's station
  bool pump = true;       ///< advance() pumps transport.handle() itself (false: someone else does)
  int timeout_ms = 1000;  ///< advance() gives up after this long without an EXC_STATE [ms]
};

class LcmMachineLink final : public MachineLink {
 public:
  /// Subscribes on transport (which must outlive this object; subscribe before anyone else pumps
  /// it). Throws std::invalid_argument for a bad client id.
  LcmMachineLink(lcm::Transport& transport, const lcm::Key& key, LcmLinkOptions options = {});
  ~LcmMachineLink() override;
  LcmMachineLink(const LcmMachineLink&) = delete;
  LcmMachineLink& operator=(const LcmMachineLink&) = delete;

  bool advance() override;
  bool send_teleop(const std::array<double, 3>& axes, bool deadman) override;
  std::int64_t send_task(int kind, std::span<const double> params = {}) override;
  [[nodiscard]] std::string describe() const override;

 private:
  struct Shared;
  lcm::Transport& transport_;
  lcm::Key key_;
  LcmLinkOptions options_;
  std::shared_ptr<Shared> shared_;  // also held by the subscriptions' handlers
};

/// The set-up both collect CLIs share (exc-calibrate-arm collect, exc-fit-joints collect): the
/// station's key, the LCM transport, the link, and Ctrl-C. The transport is owned here and
/// outlives the link (declared first, destroyed last).
struct LcmSession {
  std::unique_ptr<lcm::LcmTransport> transport;
  std::unique_ptr<LcmMachineLink> link;
};

/// A set-up step that failed; what() names the option and the value: "--key FILE: ...",
/// "--lcm URL: ...", "--client-id ID: ...".
class LinkSetupError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Loads key_file (lcm::load_key_file's checks), opens the transport at lcm_url, makes the link
/// for client_id, and installs SIGINT/SIGTERM handlers that set stop_requested() — with
/// sigaction and no SA_RESTART, so a prompt waiting for the operator returns too; the procedure
/// sees the flag within a cycle, stops the machine and returns. Throws LinkSetupError.
[[nodiscard]] LcmSession open_lcm_link(const std::string& key_file, const std::string& lcm_url,
                                       const std::string& client_id);

/// Set by SIGINT/SIGTERM once open_lcm_link installed its handlers (async-signal-safe: a lock-free
/// atomic store).
[[nodiscard]] const std::atomic<bool>& stop_requested() noexcept;

}  // namespace exc::calib
