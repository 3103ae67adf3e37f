#pragma once
// Milestone tables for vehicle controllers (SPEC §3, thesis Flowchart II.1):
// every t-th window of the sequence that a route's windows can reverse-shift
// to; a window is converted by reverse-shifting until a milestone is met
// (at most t - 1 steps). Windows of no route find no milestone: -1.
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "common/msequence.h"
#include "gen/layout.h"

namespace guidepath::gen {

struct MilestoneTable {
  int order = 0;
  gf2::Poly polynomial = 0;
  std::uint64_t period = 0;
  std::uint64_t every = 64;
  std::vector<std::pair<Window, std::uint64_t>> by_index;   // (window, index), index order
  std::vector<std::pair<Window, std::uint64_t>> by_window;  // sorted by window
  // The conversion the C header implements, for tests and tools.
  std::optional<std::uint64_t> index_of(Window w, const MSequence& seq) const;
};

// The milestones k t that cover every index of every route.
MilestoneTable make_milestones(const Layout& layout, std::uint64_t every);

std::string milestones_csv(const MilestoneTable& table);
std::string milestones_json(const MilestoneTable& table, const Layout& layout);
// Self-contained C99 header: the table, the reverse feedback, the routes,
// gp_index_of(window) and gp_route_of(index, &s_mm).
std::string milestones_c_header(const MilestoneTable& table, const Layout& layout);

}  // namespace guidepath::gen
