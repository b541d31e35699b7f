// CanBus defaults, bus-state logic shared by the backends, and the open_bus() URL factory.
#include "exc/can/can_bus.hpp"

#include <linux/can/error.h>

#include <stdexcept>
#include <string>

#include "exc/can/candump.hpp"
#include "exc/can/cannelloni.hpp"
#include "exc/can/socketcan_bus.hpp"

namespace exc::can {

const char* to_string(IoStatus s) noexcept {
  switch (s) {
    case IoStatus::kOk:
      return "ok";
    case IoStatus::kTimeout:
      return "timeout";
    case IoStatus::kWouldBlock:
      return "would block";
    case IoStatus::kError:
      return "error";
    case IoStatus::kClosed:
      return "closed";
  }
  return "unknown io status";
}

const char* to_string(BusState s) noexcept {
  switch (s) {
    case BusState::kActive:
      return "error active";
    case BusState::kWarning:
      return "error warning";
    case BusState::kPassive:
      return "error passive";
    case BusState::kBusOff:
      return "bus off";
  }
  return "unknown bus state";
}

std::size_t CanBus::drain(std::span<CanFrame> out) noexcept {
  std::size_t n = 0;
  while (n < out.size() && receive(out[n], 0) == IoStatus::kOk) ++n;
  return n;
}

BusState next_bus_state(BusState current, const CanFrame& f) noexcept {
  if (!f.error) return current;
  const std::uint32_t cls = f.id;
  // Bus-off outranks everything else in the same frame; restarted clears it.
  if ((cls & CAN_ERR_BUSOFF) != 0) return BusState::kBusOff;
  if ((cls & CAN_ERR_RESTARTED) != 0) return BusState::kActive;
  if ((cls & CAN_ERR_CRTL) != 0 && f.len >= 2) {
    const std::uint8_t crtl = f.data[1];
    if ((crtl & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) != 0) return BusState::kPassive;
    if ((crtl & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING)) != 0) return BusState::kWarning;
    if ((crtl & CAN_ERR_CRTL_ACTIVE) != 0) return BusState::kActive;
  }
  return current;
}

std::unique_ptr<CanBus> open_bus(std::string_view url, std::span<const std::uint32_t> rx_ids) {
  const auto colon = url.find(':');
  const std::string_view scheme = url.substr(0, colon);
  const std::string_view rest = colon == std::string_view::npos ? std::string_view{} : url.substr(colon + 1);
  if (scheme == "socketcan") return open_socketcan(rest, rx_ids);
  if (scheme == "cannelloni") return open_cannelloni(rest, rx_ids);
  if (scheme == "replay") return open_replay(rest, rx_ids);
  if (scheme == "sim") {
    throw std::runtime_error("CAN bus URL '" + std::string(url) +
                             "': sim: buses are opened by exc_sim (exc/sim/sim_bus.hpp), not open_bus()");
  }
  throw std::runtime_error(
      "CAN bus URL '" + std::string(url) +
      "': unknown scheme (expected socketcan:IFACE, cannelloni:HOST:PORT[:LOCAL_PORT] or "
      "replay:FILE)");
}

}  // namespace exc::can
