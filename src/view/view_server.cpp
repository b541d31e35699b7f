// exc-view's server (see view_server.hpp).
#include "view_server.hpp"

#include <httplib.h>

#include <chrono>
#include <stdexcept>

#include "exc/lcm/channels.hpp"
#include "exc/lcm/command_receiver.hpp"  // monotonic_now_ns
#include "page.hpp"

namespace exc::view {

using lcm::monotonic_now_ns;

ViewServer::ViewServer(const ServerOptions& options)
    : options_(options),
      transport_(std::make_unique<lcm::LcmTransport>(lcm::with_receive_buffer(options.lcm_url))),
      http_(std::make_unique<httplib::Server>()) {
  if (!(options_.rate_hz >= 1 && options_.rate_hz <= 100))
    throw std::invalid_argument("rate must be 1..100 Hz");
  lcm::subscribe_message<exc::arm_state_t>(*transport_, lcm::kStateChannel,
                                           [this](const exc::arm_state_t& m) {
                                             const std::lock_guard<std::mutex> lock(mutex_);
                                             model_.on_state(m, monotonic_now_ns());
                                           });
  lcm::subscribe_message<exc::task_status_t>(*transport_, lcm::kTaskStatusChannel,
                                             [this](const exc::task_status_t& m) {
                                               const std::lock_guard<std::mutex> lock(mutex_);
                                               model_.on_task(m, monotonic_now_ns());
                                             });
  lcm::subscribe_message<exc::guidance_t>(*transport_, lcm::kGuidanceChannel,
                                          [this](const exc::guidance_t& m) {
                                            const std::lock_guard<std::mutex> lock(mutex_);
                                            model_.on_guidance(m, monotonic_now_ns());
                                          });
  routes();
  if (options_.port == 0) {
    port_ = http_->bind_to_any_port(options_.host);
    if (port_ < 0) port_ = 0;
  } else if (http_->bind_to_port(options_.host, options_.port)) {
    port_ = options_.port;
  }
  if (port_ <= 0)
    throw std::runtime_error("cannot listen on " + options_.host + ":" + std::to_string(options_.port) +
                             " (address not on this machine, or the port in use)");
}

ViewServer::~ViewServer() {
  stop();
}

std::string ViewServer::frame_json() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  return model_.frame_json(monotonic_now_ns());
}

void ViewServer::routes() {
  http_->Get("/", [](const httplib::Request&, httplib::Response& res) {
    res.set_header("Cache-Control", "no-store");
    res.set_content(kPageHtml, "text/html; charset=utf-8");
  });
  http_->Get("/frame.json", [this](const httplib::Request&, httplib::Response& res) {
    res.set_header("Cache-Control", "no-store");
    res.set_content(frame_json(), "application/json");
  });
  http_->Get("/events", [this](const httplib::Request&, httplib::Response& res) {
    if (streams_.fetch_add(1) >= kMaxStreams) {
      streams_.fetch_sub(1);
      res.status = 503;
      res.set_content("too many open guidance pages\n", "text/plain");
      return;
    }
    res.set_header("Cache-Control", "no-store");
    res.set_header("X-Accel-Buffering", "no");
    const auto period = std::chrono::nanoseconds(static_cast<std::int64_t>(1e9 / options_.rate_hz));
    auto next = std::make_shared<std::chrono::steady_clock::time_point>(std::chrono::steady_clock::now());
    res.set_chunked_content_provider(
        "text/event-stream",
        [this, period, next](std::size_t, httplib::DataSink& sink) {
          // One frame per tick, on a fixed schedule (a slow write delays, never accumulates).
          *next += period;
          const auto now = std::chrono::steady_clock::now();
          if (*next < now) *next = now;
          while (running_.load() && std::chrono::steady_clock::now() < *next)
            std::this_thread::sleep_until(
                std::min(*next, std::chrono::steady_clock::now() + std::chrono::milliseconds(50)));
          if (!running_.load()) return false;
          const std::string event = "data: " + frame_json() + "\n\n";
          return sink.write(event.data(), event.size());
        },
        [this](bool) { streams_.fetch_sub(1); });
  });
}

void ViewServer::lcm_loop() {
  while (running_.load()) {
    if (transport_->handle(100) < 0) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
}

void ViewServer::start() {
  if (running_.exchange(true)) return;
  lcm_thread_ = std::thread([this] { lcm_loop(); });
  http_thread_ = std::thread([this] { http_->listen_after_bind(); });
}

void ViewServer::stop() {
  if (!running_.exchange(false)) return;
  http_->stop();
  if (http_thread_.joinable()) http_thread_.join();
  if (lcm_thread_.joinable()) lcm_thread_.join();
}

}  // namespace exc::view
