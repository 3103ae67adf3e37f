// `guidepath gen` and `guidepath milestones` (SPEC §4).
#include <iostream>
#include <memory>

#include "app/commands.h"
#include "common/error.h"
#include "gen/gen_outputs.h"
#include "gen/layout.h"
#include "gen/path_file.h"
#include "common/window_profile.h"

namespace guidepath::app {

namespace {

struct GenFlags {
  std::string paths;
  std::string out;
  std::string order = "auto";
  std::string poly;
  double module_mm = 3.0;
  std::string page = "a4";
  std::uint64_t milestone_every = 64;
  std::string polarity = "dark-on-light";
  bool no_pdf = false;
  bool quiet = false;
};

int run_gen(const GenFlags& f) {
  gen::GenOptions o;
  if (f.order != "auto") {
    try {
      std::size_t used = 0;
      o.order = std::stoi(f.order, &used);
      if (used != f.order.size()) throw std::invalid_argument("order");
    } catch (const std::exception&) {
      throw_input_error("--order", "'" + f.order + "' is not a number 3..32 or auto");
    }
    if (o.order < 3 || o.order > 32) throw_input_error("--order", "order " + f.order + " is out of range for tapes; use 3..32 or auto");
  }
  if (f.poly.rfind("best:", 0) == 0) {
    // The polynomial with the best window distance profile for K glyphs in view.
    if (o.order == 0) throw_input_error("--poly", "best:K needs --order N (3..16)");
    int k = 0;
    try {
      k = std::stoi(f.poly.substr(5));
    } catch (const std::exception&) {
      throw_input_error("--poly", "'" + f.poly + "' is not best:K with K the glyphs a camera sees");
    }
    o.polynomial = best_profile_polynomial(o.order, k);
  } else if (!f.poly.empty()) {
    o.polynomial = gf2::parse_poly(f.poly, "--poly");
  }
  o.module_mm = f.module_mm;
  o.milestone_every = f.milestone_every;
  o.polarity = f.polarity;
  o.check();
  gen::GenOutputOptions oo;
  oo.page = f.page;
  oo.pdf = !f.no_pdf;
  oo.check();
  if (!f.quiet) oo.progress = [](const std::string& s) { std::cerr << "gen: " << s << "\n"; };

  const gen::PathSpec spec = gen::read_path_file(f.paths);
  const gen::Layout layout = gen::build_layout(spec, o);
  if (!f.quiet) {
    std::cerr << "gen: " << layout.routes.size() << " routes, order " << layout.order << " (" << gf2::to_hex(layout.polynomial)
              << ", period " << layout.period << "), module " << layout.tape.module_mm << " mm\n";
  }
  const gen::GenReport rep = gen::write_gen_outputs(layout, oo, f.out);
  std::cout << "wrote " << f.out << ": ";
  for (std::size_t k = 0; k < rep.files.size(); ++k) std::cout << (k ? ", " : "") << rep.files[k];
  std::cout << "\n" << rep.glyphs << " glyphs (" << rep.omitted << " left out at crossings), " << rep.milestones << " milestones, "
            << rep.strips << " strips";
  if (rep.pdf_pages) std::cout << " on " << rep.pdf_pages << " PDF pages";
  std::cout << "\n";
  return 0;
}

struct MilestoneFlags {
  std::string layout;
  std::uint64_t every = 64;
  std::string out;
};

}  // namespace

Command add_gen_command(CLI::App& parent) {
  auto f = std::make_shared<GenFlags>();
  CLI::App* sub = parent.add_subcommand("gen", "Route network -> layout, glyph list, milestone tables and a 1:1 printable tape");
  sub->add_option("PATHFILE", f->paths, "Path file (format guidepath-paths/1, SPEC §3)")->required();
  sub->add_option("-o,--out", f->out, "Output folder (created; files appear only when all are done)")->required();
  sub->add_option("--order", f->order, "Sequence order 3..32, or auto: the smallest that holds every route with 25% to spare (default auto)");
  sub->add_option("--poly", f->poly, "Primitive polynomial, or best:K for the best window distance profile with K glyphs in view (default: SPEC §1 default for the order)");
  sub->add_option("--module-mm", f->module_mm, "Module size in mm (default 3: pitch 24, glyph 15, band 27)");
  sub->add_option("--page", f->page, "a4, a3, letter or roll:WxL (width x length in mm); pages are used landscape (default a4)");
  sub->add_option("--milestone-every", f->milestone_every, "Milestone period t for milestones.* (default 64)");
  sub->add_option("--polarity", f->polarity, "dark-on-light (default) or light-on-dark");
  sub->add_flag("--no-pdf", f->no_pdf, "Skip tape.pdf");
  sub->add_flag("-q,--quiet", f->quiet, "No progress lines on stderr");
  sub->footer(
      "Examples:\n"
      "  guidepath gen examples/loop.json -o out/loop\n"
      "  guidepath gen examples/warehouse.json -o out/wh --order 14 --page letter\n"
      "  guidepath gen examples/loop.json -o out/loop-1mm --module-mm 1 --page roll:40x3000\n"
      "Writes layout.json, symbols.csv, milestones.{csv,json,h}, overview.svg and tape.pdf.");
  return {sub, [f] { return run_gen(*f); }};
}

Command add_milestones_command(CLI::App& parent) {
  auto f = std::make_shared<MilestoneFlags>();
  CLI::App* sub = parent.add_subcommand("milestones", "Milestone tables (CSV, JSON, C99 header) for an existing layout");
  sub->add_option("--layout", f->layout, "layout.json written by gen")->required();
  sub->add_option("--every", f->every, "Milestone period t (default 64): at most t-1 reverse shifts per conversion");
  sub->add_option("-o,--out", f->out, "Output folder")->required();
  sub->footer("Example:\n  guidepath milestones --layout out/loop/layout.json --every 16 -o out/loop-m16");
  return {sub, [f] {
            const gen::Layout layout = gen::read_layout(f->layout);
            const std::size_t n = gen::write_milestone_files(layout, f->every, f->out);
            std::cout << "wrote " << f->out << ": milestones.csv, milestones.json, milestones.h (" << n << " milestones every " << f->every << ")\n";
            return 0;
          }};
}

}  // namespace guidepath::app
