// Includes zmq.h for its CURVE helpers (key pairs, Z85) only; the sockets are in
// publisher.cpp and subscriber.cpp.
#include "stream/curve_keys.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <zmq.h>

namespace px {
namespace {

namespace fs = std::filesystem;

constexpr char kZ85Alphabet[] = "0123456789abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ.-:+=^!/*?&<>()[]{}@%$#";
constexpr std::size_t kZ85KeyChars = 40;
constexpr std::uintmax_t kMaxKeyFileBytes = 64 * 1024;  // a key file is ~200 bytes; anything far larger is not one

int z85_value(char c) {
  const char* p = std::strchr(kZ85Alphabet, c);
  return c != '\0' && p ? int(p - kZ85Alphabet) : -1;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t\r") - b + 1);
}

// The key lines of a key file, by name ("public-key", "secret-key"), each checked as Z85.
struct KeyLines {
  std::optional<CurveKey> public_key, secret_key;
};

StatusOr<KeyLines> parse_key_lines(const std::string& text, const std::string& path) {
  if (text.size() > kMaxKeyFileBytes) return Status::error(path + ": " + std::to_string(text.size()) + " bytes: not a key file");
  std::istringstream in(text);
  KeyLines keys;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    const std::string where = path + ": line " + std::to_string(n) + ": ";
    const auto eq = t.find('=');
    if (eq == std::string::npos) return Status::error(where + "expected public-key = \"Z85\" or secret-key = \"Z85\"");
    const std::string name = trim(t.substr(0, eq));
    std::string value = trim(t.substr(eq + 1));
    if (value.size() >= 2 && value.front() == '"' && value.back() == '"') value = value.substr(1, value.size() - 2);
    std::optional<CurveKey>* slot = name == "public-key" ? &keys.public_key : name == "secret-key" ? &keys.secret_key : nullptr;
    if (!slot) return Status::error(where + "unknown field '" + name + "' (expected public-key or secret-key)");
    if (*slot) return Status::error(where + name + " given twice");
    auto bytes = decode_z85_key(value);
    if (!bytes.ok()) return Status::error(where + name + ": " + bytes.status().message());
    *slot = CurveKey{value};
  }
  return keys;
}

StatusOr<std::string> read_key_file(const std::string& path) {
  std::error_code ec;
  const std::uintmax_t size = fs::file_size(path, ec);
  if (ec) return Status::error(path + ": cannot read: " + ec.message());
  if (size > kMaxKeyFileBytes) return Status::error(path + ": " + std::to_string(size) + " bytes: not a key file");
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::error(path + ": cannot read: " + std::strerror(errno));
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) return Status::error(path + ": read failed");
  return text.str();
}

StatusOr<CurveKey> public_of(const CurveKey& secret) {
  char pub[kZ85KeyChars + 1] = {};
  if (zmq_curve_public(pub, secret.z85.c_str()) != 0) return Status::error(std::string("zmq_curve_public: ") + zmq_strerror(errno));
  return CurveKey{pub};
}

// Writes the files of one keygen: each to a temporary file (created 0600 or 0644), synced,
// then linked to its name (link fails with EEXIST instead of replacing); on a failure the
// files already linked are removed again, so a keygen leaves all of its files or none.
class FileSet {
 public:
  Status write(const std::string& path, const std::string& text, bool secret) {
    const std::string tmp = path + ".tmp-" + std::to_string(::getpid());
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, secret ? 0600 : 0644);
    if (fd < 0) return fail(path + ": cannot write: " + std::strerror(errno));
    // The mode is the one asked for whatever the umask (a secret key is never readable by
    // others, a public key always is).
    bool ok = ::fchmod(fd, secret ? 0600 : 0644) == 0;
    for (std::size_t done = 0; ok && done < text.size();) {
      const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
      if (n < 0 && errno == EINTR) continue;
      ok = n > 0;
      if (ok) done += std::size_t(n);
    }
    ok = ok && ::fsync(fd) == 0;
    ok = (::close(fd) == 0) && ok;
    if (!ok) {
      const std::string why = std::strerror(errno);
      ::unlink(tmp.c_str());
      return fail(path + ": write failed: " + why);
    }
    const int linked = ::link(tmp.c_str(), path.c_str());
    const int link_errno = errno;
    ::unlink(tmp.c_str());
    if (linked != 0)
      return fail(link_errno == EEXIST ? path + ": exists: not overwritten"
                                       : path + ": cannot write: " + std::strerror(link_errno));
    written_.push_back(path);
    return ok_status();
  }
  const std::vector<std::string>& written() const { return written_; }
  // Removes every file written so far.
  void rollback() {
    for (const std::string& p : written_) ::unlink(p.c_str());
    written_.clear();
  }

 private:
  Status fail(const std::string& message) {
    rollback();
    return Status::error(message);
  }
  std::vector<std::string> written_;
};

