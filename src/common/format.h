#pragma once
// Numbers in messages: fixed-point with a given number of decimals.
#include <cstdio>
#include <string>

namespace guidepath {

// printf's %.*f, which is what an ostringstream with std::fixed and this
// precision writes in the classic locale (libstdc++ formats through it),
// without the stream's construction: the self-calibration's reason, written
// on every uncalibrated frame, cost 2 us of a downward head's 0.4 ms so.
inline std::string fmt(double v, int decimals = 1) {
  char buf[64];
  const int n = std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  if (n >= 0 && n < static_cast<int>(sizeof buf)) return std::string(buf, static_cast<std::size_t>(n));
  std::string big(static_cast<std::size_t>(n > 0 ? n : 0) + 1, '\0');
  std::snprintf(big.data(), big.size(), "%.*f", decimals, v);
  big.resize(big.size() - 1);
  return big;
}

}  // namespace guidepath
