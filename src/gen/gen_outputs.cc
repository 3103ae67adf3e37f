#include "gen/gen_outputs.h"

#include "common/atomic_file.h"
#include "common/error.h"
#include "gen/milestones.h"
#include "gen/symbols_csv.h"
#include "gen/tape_pdf.h"
#include "gen/tape_strips.h"
#include "common/format.h"

namespace guidepath::gen {

void GenOutputOptions::check() const { (void)parse_page(page, "--page"); }

namespace {

void add_milestones(FileBatch& batch, const Layout& layout, std::uint64_t every, std::size_t& count) {
  const MilestoneTable table = make_milestones(layout, every);
  batch.add("milestones.csv", milestones_csv(table));
  batch.add("milestones.json", milestones_json(table, layout));
  batch.add("milestones.h", milestones_c_header(table, layout));
  count = table.by_index.size();
}

}  // namespace

GenReport write_gen_outputs(const Layout& layout, const GenOutputOptions& o, const std::filesystem::path& dir) {
  o.check();
  auto say = [&](const std::string& s) {
    if (o.progress) o.progress(s);
  };
  GenReport rep;
  const PageSpec page = parse_page(o.page, "--page");
  const std::vector<Glyph> glyphs = layout_glyphs(layout);
  rep.glyphs = glyphs.size();
  for (const auto& g : glyphs) rep.omitted += g.printed ? 0 : 1;
  const StripPlan plan = plan_strips(layout, page);
  rep.strips = static_cast<int>(plan.strips.size());
  const int sheet_pages = tape_pdf_sheet_pages(plan);  // tape.pdf's pages before the strips

  ensure_directory(dir, "-o");
  FileBatch batch(dir);
  say("writing layout.json, symbols.csv (" + std::to_string(glyphs.size()) + " glyphs)");
  {
    Layout with_page = layout;
    with_page.page = o.page;
    batch.add("layout.json", layout_to_json(with_page).dump(1) + "\n");
  }
  batch.add("symbols.csv", symbols_csv(layout, glyphs));
  {
    // The strips as cut (tape.pdf's numbers and the PDF page each is on),
    // for laying and for verify's reports.
    std::string csv = "strip,route,index_from,index_to,s_from_mm,s_to_mm,page\n";
    for (const auto& st : plan.strips)
      csv += std::to_string(st.number) + "," + layout.routes[static_cast<std::size_t>(st.route)].id + "," + std::to_string(st.first) + "," +
             std::to_string(st.last) + "," + fmt(st.s_from_mm, 3) + "," + fmt(st.s_to_mm, 3) + "," + std::to_string(sheet_pages + st.page + 1) + "\n";
    batch.add("strips.csv", csv);
  }
  say("writing milestones.csv/.json/.h (every " + std::to_string(layout.milestone_period) + ")");
  add_milestones(batch, layout, layout.milestone_period, rep.milestones);
  if (o.svg) {
    say("writing overview.svg");
    write_overview_svg(layout, glyphs, plan, batch.temp_path("overview.svg").string());
  }
  if (o.pdf) {
    say("writing tape.pdf (" + std::to_string(plan.strips.size()) + " strips on " + std::to_string(plan.pages) + " " + page.name + " pages" +
        (sheet_pages ? " after " + std::to_string(sheet_pages) + " of installation sheet" : "") + ")");
    const TapePdfInfo info = write_tape_pdf(layout, glyphs, plan, batch.temp_path("tape.pdf").string());
    rep.pdf_pages = info.pages;
    if (!layout.markers.empty()) {
      say("writing markers.pdf (" + std::to_string(layout.markers.size()) + " dock markers at 1:1)");
      write_markers_pdf(layout, batch.temp_path("markers.pdf").string());
    }
  }
  batch.commit();
  for (const char* f : {"layout.json", "symbols.csv", "strips.csv", "milestones.csv", "milestones.json", "milestones.h"}) rep.files.push_back(f);
  if (o.svg) rep.files.push_back("overview.svg");
  if (o.pdf) rep.files.push_back("tape.pdf");
  if (o.pdf && !layout.markers.empty()) rep.files.push_back("markers.pdf");
  return rep;
}

std::size_t write_milestone_files(const Layout& layout, std::uint64_t every, const std::filesystem::path& dir) {
  if (every < 1 || every > 65536) throw_input_error("--every", "milestone period must be 1..65536");
  ensure_directory(dir, "-o");
  FileBatch batch(dir);
  std::size_t count = 0;
  add_milestones(batch, layout, every, count);
  batch.commit();
  return count;
}

}  // namespace guidepath::gen
