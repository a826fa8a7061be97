// A list of problems found in one or more input files, each with its place, so that a user sees
// every mistake of a file at once ("rig.yaml:12:5: unknown key 'fsp' (did you mean 'fps'?)").
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "mvpd/base/result.hpp"

namespace mvpd {

struct Diagnostic {
  std::string file;
  int line = 0;    // 1-based; 0 = the whole file
  int column = 0;  // 1-based; 0 = unknown
  std::string message;

  std::string format() const;  // "file:line:column: message"
};

class Diagnostics {
 public:
  void add(std::string file, int line, int column, std::string message);
  bool empty() const { return items_.empty(); }
  std::size_t size() const { return items_.size(); }
  const std::vector<Diagnostic>& items() const { return items_; }
  // All diagnostics, one per line.
  std::string format() const;
  // An Error whose message lists every diagnostic (first line: a count).
  Error to_error(ErrorCode code = ErrorCode::kInvalidInput) const;

 private:
  std::vector<Diagnostic> items_;
};

// 1-based line and column of the byte at 0-based `offset` in `text` (the way editors show places),
// for parsers that report byte offsets (nlohmann_json's parse_error::byte is offset + 1).
struct TextPosition {
  std::size_t line = 1;
  std::size_t column = 1;
};
TextPosition text_position(std::string_view text, std::size_t offset);

// Levenshtein-closest candidate within a small edit distance, or "" when nothing is close.
std::string closest_match(const std::string& word, const std::vector<std::string>& candidates);

}  // namespace mvpd
