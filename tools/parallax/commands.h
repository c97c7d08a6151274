// Subcommands of the parallax program. Each adds its options to the app and returns the
// function that runs it; they only parse arguments and call the libraries.
#pragma once

#include <functional>
#include <string>

#include <CLI/CLI.hpp>

namespace px::cli {

using Run = std::function<int()>;

Run add_render(CLI::App& app);
Run add_eval(CLI::App& app);
Run add_info(CLI::App& app);
Run add_convert(CLI::App& app);
Run add_bench(CLI::App& app);

// Prints "parallax: <message>" on one line to stderr and returns the exit code 1.
int fail(const std::string& message);
// "OPTION NAME: unknown method (available: ...)", for a name parse_method() refused.
std::string unknown_method(const std::string& option, const std::string& name);

}  // namespace px::cli
