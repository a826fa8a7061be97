// Located JSON parsing: nlohmann_json's parser behind one function that never throws and turns a
// syntax error into the line and column of the offending character, so every reader of JSON
// input (calibration import, Panoptic annotations, evaluation inputs, recording manifests) places
// its errors the same way; each caller says in its own sentence what the file should have been.
// The JSON counterpart of YamlReader (mvpd/base/yaml/reader.hpp).
//
// Thread-safe (no shared state); never blocks.
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "mvpd/base/diagnostics.hpp"

namespace mvpd {

// Why a text is not JSON.
struct JsonError {
  // Where the parser stopped: 1-based line and column of the offending character. None when the
  // text is well formed but a value cannot be represented (a number out of range: 1e400).
  std::optional<TextPosition> at;
  std::string detail;  // the parser's description, without its tag and position
  std::string what;    // the parser's whole message ("[json.exception.parse_error.101] ...")

  // "file:line:column", or "file" when no position is known.
  std::string place(const std::string& file) const;
};

struct ParsedJson {
  nlohmann::json value;  // the document, when there is no error
  std::optional<JsonError> error;
};

// Parses `text` as one JSON document.
ParsedJson parse_json(std::string_view text);

// nlohmann's message of `e` without its "[json.exception.<kind>.<id>] " tag, and for a parse
// error without the "parse error at line L, column C" before the description.
std::string json_exception_text(const nlohmann::json::exception& e);

}  // namespace mvpd
