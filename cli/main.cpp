// asperity: rough implicit surfaces after Hart 1995. Global flags, the subcommands (one file
// each in cli/), and the exit status: 0 on success, 2 for bad input (the message says
// file:line:column), 1 when a run fails for another reason, 128 + the signal when interrupted
// (SIGINT, SIGTERM).
#include <tbb/global_control.h>
#include <unistd.h>

#include <csignal>
#include <iostream>
#include <memory>

#include "asperity/blender/blender_export.h"
#include "asperity/fractal/rifs.h"
#include "asperity/povray/pov_runner.h"
#include "asperity/util/files.h"
#include "asperity/util/process.h"
#include "cli/commands.h"

namespace {

using namespace asperity;

// Every command but the harness on Ctrl-C or a TERM: the renderer it runs is killed and the
// file being written removed before the process ends; earlier outputs stay as they were
// (every file is replaced whole).
extern "C" void on_command_interrupt(int signal_number) {
  kill_running_processes();
  remove_temporary_files();
  static const char message[] =
      "asperity: interrupted: the command did not finish; files it had not finished were removed\n";
  (void)!write(STDERR_FILENO, message, sizeof message - 1);
  _exit(128 + signal_number);
}

}  // namespace

int main(int argc, char** argv) {
  using namespace asperity::cli;
  CLI::App app{
      "asperity: rough implicit surfaces (Hart 1995) - evaluate, plot, inspect and render fields"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "asperity " ASPERITY_VERSION);
  int threads = 0;
  app.add_option("--threads", threads,
                 "worker threads for rendering and sampling (default: one per core)")
      ->check(CLI::Range(1, 1024));
  FractalCostLimits& limits = fractal_cost_limits();
  app.add_option("--fractal-cells", limits.distance_cells,
                 "most cells one ifs_distance evaluation may examine")
      ->capture_default_str()
      ->check(CLI::Range(1L, 1L << 30));
  app.add_option("--escape-steps", limits.escape_visits,
                 "most inverse-map steps one escape evaluation may take")
      ->capture_default_str()
      ->check(CLI::Range(1L, 1L << 30));

  std::vector<std::string> assignments;
  app.add_option("--set", assignments,
                 "NAME=VALUE: a scene parameter ([params]) for this run, within its range; "
                 "repeat for several. Allowed before or after the command")
      ->type_name("NAME=VALUE")
      ->take_all();
  // Global options may follow the subcommand too (asperity render s.toml --set a=1).
  app.fallthrough();

  GlobalOptions globals;
  std::vector<Command> commands;
  for (auto add : {add_info, add_plot, add_render, add_export, add_compare, add_voxel_study})
    for (Command& c : add(app)) commands.push_back(std::move(c));
  for (Command& c : add_harness(app, globals)) commands.push_back(std::move(c));

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  for (const std::string& text : assignments) {
    try {
      const auto [name, value] = parse_param_assignment(text);
      scene_parameters()[name] = value;
    } catch (const std::invalid_argument& e) {
      std::cerr << "asperity: error: --set: " << e.what() << '\n';
      return 2;
    }
    globals.for_children.insert(globals.for_children.end(), {"--set", text});
  }
  // The harness's jobs are asperity processes too: they get the same global options.
  if (threads > 0)
    globals.for_children.insert(globals.for_children.end(), {"--threads", std::to_string(threads)});
  if (app.count("--fractal-cells") > 0)
    globals.for_children.insert(globals.for_children.end(),
                                {"--fractal-cells", std::to_string(limits.distance_cells)});
  if (app.count("--escape-steps") > 0)
    globals.for_children.insert(globals.for_children.end(),
                                {"--escape-steps", std::to_string(limits.escape_visits)});
  std::signal(SIGINT, on_command_interrupt);  // the harness sets its own
  std::signal(SIGTERM, on_command_interrupt);
  std::unique_ptr<tbb::global_control> thread_limit;
  if (threads > 0)
    thread_limit = std::make_unique<tbb::global_control>(
        tbb::global_control::max_allowed_parallelism, threads);
  try {
    for (const Command& c : commands)
      if (*c.app) return c.run();
  } catch (const SceneError& e) {
    std::cerr << e.what() << '\n';
    return 2;
  } catch (const UsageError& e) {
    std::cerr << "asperity: error: " << e.what() << '\n';
    return 2;
  } catch (const OutputPathError& e) {
    std::cerr << "asperity: error: " << e.what() << '\n';
    return 2;
  } catch (const BlenderError& e) {
    std::cerr << "asperity: blender: " << e.what() << '\n';
    return 1;
  } catch (const PovError& e) {
    std::cerr << "asperity: povray: " << e.what() << '\n';
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "asperity: error: " << e.what() << '\n';
    return 1;
  }
  return 0;
}
