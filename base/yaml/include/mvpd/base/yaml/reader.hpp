// Typed, placed access to yaml-cpp nodes: every read either yields a checked value or records a
// Diagnostic at the node's line and column. Used by every parser of YAML input so that messages
// look the same everywhere. Not thread-safe (one instance per parse); never throws.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "mvpd/base/diagnostics.hpp"
#include "mvpd/base/input_file.hpp"

namespace mvpd {

// The deepest nesting of lists and mappings yaml-cpp 0.7 parses, the document itself included
// (its parser guards its recursion with DepthGuard<500>, which throws at a depth of 500): a
// guard against stack exhaustion. Deeper input is refused naming this limit.
inline constexpr int kYamlMaxDepth = 499;

// A rig YAML (the largest seen, a rig with inline calibration of 31 cameras: ~40 KiB).
inline constexpr InputLimits kRigYamlInput{"rig YAML", std::uint64_t{16} << 20};

class YamlReader {
 public:
  YamlReader(std::string file, Diagnostics& diagnostics)
      : file_(std::move(file)), diagnostics_(diagnostics) {}

  const std::string& file() const { return file_; }
  Diagnostics& diagnostics() { return diagnostics_; }

  // Records a problem at `node` (or at the file when the node has no mark).
  void error(const YAML::Node& node, const std::string& message);

  // Parses the whole file. A syntax error, unreadable file or non-UTF-8 text is recorded with
  // its place and yields nullopt. The file is opened through mvpd/base/input_file.hpp: only a
  // regular file no larger than `limits` allows is read (a FIFO, device or directory is
  // refused at once, without blocking).
  // A file of more than one YAML document, a `<<` merge key (yaml-cpp reads it as a plain key)
  // or nesting deeper than kYamlMaxDepth is refused with a sentence saying so.
  std::optional<YAML::Node> load_file(const InputLimits& limits = kRigYamlInput);
  std::optional<YAML::Node> load_string(const std::string& text);

  // Unknown keys of a mapping, each reported with the closest allowed key suggested.
  // Also rejects duplicate keys. Returns false if any problem was found.
  bool check_keys(const YAML::Node& map, const std::vector<std::string>& allowed,
                  const std::string& where);
  bool expect_map(const YAML::Node& node, const std::string& what);
  bool expect_sequence(const YAML::Node& node, const std::string& what);

  // `what` names the value in messages ("cameras[2].source.fps").
  std::optional<double> number(const YAML::Node& node, const std::string& what, double min,
                               double max);
  std::optional<long long> integer(const YAML::Node& node, const std::string& what, long long min,
                                   long long max);
  std::optional<std::string> string(const YAML::Node& node, const std::string& what);
  std::optional<bool> boolean(const YAML::Node& node, const std::string& what);
  // One of `choices`, reported with the closest choice when it is not.
  std::optional<std::string> choice(const YAML::Node& node, const std::string& what,
                                    const std::vector<std::string>& choices);
  // A rows x cols matrix given as a list of rows (or a flat list of rows*cols numbers).
  bool matrix(const YAML::Node& node, const std::string& what, int rows, int cols, double* out);

 private:
  bool refuse_merge_keys(const YAML::Node& root);

  std::string file_;
  Diagnostics& diagnostics_;
};

// Formats a double so that parsing it back gives the same value (17 significant digits at most,
// shortest form first).
std::string format_double(double value);

}  // namespace mvpd
