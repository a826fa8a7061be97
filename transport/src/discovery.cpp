#include "discovery.hpp"

#include <cstring>

namespace mvpd::transport::detail {

Status set_identity(dds_qos_t* qos, const WriterIdentity& identity) {
  if (identity.empty()) return {};
  const std::string bytes = encode_user_data(identity);
  if (bytes.size() > kMaxUserDataBytes) {
    return make_error(ErrorCode::kInvalidInput,
                      "rig name of " + std::to_string(identity.rig.size()) +
                          " bytes does not fit the DDS writer's user data (" +
                          std::to_string(bytes.size()) + " bytes, at most " +
                          std::to_string(kMaxUserDataBytes) + ")");
  }
  dds_qset_userdata(qos, bytes.data(), bytes.size());
  return {};
}

std::string guid_hex(const dds_guid_t& guid) {
  static const char* const kHex = "0123456789abcdef";
  std::string s;
  for (unsigned char b : guid.v) {
    s += kHex[b >> 4];
    s += kHex[b & 15];
  }
  return s;
}

std::optional<WriterIdentity> identity_of(const dds_builtintopic_endpoint_t& endpoint) {
  if (endpoint.qos == nullptr) return std::nullopt;
  void* data = nullptr;
  size_t size = 0;
  if (!dds_qget_userdata(endpoint.qos, &data, &size) || data == nullptr) return std::nullopt;
  std::optional<WriterIdentity> id =
      decode_user_data(std::string_view(static_cast<const char*>(data), size));
  dds_free(data);
  if (id) id->guid = guid_hex(endpoint.key);
  return id;
}

Result<PublicationWatch> PublicationWatch::create(dds_entity_t participant) {
  PublicationWatch w;
  MVPD_ASSIGN_OR_RETURN(
      w.reader_,
      checked(dds_create_reader(participant, DDS_BUILTIN_TOPIC_DCPSPUBLICATION, nullptr, nullptr),
              "cannot read DDS discovery (DCPSPublication)"));
  return w;
}

Result<std::vector<WriterIdentity>> PublicationWatch::writers(const std::string& topic_name,
                                                              const dds_guid_t* exclude) const {
  std::vector<WriterIdentity> out;
  constexpr int kBatch = 64;
  // dds_read (not take): the cache keeps one sample per discovered writer (of every topic), and
  // a writer that went away turns NOT_ALIVE; reading leaves it there for the next call. Loaned
  // samples, returned below. The first kBatch writers of the domain are looked at: more than
  // that is far beyond a deployment of a few daemons and tools.
  void* samples[kBatch] = {nullptr};
  dds_sample_info_t infos[kBatch];
  const dds_return_t n = dds_read(reader_.get(), samples, infos, kBatch, kBatch);
  if (n < 0) return classify_dds(n, "cannot read DDS discovery (DCPSPublication)");
  for (dds_return_t i = 0; i < n; ++i) {
    if (!infos[i].valid_data || infos[i].instance_state != DDS_IST_ALIVE) continue;
    const auto* ep = static_cast<const dds_builtintopic_endpoint_t*>(samples[i]);
    if (ep->topic_name == nullptr || topic_name != ep->topic_name) continue;
    if (exclude != nullptr && std::memcmp(ep->key.v, exclude->v, sizeof exclude->v) == 0) continue;
    if (auto id = identity_of(*ep)) out.push_back(std::move(*id));
  }
  if (n > 0) dds_return_loan(reader_.get(), samples, n);
  return out;
}

Result<bool> PublicationWatch::wait_for_news(std::chrono::nanoseconds timeout) const {
  MVPD_ASSIGN_OR_RETURN(
      DdsEntity waitset,
      checked(dds_create_waitset(dds_get_participant(reader_.get())), "cannot create DDS waitset"));
  // The reader triggers the waitset on DATA_AVAILABLE, which writers()' dds_read resets: each
  // wake-up is news since the last read, never a busy loop.
  dds_return_t rc = dds_set_status_mask(reader_.get(), DDS_DATA_AVAILABLE_STATUS);
  if (rc < 0) return classify_dds(rc, "cannot watch DDS discovery");
  rc = dds_waitset_attach(waitset.get(), reader_.get(), 0);
  if (rc < 0) return classify_dds(rc, "cannot watch DDS discovery");
  rc = dds_waitset_wait(waitset.get(), nullptr, 0, timeout.count());
  dds_waitset_detach(waitset.get(), reader_.get());
  if (rc < 0) return classify_dds(rc, "waiting for DDS discovery");
  return rc > 0;
}

}  // namespace mvpd::transport::detail
