// SocketCAN frame I/O over a socketpair(AF_UNIX, SOCK_SEQPACKET): each datagram is one 16-byte
// struct can_frame, as a CAN_RAW socket delivers them. The "kernel side" of the pair is raw here.
#include "exc/can/socketcan_bus.hpp"

#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <time.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <cstring>
#include <vector>

#include "exc/can/j1939.hpp"

namespace exc::can {
namespace {

std::int64_t mono_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts.tv_sec * 1'000'000'000LL + ts.tv_nsec;
}

class SocketCanPair : public ::testing::Test {
 protected:
  void open(std::vector<std::uint32_t> ids = {}) {
    int sv[2];
    ASSERT_EQ(socketpair(AF_UNIX, SOCK_SEQPACKET, 0, sv), 0);
    peer_ = sv[1];
    bus_ = std::make_unique<SocketCanBus>(sv[0], ids, "test0");
  }
  void TearDown() override {
    if (peer_ >= 0) close(peer_);
  }
  void inject(std::uint32_t can_id, std::initializer_list<std::uint8_t> data) {
    can_frame cf{};
    cf.can_id = can_id;
    cf.len = static_cast<std::uint8_t>(data.size());
    std::copy(data.begin(), data.end(), cf.data);
    ASSERT_EQ(write(peer_, &cf, sizeof cf), static_cast<ssize_t>(sizeof cf));
  }
  can_frame read_peer() {
    can_frame cf{};
    EXPECT_EQ(read(peer_, &cf, sizeof cf), static_cast<ssize_t>(sizeof cf));
    return cf;
  }

