#pragma once
// Helpers for gen tests: path specs from JSON text, scratch folders.
#include <filesystem>
#include <string>
#include <unistd.h>

#include "common/json_file.h"
#include "gen/layout.h"
#include "gen/path_file.h"

namespace guidepath::gen::testing {

inline PathSpec spec_from(const std::string& json_text) {
  return parse_path_spec(parse_json_text(json_text, "test.json"), "test.json");
}

inline std::filesystem::path scratch(const std::string& name) {
  const auto p = std::filesystem::temp_directory_path() / ("guidepath_test_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p;
}

inline std::string source_dir() { return GUIDEPATH_SOURCE_DIR; }

}  // namespace guidepath::gen::testing
