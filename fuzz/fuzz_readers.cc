// libFuzzer: the readers of user files on arbitrary text — layout.json, the
// path file, camera files (JSON, OpenCV YAML/XML, ROS camera_info). Bad
// input must be an InputError (or a JSON parse error) with a message, never
// a crash or any other exception.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <unistd.h>

#include "common/camera.h"
#include "common/error.h"
#include "gen/layout.h"
#include "gen/path_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  nlohmann::json j;
  bool parsed = true;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception&) {
    parsed = false;
  }
  if (parsed) {
    for (int which = 0; which < 2; ++which) {
      try {
        if (which == 0) (void)guidepath::gen::layout_from_json(j, "fuzz.json");
        else (void)guidepath::gen::parse_path_spec(j, "fuzz.json");
      } catch (const guidepath::InputError& e) {
        if (std::string(e.what()).empty()) std::abort();
      } catch (const nlohmann::json::exception&) {
        std::abort();  // a reader must turn JSON type errors into InputError with the place
      }
    }
  }
  // Camera files through their reader (it takes a path; the extension picks the format).
  static const std::string base = "/tmp/guidepath_fuzz_" + std::to_string(getpid());
  for (const char* ext : {".json", ".yaml", ".xml"}) {
    const std::string path = base + ext;
    {
      std::ofstream f(path, std::ios::binary);
      f << text;
    }
    try {
      const guidepath::Camera c = guidepath::read_camera(path);
      if (!(c.fx > 0) || c.width <= 0) std::abort();  // accepted cameras are usable
    } catch (const guidepath::InputError& e) {
      if (std::string(e.what()).empty()) std::abort();
    }
  }
  return 0;
}
