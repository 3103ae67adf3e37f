#pragma once
// Frame inputs shared by `decode` and `verify`: image files, folders (sorted),
// glob patterns and videos (frame number after '#').
#include <filesystem>
#include <string>
#include <vector>

namespace guidepath::app {

bool is_video(const std::filesystem::path& p);
bool is_image(const std::filesystem::path& p);
// Folders expanded to the images and videos inside (sorted), globs expanded.
std::vector<std::string> expand_inputs(const std::vector<std::string>& inputs);

// A flag's comma-separated numbers ("1.5,2,3"); InputError naming the flag,
// the item and `give` (what to write instead) on anything else.
std::vector<double> parse_numbers(const std::string& text, const std::string& flag, const std::string& give);

}  // namespace guidepath::app
