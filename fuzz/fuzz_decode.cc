// libFuzzer: the decoder on arbitrary images. Byte 0 picks the input kind:
// even, raw grey pixels (width and height from bytes 1-2, 16..271 px, the
// rest of the data repeated as pixels); odd, the data as an image file for
// OpenCV's readers; its bit 1 picks the pipeline (default or the thesis').
// The decoder must return (fix or no_fix), never crash, and a fix must
// carry finite numbers.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <opencv2/imgcodecs.hpp>

#include "decode/decoder.h"
#include "gen/layout.h"
#include "gen/path_file.h"

namespace {
const guidepath::gen::Layout& layout() {
  static const guidepath::gen::Layout l =
      guidepath::gen::build_layout(guidepath::gen::read_path_file(GUIDEPATH_SOURCE_DIR "/examples/dock.json"), guidepath::gen::GenOptions{});
  return l;
}
const guidepath::decode::Decoder& decoder(bool thesis) {
  static const guidepath::decode::Decoder d(layout(), std::nullopt);
  static const guidepath::decode::Decoder t(layout(), std::nullopt, [] {
    guidepath::decode::DecodeOptions o;
    o.pipeline = "thesis";
    return o;
  }());
  return thesis ? t : d;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 4) return 0;
  cv::Mat img;
  if (data[0] % 2 == 0) {
    const int w = 16 + data[1], h = 16 + data[2];
    img.create(h, w, CV_8UC1);
    for (int i = 0; i < w * h; ++i) img.data[i] = data[3 + static_cast<std::size_t>(i) % (size - 3)];
  } else {
    try {
      img = cv::imdecode(cv::Mat(1, static_cast<int>(size - 1), CV_8UC1, const_cast<std::uint8_t*>(data + 1)), cv::IMREAD_UNCHANGED);
    } catch (const cv::Exception&) {
      return 0;  // OpenCV's own readers refuse it
    }
    if (img.empty() || img.depth() != CV_8U || (img.channels() != 1 && img.channels() != 3 && img.channels() != 4)) return 0;
  }
  const guidepath::decode::Fix f = decoder((data[0] & 2) != 0).decode(img);
  if (f.status == "fix" && (!std::isfinite(f.s_mm) || !std::isfinite(f.lateral_mm) || !std::isfinite(f.x_mm))) std::abort();
  if (f.status != "fix" && f.reason.empty()) std::abort();
  (void)f.to_json("fuzz").dump();
  return 0;
}
