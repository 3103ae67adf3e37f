#include "common/window_text.h"

#include <gtest/gtest.h>

#include "common/error.h"

namespace guidepath {
namespace {

TEST(WindowText, ParsesBitsAndGlyphLetters) {
  EXPECT_EQ(parse_window("0001", 4, "--index-of"), 1u);
  EXPECT_EQ(parse_window("1000", 4, "--index-of"), 8u);
  EXPECT_EQ(parse_window("HHHE", 4, "--index-of"), 1u);
  EXPECT_EQ(parse_window("EHHE", 4, "--index-of"), 9u);
  EXPECT_EQ(window_hex(1, 12), "0x001");
  EXPECT_EQ(window_hex(0xabc, 12), "0xabc");
  EXPECT_EQ(window_hex(5, 5), "0x05");
}

void expect_error(const std::string& text, int n, const std::string& needle) {
  try {
    parse_window(text, n, "--index-of");
    ADD_FAILURE() << "accepted '" << text << "'";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(needle), std::string::npos) << m;
    EXPECT_EQ(m.rfind("--index-of: ", 0), 0u) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos);
  }
}

TEST(WindowText, RefusesImpossibleWindows) {
  expect_error("0000", 4, "all-zero");
  expect_error("01x1", 4, "'x' at position 3");
  expect_error("00011", 4, "5 bits but order 4");
  expect_error("001", 4, "3 bits but order 4");
  expect_error("", 4, "empty");
  expect_error(std::string(100, '1'), 63, "100 bits");
}

}  // namespace
}  // namespace guidepath
