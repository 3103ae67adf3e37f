#pragma once
// Everything `guidepath gen` writes, produced in full before any file is
// renamed into place (a failure leaves the output folder as it was).
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "gen/layout.h"

namespace guidepath::gen {

struct GenOutputOptions {
  std::string page = "a4";  // a4, a3, letter, roll:WxL
  bool pdf = true;
  bool svg = true;
  std::function<void(const std::string&)> progress;  // one line per stage
  void check() const;
};

struct GenReport {
  std::size_t glyphs = 0, omitted = 0;
  int strips = 0, pdf_pages = 0;
  std::size_t milestones = 0;
  std::vector<std::string> files;
};

GenReport write_gen_outputs(const Layout& layout, const GenOutputOptions& options, const std::filesystem::path& dir);

// milestones.csv, milestones.json, milestones.h for a layout.
std::size_t write_milestone_files(const Layout& layout, std::uint64_t every, const std::filesystem::path& dir);

}  // namespace guidepath::gen
