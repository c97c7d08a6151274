// Subcommands of the parallax program. Each adds its options to the app and returns the
// function that runs it; they only parse arguments, call the libraries and write files
// (options.h: what they share).
#pragma once

#include <functional>
#include <string>

#include <CLI/CLI.hpp>

#include "options.h"

namespace px::cli {

using Run = std::function<int()>;

Run add_render(CLI::App& app);
Run add_eval(CLI::App& app);
Run add_info(CLI::App& app);
Run add_convert(CLI::App& app);
Run add_bench(CLI::App& app);
Run add_view(CLI::App& app);
Run add_preview(CLI::App& app);
Run add_quilt(CLI::App& app);
Run add_serve(CLI::App& app);
Run add_keygen(CLI::App& app);
Run add_compare(CLI::App& app);

}  // namespace px::cli
