// cannelloni wire format (byte-exact vectors) and the UDP bus on 127.0.0.1.
#include "exc/can/cannelloni.hpp"

#include <arpa/inet.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <vector>

#include "exc/can/j1939.hpp"

namespace exc::can {
namespace {

TEST(CannelloniWire, EncodesHeaderAndFramesInNetworkOrder) {
  CanFrame ext = encode_ssi2({.pitch_status = SensorStatus::kOk, .roll_status = SensorStatus::kOk}, 0xE2);
  CanFrame rtr;
  rtr.id = 0x123;
  rtr.remote = true;
  rtr.len = 4;
  const std::array<CanFrame, 2> frames{ext, rtr};
  std::array<std::uint8_t, 64> buf{};
  const std::size_t n = encode_cannelloni(frames, 0x42, buf);
  ASSERT_EQ(n, 5u + 5 + 8 + 5);  // remote frames carry no data bytes
  const std::vector<std::uint8_t> expected = {
      2,           0,           0x42,        0x00,        0x02,  // header
      0x8C,        0xF0,        0x29,        0xE2,        8,
      ext.data[0], ext.data[1], ext.data[2], ext.data[3], ext.data[4],
      ext.data[5], ext.data[6], ext.data[7],                   // EFF flag in the id
      0x40,        0x00,        0x01,        0x23,        4};  // RTR flag
  EXPECT_EQ(std::vector<std::uint8_t>(buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(n)), expected);

  std::array<CanFrame, 4> out;
  const CannelloniPacket p = parse_cannelloni(std::span(buf.data(), n), out);
  ASSERT_EQ(p.error, CannelloniError::kOk) << to_string(p.error);
  EXPECT_EQ(p.sequence, 0x42);
  ASSERT_EQ(p.frames, 2u);
  EXPECT_EQ(out[0].id, ext.id);
  EXPECT_TRUE(out[0].extended);
  EXPECT_EQ(out[0].data, ext.data);
  EXPECT_EQ(out[1].id, 0x123u);
  EXPECT_TRUE(out[1].remote);
  EXPECT_FALSE(out[1].extended);
  EXPECT_EQ(out[1].len, 4);
  EXPECT_EQ(encode_cannelloni(frames, 0, std::span(buf.data(), 20)), 0u);  // too small
}

TEST(CannelloniWire, RejectsMalformedDatagrams) {
  std::array<CanFrame, 2> out;
  const auto parse = [&](std::vector<std::uint8_t> d) { return parse_cannelloni(d, out).error; };
  EXPECT_EQ(parse({2, 0, 0, 0}), CannelloniError::kTooShort);
  EXPECT_EQ(parse({1, 0, 0, 0, 0}), CannelloniError::kBadVersion);
  EXPECT_EQ(parse({2, 1, 0, 0, 0}), CannelloniError::kBadOpcode);
  EXPECT_EQ(parse({2, 0, 0, 0, 1}), CannelloniError::kTruncated);                       // count 1, no frame
  EXPECT_EQ(parse({2, 0, 0, 0, 1, 0, 0, 1, 0, 3, 0xAA}), CannelloniError::kTruncated);  // 3 bytes promised
  EXPECT_EQ(parse({2, 0, 0, 0, 1, 0, 0, 1, 0, 9, 1, 2, 3, 4, 5, 6, 7, 8, 9}), CannelloniError::kBadLength);
  EXPECT_EQ(parse({2, 0, 0, 0, 0, 0xFF}), CannelloniError::kTrailingBytes);
  EXPECT_EQ(parse({2, 0, 0, 0, 3, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0}),
            CannelloniError::kTooManyFrames);
  // A CAN FD frame (len | 0x80, flags byte, 12 data bytes) is skipped; the classic one is kept.
  std::vector<std::uint8_t> fd = {2, 0, 7, 0, 2, 0, 0, 1, 0, 0x80 | 12, 0x01};
  fd.insert(fd.end(), 12, 0x55);
  fd.insert(fd.end(), {0, 0, 2, 0, 1, 0x77});
  const CannelloniPacket p = parse_cannelloni(fd, out);
  ASSERT_EQ(p.error, CannelloniError::kOk);
  EXPECT_EQ(p.skipped_fd, 1u);
  ASSERT_EQ(p.frames, 1u);
  EXPECT_EQ(out[0].id, 0x200u);
  EXPECT_EQ(out[0].data[0], 0x77);
}

TEST(CannelloniWire, ErrorFramesKeepTheirClass) {
  CanFrame e;
  e.error = true;
  e.id = CAN_ERR_BUSOFF;
  e.len = 8;
  std::array<std::uint8_t, 32> buf{};
  const std::size_t n = encode_cannelloni(std::span(&e, 1), 0, buf);
  ASSERT_GT(n, 0u);
  EXPECT_EQ(buf[5], 0x20);  // CAN_ERR_FLAG in the top byte
  std::array<CanFrame, 1> out;
  ASSERT_EQ(parse_cannelloni(std::span(buf.data(), n), out).error, CannelloniError::kOk);
  EXPECT_TRUE(out[0].error);
  EXPECT_EQ(out[0].id, CAN_ERR_BUSOFF);
}

TEST(CannelloniEndpoint, ParsesAndRejectsSpecs) {
  auto ep = parse_cannelloni_endpoint("127.0.0.1:20000");
  EXPECT_EQ(ep.host, "127.0.0.1");
  EXPECT_EQ(ep.remote_port, 20000);
  EXPECT_EQ(ep.local_port, 20000);
  ep = parse_cannelloni_endpoint("localhost:20000:0");
  EXPECT_EQ(ep.local_port, 0);
  EXPECT_THROW((void)parse_cannelloni_endpoint("127.0.0.1"), std::invalid_argument);
  EXPECT_THROW((void)parse_cannelloni_endpoint(":20000"), std::invalid_argument);
  EXPECT_THROW((void)parse_cannelloni_endpoint("127.0.0.1:0"), std::invalid_argument);
  EXPECT_THROW((void)parse_cannelloni_endpoint("127.0.0.1:70000"), std::invalid_argument);
  EXPECT_THROW((void)parse_cannelloni_endpoint("127.0.0.1:20000:x"), std::invalid_argument);
}

/// A raw UDP peer on 127.0.0.1 standing in for a cannelloni bridge.
class Peer {
 public:
  Peer() {
    // A constructor cannot ASSERT: a failed set-up is reported and leaves port() at 0.
    fd_ = socket(AF_INET, SOCK_DGRAM, 0);
    if (fd_ < 0) {
      ADD_FAILURE() << "Peer: socket(): " << std::strerror(errno);
      return;
    }
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t len = sizeof a;
    if (bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 ||
        getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len) != 0) {
      ADD_FAILURE() << "Peer: bind/getsockname on 127.0.0.1: " << std::strerror(errno);
      return;
    }
    port_ = ntohs(a.sin_port);
  }
  ~Peer() {
    if (fd_ >= 0) close(fd_);
  }
  [[nodiscard]] std::uint16_t port() const { return port_; }
  void send_to(std::uint16_t port, const std::vector<std::uint8_t>& d) const {
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = htons(port);
    ASSERT_EQ(sendto(fd_, d.data(), d.size(), 0, reinterpret_cast<sockaddr*>(&a), sizeof a),
              static_cast<ssize_t>(d.size()));
  }
  std::vector<std::uint8_t> recv() const {
    std::vector<std::uint8_t> buf(2000);
    timeval tv{1, 0};
    setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    const ssize_t n = ::recv(fd_, buf.data(), buf.size(), 0);
    buf.resize(n > 0 ? static_cast<std::size_t>(n) : 0);
    return buf;
  }

