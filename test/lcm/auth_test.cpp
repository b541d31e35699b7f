// Key files and message MACs.
#include "exc/lcm/auth.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>

#include "exc/lcm/channels.hpp"
#include "exc/task_cmd_t.hpp"
#include "exc/teleop_cmd_t.hpp"

namespace exc::lcm {
namespace {

class KeyFile : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/exc_auth_test_XXXXXX";
    ASSERT_NE(::mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
  }
  void TearDown() override {
    for (const auto& f : files_) std::remove(f.c_str());
    ::rmdir(dir_.c_str());
  }
  std::string write(const std::string& name, const std::string& content, mode_t mode) {
    std::string path = dir_ + "/" + name;  // not const, so that the return moves
    std::ofstream(path, std::ios::binary) << content;
    ::chmod(path.c_str(), mode);
    files_.push_back(path);
    return path;
  }
  std::string dir_;
  std::vector<std::string> files_;
};

const std::string kHex = "000102030405060708090a0b0c0d0e0f101112131415161718191a1b1c1d1e1F";

TEST_F(KeyFile, LoadsHexWithTrailingNewline) {
  std::string err;
  auto key = load_key_file(write("k", kHex + "\n", 0600), err);
  ASSERT_TRUE(key) << err;
  EXPECT_EQ(key->bytes()[0], 0x00);
  EXPECT_EQ(key->bytes()[10], 0x0a);
  EXPECT_EQ(key->bytes()[31], 0x1f);
}

TEST_F(KeyFile, LoadsRaw32Bytes) {
  std::string raw(32, '\0');
  for (int i = 0; i < 32; ++i) raw[static_cast<std::size_t>(i)] = static_cast<char>(200 + i / 2);
  std::string err;
  auto key = load_key_file(write("raw", raw, 0400), err);
  ASSERT_TRUE(key) << err;
  EXPECT_EQ(key->bytes()[0], 200);
  EXPECT_EQ(key->bytes()[31], 215);
}

TEST_F(KeyFile, RefusesWorldReadableNamingTheFile) {
  const auto path = write("open", kHex, 0644);
  std::string err;
  EXPECT_FALSE(load_key_file(path, err));
  EXPECT_NE(err.find(path), std::string::npos) << err;
  EXPECT_NE(err.find("other users"), std::string::npos) << err;
  EXPECT_NE(err.find("644"), std::string::npos) << err;
}

TEST_F(KeyFile, GroupReadableIsAllowed) {
  std::string err;
  EXPECT_TRUE(load_key_file(write("grp", kHex, 0640), err)) << err;
}

TEST_F(KeyFile, RejectsWrongLengthAndBadDigit) {
  std::string err;
  EXPECT_FALSE(load_key_file(write("short", kHex.substr(0, 62), 0600), err));
  EXPECT_NE(err.find("64 hexadecimal"), std::string::npos) << err;
  std::string bad = kHex;
  bad[17] = 'g';
  EXPECT_FALSE(load_key_file(write("bad", bad, 0600), err));
  EXPECT_NE(err.find("offset 17"), std::string::npos) << err;
  EXPECT_FALSE(load_key_file(dir_ + "/missing", err));
  EXPECT_NE(err.find("missing"), std::string::npos) << err;
}

TEST_F(KeyFile, WriteThenLoadRoundTripsAndDoesNotOverwrite) {
  const Key k = Key::generate();
  const std::string path = dir_ + "/new.key";
  files_.push_back(path);
  std::string err;
  ASSERT_TRUE(write_key_file(path, k, err)) << err;
  struct stat st {};
  ASSERT_EQ(::stat(path.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u);
  auto back = load_key_file(path, err);
  ASSERT_TRUE(back) << err;
  EXPECT_EQ(back->bytes(), k.bytes());
  EXPECT_FALSE(write_key_file(path, Key::generate(), err));
}

exc::teleop_cmd_t teleop(std::int64_t seq) {
  exc::teleop_cmd_t m{};
  m.seq = seq;
  m.client_id = "cab-tablet";
  m.mode = exc::teleop_cmd_t::MODE_JOINT;
  m.axes[0] = 0.5;
  m.deadman = true;
  return m;
}

TEST(Mac, SignedMessageVerifies) {
  const Key k = Key::generate();
  auto m = teleop(7);
  ASSERT_TRUE(sign(k, kTeleopChannel, m));
  EXPECT_EQ(m.auth, +exc::teleop_cmd_t::AUTH_HMAC_SHA512_256);
  EXPECT_TRUE(verify(k, kTeleopChannel, m));
}

TEST(Mac, AnyChangedFieldBreaksIt) {
  const Key k = Key::generate();
  auto m = teleop(7);
  ASSERT_TRUE(sign(k, kTeleopChannel, m));
  auto a = m;
  a.seq = 8;
  EXPECT_FALSE(verify(k, kTeleopChannel, a));
  a = m;
  a.axes[0] = 0.5000001;
  EXPECT_FALSE(verify(k, kTeleopChannel, a));
  a = m;
  a.client_id = "cab-tablet2";
  EXPECT_FALSE(verify(k, kTeleopChannel, a));
  a = m;
  a.deadman = false;
  EXPECT_FALSE(verify(k, kTeleopChannel, a));
  a = m;
  a.mac[31] ^= 1;
  EXPECT_FALSE(verify(k, kTeleopChannel, a));
  a = m;
  a.auth = exc::teleop_cmd_t::AUTH_NONE;
  EXPECT_FALSE(verify(k, kTeleopChannel, a));
}

TEST(Mac, BoundToChannelAndKey) {
  const Key k = Key::generate();
  auto m = teleop(7);
  ASSERT_TRUE(sign(k, kTeleopChannel, m));
  EXPECT_FALSE(verify(k, "EXC_TELEOP2", m));
  EXPECT_FALSE(verify(Key::generate(), kTeleopChannel, m));
}

TEST(Mac, CoversVariableLengthParams) {
  const Key k = Key::generate();
  exc::task_cmd_t t{};
  t.seq = 1;
  t.client_id = "a";
  t.kind = exc::task_cmd_t::KIND_DIG;
  t.params = {5.0, -1.0, 0.5};
  t.num_params = 3;
  ASSERT_TRUE(sign(k, kTaskChannel, t));
  EXPECT_TRUE(verify(k, kTaskChannel, t));
  t.params[2] = 0.6;
  EXPECT_FALSE(verify(k, kTaskChannel, t));
}

TEST(Mac, MatchesLibsodiumOverDocumentedInput) {
  // Recompute the MAC independently from the documented input layout, so the wire format is
  // pinned (another implementation, e.g. a Python client, can follow the header comment).
  const Key k = Key::generate();
  auto m = teleop(99);
  ASSERT_TRUE(sign(k, kTeleopChannel, m));
  auto zero = m;
  std::memset(zero.mac, 0, sizeof(zero.mac));
  std::vector<std::uint8_t> enc(static_cast<std::size_t>(zero.getEncodedSize()));
  zero.encode(enc.data(), 0, static_cast<int>(enc.size()));
  std::vector<std::uint8_t> input;
  const std::string domain = "exc.lcm.mac.v1";
  input.insert(input.end(), domain.begin(), domain.end());
  input.push_back(0);
  const std::string ch = kTeleopChannel;
  input.insert(input.end(), {0, 0, 0, static_cast<std::uint8_t>(ch.size())});
  input.insert(input.end(), ch.begin(), ch.end());
  input.insert(input.end(), enc.begin(), enc.end());
  std::uint8_t mac[crypto_auth_BYTES];
  crypto_auth(mac, input.data(), input.size(), k.bytes().data());
  EXPECT_EQ(0, std::memcmp(mac, m.mac, sizeof(mac)));
}

}  // namespace
}  // namespace exc::lcm
