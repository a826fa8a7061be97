// Diagnostics formatting and key suggestions.
#include <gtest/gtest.h>

#include "mvpd/base/diagnostics.hpp"
#include "mvpd/base/log.hpp"
#include "mvpd/base/result.hpp"

namespace mvpd {
namespace {

// Catches a format users' editors cannot jump to (file:line:column: message).
TEST(Diagnostics, Format) {
  Diagnostics d;
  d.add("rig.yaml", 12, 5, "unknown key 'fsp'");
  d.add("rig.yaml", 0, 0, "cannot open the file");
  EXPECT_EQ(d.items()[0].format(), "rig.yaml:12:5: unknown key 'fsp'");
  EXPECT_EQ(d.items()[1].format(), "rig.yaml: cannot open the file");
  EXPECT_NE(d.to_error().message.find("2 problems"), std::string::npos);
}

// Catches suggestions for unrelated words (noise) and missing ones for typos.
TEST(Diagnostics, ClosestMatch) {
  const std::vector<std::string> keys = {"fps", "width", "height", "pixel_format", "exposure_us"};
  EXPECT_EQ(closest_match("fsp", keys), "fps");
  EXPECT_EQ(closest_match("widht", keys), "width");
  EXPECT_EQ(closest_match("pixelformat", keys), "pixel_format");
  EXPECT_EQ(closest_match("colour", keys), "");
}

// Catches Result losing the error or MVPD_TRY not propagating.
TEST(Result, PropagatesErrors) {
  auto inner = [](bool fail) -> Result<int> {
    if (fail) return make_error(ErrorCode::kNotFound, "nope");
    return 7;
  };
  auto outer = [&](bool fail) -> Result<int> {
    MVPD_ASSIGN_OR_RETURN(int v, inner(fail));
    return v * 2;
  };
  EXPECT_EQ(outer(false).value(), 14);
  ASSERT_FALSE(outer(true).ok());
  EXPECT_EQ(outer(true).error().code, ErrorCode::kNotFound);
  EXPECT_FALSE(parse_log_level("loud").ok());
  EXPECT_EQ(parse_log_level("debug").value(), 1);
}

}  // namespace
}  // namespace mvpd