Status make_dir(const fs::path& dir, bool secret) {
  std::error_code ec;
  if (fs::is_directory(dir, ec)) return ok_status();
  if (fs::exists(dir, ec)) return Status::error(dir.string() + ": exists and is not a directory");
  fs::create_directories(dir, ec);
  if (ec) return Status::error(dir.string() + ": cannot create: " + ec.message());
  if (secret) fs::permissions(dir, fs::perms::owner_all, ec);
  if (ec) return Status::error(dir.string() + ": cannot restrict to its owner: " + ec.message());
  return ok_status();
}

// A comment line: a path with a line break in it must not end the comment.
std::string one_line(std::string s) {
  std::replace_if(s.begin(), s.end(), [](char c) { return c == '\n' || c == '\r'; }, ' ');
  return s;
}

std::string public_text(const std::string& who, const std::string& use, const CurveKey& pub) {
  return "# parallax CURVE public key: " + who + ". " + one_line(use) + "\npublic-key = \"" + pub.z85 + "\"\n";
}
std::string pair_text(const std::string& who, const std::string& use, const CurveKeyPair& k) {
  return "# parallax CURVE key pair: " + who + ". SECRET: " + one_line(use) + "\npublic-key = \"" + k.public_key.z85 +
         "\"\nsecret-key = \"" + k.secret_key.z85 + "\"\n";
}

bool valid_name(const std::string& name) {
  if (name.empty() || name.size() > 64 || name[0] == '.' || name == "clients") return false;
  return std::all_of(name.begin(), name.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' || c == '_' || c == '-';
  });
}

}  // namespace

bool curve_available() { return zmq_has("curve") != 0; }

Status require_curve() {
  if (curve_available()) return ok_status();
  int major = 0, minor = 0, patch = 0;
  zmq_version(&major, &minor, &patch);
  return Status::error("CURVE is not available in this libzmq (" + std::to_string(major) + "." + std::to_string(minor) + "." +
                       std::to_string(patch) + ", built without libsodium or tweetnacl): encrypted streams need it");
}

StatusOr<CurveKeyPair> make_curve_keypair() {
  PX_RETURN_IF_ERROR(require_curve());
  char pub[kZ85KeyChars + 1] = {}, sec[kZ85KeyChars + 1] = {};
  if (zmq_curve_keypair(pub, sec) != 0) return Status::error(std::string("zmq_curve_keypair: ") + zmq_strerror(errno));
  return CurveKeyPair{CurveKey{pub}, CurveKey{sec}};
}

StatusOr<std::array<std::uint8_t, 32>> decode_z85_key(const std::string& z85) {
  if (z85.size() != kZ85KeyChars)
    return Status::error(std::to_string(z85.size()) + " characters, expected a key of 40 Z85 characters");
  for (std::size_t i = 0; i < z85.size(); i += 5) {
    std::uint64_t v = 0;  // 5 characters are one big-endian 32-bit word
    for (std::size_t j = i; j < i + 5; ++j) {
      const int d = z85_value(z85[j]);
      if (d < 0) return Status::error("character " + std::to_string(j + 1) + " '" + std::string(1, z85[j]) + "' is not Z85");
      v = v * 85 + std::uint64_t(d);
    }
    if (v > 0xFFFFFFFFu) return Status::error("characters " + std::to_string(i + 1) + "-" + std::to_string(i + 5) + " are not Z85 (over 32 bits)");
  }
  std::array<std::uint8_t, 32> out{};
  if (!zmq_z85_decode(out.data(), z85.c_str())) return Status::error("not Z85");
  return out;
}

std::string encode_z85_key(const std::array<std::uint8_t, 32>& key) {
  char z85[kZ85KeyChars + 1] = {};
  zmq_z85_encode(z85, key.data(), key.size());
  return z85;
}

StatusOr<CurveKey> parse_public_key(const std::string& text, const std::string& path) {
  PX_ASSIGN_OR_RETURN(const KeyLines k, parse_key_lines(text, path));
  if (k.secret_key) return Status::error(path + ": holds a secret key: only public keys belong here (keep the .key file private)");
  if (!k.public_key) return Status::error(path + ": no public-key line");
  return *k.public_key;
}

StatusOr<CurveKeyPair> parse_key_pair(const std::string& text, const std::string& path) {
  PX_RETURN_IF_ERROR(require_curve());
  PX_ASSIGN_OR_RETURN(const KeyLines k, parse_key_lines(text, path));
  if (!k.secret_key) return Status::error(path + ": no secret-key line (a .pub file where a .key belongs?)");
  PX_ASSIGN_OR_RETURN(const CurveKey derived, public_of(*k.secret_key));
  if (k.public_key && !(*k.public_key == derived))
    return Status::error(path + ": its public-key is not the secret key's (the file was edited or mixed up)");
  return CurveKeyPair{derived, *k.secret_key};
}

StatusOr<CurveKey> read_public_key(const std::string& path) {
  PX_ASSIGN_OR_RETURN(const std::string text, read_key_file(path));
  return parse_public_key(text, path);
}

