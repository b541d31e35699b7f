// Key files and message MACs.
#include "exc/lcm/auth.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <vector>

#include "exc/lcm/channels.hpp"
#include "exc/task_cmd_t.hpp"
#include "exc/teleop_cmd_t.hpp"

namespace exc::lcm {
namespace {

class KeyFile : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = (std::filesystem::temp_directory_path() / "exc_auth_test_XXXXXX").string();
    ASSERT_NE(::mkdtemp(tmpl.data()), nullptr);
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

TEST_F(KeyFile, RefusesRaw32BytesAsAmbiguous) {
  // One documented format: 32 raw bytes are no longer taken as a key (any 32-byte file was).
  std::string raw(32, '\0');
  for (int i = 0; i < 32; ++i) raw[static_cast<std::size_t>(i)] = static_cast<char>(200 + i / 2);
  std::string err;
  EXPECT_FALSE(load_key_file(write("raw", raw, 0400), err));
  EXPECT_NE(err.find("64 hexadecimal"), std::string::npos) << err;
}

TEST_F(KeyFile, RefusesJunkAfterTheHexLine) {
  std::string err;
  EXPECT_FALSE(load_key_file(write("crlf", kHex + "\r\n", 0600), err));
  EXPECT_FALSE(load_key_file(write("two", kHex + "\n\n", 0600), err));
  EXPECT_FALSE(load_key_file(write("long", kHex + kHex, 0600), err));
  EXPECT_NE(err.find("128 bytes"), std::string::npos) << err;
}

TEST_F(KeyFile, FifoIsRefusedWithoutBlocking) {
  // Used to hang start-up in open() waiting for a writer.
  const std::string path = dir_ + "/fifo";
  ASSERT_EQ(::mkfifo(path.c_str(), 0600), 0);
  files_.push_back(path);
  std::string err;
  EXPECT_FALSE(load_key_file(path, err));
  EXPECT_NE(err.find("not a regular file"), std::string::npos) << err;
}

TEST_F(KeyFile, SymlinkIsRefused) {
  const auto target = write("target", kHex, 0600);
  const std::string link = dir_ + "/link";
  ASSERT_EQ(::symlink(target.c_str(), link.c_str()), 0);
  files_.push_back(link);
  std::string err;
  EXPECT_FALSE(load_key_file(link, err));
  EXPECT_NE(err.find("symbolic link"), std::string::npos) << err;
}

TEST_F(KeyFile, WorldWritableAndGroupWritableAreRefused) {
  std::string err;
  EXPECT_FALSE(load_key_file(write("ww", kHex, 0602), err));
  EXPECT_NE(err.find("602"), std::string::npos) << err;
  EXPECT_FALSE(load_key_file(write("gw", kHex, 0620), err));
  EXPECT_NE(err.find("620"), std::string::npos) << err;
}

TEST_F(KeyFile, FileOfAnotherUserIsRefused) {
  const auto path = write("theirs", kHex, 0600);
  if (::geteuid() != 0) GTEST_SKIP() << "needs root to give the file to another user";
  ASSERT_EQ(::chown(path.c_str(), 65534, 65534), 0);
  std::string err;
  EXPECT_FALSE(load_key_file(path, err));
  EXPECT_NE(err.find("owned by uid 65534"), std::string::npos) << err;
}

TEST_F(KeyFile, RefusesWorldReadableNamingTheFile) {
  const auto path = write("open", kHex, 0644);
  std::string err;
  EXPECT_FALSE(load_key_file(path, err));
  EXPECT_NE(err.find(path), std::string::npos) << err;
  EXPECT_NE(err.find("other users"), std::string::npos) << err;
  EXPECT_NE(err.find("644"), std::string::npos) << err;
}

TEST_F(KeyFile, GroupReadableIsRefused) {
  // A command key is a private key: group read used to be allowed.
  std::string err;
  EXPECT_FALSE(load_key_file(write("grp", kHex, 0640), err));
  EXPECT_NE(err.find("640"), std::string::npos) << err;
}

TEST_F(KeyFile, RejectsWrongLengthAndBadDigit) {
  std::string err;
  EXPECT_FALSE(load_key_file(write("short", kHex.substr(0, 62), 0600), err));
  EXPECT_NE(err.find("64 hexadecimal"), std::string::npos) << err;
  EXPECT_NE(err.find("found 62 bytes"), std::string::npos) << err;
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

TEST_F(KeyFile, KeyDirectoryGivesOneKeyPerClient) {
  const Key a = Key::generate(), b = Key::generate();
  write("cab-1.key", a.hex() + "\n", 0600);
  write("tablet.key", b.hex(), 0600);
  write("README", "not a key", 0644);  // other names are ignored
  std::string err;
  auto ring = load_keys(dir_, err);
  ASSERT_TRUE(ring) << err;
  EXPECT_TRUE(ring->per_client());
  ASSERT_NE(ring->find("cab-1"), nullptr);
  EXPECT_EQ(ring->find("cab-1")->bytes(), a.bytes());
  EXPECT_EQ(ring->find("tablet")->bytes(), b.bytes());
  EXPECT_EQ(ring->find("other"), nullptr);
  // A plain file is one shared key.
  auto shared = load_keys(dir_ + "/cab-1.key", err);
  ASSERT_TRUE(shared) << err;
  EXPECT_FALSE(shared->per_client());
  EXPECT_EQ(shared->find("anyone")->bytes(), a.bytes());
}

TEST_F(KeyFile, KeyDirectoryRefusesABadKeyAnEmptyOrAWritableDirectory) {
  std::string err;
  EXPECT_FALSE(load_keys(dir_, err));  // no key at all
  EXPECT_NE(err.find("no <client_id>.key"), std::string::npos) << err;
  write("ok.key", kHex, 0600);
  write("open.key", kHex, 0644);
  EXPECT_FALSE(load_keys(dir_, err));
  EXPECT_NE(err.find("open.key"), std::string::npos) << err;
  std::remove((dir_ + "/open.key").c_str());
  ASSERT_EQ(::chmod(dir_.c_str(), 0777), 0);
  EXPECT_FALSE(load_keys(dir_, err));
  EXPECT_NE(err.find("not writable by group or others"), std::string::npos) << err;
  ASSERT_EQ(::chmod(dir_.c_str(), 0700), 0);
  EXPECT_TRUE(load_keys(dir_, err)) << err;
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

TEST(Mac, CommandTypesEndInAuthThenMac) {
  // verify_received relies on this layout: the tag is the last 32 bytes, auth the byte before.
  const Key k = Key::generate();
  auto m = teleop(1);
  ASSERT_TRUE(sign(k, kTeleopChannel, m));
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(m.getEncodedSize()));
  m.encode(bytes.data(), 0, static_cast<int>(bytes.size()));
  EXPECT_EQ(int{bytes[bytes.size() - 33]}, int{exc::teleop_cmd_t::AUTH_HMAC_SHA512_256});
  EXPECT_TRUE(std::equal(bytes.end() - 32, bytes.end(), m.mac));
  EXPECT_TRUE(verify_received(k, kTeleopChannel, bytes));
  exc::task_cmd_t t{};
  t.seq = 1;
  t.client_id = "x";
  t.kind = exc::task_cmd_t::KIND_ENABLE;
  ASSERT_TRUE(sign(k, kTaskChannel, t));
  std::vector<std::uint8_t> tb(static_cast<std::size_t>(t.getEncodedSize()));
  t.encode(tb.data(), 0, static_cast<int>(tb.size()));
  EXPECT_EQ(int{tb[tb.size() - 33]}, int{exc::task_cmd_t::AUTH_HMAC_SHA512_256});
  EXPECT_TRUE(verify_received(k, kTaskChannel, tb));
}

TEST(Mac, ReceivedBytesAreWhatIsChecked) {
  // Item 5: a changed string NUL terminator decodes to the same message, so a MAC over the
  // re-encoding passed; over the received bytes it does not.
  const Key k = Key::generate();
  auto m = teleop(1);
  ASSERT_TRUE(sign(k, kTeleopChannel, m));
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(m.getEncodedSize()));
  m.encode(bytes.data(), 0, static_cast<int>(bytes.size()));
  // fingerprint (8) + seq (8) + string length (4) + "cab-tablet" (10) -> its NUL terminator
  const std::size_t nul = 8 + 8 + 4 + m.client_id.size();
  ASSERT_EQ(bytes[nul], 0);
  bytes[nul] = 'X';
  exc::teleop_cmd_t decoded;
  ASSERT_EQ(decoded.decode(bytes.data(), 0, static_cast<int>(bytes.size())), static_cast<int>(bytes.size()));
  EXPECT_EQ(decoded.client_id, m.client_id);
  EXPECT_TRUE(verify(k, kTeleopChannel, decoded));  // the re-encoding hides the change
  EXPECT_FALSE(verify_received(k, kTeleopChannel, bytes));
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
