#include "mvpd/transport/preview.hpp"

#include <atomic>
#include <mutex>

#include "convert.hpp"
#include "participant.hpp"

namespace mvpd::transport {

using detail::DdsEntity;

struct PreviewPublisher::Impl {
  detail::Participant participant;
  DdsEntity topic, writer;
  std::mutex mutex;  // one dds_write at a time (the wire struct borrows from the caller's data)
  std::atomic<std::uint64_t> published{0};

  explicit Impl(detail::Participant p) : participant(std::move(p)) {}
};

Result<std::unique_ptr<PreviewPublisher>> PreviewPublisher::create(const Options& options) {
  MVPD_ASSIGN_OR_RETURN(auto participant, detail::Participant::create(options));
  auto impl = std::make_unique<Impl>(std::move(participant));
  const dds_entity_t pp = impl->participant.get();
  const std::string name = dds_topic_name(options, options.preview_topic);
  MVPD_ASSIGN_OR_RETURN(
      impl->topic,
      detail::checked(dds_create_topic(pp, &mvpd_msgs_msg_dds__CameraPreview__desc, name.c_str(),
                                       nullptr, nullptr),
                      "cannot create DDS topic '" + name + "'", detail::DdsInput::kUserConfig));
  detail::DdsQos qos;
  detail::fill_qos(qos.get(), options, detail::TopicKind::kPreview, /*for_writer=*/true);
  MVPD_ASSIGN_OR_RETURN(
      impl->writer, detail::checked(dds_create_writer(pp, impl->topic.get(), qos.get(), nullptr),
                                    "cannot create DDS writer for '" + name + "'",
                                    detail::DdsInput::kUserConfig));
  return std::unique_ptr<PreviewPublisher>(new PreviewPublisher(std::move(impl)));
}

PreviewPublisher::PreviewPublisher(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
PreviewPublisher::~PreviewPublisher() = default;

Status PreviewPublisher::publish(const CameraPreview& preview) {
  if (preview.camera.empty())
    return make_error(ErrorCode::kInvalidInput, "camera preview without a camera name");
  if (preview.jpeg.size() > kMaxPreviewBytes)
    return make_error(ErrorCode::kInvalidInput,
                      "camera preview '" + preview.camera + "' of " +
                          std::to_string(preview.jpeg.size()) + " bytes exceeds the " +
                          std::to_string(kMaxPreviewBytes) + " byte bound");
  std::lock_guard<std::mutex> lock(impl_->mutex);
  mvpd_msgs_msg_dds__CameraPreview_ wire{};
  detail::to_wire(preview, wire);
  const dds_return_t rc = dds_write(impl_->writer.get(), &wire);
  if (rc != DDS_RETCODE_OK) return detail::classify_dds(rc, "cannot publish camera preview");
  ++impl_->published;
  return {};
}

int PreviewPublisher::matched_subscribers() const {
  dds_publication_matched_status_t st{};
  if (dds_get_publication_matched_status(impl_->writer.get(), &st) < 0) return 0;
  return static_cast<int>(st.current_count);
}

std::uint64_t PreviewPublisher::published() const {
  return impl_->published.load();
}

}  // namespace mvpd::transport
