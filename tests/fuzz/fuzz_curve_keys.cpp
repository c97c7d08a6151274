// libFuzzer target: a CURVE key file's text (stream/curve_keys.h), read as a .pub
// (parse_public_key) and as a .key (parse_key_pair: the public key checked against the one
// its secret key makes). A result must be an error naming the file, or keys of 40 Z85
// characters that decode to 32 bytes and encode back to themselves. Seeds: the files
// `parallax keygen` writes (make_seeds.cpp).
#include <cstddef>
#include <cstdint>
#include <string>

#include "stream/curve_keys.h"

namespace {

void check_key(const px::CurveKey& k) {
  if (k.z85.size() != 40) __builtin_trap();
  const px::StatusOr<std::array<std::uint8_t, 32>> bytes = px::decode_z85_key(k.z85);
  if (!bytes.ok() || px::encode_z85_key(bytes.value()) != k.z85) __builtin_trap();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  if (const auto pub = px::parse_public_key(text, "fuzz.pub"); pub.ok()) check_key(pub.value());
  else if (pub.status().message().rfind("fuzz.pub: ", 0) != 0) __builtin_trap();
  if (const auto pair = px::parse_key_pair(text, "fuzz.key"); pair.ok()) {
    check_key(pair.value().public_key);
    check_key(pair.value().secret_key);
  } else if (pair.status().message().rfind("fuzz.key: ", 0) != 0) {
    __builtin_trap();
  }
  return 0;
}
