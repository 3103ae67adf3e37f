#pragma once
// Errors for misuse and bad input. Content failures (nothing readable in an
// image) are results with a reason, never exceptions (STYLE.md, habit 4).
#include <cstddef>
#include <stdexcept>
#include <string>

namespace guidepath {

// Bad input: a file, a flag, a window string. The message is one line that
// names the place and what to do; the CLI prints it and exits with code 2.
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& message);
};

// "name: message" when a name (file, flag) is known.
[[noreturn]] void throw_input_error(const std::string& where, const std::string& message);

// "file:line:col" (1-based) of the 0-based character `at` of a file's text.
std::string text_place(const std::string& text, std::size_t at, const std::string& file);

}  // namespace guidepath
