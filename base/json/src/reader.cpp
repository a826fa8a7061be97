#include "mvpd/base/json/reader.hpp"

namespace mvpd {

std::string JsonError::place(const std::string& file) const {
  if (!at) return file;
  return file + ":" + std::to_string(at->line) + ":" + std::to_string(at->column);
}

ParsedJson parse_json(std::string_view text) {
  ParsedJson out;
  try {
    out.value = nlohmann::json::parse(text.begin(), text.end());
  } catch (const nlohmann::json::parse_error& e) {
    // e.byte is 1-based and points just past the offending character.
    out.error = JsonError{text_position(text, e.byte > 0 ? e.byte - 1 : 0), json_exception_text(e),
                          e.what()};
  } catch (const nlohmann::json::exception& e) {
    // e.g. out_of_range 406, "number overflow parsing '1e400'": no position is known.
    out.error = JsonError{std::nullopt, json_exception_text(e), e.what()};
  }
  return out;
}

// "[json.exception.parse_error.101] parse error at line 1, column 2: syntax error ..." -> the
// part after the first ": ".
std::string json_exception_text(const nlohmann::json::exception& e) {
  const std::string what = e.what();
  const std::size_t colon = what.find(": ");
  if (what.rfind("[json.exception.", 0) == 0 && colon != std::string::npos) {
    return what.substr(colon + 2);
  }
  const std::size_t bracket = what.find("] ");
  return bracket != std::string::npos ? what.substr(bracket + 2) : what;
}

}  // namespace mvpd
