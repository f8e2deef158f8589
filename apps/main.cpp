// The `bisector` command line: one binary, one subcommand per task, each a thin layer over
// the libraries.
#include "commands.h"

#include <bisector/data_dir.h>
#include <bisector/version.h>
#include <spdlog/spdlog.h>

#include <cstdlib>
#include <iostream>

int main(int argc, char** argv) {
  CLI::App app{
      "bisector: live human-object interaction recognition with the Interaction Bisector "
      "Surface (Zhao, Choi, Komura).\n"
      "Reads six-DoF magnetic trackers (14 body sensors, 2 on the object) or replays recorded "
      "sessions, computes the IBS feature of every frame, and recognises interactions "
      "(pick up, put down, hold/manipulate, step over) against a database of labelled clips.",
      "bisector"};
  app.require_subcommand(1);
  // --version: the version and the data directory this binary uses (and how it found it).
  app.add_flag_callback(
      "--version",
      [] {
        const bisector::DataDir d = bisector::find_data_dir();
        std::cout << "bisector " << bisector::kVersion << "\ndata " << d.path << " (" << d.origin
                  << ")\n";
        throw CLI::Success();
      },
      "Print the version and the data directory (configuration, meshes) in use, then exit");
  app.set_help_all_flag("--help-all", "Print help for every subcommand");
  std::string log_level = "info";
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error, off")
      ->capture_default_str();
  app.parse_complete_callback([&] { spdlog::set_level(spdlog::level::from_str(log_level)); });

  // Subcommand table (order = --help order). Each register_* is in apps/cmd_<name>.cpp.
  using namespace bisector::apps;
  register_demo(app);
  register_live(app);
  register_view(app);
  register_eval_online(app);
  register_record(app);
  register_info(app);
  register_export(app);
  register_annotate(app);
  register_index(app);
  register_query(app);
  register_eval(app);
  register_db(app);
  register_import(app);
  register_prop(app);
  register_synth(app);
  register_render(app);
  register_calibrate(app);
  register_emulate(app);
  register_ibs(app);
  // @@register-table@@
  try {
    CLI11_PARSE(app, argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "bisector: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
