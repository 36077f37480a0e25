// The asperity command line: one file per subcommand, each registering its options and
// returning what runs it (cli/main.cpp: global flags, dispatch, exit codes).
#pragma once

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "asperity/mesh_formats/mesh_writer.h"
#include "asperity/scene/scene.h"
#include "asperity/vdb/vdb_writer.h"

namespace asperity::cli {

// Bad input on the command line: exit status 2, like a bad scene.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// A subcommand: its CLI11 app (to see whether it was chosen) and what runs it (the exit status).
struct Command {
  CLI::App* app;
  std::function<int()> run;
};

// Options the harness passes on to the asperity processes it starts.
struct GlobalOptions {
  std::vector<std::string> for_children;
};

std::vector<Command> add_info(CLI::App& app);
std::vector<Command> add_plot(CLI::App& app);
std::vector<Command> add_render(CLI::App& app);
std::vector<Command> add_export(CLI::App& app);  // export pov, export vdb, export blender
std::vector<Command> add_compare(CLI::App& app);
std::vector<Command> add_voxel_study(CLI::App& app);
std::vector<Command> add_harness(CLI::App& app, const GlobalOptions& globals);

// ---- shared by the subcommands (common.cpp) ----
// --size W H within the image limits, or empty.
void check_size(const std::vector<int>& size);
// --stats FILE: the run's numbers as JSON, for the harness (and anyone scripting asperity).
void write_stats(const std::string& path, const nlohmann::json& stats);
nlohmann::json vdb_stats_json(const VdbExportStats& s);
void print_vdb_stats(const std::string& path, const VdbExportStats& s);
nlohmann::json mesh_stats_json(double cell, const MeshExportStats& s);
void print_mesh_stats(const std::string& path, double cell, const MeshExportStats& s);
// The values of the scene parameters given with --set (main.cpp sets them once), which
// every command applies to the scenes it reads.
ParamValues& scene_parameters();
// load_scene with those values.
Scene load_cli_scene(const std::string& path);
// The scene's field of that name, or a UsageError naming --field.
const Field& named_field(const Scene& scene, const std::string& name);

}  // namespace asperity::cli