StatusOr<CurveKeyPair> read_key_pair(const std::string& path) {
  PX_RETURN_IF_ERROR(require_curve());
  PX_ASSIGN_OR_RETURN(const std::string text, read_key_file(path));
  return parse_key_pair(text, path);
}

StatusOr<CurveServerKeys> read_server_keys(const std::string& dir) {
  const fs::path root(dir);
  CurveServerKeys keys;
  PX_ASSIGN_OR_RETURN(keys.server, read_key_pair((root / "server.key").string()));
  const fs::path clients = root / "clients";
  std::error_code ec;
  std::vector<fs::path> files;
  for (fs::directory_iterator it(clients, ec), end; !ec && it != end; it.increment(ec))
    if (it->path().extension() == ".pub") files.push_back(it->path());
  if (ec) return Status::error(clients.string() + ": cannot list: " + ec.message());
  std::sort(files.begin(), files.end());
  for (const fs::path& f : files) {
    PX_ASSIGN_OR_RETURN(CurveKey pub, read_public_key(f.string()));
    keys.clients.push_back({f.stem().string(), std::move(pub)});
  }
  if (keys.clients.empty())
    return Status::error(clients.string() + ": no client keys (*.pub): no panel could connect (parallax keygen --out " + dir +
                         " --name NAME makes one)");
  return keys;
}

StatusOr<CurveClientKeys> read_client_keys(const std::string& dir) {
  const fs::path root(dir);
  CurveClientKeys keys;
  std::error_code ec;
  if (!fs::exists(root / "client.key", ec) && fs::exists(root / "server.key", ec))
    return Status::error((root / "client.key").string() +
                         ": missing; this is the server's key folder: a client takes its own, DIR/NAME from parallax keygen --name NAME");
  PX_ASSIGN_OR_RETURN(keys.client, read_key_pair((root / "client.key").string()));
  PX_ASSIGN_OR_RETURN(keys.server_public, read_public_key((root / "server.pub").string()));
  return keys;
}

StatusOr<KeygenResult> keygen(const std::string& dir, const std::string& name) {
  PX_RETURN_IF_ERROR(require_curve());
  if (!name.empty() && !valid_name(name))
    return Status::error("client name " + name + ": expected letters, digits, '.', '_' or '-' (at most 64, not starting with '.', not 'clients')");
  const fs::path root(dir);
  const std::string server_key = (root / "server.key").string();
  KeygenResult result;
  std::error_code ec;
  const bool have_server = fs::exists(server_key, ec);
  if (have_server && name.empty())
    return Status::error(server_key + ": exists: not overwritten (remove it for a new server key, and give every panel the new "
                         "server.pub; --name NAME adds a client)");
  // Client NAME's files first checked, so that an existing client leaves the folder untouched.
  const fs::path client_dir = root / name;
  const std::string client_key = (client_dir / "client.key").string(), client_server_pub = (client_dir / "server.pub").string(),
                    authorized = (root / "clients" / (name + ".pub")).string();
  if (!name.empty())
    for (const std::string& p : {client_key, client_server_pub, authorized})
      if (fs::exists(p, ec)) return Status::error(p + ": exists: not overwritten (client " + name + " has keys; remove them first)");

  CurveKeyPair server;
  if (have_server) {
    PX_ASSIGN_OR_RETURN(server, read_key_pair(server_key));
  } else {
    PX_ASSIGN_OR_RETURN(server, make_curve_keypair());
  }
  PX_RETURN_IF_ERROR(make_dir(root, false));
  PX_RETURN_IF_ERROR(make_dir(root / "clients", false));
  FileSet files;
  if (!have_server) {
    PX_RETURN_IF_ERROR(files.write((root / "server.pub").string(),
                                   public_text("the server", "Give it to every panel (keygen --name NAME puts it in " + (root / "NAME").string() + "/).", server.public_key), false));
    PX_RETURN_IF_ERROR(files.write(server_key, pair_text("the server", "keep it on the server only (serve --curve-keys " + dir + ").", server), true));
    result.server_made = true;
  }
  if (!name.empty()) {
    PX_ASSIGN_OR_RETURN(const CurveKeyPair client, make_curve_keypair());
    // A failure past here removes what this call wrote, the server's new keys included.
    Status s = make_dir(client_dir, true);
    if (s.ok()) s = files.write(client_server_pub, public_text("the server", "Panel " + name + " checks the server against it.", server.public_key), false);
    if (s.ok()) s = files.write(client_key, pair_text("client " + name, "copy this folder to panel " + name + " only (--curve-keys " + client_dir.string() + ").", client), true);
    if (s.ok()) s = files.write(authorized, public_text("client " + name, "serve lets it in while this file is here; delete it (and restart serve) to revoke.", client.public_key), false);
    if (!s.ok()) {
      files.rollback();
      ::rmdir(client_dir.c_str());  // only if empty: a folder that was there before keeps what it had
      return s;
    }
  }
  result.files = files.written();
  return result;
}

}  // namespace px
