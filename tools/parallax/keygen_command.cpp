// parallax keygen: CURVE key pairs for an encrypted, authenticated stream (serve and
// --connect with --curve-keys; the folder's layout is stream/curve_keys.h's).
#include <cstdio>

#include "commands.h"
#include "stream/curve_keys.h"

namespace px::cli {
namespace {

struct KeygenArgs {
  std::string out, name;
};

int run_keygen(const KeygenArgs& args) {
  StatusOr<KeygenResult> keys = keygen(args.out, args.name);
  if (!keys.ok()) {  // the library's words; a bad client name is --name's
    const std::string& m = keys.status().message();
    return fail(m.starts_with("client name ") ? "--name " + m.substr(std::string("client name ").size()) : m);
  }
  const KeygenResult& made = keys.value();
  for (const std::string& f : made.files) std::printf("wrote %s\n", f.c_str());
  if (made.server_made)
    std::printf("the server: parallax serve --curve-keys %s (keep %s/server.key on the server only)\n", args.out.c_str(), args.out.c_str());
  if (!args.name.empty())
    std::printf("panel %s: copy the folder %s/%s to it, then --connect ... --curve-keys %s (revoke: delete %s/clients/%s.pub, restart serve)\n",
                args.name.c_str(), args.out.c_str(), args.name.c_str(), args.name.c_str(), args.out.c_str(), args.name.c_str());
  else
    std::printf("no client yet: parallax keygen --out %s --name NAME makes one for each panel\n", args.out.c_str());
  return 0;
}

}  // namespace

Run add_keygen(CLI::App& app) {
  auto args = std::make_shared<KeygenArgs>();
  CLI::App* cmd = app.add_subcommand(
      "keygen", "Make CURVE key pairs for an encrypted, authenticated stream (serve / --connect with --curve-keys)");
  cmd->add_option("--out", args->out,
                  "Key folder: DIR/server.key (secret, 0600) and server.pub, made when missing; DIR/clients/NAME.pub, the "
                  "clients serve lets in; DIR/NAME/ (client.key, server.pub), what panel NAME gets")
      ->required()->type_name("DIR");
  cmd->add_option("--name", args->name,
                  "Also make client NAME's key pair (letters, digits, . _ -); the server's is kept when DIR has one")
      ->type_name("NAME");
  return [args] { return run_keygen(*args); };
}

}  // namespace px::cli
