#include "mvpd/transport/writer_identity.hpp"

#include <time.h>
#include <unistd.h>

#include <charconv>
#include <climits>
#include <cstdio>
#include <ctime>
#include <tuple>

namespace mvpd::transport {
namespace {

constexpr std::string_view kMagic = "mvpd-writer/1";

std::string one_line(std::string s) {
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  return s;
}

bool parse_int(std::string_view text, std::int64_t& out) {
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), out);
  return ec == std::errc() && end == text.data() + text.size();
}

}  // namespace

WriterIdentity this_process_identity(const std::string& rig) {
  WriterIdentity id;
  char host[HOST_NAME_MAX + 1] = {0};
  if (::gethostname(host, sizeof host - 1) == 0) id.host = host;
  id.pid = static_cast<std::int64_t>(::getpid());
  id.rig = rig;
  timespec ts{};
  ::clock_gettime(CLOCK_REALTIME, &ts);
  id.start_unix_ns = static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
  return id;
}

std::string encode_user_data(const WriterIdentity& id) {
  std::string s(kMagic);
  s += "\nhost=" + one_line(id.host);
  s += "\npid=" + std::to_string(id.pid);
  s += "\nrig=" + one_line(id.rig);
  s += "\nstart_ns=" + std::to_string(id.start_unix_ns);
  s += "\n";
  return s;
}

std::optional<WriterIdentity> decode_user_data(std::string_view bytes) {
  if (bytes.substr(0, kMagic.size()) != kMagic) return std::nullopt;
  if (bytes.size() > kMagic.size() && bytes[kMagic.size()] != '\n') return std::nullopt;
  WriterIdentity id;
  bool have_pid = false, have_rig = false, have_start = false;
  std::size_t pos = kMagic.size();
  while (pos < bytes.size()) {
    if (bytes[pos] == '\n') {
      ++pos;
      continue;
    }
    std::size_t end = bytes.find('\n', pos);
    if (end == std::string_view::npos) end = bytes.size();
    const std::string_view line = bytes.substr(pos, end - pos);
    pos = end;
    const std::size_t eq = line.find('=');
    if (eq == std::string_view::npos) continue;  // unknown line: later versions may add some
    const std::string_view key = line.substr(0, eq), value = line.substr(eq + 1);
    if (key == "host") {
      id.host = std::string(value);
    } else if (key == "pid") {
      have_pid = parse_int(value, id.pid);
    } else if (key == "rig") {
      id.rig = std::string(value);
      have_rig = true;
    } else if (key == "start_ns") {
      have_start = parse_int(value, id.start_unix_ns);
    }
  }
  if (!have_pid || !have_rig || !have_start) return std::nullopt;
  return id;
}

bool started_after(const WriterIdentity& a, const WriterIdentity& b) {
  return std::tie(a.start_unix_ns, a.host, a.pid, a.guid) >
         std::tie(b.start_unix_ns, b.host, b.pid, b.guid);
}

std::string describe(const WriterIdentity& id) {
  const time_t secs = static_cast<time_t>(id.start_unix_ns / 1'000'000'000);
  tm utc{};
  char when[32] = "?";
  if (::gmtime_r(&secs, &utc) != nullptr) std::strftime(when, sizeof when, "%F %T UTC", &utc);
  return "host " + (id.host.empty() ? std::string("?") : id.host) + ", pid " +
         std::to_string(id.pid) + " (rig '" + id.rig + "', started " + when + ")";
}

}  // namespace mvpd::transport
