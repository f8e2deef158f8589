// The subcommands of the `bisector` binary. Each lives in its own apps/cmd_*.cpp and adds
// itself to the app in register_*(); main.cpp calls them in the order --help lists them.
#pragma once

#include <CLI/CLI.hpp>

namespace bisector::apps {

void register_demo(CLI::App& app);
void register_live(CLI::App& app);
void register_record(CLI::App& app);
void register_info(CLI::App& app);
void register_export(CLI::App& app);
void register_annotate(CLI::App& app);
void register_import(CLI::App& app);
void register_prop(CLI::App& app);
void register_synth(CLI::App& app);
void register_render(CLI::App& app);
void register_ibs(CLI::App& app);
void register_index(CLI::App& app);
void register_query(CLI::App& app);
void register_eval(CLI::App& app);
void register_db(CLI::App& app);
void register_calibrate(CLI::App& app);
void register_emulate(CLI::App& app);
void register_eval_online(CLI::App& app);
void register_view(CLI::App& app);

/// Subcommand callbacks may throw: BisectorError and std::exception end the program with
/// "bisector: error: <message>" and exit code 1; CLI::RuntimeError(code) exits with `code`.

}  // namespace bisector::apps
