#include "args.hpp"

#include <cerrno>
#include <cstdlib>
#include <sstream>

namespace mvpd::infer_check {

Result<Args> Args::parse(const std::vector<std::string>& argv, const std::set<std::string>& options,
                         const std::set<std::string>& flags) {
  Args a;
  for (std::size_t i = 0; i < argv.size(); ++i) {
    const std::string& arg = argv[i];
    if (arg.rfind("--", 0) != 0)
      return make_error(ErrorCode::kInvalidInput, "unexpected argument '" + arg + "'");
    std::string name = arg.substr(2), value;
    if (auto eq = name.find('='); eq != std::string::npos) {
      value = name.substr(eq + 1);
      name.erase(eq);
      if (!options.count(name))
        return make_error(ErrorCode::kInvalidInput, "unknown option --" + name);
    } else if (flags.count(name)) {
      value = "1";
    } else if (options.count(name)) {
      if (i + 1 >= argv.size())
        return make_error(ErrorCode::kInvalidInput, "option --" + name + " needs a value");
      value = argv[++i];
    } else {
      return make_error(ErrorCode::kInvalidInput, "unknown option --" + name);
    }
    a.values_[name] = value;
  }
  return a;
}

std::string Args::get(const std::string& name, const std::string& fallback) const {
  auto it = values_.find(name);
  return it == values_.end() ? fallback : it->second;
}

Result<int> Args::get_int(const std::string& name, int fallback) const {
  auto it = values_.find(name);
  if (it == values_.end()) return fallback;
  errno = 0;
  char* end = nullptr;
  const long v = std::strtol(it->second.c_str(), &end, 10);
  if (it->second.empty() || *end != '\0' || errno != 0 || v < 0 || v > 1000000)
    return make_error(ErrorCode::kInvalidInput,
                      "--" + name + " must be a non-negative integer, not '" + it->second + "'");
  return static_cast<int>(v);
}

std::vector<std::string> Args::get_list(const std::string& name,
                                        const std::string& fallback) const {
  std::vector<std::string> out;
  std::istringstream in(get(name, fallback));
  for (std::string item; std::getline(in, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

Result<std::string> Args::require(const std::string& name) const {
  auto it = values_.find(name);
  if (it == values_.end() || it->second.empty())
    return make_error(ErrorCode::kInvalidInput, "option --" + name + " is required");
  return it->second;
}

}  // namespace mvpd::infer_check
