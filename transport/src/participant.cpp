#include "participant.hpp"

#include <dirent.h>
#include <errno.h>
#include <spdlog/spdlog.h>
#include <sys/resource.h>
#include <sys/stat.h>

#include <map>
#include <mutex>
#include <string>
#include <vector>

namespace mvpd::transport::detail {

struct DomainRef {
  DdsEntity domain;
  std::string xml;
};

namespace {

std::mutex g_domains_mutex;  // guards g_domains and the Cyclone log sink swap
std::map<int, std::weak_ptr<DomainRef>> g_domains;

// Collects what Cyclone logs while a domain or participant is being created, so that a rejected
// configuration becomes one error message rather than lines on stderr.
struct LogCapture {
  std::mutex mutex;
  std::vector<std::string> lines;

  static void sink(void* self, const dds_log_data_t* data) {
    auto* capture = static_cast<LogCapture*>(self);
    // `message` excludes the timestamp header the default sink would print (hdrsize).
    std::string text(data->message, data->size);
    while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
    if (text.empty()) return;
    std::lock_guard<std::mutex> lock(capture->mutex);
    capture->lines.push_back(std::move(text));
  }
  std::string joined() {
    std::lock_guard<std::mutex> lock(mutex);
    std::string all;
    for (const auto& line : lines) all += (all.empty() ? "" : "; ") + line;
    return all;
  }
};

class ScopedLogCapture {
 public:
  explicit ScopedLogCapture(LogCapture& capture) { dds_set_log_sink(&LogCapture::sink, &capture); }
  ~ScopedLogCapture() { dds_set_log_sink(nullptr, nullptr); }
};

bool is_file(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

// Turns Options::cyclonedds_xml into what dds_create_domain() takes.
Result<std::string> resolve_xml(const std::string& xml) {
  std::size_t first = xml.find_first_not_of(" \t\r\n");
  if (first != std::string::npos && xml[first] == '<') return xml;
  if (xml.rfind("file://", 0) == 0) {
    if (!is_file(xml.substr(7))) {
      return make_error(ErrorCode::kNotFound,
                        "transport.cyclonedds_xml: file '" + xml.substr(7) + "' does not exist");
    }
    return xml;
  }
  if (is_file(xml)) return "file://" + xml;
  return make_error(ErrorCode::kInvalidInput,
                    "transport.cyclonedds_xml: '" + xml.substr(0, 60) +
                        "' is neither inline XML (starting with '<') nor an existing file");
}

// File descriptors the first participant of a process needs free: Cyclone DDS opens its sockets
// (discovery and data, unicast and multicast) and wake-up pipes when the domain starts. Measured
// with Cyclone 0.10.2 on Debian 12: a participant holds 6 more descriptors once created and needs
// 7 free while it is created on a multicast loopback (with 6 it crashes in its own error path: a
// SIGSEGV in dds_create_participant, `mvpctl view` under `ulimit -n 10`); on a loopback without
// multicast 8 free were not enough (a clean "Out Of Resources"). So the headroom is checked
// before calling in, with a margin over both.
constexpr long kDomainFds = 12;

// Descriptors still free below the soft RLIMIT_NOFILE (-1 when it cannot be told).
long free_fds() {
  rlimit limit{};
  if (::getrlimit(RLIMIT_NOFILE, &limit) != 0 || limit.rlim_cur == RLIM_INFINITY) return -1;
  DIR* dir = ::opendir("/proc/self/fd");
  if (dir == nullptr) return errno == EMFILE ? 0 : -1;  // not even one descriptor left
  long open = -1;  // the directory's own descriptor is counted below
  while (const dirent* e = ::readdir(dir)) {
    if (e->d_name[0] != '.') ++open;
  }
  ::closedir(dir);
  return static_cast<long>(limit.rlim_cur) - open;
}

Status check_fd_headroom(const std::string& domain_text) {
  const long free = free_fds();
  if (free < 0 || free >= kDomainFds) return {};
  return make_error(ErrorCode::kResourceExhausted,
                    "cannot join " + domain_text + ": only " + std::to_string(free) +
                        " file descriptors are free below the limit (ulimit -n), Cyclone DDS "
                        "needs " +
                        std::to_string(kDomainFds));
}

}  // namespace

Participant::~Participant() = default;

Result<Participant> Participant::create(const Options& options) {
  MVPD_TRY(validate(options));
  Participant p;
  std::lock_guard<std::mutex> lock(g_domains_mutex);
  LogCapture capture;
  ScopedLogCapture scoped(capture);
  const std::string domain_text = "DDS domain " + std::to_string(options.domain);
  if (!options.cyclonedds_xml.empty()) {
    MVPD_ASSIGN_OR_RETURN(std::string xml, resolve_xml(options.cyclonedds_xml));
    auto& slot = g_domains[options.domain];
    p.domain_ = slot.lock();
    if (p.domain_ && p.domain_->xml != xml) {
      spdlog::warn("{} already configured in this process; ignoring a different Cyclone XML",
                   domain_text);
    }
    if (!p.domain_) {
      MVPD_TRY(check_fd_headroom(domain_text));
      dds_entity_t d = dds_create_domain(static_cast<dds_domainid_t>(options.domain), xml.c_str());
      if (d == DDS_RETCODE_PRECONDITION_NOT_MET) {
        // Created implicitly by a participant without XML: join it as it is.
        spdlog::warn("{} already exists in this process without the given Cyclone XML",
                     domain_text);
      } else if (d < 0) {
        // The XML is the call's only input: what Cyclone rejects is the user's to fix (exit 2),
        // unless it ran out of resources.
        const std::string why = capture.joined();
        return classify_dds(d, "transport.cyclonedds_xml: Cyclone DDS rejected the configuration",
                            DdsInput::kUserConfig, why);
      } else {
        p.domain_ = std::make_shared<DomainRef>();
        p.domain_->domain = DdsEntity(d);
        p.domain_->xml = xml;
        slot = p.domain_;
      }
    }
  }
  MVPD_TRY(check_fd_headroom(domain_text));
  dds_entity_t pp =
      dds_create_participant(static_cast<dds_domainid_t>(options.domain), nullptr, nullptr);
  if (pp < 0) {
    // Joining depends on the network (interfaces, ports): a generic failure is kUnavailable.
    return classify_dds(pp, "cannot join " + domain_text, DdsInput::kNetwork, capture.joined());
  }
  p.participant_ = DdsEntity(pp);
  for (const auto& line : capture.lines) spdlog::debug("cyclonedds: {}", line);
  return p;
}

void fill_qos(dds_qos_t* qos, const Options& options, TopicKind kind, bool for_writer) {
  const dds_duration_t max_blocking = static_cast<dds_duration_t>(options.publish_timeout_ms * 1e6);
  // ROS 2 (rmw_cyclonedds) speaks XCDR1; our @final types need nothing newer.
  const dds_data_representation_id_t xcdr1 = DDS_DATA_REPRESENTATION_XCDR1;
  dds_qset_data_representation(qos, 1, &xcdr1);
  switch (kind) {
    case TopicKind::kPoses: {
      const auto& q = options.qos;
      dds_qset_reliability(qos,
                           q.reliability == Reliability::kReliable ? DDS_RELIABILITY_RELIABLE
                                                                   : DDS_RELIABILITY_BEST_EFFORT,
                           max_blocking);
      dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, q.history_depth);
      dds_qset_durability(qos, DDS_DURABILITY_VOLATILE);
      dds_qset_deadline(
          qos, q.deadline_ms > 0 ? static_cast<dds_duration_t>(q.deadline_ms * 1e6) : DDS_INFINITY);
      dds_qset_liveliness(
          qos, DDS_LIVELINESS_AUTOMATIC,
          q.liveliness_ms > 0 ? static_cast<dds_duration_t>(q.liveliness_ms * 1e6) : DDS_INFINITY);
      break;
    }
    case TopicKind::kSkeleton:
      dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, max_blocking);
      dds_qset_durability(qos, DDS_DURABILITY_TRANSIENT_LOCAL);
      dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 1);
      break;
    case TopicKind::kStatus:
      dds_qset_reliability(qos, DDS_RELIABILITY_BEST_EFFORT, 0);
      dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, for_writer ? 1 : 8);
      break;
    case TopicKind::kPreview:
      // Keyed by camera: KEEP_LAST 1 is the newest image of each camera. Best effort, so a
      // preview never waits for a reader and never holds back the pose writer.
      dds_qset_reliability(qos, DDS_RELIABILITY_BEST_EFFORT, 0);
      dds_qset_durability(qos, DDS_DURABILITY_VOLATILE);
      dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 1);
      break;
    case TopicKind::kFrames:
      // Live camera frames (docs/performance.md#frames-over-dds): reliable, so that a lost
      // fragment of a large sample is resent instead of losing the whole frame, but KEEP_LAST 2
      // per camera (the topic is keyed by camera): Cyclone never makes a KEEP_LAST writer wait
      // for a slow reader, which only loses its oldest frames; publish_timeout_ms bounds any
      // remaining wait. A slow inference node therefore never stalls a capture node.
      dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, max_blocking);
      dds_qset_durability(qos, DDS_DURABILITY_VOLATILE);
      dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 2);
      break;
  }
}

}  // namespace mvpd::transport::detail
