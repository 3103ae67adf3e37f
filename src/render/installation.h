#pragma once
// What was laid, when it differs from the layout (issue 7: defects to find):
// strips reversed, swapped, copied from elsewhere, missing or shifted along
// the track, and glyphs damaged or made unreadable. Read from an install
// file (guidepath-install/1); applied to the layout's glyphs it gives the
// tape as laid, which Scene renders.
#include <cstdint>
#include <string>
#include <vector>

#include "gen/layout.h"
#include "gen/tape_strips.h"

namespace guidepath::render {

struct InstallDefect {
  std::string type;          // reversed | swapped | foreign | missing | shifted | damaged | unreadable
  int strip = 0;             // strip number (tape.pdf, 1-based) for strip defects
  int other = 0;             // swapped: the other strip; foreign: the strip whose copy was laid here
  double shift_mm = 0;       // shifted: along the track, towards higher indices
  std::string route;         // damaged / unreadable: glyph range
  std::uint64_t index_from = 0, index_to = 0;
  double damage = 0;         // probability that an inked module is erased (damaged 0.5, unreadable 1)
};

struct Installation {
  std::string page;          // strips as cut for this page (default: the layout's)
  std::vector<InstallDefect> defects;
};

// {"format": "guidepath-install/1", "page": "a4", "defects": [
//   {"type": "reversed", "strip": 7}, {"type": "swapped", "strip": 9, "with": 10},
//   {"type": "foreign", "strip": 12, "from_strip": 3}, {"type": "missing", "strip": 15},
//   {"type": "shifted", "strip": 18, "shift_mm": 4},
//   {"type": "damaged", "route": "main", "index_from": 300, "index_to": 301, "damage": 0.5},
//   {"type": "unreadable", "route": "main", "index_from": 400, "index_to": 405}]}
// Throws InputError naming the file and the entry.
Installation read_installation(const std::string& file, const gen::Layout& layout);

struct BandGap {
  int route = 0;
  double s_from_mm = 0, s_to_mm = 0;
};

// The tape as laid: glyphs where they lie (a moved glyph keeps its index and
// bit: what is printed on it), per-glyph damage, and stretches without tape.
struct LaidTape {
  std::vector<gen::Glyph> glyphs;
  std::vector<double> damage;  // parallel to glyphs
  std::vector<BandGap> gaps;
};
LaidTape lay_tape(const gen::Layout& layout, const Installation& install);

// Strips of the layout as cut for `page` (empty: the layout's page).
gen::StripPlan layout_strips(const gen::Layout& layout, const std::string& page = "");

}  // namespace guidepath::render
