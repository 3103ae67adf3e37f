#pragma once
// Tape clearances (CGAL): self-overlap, overlap between routes, and the
// glyphs left out where declared crossings let two tapes overlap.
#include <vector>

#include "gen/layout.h"

namespace guidepath::gen {

// Throws InputError for an undeclared overlap or a self-overlap; fills each
// route's `omitted` with the glyphs that would overlap another route's code
// band at a declared crossing.
void apply_clearances(Layout& layout, const std::vector<CrossingSpec>& crossings, const std::string& file);

}  // namespace guidepath::gen
