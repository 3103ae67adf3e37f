#pragma once
// Numbers in messages: fixed-point with a given number of decimals.
#include <sstream>
#include <string>

namespace guidepath {

inline std::string fmt(double v, int decimals = 1) {
  std::ostringstream s;
  s.precision(decimals);
  s << std::fixed << v;
  return s.str();
}

}  // namespace guidepath
