// Who publishes a pose stream: the identity a PosePublisher puts in its pose writer's DDS user
// data (USER_DATA QoS), so that DDS discovery tells every other participant which process on
// which host writes which rig. The daemon uses it to refuse to be a second publisher of a rig
// (docs/transport.md#one-publisher-per-rig); subscribers (mvpctl echo/stats) warn when they see
// two writers of one rig.
//
// Plain data and pure functions: no DDS here. Thread-safe.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace mvpd::transport {

struct WriterIdentity {
  std::string host;                // gethostname()
  std::int64_t pid = 0;            // getpid()
  std::string rig;                 // rig name (rig.name of the YAML)
  std::int64_t start_unix_ns = 0;  // CLOCK_REALTIME at start: comparable across hosts
  // The pose writer's DDS GUID (hex), filled in by discovery on the receiving side; the last
  // tie-breaker when two instances started in the same nanosecond on hosts of the same name.
  std::string guid;

  bool empty() const { return rig.empty() && host.empty() && pid == 0; }
};

// The identity of this process for `rig`: host name, pid and the current CLOCK_REALTIME.
WriterIdentity this_process_identity(const std::string& rig);

// The most user-data bytes a DDS writer can carry: USER_DATA travels in discovery as one RTPS
// parameter, whose length field is 16 bits (at most 65535 bytes, a multiple of 4), holding the
// octet sequence's 4-byte length and the bytes. Cyclone DDS 0.10 does not check it: a larger
// USER_DATA crashes inside dds_create_writer.
inline constexpr std::size_t kMaxUserDataBytes = 65532 - 4;
// What encode_user_data adds to the rig name, at most: the magic, the keys, a 64-byte host name
// (HOST_NAME_MAX), a 20-digit pid and start time; rounded up. A rig name of at most
// kMaxUserDataBytes - kUserDataOverheadBytes always fits (config's limit on rig.name is that).
inline constexpr std::size_t kUserDataOverheadBytes = 256;

// User-data bytes: "mvpd-writer/1\nhost=H\npid=P\nrig=R\nstart_ns=S\n" (newlines in values
// replaced by spaces). The rig name's length plus at most kUserDataOverheadBytes.
std::string encode_user_data(const WriterIdentity& identity);
// The identity in user data written by encode_user_data; nullopt for anything else (another
// program's writer, an older mvpd without user data).
std::optional<WriterIdentity> decode_user_data(std::string_view bytes);

// True when `a` is the newcomer with respect to `b`: started later, or at the same instant and
// greater by (host, pid, guid). Exactly one of started_after(a, b) and started_after(b, a) holds
// for two different identities, so both instances agree who yields.
bool started_after(const WriterIdentity& a, const WriterIdentity& b);

// "host H, pid P (rig 'R', started YYYY-MM-DD HH:MM:SS UTC)" for messages.
std::string describe(const WriterIdentity& identity);

}  // namespace mvpd::transport
