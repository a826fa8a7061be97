// The options table of docs/configuration.md against the rig schema's field tables.
#include "mvpd/config/options_table.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

namespace mvpd::config {
namespace {

constexpr const char* kBegin = "<!-- options table: printed by the rig schema -->\n";
constexpr const char* kEnd = "<!-- end of options table -->\n";

// Catches a field added, renamed, re-ranged, re-classified for reload or given another default
// in the schema without the document following (or the document edited by hand): the table
// between the markers must be exactly what the schema prints.
TEST(OptionsTable, DocumentIsWhatTheSchemaPrints) {
  const std::filesystem::path doc =
      std::filesystem::path(MVPD_SOURCE_DIR) / "docs" / "configuration.md";
  std::ifstream in(doc);
  ASSERT_TRUE(in) << doc;
  std::stringstream buf;
  buf << in.rdbuf();
  const std::string text = buf.str();
  const std::size_t begin = text.find(kBegin);
  ASSERT_NE(begin, std::string::npos) << doc << " has no line " << kBegin;
  const std::size_t from = begin + std::string(kBegin).size();
  const std::size_t end = text.find(kEnd, from);
  ASSERT_NE(end, std::string::npos) << doc << " has no line " << kEnd;
  const std::string expected = options_table_markdown();
  EXPECT_EQ(text.substr(from, end - from), expected)
      << "docs/configuration.md's options table differs from the schema; it should read:\n"
      << expected;
}

// Catches a table that lost its rows (a section left out of the schema's doc rows): the counts of
// the declared sections' keys.
TEST(OptionsTable, EveryDeclaredSectionHasItsRows) {
  const std::string table = options_table_markdown();
  auto rows = [&](const std::string& prefix) {
    int n = 0;
    for (std::size_t at = table.find("| `" + prefix); at != std::string::npos;
         at = table.find("| `" + prefix, at + 1))
      ++n;
    return n;
  };
  EXPECT_EQ(rows("rig."), 3);
  EXPECT_EQ(rows("cameras[].source."), 28);
  EXPECT_EQ(rows("sync."), 7);
  EXPECT_EQ(rows("inference."), 17);
  EXPECT_EQ(rows("tracking."), 35);
  EXPECT_EQ(rows("transport."), 14);
  EXPECT_EQ(rows("service."), 11);
}

}  // namespace
}  // namespace mvpd::config