 private:
  int fd_ = -1;
  std::uint16_t port_ = 0;
};

std::vector<std::uint8_t> packet(std::uint8_t seq, const std::vector<CanFrame>& frames) {
  std::vector<std::uint8_t> buf(kCannelloniMaxDatagram);
  buf.resize(encode_cannelloni(frames, seq, buf));
  return buf;
}

CannelloniEndpoint endpoint_for(const Peer& peer) {
  return {.host = "127.0.0.1", .remote_port = peer.port(), .local_port = 0};
}

TEST(CannelloniBus, SendsOneDatagramPerFrameWithRisingSequence) {
  Peer peer;
  CannelloniBus bus(endpoint_for(peer), {});
  ASSERT_NE(bus.local_port(), 0);
  const CanFrame cmd = encode_plc_command({.duty = {1, 2, 3}, .counter = 1});
  ASSERT_EQ(bus.send(cmd), IoStatus::kOk);
  ASSERT_EQ(bus.send(cmd), IoStatus::kOk);
  std::array<CanFrame, 2> out;
  for (std::uint8_t seq = 0; seq < 2; ++seq) {
    const auto d = peer.recv();
    const CannelloniPacket p = parse_cannelloni(d, out);
    ASSERT_EQ(p.error, CannelloniError::kOk);
    EXPECT_EQ(p.sequence, seq);
    ASSERT_EQ(p.frames, 1u);
    EXPECT_EQ(out[0].id, kPlcCommandId);
    EXPECT_EQ(out[0].data, cmd.data);
  }
  EXPECT_EQ(bus.stats().tx_frames, 2u);
}

TEST(CannelloniBus, ReceivesBatchesFiltersAndCountsSequenceGaps) {
  Peer peer;
  const std::array<std::uint32_t, 1> ids{ssi2_id(0xE2)};
  CannelloniBus bus(endpoint_for(peer), ids);
  const CanFrame a = encode_ssi2({.pitch_status = SensorStatus::kOk}, 0xE2);
  const CanFrame other = encode_ssi2({.pitch_status = SensorStatus::kOk}, 0xE3);
  peer.send_to(bus.local_port(), packet(10, {a, other, a}));
  peer.send_to(bus.local_port(), packet(11, {a}));
  peer.send_to(bus.local_port(), packet(14, {a}));  // 12 and 13 lost
  CanFrame f;
  int got = 0;
  while (bus.receive(f, 200'000'000) == IoStatus::kOk) {
    EXPECT_EQ(f.id, a.id);
    EXPECT_GT(f.timestamp_ns, 0);
    if (++got == 4) break;
  }
  EXPECT_EQ(got, 4);
  EXPECT_EQ(bus.receive(f, 0), IoStatus::kTimeout);
  EXPECT_EQ(bus.stats().rx_frames, 4u);
  EXPECT_EQ(bus.stats().rx_dropped, 2u);
  // Sequence wrap 255 -> 0 is not a gap; jumps of half the space or more resynchronise.
  peer.send_to(bus.local_port(), packet(254, {a}));  // 239 ahead of 15: a restarted peer, resync
  peer.send_to(bus.local_port(), packet(255, {a}));
  peer.send_to(bus.local_port(), packet(0, {a}));
  peer.send_to(bus.local_port(), packet(1, {a}));
  peer.send_to(bus.local_port(), packet(0, {a}));  // duplicate / reordered
  std::array<CanFrame, 8> out;
  ASSERT_EQ(bus.receive(f, 200'000'000), IoStatus::kOk);
  usleep(20'000);
  EXPECT_EQ(bus.drain(out), 4u);          // late frames are still delivered
  EXPECT_EQ(bus.stats().rx_dropped, 2u);  // unchanged: no real loss
}

TEST(CannelloniBus, MalformedAndForeignDatagramsAreErrors) {
  Peer peer;
  Peer stranger;
  CannelloniBus bus(endpoint_for(peer), {});
  peer.send_to(bus.local_port(), {2, 0, 0, 0, 1, 0xFF});
  stranger.send_to(bus.local_port(), packet(0, {encode_plc_status({})}));
  peer.send_to(bus.local_port(), packet(1, {encode_plc_status({.counter = 7})}));
  CanFrame f;
  ASSERT_EQ(bus.receive(f, 500'000'000), IoStatus::kOk);
  PlcStatus s;
  ASSERT_EQ(decode_plc_status(f, s), DecodeStatus::kOk);
  EXPECT_EQ(s.counter, 7);
  EXPECT_EQ(bus.stats().rx_errors, 2u);
  EXPECT_EQ(bus.stats().rx_frames, 1u);
}

TEST(CannelloniBus, ErrorFramesDriveTheBusState) {
  Peer peer;
  CannelloniBus bus(endpoint_for(peer), std::array<std::uint32_t, 1>{kPlcStatusId});
  CanFrame e;
  e.error = true;
  e.id = CAN_ERR_BUSOFF;
  e.len = 8;
  peer.send_to(bus.local_port(), packet(0, {e}));
  CanFrame f;
  ASSERT_EQ(bus.receive(f, 500'000'000), IoStatus::kOk);
  EXPECT_TRUE(f.error);
  EXPECT_EQ(bus.state(), BusState::kBusOff);
  EXPECT_EQ(bus.stats().error_frames, 1u);
}

std::uint16_t free_port() {
  const Peer probe;  // bind port 0, read the number, release it
  return probe.port();
}

TEST(CannelloniBus, TwoBusesOpenedByUrlTalkToEachOther) {
  // The daemon / exc-sim arrangement: each names the other's port as remote.
  const std::uint16_t pa = free_port(), pb = free_port();
  const auto a = open_bus("cannelloni:127.0.0.1:" + std::to_string(pb) + ":" + std::to_string(pa));
  const auto b = open_bus("cannelloni:127.0.0.1:" + std::to_string(pa) + ":" + std::to_string(pb));
  for (std::uint8_t i = 0; i < 20; ++i) {
    ASSERT_EQ(a->send(encode_plc_command({.duty = {i, 0, 0}, .counter = i})), IoStatus::kOk);
  }
  std::array<CanFrame, 32> out;
  std::size_t n = 0;
  CanFrame f;
  while (n < 20 && b->receive(f, 500'000'000) == IoStatus::kOk) out[n++] = f;
  ASSERT_EQ(n, 20u);
  for (std::size_t i = 0; i < n; ++i) {
    PlcCommand c;
    ASSERT_EQ(decode_plc_command(out[i], c), DecodeStatus::kOk);
    EXPECT_EQ(c.duty[0], static_cast<std::int16_t>(i));
  }
  EXPECT_EQ(b->stats().rx_dropped, 0u);
  ASSERT_EQ(b->send(encode_plc_status({.counter = 9})), IoStatus::kOk);
  ASSERT_EQ(a->receive(f, 500'000'000), IoStatus::kOk);
  EXPECT_EQ(f.id, kPlcStatusId);
}

TEST(CannelloniBus, OpenErrorsNameTheUrl) {
  try {
    (void)open_bus("cannelloni:127.0.0.1");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("cannelloni:127.0.0.1"), std::string::npos) << e.what();
  }
  const Peer taken;
  try {
    (void)open_bus("cannelloni:127.0.0.1:9:" + std::to_string(taken.port()));
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("Address already in use"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace exc::can
