// bisector::rounded: the numbers written to JSON and manifests.
#include <bisector/decimal.h>

#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

using bisector::rounded;

TEST_CASE("rounded: to the given decimals, half away from zero, non-finite values kept") {
  CHECK(rounded(1.23456, 4) == 1.2346);
  CHECK(rounded(-1.23455, 2) == -1.23);
  CHECK(rounded(2.5, 0) == 3.0);
  CHECK(rounded(-2.5, 0) == -3.0);
  CHECK(rounded(0.1 + 0.2, 4) == 0.3);  // the float noise gone: prints as 0.3
  CHECK(std::isnan(rounded(std::nan(""), 3)));
  CHECK(rounded(std::numeric_limits<double>::infinity(), 3) == std::numeric_limits<double>::infinity());
}
