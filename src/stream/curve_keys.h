// CURVE keys for the stream (docs/streaming.md, "Security"): ZeroMQ's CurveZMQ (Curve25519
// key exchange, XSalsa20-Poly1305 per message) encrypts and authenticates the PUB/SUB link.
// Keys are 32 bytes, kept in text files as Z85 (ZeroMQ's base-85: 40 characters).
//
// The key folder `parallax keygen --out DIR [--name NAME]` makes:
//
//   DIR/server.key         the server's key pair (public-key and secret-key lines), mode 0600
//   DIR/server.pub         the server's public key
//   DIR/clients/NAME.pub   the public key of client NAME: serve accepts these and only these
//   DIR/NAME/client.key    client NAME's key pair, mode 0600    } DIR/NAME/ is what goes to
//   DIR/NAME/server.pub    a copy of DIR/server.pub             } panel NAME
//
// `serve --curve-keys DIR` reads DIR/server.key and DIR/clients/*.pub; a client's
// `--curve-keys DIR/NAME` reads DIR/NAME/client.key and DIR/NAME/server.pub.
//
// A key file: lines `public-key = "Z85"` and (in a .key) `secret-key = "Z85"`, the quotes
// optional; blank lines and lines starting with # are ignored; anything else is an error
// naming the file and the line. A .key's public key must be the one its secret key makes.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/status.h"

namespace px {

// A Curve25519 key, public or secret, as its 40 Z85 characters (what ZeroMQ's socket
// options take).
struct CurveKey {
  std::string z85;
  bool operator==(const CurveKey&) const = default;
};

struct CurveKeyPair {
  CurveKey public_key, secret_key;
};

// An authorized client: its name (the file's stem) and its public key.
struct AuthorizedKey {
  std::string name;
  CurveKey public_key;
};

// What `serve --curve-keys DIR` needs: its own key pair and the clients it lets in.
struct CurveServerKeys {
  CurveKeyPair server;
  std::vector<AuthorizedKey> clients;  // in name order
};

// What `render/bench/view --connect ... --curve-keys DIR` needs: its key pair and the
// server's public key (which the server proves it holds the secret of in the handshake).
struct CurveClientKeys {
  CurveKeyPair client;
  CurveKey server_public;
};

// Whether this libzmq was built with CURVE (zmq_has("curve")).
bool curve_available();
// An error "CURVE is not available in this libzmq ..." when it is not, for every entry point.
Status require_curve();

// A fresh key pair (zmq_curve_keypair: libsodium's or tweetnacl's randombytes).
StatusOr<CurveKeyPair> make_curve_keypair();

// Checks 40 characters of the Z85 alphabet; the error says which character is wrong.
// The 32 bytes they decode to, e.g. to compare with a ZAP request's binary key.
StatusOr<std::array<std::uint8_t, 32>> decode_z85_key(const std::string& z85);
std::string encode_z85_key(const std::array<std::uint8_t, 32>& key);

// Reads a .pub file: its public-key line. A file that holds a secret-key line is refused
// (a secret key where only public ones belong).
StatusOr<CurveKey> read_public_key(const std::string& path);
// Reads a .key file: both lines, the public key checked against the secret's.
StatusOr<CurveKeyPair> read_key_pair(const std::string& path);
// The same from a key file's text (at most 64 KiB; untrusted); path names it in the errors.
StatusOr<CurveKey> parse_public_key(const std::string& text, const std::string& path);
StatusOr<CurveKeyPair> parse_key_pair(const std::string& text, const std::string& path);

// DIR/server.key and every DIR/clients/*.pub (at least one: with none, no client could ever
// connect). Errors name the file.
StatusOr<CurveServerKeys> read_server_keys(const std::string& dir);
// DIR/client.key and DIR/server.pub.
StatusOr<CurveClientKeys> read_client_keys(const std::string& dir);

// What `parallax keygen` wrote.
struct KeygenResult {
  bool server_made = false;       // false: DIR/server.key was there and is kept
  std::vector<std::string> files;  // the files written, in order
};
// Makes DIR (and DIR/clients, DIR/NAME) as needed, the server's key pair when DIR/server.key
// is missing, and with a non-empty name client NAME's key pair. Never overwrites a file: an
// existing DIR/server.key without a name, or any of client NAME's files, is an error naming
// it. Each file is written whole or not at all (a temporary file, then linked into place,
// which fails rather than replace), secret keys created with mode 0600; when one file fails,
// those written before it are removed. NAME: letters, digits, '.', '_', '-', not starting
// with '.', not "clients".
StatusOr<KeygenResult> keygen(const std::string& dir, const std::string& name);

}  // namespace px
