#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <set>
#include <sstream>

#include "mvpd/base/yaml/reader.hpp"

#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/eventhandler.h>

namespace mvpd {
namespace {

// The start of the text's second YAML document (a null mark when it holds at most one), from at
// most two documents' parser events.
YAML::Mark second_document(const std::string& text) {
  struct Starts : YAML::EventHandler {
    int documents = 0;
    YAML::Mark second = YAML::Mark::null_mark();
    void OnDocumentStart(const YAML::Mark& mark) override {
      if (++documents == 2) second = mark;
    }
    void OnDocumentEnd() override {}
    void OnNull(const YAML::Mark&, YAML::anchor_t) override {}
    void OnAlias(const YAML::Mark&, YAML::anchor_t) override {}
    void OnScalar(const YAML::Mark&, const std::string&, YAML::anchor_t,
                  const std::string&) override {}
    void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                         YAML::EmitterStyle::value) override {}
    void OnSequenceEnd() override {}
    void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                    YAML::EmitterStyle::value) override {}
    void OnMapEnd() override {}
  };
  std::istringstream in(text);
  YAML::Parser parser(in);
  Starts starts;
  for (int i = 0; i < 2 && starts.documents < 2 && parser.HandleNextDocument(starts); ++i) {
  }
  return starts.documents >= 2 ? starts.second : YAML::Mark::null_mark();
}

// yaml-cpp accepts arbitrary bytes in scalars; a config with broken UTF-8 is almost always a
// mangled file, and echoing its bytes back would garble the terminal, so reject it up front.
// Returns the byte offset of the first invalid sequence, or npos.
std::size_t first_invalid_utf8(const std::string& s) {
  std::size_t i = 0;
  while (i < s.size()) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    int extra = 0;
    if (c < 0x80)
      extra = 0;
    else if ((c & 0xE0) == 0xC0 && c >= 0xC2)
      extra = 1;
    else if ((c & 0xF0) == 0xE0)
      extra = 2;
    else if ((c & 0xF8) == 0xF0 && c <= 0xF4)
      extra = 3;
    else
      return i;
    if (i + extra >= s.size() && extra > 0) return i;  // truncated sequence
    for (int k = 1; k <= extra; ++k) {
      if ((static_cast<unsigned char>(s[i + k]) & 0xC0) != 0x80) return i;
    }
    i += extra + 1;
  }
  return std::string::npos;
}

void line_column_of(const std::string& s, std::size_t offset, int& line, int& column) {
  line = 1;
  column = 1;
  for (std::size_t i = 0; i < offset && i < s.size(); ++i) {
    if (s[i] == '\n') {
      ++line;
      column = 1;
    } else {
      ++column;
    }
  }
}

std::string kind_name(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Null:
      return "nothing";
    case YAML::NodeType::Scalar:
      return "'" + node.Scalar() + "'";
    case YAML::NodeType::Sequence:
      return "a list";
    case YAML::NodeType::Map:
      return "a mapping";
    default:
      return "nothing";
  }
}

}  // namespace

void YamlReader::error(const YAML::Node& node, const std::string& message) {
  const YAML::Mark mark = node.IsDefined() ? node.Mark() : YAML::Mark::null_mark();
  if (mark.is_null() || mark.line < 0) {
    diagnostics_.add(file_, 0, 0, message);
  } else {
    diagnostics_.add(file_, mark.line + 1, mark.column + 1, message);
  }
}

std::optional<YAML::Node> YamlReader::load_file(const InputLimits& limits) {
  Result<std::string> text = read_input_file(file_, limits);
  if (!text.ok()) {
    // The message starts with the path; the diagnostic adds it again.
    std::string message = text.error().message;
    if (message.rfind(file_ + ": ", 0) == 0) message.erase(0, file_.size() + 2);
    diagnostics_.add(file_, 0, 0, message);
    return std::nullopt;
  }
  return load_string(*text);
}

