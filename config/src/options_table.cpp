#include "mvpd/config/options_table.hpp"

#include "schema.hpp"

namespace mvpd::config {
namespace {

// A table cell: '|' would end it.
std::string cell(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '|') out += '\\';
    out += c;
  }
  return out;
}

const char* reload_word(Reload r) {
  switch (r) {
    case Reload::kHot:
      return "live";
    case Reload::kRestart:
      return "restart";
    case Reload::kIgnored:
      return "ignored";
  }
  return "?";
}

}  // namespace

std::string options_table_markdown() {
  std::string s =
      "| key | default | values | on SIGHUP | meaning |\n"
      "|---|---|---|---|---|\n";
  for (const schema::DocRow& r : schema::doc_rows()) {
    const std::string def = r.default_value.empty() ? "—" : "`" + cell(r.default_value) + "`";
    s += "| `" + r.key + "` | " + def + " | " + cell(r.values) + " | " + reload_word(r.reload) +
         " | " + cell(r.doc) + " |\n";
  }
  return s;
}

}  // namespace mvpd::config
