// The command line of mvpd-infer-check: `--name value` options and `--flag` switches. The
// inference-only build has no CLI11 (a GPU machine carries no Debian -dev packages), and this
// internal check tool needs nothing more than this. Not thread-safe; never blocks.
#pragma once

#include <map>
#include <set>
#include <string>
#include <vector>

#include "mvpd/base/result.hpp"

namespace mvpd::infer_check {

class Args {
 public:
  // options: names taking a value; flags: switches. Errors (kInvalidInput) name the argument.
  static Result<Args> parse(const std::vector<std::string>& argv,
                            const std::set<std::string>& options,
                            const std::set<std::string>& flags);

  bool has(const std::string& name) const { return values_.count(name) > 0; }
  std::string get(const std::string& name, const std::string& fallback = "") const;
  Result<int> get_int(const std::string& name, int fallback) const;
  // A comma-separated value: "cpu,cuda" -> {"cpu", "cuda"}.
  std::vector<std::string> get_list(const std::string& name, const std::string& fallback) const;
  Result<std::string> require(const std::string& name) const;

 private:
  std::map<std::string, std::string> values_;  // flags map to "1"
};

}  // namespace mvpd::infer_check
