// Subcommands of the parallax program. Each adds its options to the app and returns the
// function that runs it; they only parse arguments, call the libraries and write files
// (options.h: the options they share; backends.h, report_json.h, progress_line.h).
#pragma once

#include <functional>
#include <string>

#include <CLI/CLI.hpp>

#include "backends.h"
#include "options.h"
#include "progress_line.h"
#include "report_json.h"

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
