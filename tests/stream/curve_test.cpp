// CURVE on the stream: the key files (keygen, reading, every way one can be malformed), and
// on loopback with real ZeroMQ an encrypted stream, clients that must get nothing (a key the
// publisher does not know, a wrong server key, no keys at all), the bytes on the wire, and
// the ZAP handler stopping with its publisher. Every wait is for an event, with a deadline.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <thread>

#include "stream/curve_keys.h"
#include "stream/publisher.h"
#include "stream/stream_source.h"
#include "stream/subscriber.h"

#include "stream/loopback.h"

namespace px {
namespace {

namespace fs = std::filesystem;
using namespace loopback;
using namespace std::chrono_literals;

// A fresh, empty folder per test, removed after it.
class TempDir {
 public:
  TempDir() {
    path_ = fs::temp_directory_path() /
            ("px_curve_test_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "_" +
             std::to_string(::getpid()));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  std::string operator/(const std::string& p) const { return (path_ / p).string(); }
  std::string str() const { return path_.string(); }

 private:
  fs::path path_;
};

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}
void put(const std::string& path, const std::string& text) { std::ofstream(path) << text; }
unsigned mode_of(const std::string& path) {
  struct stat st {};
  ::stat(path.c_str(), &st);
  return unsigned(st.st_mode & 0777);
}
bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// keygen's server and client "panel" in dir.
struct Keys {
  CurveServerKeys server;
  CurveClientKeys client;
};
Keys make_keys(const TempDir& dir) {
  StatusOr<KeygenResult> made = keygen(dir.str(), "panel");
  EXPECT_TRUE(made.ok()) << made.status().message();
  StatusOr<CurveServerKeys> server = read_server_keys(dir.str());
  StatusOr<CurveClientKeys> client = read_client_keys(dir / "panel");
  EXPECT_TRUE(server.ok()) << server.status().message();
  EXPECT_TRUE(client.ok()) << client.status().message();
  return {server.value(), client.value()};
}

PublisherOptions curve_server(const CurveServerKeys& k) {
  PublisherOptions o;
  o.curve = k;
  return o;
}
SubscriberOptions curve_client(const CurveClientKeys& k) {
  SubscriberOptions o;
  o.curve = k;
  return o;
}

// --- The key files ---

TEST(CurveKeys, CurveIsBuiltIn) { ASSERT_TRUE(curve_available()) << require_curve().message(); }

// The server key pair of ZeroMQ's manual (zmq_curve(7), its example): made
// outside this project, so that reading does not only agree with its own writing.
TEST(CurveKeys, ReadsZeroMqsTestKeyPair) {
  TempDir dir;
  put(dir / "x.key", "# from libzmq\n\npublic-key = \"rq:rM>}U?@Lns47E1%kR.o@n%FcmmsL/@{H8]yf7\"\n"
                     "  secret-key = JTKVSB%%)wK0E.X)V>+}o?pNmC{O&4W4b!Ni{Lh6  \n");
  StatusOr<CurveKeyPair> k = read_key_pair(dir / "x.key");
  ASSERT_TRUE(k.ok()) << k.status().message();
  EXPECT_EQ(k.value().public_key.z85, "rq:rM>}U?@Lns47E1%kR.o@n%FcmmsL/@{H8]yf7");
  // Z85 both ways: 40 characters are 32 bytes, and back.
  StatusOr<std::array<std::uint8_t, 32>> bytes = decode_z85_key(k.value().secret_key.z85);
  ASSERT_TRUE(bytes.ok());
  EXPECT_EQ(encode_z85_key(bytes.value()), "JTKVSB%%)wK0E.X)V>+}o?pNmC{O&4W4b!Ni{Lh6");
}

TEST(CurveKeys, KeygenLayoutRoundTrips) {
  TempDir dir;
  StatusOr<KeygenResult> made = keygen(dir.str(), "panel1");
  ASSERT_TRUE(made.ok()) << made.status().message();
  EXPECT_TRUE(made.value().server_made);
  const std::vector<std::string> expected = {dir / "server.pub", dir / "server.key", dir / "panel1/server.pub",
                                             dir / "panel1/client.key", dir / "clients/panel1.pub"};
  EXPECT_EQ(made.value().files, expected);
  EXPECT_EQ(mode_of(dir / "server.key"), 0600u);
  EXPECT_EQ(mode_of(dir / "panel1/client.key"), 0600u);
  EXPECT_EQ(mode_of(dir / "panel1"), 0700u);
  EXPECT_EQ(mode_of(dir / "server.pub"), 0644u);
  EXPECT_EQ(mode_of(dir / "clients/panel1.pub"), 0644u);
  for (const fs::directory_entry& e : fs::recursive_directory_iterator(dir.str()))
    EXPECT_FALSE(contains(e.path().filename().string(), ".tmp")) << e.path();

  StatusOr<CurveServerKeys> server = read_server_keys(dir.str());
  ASSERT_TRUE(server.ok()) << server.status().message();
  StatusOr<CurveClientKeys> client = read_client_keys(dir / "panel1");
  ASSERT_TRUE(client.ok()) << client.status().message();
  ASSERT_EQ(server.value().clients.size(), 1u);
  EXPECT_EQ(server.value().clients[0].name, "panel1");
  EXPECT_EQ(server.value().clients[0].public_key, client.value().client.public_key);
  EXPECT_EQ(client.value().server_public, server.value().server.public_key);
  EXPECT_NE(client.value().client.secret_key, server.value().server.secret_key);

  // A second client keeps the server's key; the first's files are not touched.
  const std::string server_key = slurp(dir / "server.key"), panel1 = slurp(dir / "panel1/client.key");
  StatusOr<KeygenResult> second = keygen(dir.str(), "panel2");
  ASSERT_TRUE(second.ok()) << second.status().message();
  EXPECT_FALSE(second.value().server_made);
  EXPECT_EQ(second.value().files.size(), 3u);
  EXPECT_EQ(slurp(dir / "server.key"), server_key);
  EXPECT_EQ(read_server_keys(dir.str()).value().clients.size(), 2u);
  EXPECT_EQ(read_client_keys(dir / "panel2").value().server_public, server.value().server.public_key);

  // Nothing is overwritten: the server again, or a client again, is an error naming the file.
  StatusOr<KeygenResult> again = keygen(dir.str(), "");
  ASSERT_FALSE(again.ok());
  EXPECT_TRUE(contains(again.status().message(), dir / "server.key" + ": exists: not overwritten")) << again.status().message();
  StatusOr<KeygenResult> twice = keygen(dir.str(), "panel1");
  ASSERT_FALSE(twice.ok());
  EXPECT_TRUE(contains(twice.status().message(), "exists: not overwritten")) << twice.status().message();
  EXPECT_EQ(slurp(dir / "server.key"), server_key);
  EXPECT_EQ(slurp(dir / "panel1/client.key"), panel1);

  for (const std::string& bad : std::vector<std::string>{"clients", ".hidden", "a/b", "x y", std::string(65, 'n')}) {
    StatusOr<KeygenResult> named = keygen(dir.str(), bad);
    ASSERT_FALSE(named.ok()) << bad;
    EXPECT_TRUE(contains(named.status().message(), "client name " + bad + ": expected")) << named.status().message();  // (keygen says --name)
  }
}

// A keygen that cannot write leaves nothing behind: here the client's folder is a file.
TEST(CurveKeys, KeygenWritesAllOrNothing) {
  TempDir dir;
  put(dir / "panel", "in the way\n");
  StatusOr<KeygenResult> made = keygen(dir.str(), "panel");
  ASSERT_FALSE(made.ok());
  EXPECT_TRUE(contains(made.status().message(), dir / "panel")) << made.status().message();
  EXPECT_FALSE(fs::exists(dir / "server.key"));
  EXPECT_FALSE(fs::exists(dir / "server.pub"));
  EXPECT_FALSE(fs::exists(dir / "clients/panel.pub"));
}

TEST(CurveKeys, MalformedFilesAreNamed) {
  TempDir dir;
  ASSERT_TRUE(keygen(dir.str(), "panel").ok());
  const std::string good_pub = "rq:rM>}U?@Lns47E1%kR.o@n%FcmmsL/@{H8]yf7";  // zmq_curve(7)'s: no '=' in it, for the bare-key case
  struct Case {
    std::string text, expected;
  };
  const std::vector<Case> pubs = {
      {"", "no public-key line"},
      {"# only a comment\n", "no public-key line"},
      {"public-key = \"" + good_pub.substr(0, 39) + "\"\n", "line 1: public-key: 39 characters, expected a key of 40"},
      {"\npublic-key = \"" + good_pub.substr(0, 39) + "~\"\n", "line 2: public-key: character 40 '~' is not Z85"},
      {"public-key = \"" + std::string(40, '#') + "\"\n", "characters 1-5 are not Z85 (over 32 bits)"},
      {"publickey = \"" + good_pub + "\"\n", "line 1: unknown field 'publickey'"},
      {good_pub + "\n", "line 1: expected public-key = \"Z85\""},
      {"public-key = \"" + good_pub + "\"\npublic-key = \"" + good_pub + "\"\n", "line 2: public-key given twice"},
      {slurp(dir / "panel/client.key"), "holds a secret key: only public keys belong here"},
      {std::string(100000, '#'), "100000 bytes: not a key file"},
  };
  for (const Case& c : pubs) {
    put(dir / "clients/panel.pub", c.text);
    StatusOr<CurveServerKeys> k = read_server_keys(dir.str());
    ASSERT_FALSE(k.ok()) << c.expected;
    EXPECT_TRUE(contains(k.status().message(), dir / "clients/panel.pub" + ": ")) << k.status().message();
    EXPECT_TRUE(contains(k.status().message(), c.expected)) << k.status().message();
    EXPECT_FALSE(contains(k.status().message(), "\n"));
  }
  fs::remove(dir / "clients/panel.pub");
  StatusOr<CurveServerKeys> none = read_server_keys(dir.str());
  ASSERT_FALSE(none.ok());
  EXPECT_TRUE(contains(none.status().message(), dir / "clients" + ": no client keys (*.pub)")) << none.status().message();

  // A key pair: a .pub in its place, a public key that is not its secret's, missing files.
  const std::string pair = slurp(dir / "panel/client.key");
  put(dir / "panel/client.key", slurp(dir / "server.pub"));
  EXPECT_TRUE(contains(read_client_keys(dir / "panel").status().message(), dir / "panel/client.key: no secret-key line"));
  std::string swapped = pair;
  swapped.replace(swapped.find("public-key = \"") + 14, 40, good_pub);
  put(dir / "panel/client.key", swapped);
  EXPECT_TRUE(contains(read_client_keys(dir / "panel").status().message(), "its public-key is not the secret key's"));
  put(dir / "panel/client.key", pair);
  ASSERT_TRUE(read_client_keys(dir / "panel").ok());
  fs::remove(dir / "panel/server.pub");
  EXPECT_TRUE(contains(read_client_keys(dir / "panel").status().message(), dir / "panel/server.pub: cannot read"));
  EXPECT_TRUE(contains(read_client_keys(dir / "nowhere").status().message(), dir / "nowhere/client.key: cannot read"));
  // The server's folder given to a client says which folder a client takes.
  EXPECT_TRUE(contains(read_client_keys(dir.str()).status().message(), "this is the server's key folder"));
  fs::remove(dir / "server.key");
  EXPECT_TRUE(contains(read_server_keys(dir.str()).status().message(), dir / "server.key: cannot read"));
}

// --- On loopback ---

TEST(CurveLoopback, AnEncryptedStreamDeliversFrames) {
  TempDir dir;
  const Keys keys = make_keys(dir);
  std::unique_ptr<Publisher> pub = publisher("tcp://127.0.0.1:*", curve_server(keys.server));
  ASSERT_TRUE(pub);
  EXPECT_TRUE(pub->encrypted());
  StreamSourceOptions o = source_options(pub->endpoint());
  o.subscriber.curve = keys.client;
  StatusOr<std::unique_ptr<StreamSource>> source = open_stream_source(o);
  ASSERT_TRUE(source.ok()) << source.status().message();
  Repeater r(*pub, 300);
  StageTimer timer;
  for (std::size_t f = 0; f < 3; ++f) {
    StatusOr<PointCloud> cloud = source.value()->load(f, timer);
    ASSERT_TRUE(cloud.ok()) << cloud.status().message();
    EXPECT_EQ(cloud.value().size(), 300u);
  }
  const StreamStats s = source.value()->stats();
  EXPECT_EQ(s.corrupt, 0u);
  EXPECT_GE(s.handshakes, 1u);
  EXPECT_EQ(s.handshake_failures, 0u);
  const AuthStats a = pub->auth_stats();
  EXPECT_GE(a.accepted, 1u);
  EXPECT_EQ(a.refused, 0u);
  EXPECT_EQ(a.last_accepted, "panel");
}

// A client that must get nothing: it fails its handshake (twice, so it retried), takes no
// message off the socket, and the source's error says why.
void expect_nothing(Publisher& pub, const SubscriberOptions& client, const std::string& why, bool may_hang_up = false) {
  StreamSourceOptions o = source_options(pub.endpoint());
  o.subscriber.curve = client.curve;
  StatusOr<std::unique_ptr<StreamSource>> source = open_stream_source(o);
  ASSERT_TRUE(source.ok()) << source.status().message();
  Repeater r(pub, 300);
  ASSERT_TRUE(wait_until([&] { return source.value()->stats().handshake_failures >= 2; }));
  const StreamStats s = source.value()->stats();
  EXPECT_EQ(s.messages, 0u);
  EXPECT_EQ(s.handshakes, 0u);
  // Which side reads the other's greeting first decides whether a mismatch is reported as
  // one or as the peer hanging up: either is a failed handshake.
  const bool hung_up = contains(s.last_handshake_error, "handshake failed: ");
  EXPECT_TRUE(contains(s.last_handshake_error, why) || (may_hang_up && hung_up)) << s.last_handshake_error;
  // The source, asked for a frame, gives the --connect-timeout error with the reason.
  StreamSourceOptions quick = o;
  quick.connect_timeout_s = 0.2;
  StatusOr<std::unique_ptr<StreamSource>> impatient = open_stream_source(quick);
  ASSERT_TRUE(impatient.ok());
  ASSERT_TRUE(wait_until([&] { return impatient.value()->stats().handshake_failures >= 1; }));
  StageTimer timer;
  StatusOr<PointCloud> f = impatient.value()->load(0, timer);
  ASSERT_FALSE(f.ok());
  const std::string m = f.status().message();
  EXPECT_TRUE(contains(m, "no frame within 0.2 s (")) << m;
  EXPECT_TRUE(contains(m, "handshake(s) failed, the last: " + why) || (may_hang_up && contains(m, "the last: handshake failed: ")))
      << m;
  EXPECT_EQ(contains(m, "authentication may be the cause"), client.curve.has_value()) << m;
  EXPECT_EQ(contains(m, "does the publisher encrypt (CURVE keys)?"), !client.curve.has_value()) << m;
  EXPECT_FALSE(contains(m, "\n"));
}

TEST(CurveLoopback, AnUnauthorizedKeyGetsNothing) {
  TempDir dir;
  const Keys keys = make_keys(dir);
  std::unique_ptr<Publisher> pub = publisher("tcp://127.0.0.1:*", curve_server(keys.server));
  ASSERT_TRUE(pub);
  CurveClientKeys stranger = keys.client;
  stranger.client = make_curve_keypair().value();  // knows the server's key, but is not in clients/
  expect_nothing(*pub, curve_client(stranger), "the publisher refused this client's key (ZAP status 400)");
  const AuthStats a = pub->auth_stats();
  EXPECT_GE(a.refused, 2u);
  EXPECT_EQ(a.accepted, 0u);
  EXPECT_TRUE(contains(a.last_refused, stranger.client.public_key.z85 + " from 127.0.0.1")) << a.last_refused;
}

TEST(CurveLoopback, AWrongServerKeyGetsNothing) {
  TempDir dir;
  const Keys keys = make_keys(dir);
  std::unique_ptr<Publisher> pub = publisher("tcp://127.0.0.1:*", curve_server(keys.server));
  ASSERT_TRUE(pub);
  CurveClientKeys misled = keys.client;  // an authorized client, told another server's key
  misled.server_public = make_curve_keypair().value().public_key;
  expect_nothing(*pub, curve_client(misled), "handshake failed");
  EXPECT_EQ(pub->auth_stats().accepted, 0u);  // it never got as far as the ZAP handler
}

TEST(CurveLoopback, APlaintextClientGetsNothing) {
  TempDir dir;
  const Keys keys = make_keys(dir);
  std::unique_ptr<Publisher> pub = publisher("tcp://127.0.0.1:*", curve_server(keys.server));
  ASSERT_TRUE(pub);
  expect_nothing(*pub, SubscriberOptions{}, "security mismatch: only one side uses CURVE", true);
}

TEST(CurveLoopback, ACurveClientOfAPlaintextPublisherGetsNothing) {
  TempDir dir;
  const Keys keys = make_keys(dir);
  std::unique_ptr<Publisher> pub = publisher();
  ASSERT_TRUE(pub);
  EXPECT_FALSE(pub->encrypted());
  expect_nothing(*pub, curve_client(keys.client), "security mismatch: only one side uses CURVE", true);
}

// A TCP relay between a subscriber and a publisher that keeps every byte the publisher sends.
class Tap {
 public:
  explicit Tap(int upstream_port) : upstream_port_(upstream_port) {
    listener_ = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t len = sizeof a;
    EXPECT_EQ(::bind(listener_, reinterpret_cast<sockaddr*>(&a), len), 0);
    EXPECT_EQ(::listen(listener_, 4), 0);
    ::getsockname(listener_, reinterpret_cast<sockaddr*>(&a), &len);
    port_ = ntohs(a.sin_port);
    thread_ = std::thread([this] { run(); });
  }
  ~Tap() {
    stop_ = true;
    thread_.join();
    ::close(listener_);
  }
  int port() const { return port_; }
  std::string captured() {
    std::lock_guard lock(mutex_);
    return captured_;
  }

