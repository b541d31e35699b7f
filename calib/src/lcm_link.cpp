#include "exc/calib/lcm_link.hpp"

#include <csignal>
#include <optional>
#include <stdexcept>
#include <utility>
#include <vector>

#include "exc/arm_state_t.hpp"
#include "exc/lcm/channels.hpp"
#include "exc/lcm/daemon_session.hpp"
#include "exc/lcm/messages.hpp"
#include "exc/sim_truth_t.hpp"
#include "exc/task_cmd_t.hpp"
#include "exc/task_status_t.hpp"
#include "exc/teleop_cmd_t.hpp"

namespace exc::calib {

struct LcmMachineLink::Shared {
  std::mutex mutex;
  std::condition_variable cv;
  std::vector<lcm::ArmStateSnapshot> states;  // arrived since the last advance()
  std::optional<TaskStatus> status;
  std::optional<SimTruth> truth;
  lcm::DaemonSession session;  // session id, newest daemon time, seq (as every station's)
};

TaskStatus task_status_from(const exc::task_status_t& m) {
  TaskStatus t;
  t.time_s = static_cast<double>(m.time_ns) * 1e-9;
  t.task_seq = m.task_seq;
  t.kind = m.kind;
  t.state = m.state;
  t.progress = m.progress;
  t.message = m.message;
  t.enabled = m.enabled;
  t.control_client = m.control_client;
  return t;
}

LcmMachineLink::LcmMachineLink(lcm::Transport& transport, const lcm::Key& key, LcmLinkOptions options)
    : transport_(transport), key_(key), options_(std::move(options)), shared_(std::make_shared<Shared>()) {
  lcm::ClientId id;
  if (!id.assign(options_.client_id))
    throw std::invalid_argument("client id '" + options_.client_id +
                                "': must be 1..31 printable ASCII characters without spaces");
  std::shared_ptr<Shared> sh = shared_;
  lcm::subscribe_message<exc::arm_state_t>(transport_, lcm::kStateChannel, [sh](const exc::arm_state_t& m) {
    std::lock_guard<std::mutex> lock(sh->mutex);
    sh->session.on_state(m);
    sh->states.push_back(lcm::from_lcm(m));
    sh->cv.notify_all();
  });
  lcm::subscribe_message<exc::task_status_t>(transport_, lcm::kTaskStatusChannel,
                                             [sh](const exc::task_status_t& m) {
                                               TaskStatus t = task_status_from(m);
                                               std::lock_guard<std::mutex> lock(sh->mutex);
                                               sh->status = std::move(t);
                                             });
  lcm::subscribe_message<exc::sim_truth_t>(transport_, lcm::kSimTruthChannel,
                                           [sh](const exc::sim_truth_t& m) {
                                             SimTruth t;
                                             t.time_s = static_cast<double>(m.time_ns) * 1e-9;
                                             for (std::size_t j = 0; j < 3; ++j) t.theta_rad[j] = m.theta[j];
                                             t.stick_end_m = {m.stick_end_x, m.stick_end_z};
                                             t.tip_m = {m.tip_x, m.tip_z};
                                             t.tip_depth_m = m.tip_depth;
                                             std::lock_guard<std::mutex> lock(sh->mutex);
                                             sh->truth = t;
                                           });
}

LcmMachineLink::~LcmMachineLink() = default;

bool LcmMachineLink::advance() {
  received_.clear();
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(options_.timeout_ms);
  std::unique_lock<std::mutex> lock(shared_->mutex);
  while (shared_->states.empty()) {
    const auto now = std::chrono::steady_clock::now();
    if (now >= deadline) break;
    if (options_.pump) {
      lock.unlock();
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - now).count();
      (void)transport_.handle(static_cast<int>(std::min<long long>(std::max<long long>(left, 1), 20)));
      lock.lock();
    } else {
      shared_->cv.wait_until(lock, deadline);
    }
  }
  received_.swap(shared_->states);
  if (!received_.empty()) state_ = received_.back();
  status_ = shared_->status;
  truth_ = shared_->truth;
  return !received_.empty();
}

bool LcmMachineLink::send_teleop(const std::array<double, 3>& axes, bool deadman) {
  exc::teleop_cmd_t msg{};
  msg.client_id = options_.client_id;
  msg.mode = exc::teleop_cmd_t::MODE_JOINT;
  for (std::size_t j = 0; j < 3; ++j) msg.axes[j] = axes[j];
  msg.bucket_lock = false;
  msg.deadman = deadman;
  {
    std::lock_guard<std::mutex> lock(shared_->mutex);
    if (!shared_->session.stamp(msg)) return false;  // nothing heard from the daemon yet
  }
  return lcm::sign(key_, lcm::kTeleopChannel, msg) &&
         lcm::publish_message(transport_, lcm::kTeleopChannel, msg);
}

std::int64_t LcmMachineLink::send_task(int kind, std::span<const double> params) {
  exc::task_cmd_t msg{};
  msg.client_id = options_.client_id;
  msg.kind = static_cast<std::int8_t>(kind);
  msg.num_params = static_cast<std::int16_t>(params.size());
  msg.params.assign(params.begin(), params.end());
  {
    std::lock_guard<std::mutex> lock(shared_->mutex);
    if (!shared_->session.stamp(msg)) return 0;
  }
  if (!lcm::sign(key_, lcm::kTaskChannel, msg) || !lcm::publish_message(transport_, lcm::kTaskChannel, msg))
    return 0;
  return msg.seq;
}

std::string LcmMachineLink::describe() const {
  if (const auto* t = dynamic_cast<const lcm::LcmTransport*>(&transport_))
    return "excavatord over LCM " + t->url();
  return "excavatord over LCM";
}

namespace {
std::atomic<bool> g_stop_requested{false};
static_assert(std::atomic<bool>::is_always_lock_free, "the signal handler stores into it");
extern "C" void on_stop_signal(int) {
  g_stop_requested.store(true);
}
}  // namespace

const std::atomic<bool>& stop_requested() noexcept {
  return g_stop_requested;
}

LcmSession open_lcm_link(const std::string& key_file, const std::string& lcm_url,
                         const std::string& client_id) {
  std::string error;
  const std::optional<lcm::Key> key = lcm::load_key_file(key_file, error);
  if (!key) throw LinkSetupError("--key " + key_file + ": " + error);
  LcmSession s;
  try {
    s.transport = std::make_unique<lcm::LcmTransport>(lcm_url);
  } catch (const std::exception& e) {
    throw LinkSetupError("--lcm " + lcm_url + ": " + e.what());
  }
  LcmLinkOptions lo;
  lo.client_id = client_id;
  try {
    s.link = std::make_unique<LcmMachineLink>(*s.transport, *key, lo);
  } catch (const std::invalid_argument& e) {
    throw LinkSetupError("--client-id " + client_id + ": " + e.what());
  }
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  return s;
}

}  // namespace exc::calib