std::optional<YAML::Node> YamlReader::load_string(const std::string& text) {
  if (const std::size_t bad = first_invalid_utf8(text); bad != std::string::npos) {
    int line, column;
    line_column_of(text, bad, line, column);
    diagnostics_.add(file_, line, column, "the file is not valid UTF-8 text");
    return std::nullopt;
  }
  if (text.find('\0') != std::string::npos) {
    int line, column;
    line_column_of(text, text.find('\0'), line, column);
    diagnostics_.add(file_, line, column, "the file contains a NUL byte; it is not a text file");
    return std::nullopt;
  }
  try {
    // YAML::Load returns the first document and drops the rest without a word; YAML::LoadAll
    // never returns on some malformed input (yaml-cpp 0.7 keeps finding new empty documents).
    // So the first document is loaded, and the parser is asked for at most a second one.
    YAML::Node root = YAML::Load(text);
    if (const YAML::Mark second = second_document(text); !second.is_null()) {
      diagnostics_.add(file_, second.line + 1, second.column + 1,
                       "the file holds more than one YAML document (separated by '---'); it "
                       "must hold one");
      return std::nullopt;
    }
    if (!refuse_merge_keys(root)) return std::nullopt;
    return root;
  } catch (const YAML::DeepRecursion& e) {
    diagnostics_.add(
        file_, e.mark.is_null() ? 0 : e.mark.line + 1, e.mark.is_null() ? 0 : e.mark.column + 1,
        "YAML nesting too deep: lists and mappings nest deeper than the parser's limit of " +
            std::to_string(kYamlMaxDepth) + " levels");
  } catch (const YAML::Exception& e) {
    diagnostics_.add(file_, e.mark.is_null() ? 0 : e.mark.line + 1,
                     e.mark.is_null() ? 0 : e.mark.column + 1, "YAML syntax error: " + e.msg);
  } catch (const std::exception& e) {
    diagnostics_.add(file_, 0, 0, std::string("cannot parse the file: ") + e.what());
  }
  return std::nullopt;
}

bool YamlReader::refuse_merge_keys(const YAML::Node& root) {
  // yaml-cpp takes '<<' for an ordinary key, so a merge would surface as missing keys far from
  // their cause. Walks every node once per path; aliases can make that exponential in the
  // text, so the walk stops (refusing nothing more) after a budget proportional to real files.
  std::vector<YAML::Node> stack{root};
  std::size_t budget = 1u << 20;
  while (!stack.empty() && budget-- > 0) {
    const YAML::Node node = stack.back();
    stack.pop_back();
    if (node.IsMap()) {
      for (auto it = node.begin(); it != node.end(); ++it) {
        if (it->first.IsScalar() && it->first.Scalar() == "<<" && it->first.Tag() != "!") {
          error(it->first, "YAML merge keys ('<<') are not supported: write the merged keys out");
          return false;
        }
        stack.push_back(it->second);
      }
    } else if (node.IsSequence()) {
      for (const YAML::Node& child : node) stack.push_back(child);
    }
  }
  return true;
}

bool YamlReader::expect_map(const YAML::Node& node, const std::string& what) {
  if (node.IsMap()) return true;
  error(node, what + " must be a mapping (key: value), not " + kind_name(node));
  return false;
}

bool YamlReader::expect_sequence(const YAML::Node& node, const std::string& what) {
  if (node.IsSequence()) return true;
  error(node, what + " must be a list, not " + kind_name(node));
  return false;
}

bool YamlReader::check_keys(const YAML::Node& map, const std::vector<std::string>& allowed,
                            const std::string& where) {
  if (!map.IsMap()) return true;
  bool ok = true;
  std::set<std::string> seen;
  for (auto it = map.begin(); it != map.end(); ++it) {
    if (!it->first.IsScalar()) {
      error(it->first, "keys of " + where + " must be plain words");
      ok = false;
      continue;
    }
    const std::string key = it->first.Scalar();
    if (!seen.insert(key).second) {
      error(it->first, "duplicate key '" + key + "' in " + where);
      ok = false;
    }
    bool known = false;
    for (const auto& a : allowed) known = known || a == key;
    if (!known) {
      const std::string hint = closest_match(key, allowed);
      error(it->first, "unknown key '" + key + "' in " + where +
                           (hint.empty() ? "" : " (did you mean '" + hint + "'?)"));
      ok = false;
    }
  }
  return ok;
}

std::optional<double> YamlReader::number(const YAML::Node& node, const std::string& what,
                                         double min, double max) {
  if (!node.IsScalar()) {
    error(node, what + " must be a number, not " + kind_name(node));
    return std::nullopt;
  }
  const std::string& s = node.Scalar();
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || end != s.c_str() + s.size()) {
    error(node, what + " must be a number, not '" + s + "'");
    return std::nullopt;
  }
  if (!std::isfinite(v) || errno == ERANGE) {
    error(node, what + " '" + s + "' is not a finite number in range");
    return std::nullopt;
  }
  if (v < min || v > max) {
    error(node, what + " must be between " + format_double(min) + " and " + format_double(max) +
                    ", not " + s);
    return std::nullopt;
  }
  return v;
}

