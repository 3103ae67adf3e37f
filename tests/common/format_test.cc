// fmt (common/format.h) writes what an ostringstream with std::fixed and the
// same precision writes, the way every message wrote numbers before.
#include "common/format.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <sstream>

namespace {

std::string by_stream(double v, int decimals) {
  std::ostringstream s;
  s.precision(decimals);
  s << std::fixed << v;
  return s.str();
}

TEST(Format, FixedDecimalsAsAStreamWritesThem) {
  const double values[] = {0,     -0.0,   0.05,  0.15,   0.25,   1.005, 2.5,    -2.5,   123.456789, -0.0001, 1e-300,
                           1e15,  1e300, -1e300, 12.345, 99.995, 0.125, 7.0 / 3, 1e22,   -4.75,      3.14159265358979};
  for (const double v : values)
    for (const int d : {0, 1, 2, 3, 6, 12}) EXPECT_EQ(guidepath::fmt(v, d), by_stream(v, d)) << v << " " << d;
  for (const double v : {std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(), std::nan("")})
    EXPECT_EQ(guidepath::fmt(v, 2), by_stream(v, 2));
  EXPECT_EQ(guidepath::fmt(1e300, 1).size(), 303u);  // past the short buffer
  EXPECT_EQ(guidepath::fmt(2.25), "2.2");            // the default: one decimal, round half to even of the binary value
}

}  // namespace
