#include "common/window_text.h"

#include <cstdio>

#include "common/error.h"

namespace guidepath {

Window parse_window(const std::string& text, int order, const std::string& where) {
  if (text.empty()) throw_input_error(where, "empty window; give " + std::to_string(order) + " bits of 0/1 (or E/H)");
  Window w = 0;
  for (std::size_t k = 0; k < text.size(); ++k) {
    const char c = text[k];
    int bit;
    if (c == '0' || c == 'H' || c == 'h') bit = 0;
    else if (c == '1' || c == 'E' || c == 'e') bit = 1;
    else {
      std::string shown = (c >= 32 && c < 127) ? std::string(1, c) : "\\x" + std::to_string(static_cast<unsigned char>(c));
      throw_input_error(where, "window '" + text + "' has '" + shown + "' at position " + std::to_string(k + 1) +
                                   "; use only 0 and 1 (or E and H)");
    }
    if (k < 64) w = (w << 1) | static_cast<Window>(bit);
  }
  if (text.size() != static_cast<std::size_t>(order))
    throw_input_error(where, "window '" + (text.size() > 80 ? text.substr(0, 80) + "..." : text) + "' has " +
                                 std::to_string(text.size()) + " bits but order " + std::to_string(order) +
                                 " needs exactly " + std::to_string(order));
  if (w == 0)
    throw_input_error(where, "the all-zero window never occurs in an m-sequence (the longest zero run is " +
                                 std::to_string(order - 1) + "); check the reading");
  return w;
}

std::string window_hex(Window w, int order) {
  const int digits = (order + 3) / 4;
  char buf[32];
  std::snprintf(buf, sizeof buf, "0x%0*llx", digits, static_cast<unsigned long long>(w));
  return buf;
}

}  // namespace guidepath
