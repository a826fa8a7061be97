#include "mvpd/http/metrics.hpp"

#include <spdlog/spdlog.h>

#include <charconv>
#include <cmath>

namespace mvpd::http {
namespace {

bool valid_metric_name(std::string_view name) {
  if (name.empty()) return false;
  for (std::size_t i = 0; i < name.size(); ++i) {
    const char c = name[i];
    const bool alpha = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_' || c == ':';
    if (!alpha && !(i > 0 && c >= '0' && c <= '9')) return false;
  }
  return true;
}

bool valid_label_name(std::string_view name) {
  if (name.empty() || name.substr(0, 2) == "__") return false;
  for (std::size_t i = 0; i < name.size(); ++i) {
    const char c = name[i];
    const bool alpha = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_';
    if (!alpha && !(i > 0 && c >= '0' && c <= '9')) return false;
  }
  return true;
}

bool ends_with(std::string_view s, std::string_view suffix) {
  return s.size() >= suffix.size() && s.substr(s.size() - suffix.size()) == suffix;
}

// HELP: backslash and line feed escaped. Label values: also the double quote.
std::string escape(std::string_view text, bool quote) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    if (c == '\\') {
      out += "\\\\";
    } else if (c == '\n') {
      out += "\\n";
    } else if (quote && c == '"') {
      out += "\\\"";
    } else {
      out += c;
    }
  }
  return out;
}

// {a="x",b="y"} (nothing when empty); false when a label name is invalid.
bool format_labels(const Labels& labels, const std::pair<std::string, std::string>* extra,
                   std::string& out) {
  out.clear();
  if (labels.empty() && extra == nullptr) return true;
  out += '{';
  bool first = true;
  auto add = [&](const std::pair<std::string, std::string>& l) {
    if (!valid_label_name(l.first)) return false;
    if (!first) out += ',';
    first = false;
    out += l.first;
    out += "=\"";
    out += escape(l.second, true);
    out += '"';
    return true;
  };
  for (const auto& l : labels) {
    if (l.first == "le" && extra != nullptr) return false;  // reserved for the buckets
    if (!add(l)) return false;
  }
  if (extra != nullptr && !add(*extra)) return false;
  out += '}';
  return true;
}

}  // namespace

std::string format_metric_value(double value) {
  if (std::isnan(value)) return "NaN";
  if (std::isinf(value)) return value > 0 ? "+Inf" : "-Inf";
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, value);
  return std::string(buf, r.ptr);
}

MetricsWriter::Family* MetricsWriter::family(std::string_view name, std::string_view help,
                                             const char* type) {
  if (!valid_metric_name(name)) {
    spdlog::error("metrics: '{}' is not a valid metric name; left out", name);
    return nullptr;
  }
  if (std::string_view(type) == "counter" && !ends_with(name, "_total")) {
    spdlog::error("metrics: counter '{}' does not end in _total; left out", name);
    return nullptr;
  }
  auto it = families_.find(name);
  if (it == families_.end()) {
    it = families_.emplace(std::string(name), Family{type, std::string(help), {}}).first;
    order_.emplace_back(name);
  } else if (it->second.type != type || it->second.help != help) {
    spdlog::error("metrics: '{}' written again with another type or help; left out", name);
    return nullptr;
  }
  return &it->second;
}

void MetricsWriter::counter(std::string_view name, std::string_view help, const Labels& labels,
                            double value) {
  Family* f = family(name, help, "counter");
  std::string l;
  if (f == nullptr) return;
  if (!format_labels(labels, nullptr, l)) {
    spdlog::error("metrics: '{}' has an invalid label name; left out", name);
    return;
  }
  f->lines.push_back(std::string(name) + l + " " + format_metric_value(value));
}

void MetricsWriter::gauge(std::string_view name, std::string_view help, const Labels& labels,
                          double value) {
  Family* f = family(name, help, "gauge");
  std::string l;
  if (f == nullptr) return;
  if (!format_labels(labels, nullptr, l)) {
    spdlog::error("metrics: '{}' has an invalid label name; left out", name);
    return;
  }
  f->lines.push_back(std::string(name) + l + " " + format_metric_value(value));
}

void MetricsWriter::histogram(std::string_view name, std::string_view help, const Labels& labels,
                              const HistogramSample& h) {
  bool ok = h.upper_bounds.size() == h.cumulative.size();
  for (std::size_t i = 0; ok && i < h.upper_bounds.size(); ++i) {
    ok = std::isfinite(h.upper_bounds[i]) &&
         (i == 0 || h.upper_bounds[i] > h.upper_bounds[i - 1]) &&
         (i == 0 || h.cumulative[i] >= h.cumulative[i - 1]) && h.cumulative[i] <= h.count;
  }
  if (!ok) {
    spdlog::error("metrics: histogram '{}' has unordered buckets; left out", name);
    return;
  }
  std::string l;
  const std::pair<std::string, std::string> inf_le{"le", "+Inf"};
  if (!format_labels(labels, &inf_le, l)) {
    spdlog::error("metrics: '{}' has an invalid label name; left out", name);
    return;
  }
  Family* f = family(name, help, "histogram");
  if (f == nullptr) return;
  const std::string n(name);
  for (std::size_t i = 0; i <= h.upper_bounds.size(); ++i) {
    const bool inf = i == h.upper_bounds.size();
    const std::pair<std::string, std::string> le{
        "le", inf ? std::string("+Inf") : format_metric_value(h.upper_bounds[i])};
    format_labels(labels, &le, l);
    f->lines.push_back(n + "_bucket" + l + " " +
                       format_metric_value(static_cast<double>(inf ? h.count : h.cumulative[i])));
  }
  format_labels(labels, nullptr, l);
  f->lines.push_back(n + "_sum" + l + " " + format_metric_value(h.sum));
  f->lines.push_back(n + "_count" + l + " " + format_metric_value(static_cast<double>(h.count)));
}

std::string MetricsWriter::text() const {
  std::string out;
  for (const auto& name : order_) {
    const Family& f = families_.find(name)->second;
    out += "# HELP " + name + " " + escape(f.help, false) + "\n";
    out += "# TYPE " + name + " " + f.type + "\n";
    for (const auto& line : f.lines) {
      out += line;
      out += '\n';
    }
  }
  return out;
}

void MetricsRegistry::add(Collector collector) {
  collectors_.push_back(std::move(collector));
}

std::string MetricsRegistry::render() const {
  MetricsWriter w;
  for (const auto& c : collectors_) c(w);
  return w.text();
}

}  // namespace mvpd::http
