#include "common/error.h"

namespace guidepath {

InputError::InputError(const std::string& message) : std::runtime_error(message) {}

void throw_input_error(const std::string& where, const std::string& message) {
  if (where.empty()) throw InputError(message);
  throw InputError(where + ": " + message);
}

}  // namespace guidepath
