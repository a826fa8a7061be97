// A minimal JSON writer for the figures mvpd-infer-check leaves behind (no JSON library on a GPU
// machine that has only LibTorch). Builds the text in memory; objects and arrays are opened and
// closed explicitly and commas are inserted automatically. Non-finite numbers become null. Not
// thread-safe; never blocks.
#pragma once

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace mvpd::infer_check {

class Json {
 public:
  Json& begin_object() { return open('{'); }
  Json& end_object() { return close('}'); }
  Json& begin_array() { return open('['); }
  Json& end_array() { return close(']'); }
  Json& key(const std::string& k) {
    comma();
    quote(k);
    out_ += ": ";
    after_key_ = true;
    return *this;
  }
  Json& value(const std::string& s) {
    comma();
    quote(s);
    return *this;
  }
  Json& value(const char* s) { return value(std::string(s)); }
  Json& value(bool b) {
    comma();
    out_ += b ? "true" : "false";
    return *this;
  }
  Json& value(int v) { return raw(std::to_string(v)); }
  Json& value(long v) { return raw(std::to_string(v)); }
  Json& value(long long v) { return raw(std::to_string(v)); }
  Json& value(double v) {
    if (!std::isfinite(v)) return raw("null");
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6g", v);
    return raw(buf);
  }
  Json& null() { return raw("null"); }
  template <typename T>
  Json& field(const std::string& k, const T& v) {
    key(k);
    return value(v);
  }
  // Splices already-serialised JSON (a figure file written by another step) as one value.
  Json& raw(const std::string& text) {
    comma();
    out_ += text;
    return *this;
  }
  const std::string& str() const { return out_; }

 private:
  Json& open(char c) {
    comma();
    out_ += c;
    first_.push_back(true);
    return *this;
  }
  Json& close(char c) {
    first_.pop_back();
    out_ += c;
    return *this;
  }
  void comma() {
    if (after_key_) {
      after_key_ = false;
      return;
    }
    if (!first_.empty()) {
      if (!first_.back()) out_ += ", ";
      first_.back() = false;
    }
  }
  void quote(const std::string& s) {
    out_ += '"';
    for (unsigned char ch : s) {
      if (ch == '"' || ch == '\\') {
        out_ += '\\';
        out_ += static_cast<char>(ch);
      } else if (ch < 0x20) {
        char buf[8];
        std::snprintf(buf, sizeof buf, "\\u%04x", ch);
        out_ += buf;
      } else {
        out_ += static_cast<char>(ch);
      }
    }
    out_ += '"';
  }
  std::string out_;
  std::vector<bool> first_;
  bool after_key_ = false;
};

}  // namespace mvpd::infer_check