  int peer_ = -1;
  std::unique_ptr<SocketCanBus> bus_;
};

TEST_F(SocketCanPair, SendsA16ByteCanFrameWithFlags) {
  open();
  const CanFrame cmd = encode_plc_command({.duty = {100, -200, 300}, .counter = 5, .enable = true});
  ASSERT_EQ(bus_->send(cmd), IoStatus::kOk);
  const can_frame cf = read_peer();
  EXPECT_EQ(cf.can_id, kPlcCommandId | CAN_EFF_FLAG);
  EXPECT_EQ(cf.len, 8);
  EXPECT_EQ(std::memcmp(cf.data, cmd.data.data(), 8), 0);

  CanFrame rtr;
  rtr.id = 0x123;
  rtr.remote = true;
  rtr.len = 2;
  ASSERT_EQ(bus_->send(rtr), IoStatus::kOk);
  EXPECT_EQ(read_peer().can_id, 0x123u | CAN_RTR_FLAG);
  EXPECT_EQ(bus_->stats().tx_frames, 2u);
}

TEST_F(SocketCanPair, RejectsInvalidFramesWithoutWriting) {
  open();
  CanFrame f;
  f.id = 0x800;  // 12 bits in a standard frame
  EXPECT_EQ(bus_->send(f), IoStatus::kError);
  f.id = 0x100;
  f.len = 9;
  EXPECT_EQ(bus_->send(f), IoStatus::kError);
  EXPECT_EQ(bus_->stats().tx_errors, 2u);
  EXPECT_EQ(bus_->stats().tx_frames, 0u);
}

TEST_F(SocketCanPair, ReceivesFramesWithMonotonicTimestamps) {
  open();
  inject(0x0CF029E2u | CAN_EFF_FLAG, {0x00, 0x00, 0x7D, 0x00, 0x80, 0x7D, 0x00, 0x02});
  const std::int64_t before = mono_ns();
  CanFrame f;
  ASSERT_EQ(bus_->receive(f, 100'000'000), IoStatus::kOk);
  EXPECT_TRUE(f.extended);
  EXPECT_FALSE(f.remote);
  EXPECT_FALSE(f.error);
  EXPECT_EQ(f.id, 0x0CF029E2u);
  EXPECT_EQ(f.len, 8);
  EXPECT_EQ(f.data[4], 0x80);
  EXPECT_GE(f.timestamp_ns, before);
  EXPECT_LE(f.timestamp_ns, mono_ns());
  SlopeReading r;
  EXPECT_EQ(decode_ssi2(f, r), DecodeStatus::kOk);
  EXPECT_EQ(bus_->stats().rx_frames, 1u);
}

TEST_F(SocketCanPair, TimeoutWaitsAndPollReturnsAtOnce) {
  open();
  CanFrame f;
  auto t0 = mono_ns();
  EXPECT_EQ(bus_->receive(f, 0), IoStatus::kTimeout);
  EXPECT_LT(mono_ns() - t0, 5'000'000);
  t0 = mono_ns();
  EXPECT_EQ(bus_->receive(f, 20'000'000), IoStatus::kTimeout);
  const auto waited = mono_ns() - t0;
  EXPECT_GE(waited, 20'000'000);
  EXPECT_LT(waited, 500'000'000);
}

TEST_F(SocketCanPair, SoftwareFiltersMatchKernelSemantics) {
  const std::uint32_t wanted = ssi2_id(0xE3);
  open({wanted, kPlcStatusId});
  inject(ssi2_id(0xE2) | CAN_EFF_FLAG, {1});         // other sensor
  inject(wanted, {2});                               // same number but a standard frame
  inject(wanted | CAN_EFF_FLAG | CAN_RTR_FLAG, {});  // remote request for the id
  inject(wanted | CAN_EFF_FLAG, {3});
  inject(kPlcStatusId | CAN_EFF_FLAG, {4});
  std::array<CanFrame, 8> out;
  const std::size_t n = bus_->drain(out);
  ASSERT_EQ(n, 2u);
  EXPECT_EQ(out[0].id, wanted);
  EXPECT_EQ(out[0].data[0], 3);
  EXPECT_EQ(out[1].id, kPlcStatusId);
  EXPECT_EQ(bus_->stats().rx_frames, 2u);
}

TEST(SocketCanFilter, PureDecisionMatchesTheKernelRule) {
  const auto filters = filters_for_ids(std::array<std::uint32_t, 1>{0x0CF029E2u});
  ASSERT_EQ(filters.size(), 1u);
  EXPECT_EQ(filters[0].id, 0x0CF029E2u | CAN_EFF_FLAG);
  EXPECT_TRUE(socketcan_accepts(0x0CF029E2u | CAN_EFF_FLAG, filters, 0));
  EXPECT_FALSE(socketcan_accepts(0x0CF029E3u | CAN_EFF_FLAG, filters, 0));
  EXPECT_FALSE(socketcan_accepts(0x1CF029E2u | CAN_EFF_FLAG, filters, 0));  // other priority
  // Error frames ignore the id filters and go by the error mask alone.
  EXPECT_TRUE(socketcan_accepts(CAN_ERR_FLAG | CAN_ERR_BUSOFF, filters, CAN_ERR_BUSOFF));
  EXPECT_FALSE(socketcan_accepts(CAN_ERR_FLAG | CAN_ERR_BUSERROR, filters, CAN_ERR_BUSOFF));
  // A user-built mask filter: everything from source 0xE4, any PGN.
  const std::array<CanIdFilter, 1> by_source{{{0xE4u | CAN_EFF_FLAG, 0xFFu | CAN_EFF_FLAG}}};
  EXPECT_TRUE(socketcan_accepts(0x18FEF1E4u | CAN_EFF_FLAG, by_source, 0));
  EXPECT_FALSE(socketcan_accepts(0x0E4u, by_source, 0));
  EXPECT_TRUE(socketcan_accepts(0x123u, {}, 0));  // no filters: everything
}

TEST_F(SocketCanPair, ErrorFramesDriveTheBusState) {
  open({ssi2_id(0xE2)});
  EXPECT_EQ(bus_->state(), BusState::kActive);
  inject(CAN_ERR_FLAG | CAN_ERR_CRTL, {0, CAN_ERR_CRTL_RX_WARNING, 0, 0, 0, 0, 90, 0});
  CanFrame f;
  ASSERT_EQ(bus_->receive(f, 0), IoStatus::kOk);
  EXPECT_TRUE(f.error);
  EXPECT_EQ(f.id, CAN_ERR_CRTL);
  EXPECT_EQ(bus_->state(), BusState::kWarning);
  inject(CAN_ERR_FLAG | CAN_ERR_CRTL, {0, CAN_ERR_CRTL_TX_PASSIVE, 0, 0, 0, 0, 0, 0});
  ASSERT_EQ(bus_->receive(f, 0), IoStatus::kOk);
  EXPECT_EQ(bus_->state(), BusState::kPassive);
  inject(CAN_ERR_FLAG | CAN_ERR_BUSOFF, {0, 0, 0, 0, 0, 0, 0, 0});
  ASSERT_EQ(bus_->receive(f, 0), IoStatus::kOk);
  EXPECT_EQ(bus_->state(), BusState::kBusOff);
  // A bus error is not in the error mask the kernel was given: consumed, state unchanged.
  inject(CAN_ERR_FLAG | CAN_ERR_BUSERROR, {0, 0, 0, 0, 0, 0, 0, 0});
  EXPECT_EQ(bus_->receive(f, 0), IoStatus::kTimeout);
  EXPECT_EQ(bus_->state(), BusState::kBusOff);
  inject(CAN_ERR_FLAG | CAN_ERR_RESTARTED, {0, 0, 0, 0, 0, 0, 0, 0});
  ASSERT_EQ(bus_->receive(f, 0), IoStatus::kOk);
  EXPECT_EQ(bus_->state(), BusState::kActive);
  EXPECT_EQ(bus_->stats().error_frames, 4u);
  EXPECT_EQ(bus_->stats().rx_frames, 0u);
}

TEST_F(SocketCanPair, ShortOrOversizeReadsAreErrorsNotFrames) {
  open();
  const std::uint8_t shorty[10] = {};
  ASSERT_EQ(write(peer_, shorty, sizeof shorty), 10);
  std::uint8_t fd_frame[72] = {};  // CANFD_MTU
  ASSERT_EQ(write(peer_, fd_frame, sizeof fd_frame), 72);
  CanFrame f;
  EXPECT_EQ(bus_->receive(f, 0), IoStatus::kError);
  EXPECT_EQ(bus_->receive(f, 0), IoStatus::kError);
  EXPECT_EQ(bus_->stats().rx_errors, 2u);
  inject(0x100, {9});
  ASSERT_EQ(bus_->receive(f, 0), IoStatus::kOk);  // the stream recovers at the next datagram
  EXPECT_EQ(f.data[0], 9);
}

TEST_F(SocketCanPair, FullTransmitQueueIsCountedNeverSpun) {
  open();
  const int small = 4096;
  ASSERT_EQ(setsockopt(bus_->fd(), SOL_SOCKET, SO_SNDBUF, &small, sizeof small), 0);
  const CanFrame cmd = encode_plc_command({});
  IoStatus st = IoStatus::kOk;
  int sent = 0;
  const auto t0 = mono_ns();
  for (int i = 0; i < 10000 && st == IoStatus::kOk; ++i) {
    st = bus_->send(cmd);
    if (st == IoStatus::kOk) ++sent;
  }
  EXPECT_EQ(st, IoStatus::kWouldBlock);
  EXPECT_GT(sent, 0);
  EXPECT_EQ(bus_->send(cmd), IoStatus::kWouldBlock);  // still full, returns at once
  EXPECT_LT(mono_ns() - t0, 1'000'000'000);
  EXPECT_EQ(bus_->stats().tx_dropped, 2u);
  EXPECT_EQ(bus_->stats().tx_frames, static_cast<std::uint64_t>(sent));
  EXPECT_EQ(bus_->stats().tx_errors, 0u);
  (void)read_peer();  // the peer reads one: there is room again
  EXPECT_EQ(bus_->send(cmd), IoStatus::kOk);
}

TEST_F(SocketCanPair, PeerGoneIsClosed) {
  open();
  close(peer_);
  peer_ = -1;
  CanFrame f;
  EXPECT_EQ(bus_->receive(f, 0), IoStatus::kClosed);
  EXPECT_EQ(bus_->send(encode_plc_command({})), IoStatus::kClosed);
}

TEST(SocketCanControl, ParsesTimestampAndDropCounterCmsgs) {
  alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timeval)) + CMSG_SPACE(sizeof(std::uint32_t))] = {};
  msghdr msg{};
  msg.msg_control = control;
  msg.msg_controllen = sizeof control;
  cmsghdr* c = CMSG_FIRSTHDR(&msg);
  c->cmsg_level = SOL_SOCKET;
  c->cmsg_type = SCM_TIMESTAMP;
  c->cmsg_len = CMSG_LEN(sizeof(timeval));
  const timeval tv{1'700'000'000, 123'456};
  std::memcpy(CMSG_DATA(c), &tv, sizeof tv);
  c = CMSG_NXTHDR(&msg, c);
  ASSERT_NE(c, nullptr);
  c->cmsg_level = SOL_SOCKET;
  c->cmsg_type = SO_RXQ_OVFL;
  c->cmsg_len = CMSG_LEN(sizeof(std::uint32_t));
  const std::uint32_t drops = 17;
  std::memcpy(CMSG_DATA(c), &drops, sizeof drops);
  const RxControl r = parse_rx_control(msg);
  EXPECT_TRUE(r.has_timestamp);
  EXPECT_EQ(r.realtime_ns, 1'700'000'000'123'456'000LL);
  EXPECT_TRUE(r.has_drop_count);
  EXPECT_EQ(r.drop_count, 17u);

  msghdr empty{};
  const RxControl none = parse_rx_control(empty);
  EXPECT_FALSE(none.has_timestamp);
  EXPECT_FALSE(none.has_drop_count);
}

