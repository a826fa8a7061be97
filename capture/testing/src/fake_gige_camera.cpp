#include "mvpd/capture/testing/fake_gige_camera.hpp"

#include <arpa/inet.h>
#include <arv.h>
#include <dirent.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>

namespace mvpd::capture::testing {
namespace {

constexpr unsigned kGvcpPort = 3956;

// The inodes of the UDP sockets bound to `address`:`port` in this network namespace, from
// /proc/self/net/udp (addresses there are the raw 32-bit value printed in host order).
std::set<unsigned long> udp_socket_inodes(const in_addr& address, unsigned port) {
  std::set<unsigned long> inodes;
  std::ifstream table("/proc/self/net/udp");
  std::string line;
  std::getline(table, line);  // header
  while (std::getline(table, line)) {
    std::istringstream in(line);
    std::string slot, local, remote, state, queues, timer, retransmits, uid, timeout;
    unsigned long inode = 0;
    if (!(in >> slot >> local >> remote >> state >> queues >> timer >> retransmits >> uid >>
          timeout >> inode)) {
      continue;
    }
    unsigned long a = 0, p = 0;
    if (std::sscanf(local.c_str(), "%lX:%lX", &a, &p) != 2) continue;
    if (a == address.s_addr && p == port) inodes.insert(inode);
  }
  return inodes;
}

// True when one of this process's descriptors is one of `inodes` (a socket it owns).
bool own_any_socket(const std::set<unsigned long>& inodes) {
  DIR* dir = opendir("/proc/self/fd");
  if (dir == nullptr) return false;
  bool found = false;
  while (dirent* e = readdir(dir)) {
    char target[64];
    const std::string link = std::string("/proc/self/fd/") + e->d_name;
    const ssize_t n = readlink(link.c_str(), target, sizeof target - 1);
    if (n <= 0) continue;
    target[n] = '\0';
    unsigned long inode = 0;
    if (std::sscanf(target, "socket:[%lu]", &inode) == 1 && inodes.count(inode) != 0) {
      found = true;
      break;
    }
  }
  closedir(dir);
  return found;
}

}  // namespace

Result<FakeGigeCamera> FakeGigeCamera::start(const std::string& interface_address,
                                             const std::string& serial) {
  in_addr address{};
  if (inet_pton(AF_INET, interface_address.c_str(), &address) != 1) {
    return make_error(ErrorCode::kInvalidInput,
                      "fake GigE camera: '" + interface_address + "' is not an IPv4 address");
  }
  const std::set<unsigned long> before = udp_socket_inodes(address, kGvcpPort);
  ArvGvFakeCamera* cam = arv_gv_fake_camera_new(interface_address.c_str(), serial.c_str());
  if (cam == nullptr) {
    return make_error(ErrorCode::kUnavailable,
                      "cannot start the GigE Vision fake camera on " + interface_address);
  }
  // arv_gv_fake_camera_is_running() is TRUE even when the GVCP socket failed to bind (Aravis
  // 0.8.26 only logs "Failed to bind GVCP socket: Address already in use"). A camera started
  // that way serves nothing, and the clients of the test then talk to whichever process does
  // hold the port: with two test processes at once, the other test's camera, which ignores a
  // second controller, so `open()` ends in "Controller privilege required for streaming
  // control" or in GVCP timeouts (the GigE flake). So check that a socket bound to
  // the GVCP port appeared with this camera and belongs to this process (a camera already
  // serving in this process holds the port too: hence the set difference).
  std::set<unsigned long> appeared;
  for (unsigned long inode : udp_socket_inodes(address, kGvcpPort)) {
    if (before.count(inode) == 0) appeared.insert(inode);
  }
  if (!arv_gv_fake_camera_is_running(cam) || !own_any_socket(appeared)) {
    g_object_unref(cam);
    return make_error(ErrorCode::kUnavailable,
                      "the GigE Vision fake camera could not bind " + interface_address + ":" +
                          std::to_string(kGvcpPort) +
                          " (is the interface up? is another fake camera serving there?)");
  }
  return FakeGigeCamera(cam);
}

FakeGigeCamera::~FakeGigeCamera() {
  if (camera_ != nullptr) g_object_unref(static_cast<ArvGvFakeCamera*>(camera_));
}

bool FakeGigeCamera::running() const {
  return camera_ != nullptr &&
         arv_gv_fake_camera_is_running(static_cast<ArvGvFakeCamera*>(camera_));
}

}  // namespace mvpd::capture::testing
