// LCM URLs whose provider cannot give a descriptor: tcpq:// with no server listening
// made liblcm abort the process in FD_SET(-1) on the first handle(); now the transport refuses
// to be built, naming the URL. Its own binary: before the fix the abort took the process down.
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include <string>

#include "exc/lcm/transport.hpp"

namespace exc::lcm {
namespace {

/// A TCP port on 127.0.0.1 with nobody listening: bound and closed again.
int closed_port() {
  const int s = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  EXPECT_EQ(::bind(s, reinterpret_cast<const sockaddr*>(&a), sizeof a), 0);
  socklen_t len = sizeof a;
  EXPECT_EQ(::getsockname(s, reinterpret_cast<sockaddr*>(&a), &len), 0);
  ::close(s);
  return ntohs(a.sin_port);
}

TEST(LcmTransportDescriptor, TcpqWithoutAServerIsRefusedNamingTheUrl) {
  const std::string url = "tcpq://127.0.0.1:" + std::to_string(closed_port());
  try {
    LcmTransport t(url);
    (void)t.handle(10);  // before the fix: abort() in FD_SET(-1)
    FAIL() << "a transport without a descriptor was built";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("'" + url + "'"), std::string::npos) << what;
    EXPECT_NE(what.find("no LCM TCP server listening"), std::string::npos) << what;
  }
}

TEST(LcmTransportDescriptor, PortOneAsInTheIssueIsRefusedToo) {
  EXPECT_THROW(LcmTransport("tcpq://127.0.0.1:1"), std::runtime_error);
}

TEST(LcmTransportDescriptor, MemqStillHasADescriptorAndHandles) {
  LcmTransport t("memq://");
  EXPECT_EQ(t.handle(0), 0);
}

TEST(LcmTransportDescriptor, AFileLogThatIsAFifoOrADeviceIsRefusedWithoutBlocking) {
  // liblcm fopen()s the log by name: a FIFO blocked start-up, /dev/zero was an endless log and
  // excavatord hung past --duration.
  const std::string fifo = ::testing::TempDir() + "lcm_log_" + std::to_string(::getpid()) + ".fifo";
  ::unlink(fifo.c_str());
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  for (const std::string& path : {fifo, std::string("/dev/zero")}) {
    const std::string url = "file://" + path + "?mode=r";
    try {
      LcmTransport t(url);
      FAIL() << url << " was opened";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("LCM: URL '" + url + "': " + path + ": is a "), std::string::npos)
          << e.what();
    }
  }
  EXPECT_THROW(LcmTransport("file://" + fifo + "?mode=w"), std::runtime_error);
  ::unlink(fifo.c_str());
}

TEST(LcmTransportDescriptor, ARegularFileLogStillOpens) {
  const std::string log = ::testing::TempDir() + "lcm_log_" + std::to_string(::getpid()) + ".lcmlog";
  ::unlink(log.c_str());
  {
    LcmTransport w("file://" + log + "?mode=w");
    const std::uint8_t byte = 1;
    ASSERT_TRUE(w.publish("X", std::span<const std::uint8_t>(&byte, 1)));  // liblcm refuses an empty log
  }
  LcmTransport r("file://" + log + "?mode=r");
  ::unlink(log.c_str());
}

}  // namespace
}  // namespace exc::lcm
