#pragma once
// The sub-commands of `guidepath`: each maps its flags onto library options
// and the results onto stdout and files; no algorithm lives here.
#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

namespace guidepath::app {

struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;  // returns the exit code (SPEC §4: 0, 1, 2)
};

Command add_sequence_command(CLI::App& parent);
Command add_gen_command(CLI::App& parent);
Command add_milestones_command(CLI::App& parent);
Command add_render_command(CLI::App& parent);
Command add_simulate_command(CLI::App& parent);
Command add_plan_command(CLI::App& parent);
Command add_decode_command(CLI::App& parent);
Command add_verify_command(CLI::App& parent);
Command add_rect_command(CLI::App& parent);

}  // namespace guidepath::app
