#include "mvpd/inference/image.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <filesystem>

#include "mvpd/base/input_file.hpp"

namespace mvpd::inference {

Result<cv::Mat> load_image(const std::string& path) {
  // base's input hygiene (regular file, size limit, never a FIFO), then decoding from memory.
  Result<std::string> bytes = read_input_file(path, kImageInput);
  if (!bytes.ok()) return make_error(bytes.error().code, "image " + bytes.error().message);
  cv::Mat img;
  try {
    const cv::Mat raw(1, static_cast<int>(bytes->size()), CV_8UC1, bytes->data());
    img = cv::imdecode(raw, cv::IMREAD_COLOR | cv::IMREAD_IGNORE_ORIENTATION);
  } catch (const cv::Exception& e) {
    return make_error(ErrorCode::kInvalidInput,
                      "image " + path + ": cannot decode (" + e.msg + ")");
  }
  if (img.empty())
    return make_error(ErrorCode::kInvalidInput,
                      "image " + path + ": not a readable image (unknown format or corrupt data)");
  return img;
}

cv::Mat crop_exact(const cv::Mat& bgr, const Affine2x3& affine, int net_width, int net_height,
                   bool to_rgb) {
  cv::Mat src;  // never convert in place: `bgr` belongs to the caller
  if (to_rgb)
    cv::cvtColor(bgr, src, cv::COLOR_BGR2RGB);
  else
    src = bgr;
  cv::Mat m(2, 3, CV_64F);
  for (int i = 0; i < 6; ++i) m.at<double>(i / 3, i % 3) = affine[i];
  cv::Mat out;
  cv::warpAffine(src, out, m, cv::Size(net_width, net_height), cv::INTER_LINEAR,
                 cv::BORDER_CONSTANT, cv::Scalar());
  return out;
}

void warp_crop(const cv::Mat& frame, const Affine2x3& affine, int net_width, int net_height,
               cv::Mat& out) {
  cv::Matx23d m(affine[0], affine[1], affine[2], affine[3], affine[4], affine[5]);
  out.create(net_height, net_width, frame.type());  // no-op when the buffer already fits
  cv::warpAffine(frame, out, m, out.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar());
}

}  // namespace mvpd::inference
