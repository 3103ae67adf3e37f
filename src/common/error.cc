#include "common/error.h"

#include <algorithm>

namespace guidepath {

InputError::InputError(const std::string& message) : std::runtime_error(message) {}

void throw_input_error(const std::string& where, const std::string& message) {
  if (where.empty()) throw InputError(message);
  throw InputError(where + ": " + message);
}

std::string text_place(const std::string& text, std::size_t at, const std::string& file) {
  std::size_t line = 1, col = 1;
  for (std::size_t k = 0, upto = std::min(at, text.size()); k < upto; ++k) {
    if (text[k] == '\n') {
      ++line;
      col = 1;
    } else {
      ++col;
    }
  }
  return file + ":" + std::to_string(line) + ":" + std::to_string(col);
}

}  // namespace guidepath
