// exc-view's server: subscribes to EXC_STATE, EXC_TASK_STATUS and EXC_GUIDANCE over LCM and serves
// the guidance page over HTTP (cpp-httplib, Debian's libcpp-httplib-dev):
//   GET /            the page (page.html, embedded in the binary: no file, no CDN)
//   GET /events      server-sent events: one `data: FRAME` (view_model.hpp's JSON) per tick
//   GET /frame.json  the current frame once (scripts, curl)
// Nothing else: every other path is 404 and there is no method that changes anything. The page is
// read-only; it sends no command, so it needs no key (docs/TELEOP.md "The guidance page").
//
// Threads: one LCM thread (handle() with a 100 ms timeout, so stop() is seen), httplib's listener
// and its worker pool (one worker per open event stream; kMaxStreams streams at once, further ones
// get 503 so a reloading browser cannot starve the pool). The model is shared under one mutex.
// Not real-time code; nothing here talks to the daemon's loop but through LCM.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "exc/lcm/transport.hpp"
#include "view_model.hpp"

namespace httplib {
class Server;
}

namespace exc::view {

struct ServerOptions {
  std::string lcm_url;
  std::string host = "127.0.0.1";  ///< the address to listen on (a cab screen: the station's LAN address)
  int port = 8080;                 ///< 0: any free port (port() says which)
  double rate_hz = 25.0;           ///< frames per second on each event stream
};

class ViewServer {
 public:
  static constexpr int kMaxStreams = 6;

  /// Opens LCM (throws std::runtime_error naming the URL) and binds host:port (throws naming it).
  explicit ViewServer(const ServerOptions& options);
  ~ViewServer();
  ViewServer(const ViewServer&) = delete;
  ViewServer& operator=(const ViewServer&) = delete;

  /// The port bound.
  [[nodiscard]] int port() const noexcept { return port_; }
  /// Starts the LCM thread and the HTTP listener.
  void start();
  /// Ends every event stream, the listener and the LCM thread. Idempotent.
  void stop();

  /// The current frame (view_model.hpp).
  [[nodiscard]] std::string frame_json() const;

 private:
  void lcm_loop();
  void routes();

  ServerOptions options_;
  std::unique_ptr<lcm::Transport> transport_;
  std::unique_ptr<httplib::Server> http_;
  int port_ = 0;
  mutable std::mutex mutex_;
  ViewModel model_;
  std::atomic<bool> running_{false};
  std::atomic<int> streams_{0};
  std::thread lcm_thread_, http_thread_;
};

}  // namespace exc::view
