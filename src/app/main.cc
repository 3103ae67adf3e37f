// guidepath: one program, a table of sub-commands (SPEC §4).
#include <malloc.h>

#include <exception>
#include <iostream>
#include <new>
#include <opencv2/core.hpp>
#include <opencv2/core/utils/logger.hpp>

#include "app/commands.h"
#include "common/error.h"

namespace {

std::string first_line(const std::string& s) {
  const auto nl = s.find('\n');
  return nl == std::string::npos ? s : s.substr(0, nl);
}

}  // namespace

int main(int argc, char** argv) {
  using namespace guidepath;
  // OpenCV's own log lines (a video backend that declines a file) would break
  // the one-line messages of SPEC §4; failures reach the user as our message.
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
  // Frames run in parallel on our threads (--threads); OpenCV's own pool
  // would only compete with them (and spin: sched_yield in the profiles).
  cv::setNumThreads(1);
  // Frame-sized buffers are allocated and freed per frame; served by mmap,
  // each one page-faults afresh (a fifth of verify's time in the profile).
  // Keep them in the heap instead.
  mallopt(M_MMAP_THRESHOLD, 256 << 20);
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
  CLI::App app{"guidepath: print absolute-position guide tapes (m-sequence of E/H glyphs) and read camera images of them back to track coordinates."};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("guidepath 0.1.0"));
  app.footer("Run `guidepath <command> --help` for a command's options and examples.");

  std::vector<app::Command> commands;
  commands.push_back(app::add_sequence_command(app));
  commands.push_back(app::add_gen_command(app));
  commands.push_back(app::add_milestones_command(app));
  commands.push_back(app::add_render_command(app));
  commands.push_back(app::add_simulate_command(app));
  commands.push_back(app::add_plan_command(app));
  commands.push_back(app::add_decode_command(app));
  commands.push_back(app::add_verify_command(app));
  commands.push_back(app::add_rect_command(app));

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    std::cout << app.help();
    return 0;
  } catch (const CLI::CallForAllHelp&) {
    std::cout << app.help("", CLI::AppFormatMode::All);
    return 0;
  } catch (const CLI::CallForVersion&) {
    std::cout << "guidepath 0.1.0\n";
    return 0;
  } catch (const CLI::ParseError& e) {
    // Sub-command help is raised as CallForHelp from the sub-command too.
    if (e.get_exit_code() == 0) {
      for (const auto& c : commands)
        if (c.app->parsed()) {
          std::cout << c.app->help();
          return 0;
        }
      std::cout << app.help();
      return 0;
    }
    std::string where = "guidepath";
    for (const auto& c : commands)
      if (c.app->parsed()) where += " " + c.app->get_name();
    std::cerr << where << ": " << first_line(e.what()) << " (see `" << where << " --help`)\n";
    return 2;
  }

  for (const auto& c : commands) {
    if (!c.app->parsed()) continue;
    const std::string where = "guidepath " + c.app->get_name();
    try {
      return c.run();
    } catch (const InputError& e) {
      std::cerr << where << ": " << first_line(e.what()) << "\n";
      return 2;
    } catch (const std::bad_alloc&) {
      std::cerr << where << ": out of memory; try a smaller order, period or image\n";
      return 2;
    } catch (const std::exception& e) {
      std::cerr << where << ": internal error: " << first_line(e.what()) << " (please report this)\n";
      return 3;
    }
  }
  return 2;
}