 private:
  void run() {
    pollfd l{listener_, POLLIN, 0};
    while (!stop_ && ::poll(&l, 1, 50) <= 0) {}
    if (stop_) return;
    const int down = ::accept(listener_, nullptr, nullptr);
    const int up = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = htons(std::uint16_t(upstream_port_));
    if (::connect(up, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0) {
      pollfd fds[2] = {{down, POLLIN, 0}, {up, POLLIN, 0}};
      char buf[65536];
      for (bool open = true; open && !stop_;) {
        if (::poll(fds, 2, 50) <= 0) continue;
        for (int i = 0; i < 2 && open; ++i) {
          if (!(fds[i].revents & (POLLIN | POLLHUP | POLLERR))) continue;
          const ssize_t n = ::read(fds[i].fd, buf, sizeof buf);
          open = n > 0 && ::write(fds[1 - i].fd, buf, std::size_t(n)) == n;
          if (open && i == 1) {
            std::lock_guard lock(mutex_);
            captured_.append(buf, std::size_t(n));
          }
        }
      }
    }
    ::close(up);
    ::close(down);
  }
  int upstream_port_, port_ = 0, listener_ = -1;
  std::atomic<bool> stop_{false};
  std::mutex mutex_;
  std::string captured_;
  std::thread thread_;
};

int port_of(const std::string& endpoint) { return std::stoi(endpoint.substr(endpoint.rfind(':') + 1)); }

// What crosses the wire from the publisher, with and without CURVE: the frames' magic and
// their Draco payload are there in the clear without, and nowhere with.
std::string wire_bytes(const std::optional<Keys>& keys) {
  std::unique_ptr<Publisher> pub = publisher("tcp://127.0.0.1:*", keys ? curve_server(keys->server) : PublisherOptions{});
  if (!pub) return "";
  Tap tap(port_of(pub->endpoint()));
  StatusOr<std::unique_ptr<Subscriber>> sub =
      Subscriber::connect("tcp://127.0.0.1:" + std::to_string(tap.port()), keys ? curve_client(keys->client) : SubscriberOptions{});
  EXPECT_TRUE(sub.ok());
  if (!sub.ok()) return "";
  Repeater r(*pub, 300);
  std::uint64_t gen = 0;
  for (int k = 0; k < 3; ++k) {  // three frames through the tap
    std::optional<Subscriber::Frame> f = sub.value()->take_newer(gen, kDeadline);
    EXPECT_TRUE(f);
    if (!f) break;
    gen = f->generation;
  }
  return tap.captured();
}

TEST(CurveLoopback, TheBytesOnTheWireAreEncrypted) {
  TempDir dir;
  const Keys keys = make_keys(dir);
  const std::vector<char> frame = good_message(300, 0);
  const std::string draco(frame.begin() + kFrameHeaderBytes, frame.begin() + kFrameHeaderBytes + 5);  // "DRACO"
  ASSERT_EQ(draco, "DRACO");
  const std::string plain = wire_bytes(std::nullopt);
  EXPECT_TRUE(contains(plain, "PXF1"));
  EXPECT_TRUE(contains(plain, draco));
  EXPECT_TRUE(contains(plain, "NULL"));  // ZMTP's greeting names the mechanism
  const std::string encrypted = wire_bytes(keys);
  EXPECT_GT(encrypted.size(), 3 * frame.size());
  EXPECT_TRUE(contains(encrypted, "CURVE"));
  EXPECT_FALSE(contains(encrypted, "PXF1"));
  EXPECT_FALSE(contains(encrypted, draco));
}

// The publisher stops its ZAP handler and joins it whatever its clients are doing (one
// authenticated, one being refused over and over); a publisher bound again on the same
// endpoint (a fresh handler at the same inproc name) is picked up by the same subscriber.
TEST(CurveLoopback, TheZapHandlerStopsWithItsPublisher) {
  TempDir dir;
  const Keys keys = make_keys(dir);
  std::unique_ptr<Publisher> pub = publisher("tcp://127.0.0.1:*", curve_server(keys.server));
  ASSERT_TRUE(pub);
  const std::string endpoint = pub->endpoint();
  StatusOr<std::unique_ptr<Subscriber>> sub = Subscriber::connect(endpoint, curve_client(keys.client));
  CurveClientKeys stranger = keys.client;
  stranger.client = make_curve_keypair().value();
  StatusOr<std::unique_ptr<Subscriber>> refused = Subscriber::connect(endpoint, curve_client(stranger));
  ASSERT_TRUE(sub.ok() && refused.ok());
  std::uint64_t gen = 0;
  for (int run = 0; run < 3; ++run) {
    {
      Repeater r(*pub, 100 + std::size_t(run), 0);
      std::optional<Subscriber::Frame> f = sub.value()->take_newer(gen, kDeadline);
      while (f && f->cloud.size() != 100u + std::size_t(run)) f = sub.value()->take_newer(f->generation, kDeadline);
      ASSERT_TRUE(f) << "run " << run;
      gen = f->generation;
      ASSERT_TRUE(wait_until([&] { return pub->auth_stats().refused >= 1; }));
    }
    pub.reset();  // closes the socket, stops and joins the ZAP thread
    std::string why;
    ASSERT_TRUE(wait_until([&] {
      StatusOr<std::unique_ptr<Publisher>> p = Publisher::bind(endpoint, curve_server(keys.server));
      if (p.ok()) pub = std::move(p).value();
      else why = p.status().message();
      return pub != nullptr;
    })) << why;
  }
  EXPECT_EQ(refused.value()->stats().messages, 0u);
  EXPECT_GE(refused.value()->stats().handshake_failures, 3u);
}

}  // namespace
}  // namespace px
