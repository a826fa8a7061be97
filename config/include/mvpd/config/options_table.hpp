// The options table of docs/configuration.md, printed from the rig schema's field tables (every
// key of the sections declared there, with its default, accepted values, reload class and doc
// line). tests/config/options_table_test.cpp fails when the document's table differs from it,
// and prints the table to paste.
//
// Pure; thread-safe; never fails.
#pragma once

#include <string>

namespace mvpd::config {

// The Markdown table, header row included, one line per key, each ending in '\n'.
std::string options_table_markdown();

}  // namespace mvpd::config