TEST(SocketCanControl, OverflowCounterCountsNewDropsAcrossTheWrap) {
  RxqOverflow o;
  EXPECT_EQ(o.update(3), 3u);  // drops before our first read count too
  EXPECT_EQ(o.update(3), 0u);
  EXPECT_EQ(o.update(10), 7u);
  o.last = 0xFFFFFFFEu;
  EXPECT_EQ(o.update(1), 3u);
}

TEST_F(SocketCanPair, UsesTheKernelReceiveTimestamp) {
  open();
  // AF_UNIX honours SO_TIMESTAMP, so the SCM_TIMESTAMP path runs here just as on CAN_RAW.
  const int one = 1;
  ASSERT_EQ(setsockopt(bus_->fd(), SOL_SOCKET, SO_TIMESTAMP, &one, sizeof one), 0);
  const std::int64_t before = mono_ns();
  inject(0x100, {1});
  usleep(20'000);  // the frame waits in the queue: its time is the arrival, not the read
  CanFrame f;
  ASSERT_EQ(bus_->receive(f, 0), IoStatus::kOk);
  EXPECT_GE(f.timestamp_ns, before - 2'000'000);  // realtime->monotonic mapping, microsecond stamps
  EXPECT_LT(f.timestamp_ns, before + 15'000'000);
}

TEST(SocketCanOpen, FailsWithTheInterfaceAndReason) {
  // No PF_CAN on the development kernel (EAFNOSUPPORT), or no such interface on a CAN kernel.
  try {
    (void)open_socketcan("nosuchcan9", {});
    FAIL() << "opened a CAN interface that does not exist";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("socketcan:nosuchcan9"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)open_socketcan("", {}), std::runtime_error);
  EXPECT_THROW((void)open_socketcan("a_name_longer_than_ifnamsiz", {}), std::runtime_error);
}

}  // namespace
}  // namespace exc::can
