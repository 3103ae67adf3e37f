#include "app/inputs.h"

#include <glob.h>

#include <algorithm>
#include <sstream>
#include <stdexcept>

#include "common/error.h"

namespace guidepath::app {

namespace fs = std::filesystem;

namespace {
std::string lower_ext(const fs::path& p) {
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), ::tolower);
  return e;
}
}  // namespace

bool is_video(const fs::path& p) {
  const std::string e = lower_ext(p);
  return e == ".avi" || e == ".mp4" || e == ".mkv" || e == ".mov";
}

bool is_image(const fs::path& p) {
  const std::string e = lower_ext(p);
  return e == ".png" || e == ".jpg" || e == ".jpeg" || e == ".pgm" || e == ".ppm" || e == ".bmp" || e == ".tif" || e == ".tiff";
}

std::vector<std::string> expand_inputs(const std::vector<std::string>& inputs) {
  std::vector<std::string> out;
  for (const auto& in : inputs) {
    std::error_code ec;
    if (fs::is_directory(in, ec)) {
      std::vector<std::string> files;
      for (const auto& e : fs::directory_iterator(in))
        if (e.is_regular_file() && (is_image(e.path()) || is_video(e.path()))) files.push_back(e.path().string());
      std::sort(files.begin(), files.end());
      out.insert(out.end(), files.begin(), files.end());
    } else if (in.find_first_of("*?[") != std::string::npos) {
      glob_t g;
      if (::glob(in.c_str(), 0, nullptr, &g) == 0)
        for (std::size_t k = 0; k < g.gl_pathc; ++k) out.emplace_back(g.gl_pathv[k]);
      globfree(&g);
    } else {
      out.push_back(in);
    }
  }
  return out;
}

std::vector<double> parse_numbers(const std::string& text, const std::string& flag, const std::string& give) {
  std::vector<double> v;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      std::size_t used = 0;
      v.push_back(std::stod(item, &used));
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      throw_input_error(flag, "'" + item + "' is not a number; " + give);
    }
  }
  return v;
}

}  // namespace guidepath::app
