// exc-view: the guidance page of excavatord for a browser (docs/TELEOP.md "The guidance page").
//
//   exc-view [--lcm URL] [--listen ADDR:PORT] [--rate HZ] [--duration S]
//
// Listens on 127.0.0.1:8080 by default (this machine only); a cab screen or a laptop on the
// station's network needs --listen with the station's address (or 0.0.0.0). Read-only: the page
// shows the daemon's state and sends nothing back.
#include <arpa/inet.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <string>
#include <thread>

#include "exc/lcm/channels.hpp"
#include "exc/lcm/url_check.hpp"
#include "exc_cli.hpp"
#include "view_server.hpp"

namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) {
  g_stop = 1;
}

constexpr const char* kDescription =
    "exc-view: the guidance page of excavatord, served over HTTP for a browser on the station, a\n"
    "cab screen or a laptop. It subscribes to EXC_STATE, EXC_TASK_STATUS and EXC_GUIDANCE and\n"
    "shows the arm to scale against the design, the cut/fill in centimetres, the fences, the\n"
    "mode, the task and its phase, the limit or rule acting, faults and sensor health; the page\n"
    "updates over server-sent events (GET /events) at --rate. Read-only: no page or request\n"
    "sends anything to the daemon. Open http://ADDR:PORT/ in a browser.";

/// "ADDR:PORT" with ADDR a dotted IPv4 address (or "localhost") and PORT 0..65535 (0: any free).
std::string check_listen(const std::string& text, std::string* host = nullptr, int* port = nullptr) {
  const std::size_t colon = text.rfind(':');
  if (colon == std::string::npos) return "must be ADDR:PORT, e.g. 127.0.0.1:8080";
  const std::string addr = text.substr(0, colon);
  std::int64_t p = 0;
  if (!exc::cli::parse_integer(text.substr(colon + 1), 0, 65535, p)) return "PORT must be 0..65535";
  in_addr a{};
  if (addr != "localhost" && ::inet_pton(AF_INET, addr.c_str(), &a) != 1)
    return "ADDR must be a dotted IPv4 address (0.0.0.0: every interface) or localhost";
  if (host) *host = addr == "localhost" ? "127.0.0.1" : addr;
  if (port) *port = static_cast<int>(p);
  return "";
}

int run(int argc, char** argv) {
  exc::view::ServerOptions o;
  o.lcm_url = exc::lcm::kDefaultUrl;
  std::string listen = "127.0.0.1:8080";
  double duration_s = 0;
  CLI::App app;
  exc::cli::configure(app, "exc-view");
  app.description(kDescription);
  app.footer(
      "Exit status: 0 stopped (SIGINT, SIGTERM, --duration); 1 LCM or the address refused; 2 bad arguments.");
  exc::cli::add_text(app, "--lcm", o.lcm_url, "URL", "LCM URL")->check(exc::lcm::lcm_url_validator());
  exc::cli::add_text(app, "--listen", listen, "ADDR:PORT",
                     "where to serve the page (0.0.0.0:PORT: every interface, for a cab screen)")
      ->check(CLI::Validator([](const std::string& s) { return check_listen(s); }, "", "ADDR:PORT"));
  exc::cli::add_number(app, "--rate", o.rate_hz, exc::cli::between(20, 50), "HZ",
                       "frames per second pushed to each open page, 20..50");
  exc::cli::add_number(app, "--duration", duration_s, exc::cli::at_least(0), "S",
                       "stop after S seconds (0: until SIGINT / SIGTERM)");
  switch (exc::cli::parse(app, argc, argv)) {
    case exc::cli::Parsed::kHelp:
      std::cout << exc::cli::help_text(app);
      return exc::cli::kExitOk;
    case exc::cli::Parsed::kVersion:
      std::cout << exc::cli::version_line("exc-view") << "\n";
      return exc::cli::kExitOk;
    case exc::cli::Parsed::kRun:
      break;
  }
  (void)check_listen(listen, &o.host, &o.port);
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  std::signal(SIGPIPE, SIG_IGN);  // a browser closing its stream mid-write
  exc::view::ViewServer server(o);
  server.start();
  // Tests and the demo wait for this line; it names the port actually bound (--listen ...:0).
  std::printf("exc-view: serving http://%s:%d/ (read-only)\n", o.host.c_str(), server.port());
  std::fflush(stdout);
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(duration_s);
  while (!g_stop && (duration_s <= 0 || std::chrono::steady_clock::now() < end))
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  server.stop();
  return exc::cli::kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  return exc::cli::run_main("exc-view", [&] { return run(argc, argv); });
}
