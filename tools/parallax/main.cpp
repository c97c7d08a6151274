// parallax: renders point clouds into elemental image arrays for integral-imaging displays.
#include <cstdio>
#include <cstdlib>
#include <exception>

#include "commands.h"
#include "core/cpu.h"

int main(int argc, char** argv) {
  CLI::App app{"parallax: point clouds to elemental image arrays for integral-imaging (light-field) displays"};
  app.require_subcommand(1);
  app.failure_message([](const CLI::App* a, const CLI::Error& e) {
    return "parallax" + (a->get_parent() ? " " + a->get_name() : std::string()) + ": " + e.what() + " (see --help)\n";
  });
  px::cli::Run render = px::cli::add_render(app);
  px::cli::Run eval = px::cli::add_eval(app);
  px::cli::Run info = px::cli::add_info(app);
  px::cli::Run convert = px::cli::add_convert(app);
  px::cli::Run bench = px::cli::add_bench(app);
  px::cli::Run view = px::cli::add_view(app);
  px::cli::Run preview = px::cli::add_preview(app);
  px::cli::Run quilt = px::cli::add_quilt(app);
  px::cli::Run serve = px::cli::add_serve(app);
  px::cli::Run keygen = px::cli::add_keygen(app);
  px::cli::Run compare = px::cli::add_compare(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  // PARALLAX_ISA (core/cpu.h) checked before any work: a value it does not know is an error
  // here, not at the first kernel.
  if (const auto isa = px::parse_isa_setting(std::getenv("PARALLAX_ISA")); !isa.ok()) return px::cli::fail(isa.status().message());
  try {
    if (app.got_subcommand("render")) return render();
    if (app.got_subcommand("eval")) return eval();
    if (app.got_subcommand("info")) return info();
    if (app.got_subcommand("convert")) return convert();
    if (app.got_subcommand("bench")) return bench();
    if (app.got_subcommand("view")) return view();
    if (app.got_subcommand("preview")) return preview();
    if (app.got_subcommand("quilt")) return quilt();
    if (app.got_subcommand("serve")) return serve();
    if (app.got_subcommand("keygen")) return keygen();
    if (app.got_subcommand("compare")) return compare();
  } catch (const std::exception& e) {  // a bug or an exhausted resource: still one line
    return px::cli::fail(std::string("unexpected error: ") + e.what());
  }
  return 1;
}