std::optional<long long> YamlReader::integer(const YAML::Node& node, const std::string& what,
                                             long long min, long long max) {
  if (!node.IsScalar()) {
    error(node, what + " must be a whole number, not " + kind_name(node));
    return std::nullopt;
  }
  const std::string& s = node.Scalar();
  char* end = nullptr;
  errno = 0;
  const long long v = std::strtoll(s.c_str(), &end, 10);
  if (s.empty() || end != s.c_str() + s.size()) {
    error(node, what + " must be a whole number, not '" + s + "'");
    return std::nullopt;
  }
  if (errno == ERANGE || v < min || v > max) {
    error(node, what + " must be between " + std::to_string(min) + " and " + std::to_string(max) +
                    ", not " + s);
    return std::nullopt;
  }
  return v;
}

std::optional<std::string> YamlReader::string(const YAML::Node& node, const std::string& what) {
  if (!node.IsScalar()) {
    error(node, what + " must be a text value, not " + kind_name(node));
    return std::nullopt;
  }
  return node.Scalar();
}

std::optional<bool> YamlReader::boolean(const YAML::Node& node, const std::string& what) {
  if (node.IsScalar()) {
    const std::string& s = node.Scalar();
    if (s == "true" || s == "yes" || s == "on" || s == "True") return true;
    if (s == "false" || s == "no" || s == "off" || s == "False") return false;
  }
  error(node, what + " must be true or false, not " + kind_name(node));
  return std::nullopt;
}

std::optional<std::string> YamlReader::choice(const YAML::Node& node, const std::string& what,
                                              const std::vector<std::string>& choices) {
  auto s = string(node, what);
  if (!s) return std::nullopt;
  for (const auto& c : choices) {
    if (c == *s) return s;
  }
  std::string list;
  for (std::size_t i = 0; i < choices.size(); ++i) {
    list += (i ? ", " : "") + choices[i];
  }
  const std::string hint = closest_match(*s, choices);
  error(node, what + " must be one of " + list + ", not '" + *s + "'" +
                  (hint.empty() ? "" : " (did you mean '" + hint + "'?)"));
  return std::nullopt;
}

bool YamlReader::matrix(const YAML::Node& node, const std::string& what, int rows, int cols,
                        double* out) {
  const std::string shape = std::to_string(rows) + "x" + std::to_string(cols);
  if (!node.IsSequence()) {
    error(node, what + " must be a " + shape + " list of numbers, not " + kind_name(node));
    return false;
  }
  bool ok = true;
  const bool nested = node.size() > 0 && node[0].IsSequence();
  if (nested && rows > 1) {
    if (static_cast<int>(node.size()) != rows) {
      error(node, what + " must have " + std::to_string(rows) + " rows, not " +
                      std::to_string(node.size()));
      return false;
    }
    for (int r = 0; r < rows; ++r) {
      const YAML::Node row = node[r];
      if (!row.IsSequence() || static_cast<int>(row.size()) != cols) {
        error(row, what + " row " + std::to_string(r + 1) + " must be a list of " +
                       std::to_string(cols) + " numbers");
        ok = false;
        continue;
      }
      for (int c = 0; c < cols; ++c) {
        auto v = number(row[c], what + "[" + std::to_string(r) + "][" + std::to_string(c) + "]",
                        -1e300, 1e300);
        if (v)
          out[r * cols + c] = *v;
        else
          ok = false;
      }
    }
    return ok;
  }
  if (static_cast<int>(node.size()) != rows * cols) {
    error(node, what + " must be a " + shape + " list of numbers (" + std::to_string(rows * cols) +
                    " values), not " + std::to_string(node.size()));
    return false;
  }
  for (int i = 0; i < rows * cols; ++i) {
    auto v = number(node[i], what + "[" + std::to_string(i) + "]", -1e300, 1e300);
    if (v)
      out[i] = *v;
    else
      ok = false;
  }
  return ok;
}

std::string format_double(double value) {
  char buf[40];
  for (int precision = 6; precision <= 17; ++precision) {
    std::snprintf(buf, sizeof buf, "%.*g", precision, value);
    if (std::strtod(buf, nullptr) == value) break;
  }
  return buf;
}

}  // namespace mvpd
