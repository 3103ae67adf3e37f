#pragma once
// tape.pdf: vector, exactly 1:1 (1 mm = 72/25.4 pt). An installation sheet
// (plant map with strip numbers, strip list), then the strips.
#include <string>
#include <vector>

#include "gen/layout.h"
#include "gen/tape_strips.h"

namespace guidepath::gen {

struct TapePdfInfo {
  int pages = 0;
  int strips = 0;
};

// The installation sheet's pages before the strips (the plant map and the
// strip list; none on a roll): strip page k is PDF page sheet + k + 1.
int tape_pdf_sheet_pages(const StripPlan& plan);

// Writes to `path` (the caller renames it into place). Throws InputError on
// a cairo failure.
TapePdfInfo write_tape_pdf(const Layout& layout, const std::vector<Glyph>& glyphs, const StripPlan& plan, const std::string& path);

// overview.svg: the plant map (routes, direction, index ranges, crossings,
// strip boundaries).
// markers.pdf (marker_pdf.cc): one page per dock marker at 1:1; returns the page count (0: no markers, no file).
int write_markers_pdf(const Layout& layout, const std::string& path);

void write_overview_svg(const Layout& layout, const std::vector<Glyph>& glyphs, const StripPlan& plan, const std::string& path);

}  // namespace guidepath::gen
