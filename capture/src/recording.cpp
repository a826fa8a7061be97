#include "mvpd/capture/recording.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include <spdlog/spdlog.h>
#include <zlib.h>

#include <limits>
#include <type_traits>
#include "mvpd/base/atomic_file.hpp"

#include "mvpd/base/input_file.hpp"
#include "mvpd/base/json/reader.hpp"
#include "mvpd/capture/jpeg.hpp"

namespace mvpd::capture {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// The files of a recording and the most bytes the reader accepts of each.
// recording.json: ~2 KiB.
constexpr InputLimits kRecordingManifestInput{"recording manifest", std::uint64_t{16} << 20};
// index.jsonl of a day at 25 Hz (2.2 M lines): ~1 GiB.
constexpr InputLimits kRecordingIndexInput{"recording index", std::uint64_t{2} << 30};
// One camera's frames back to back (only opened, read with pread).
constexpr InputLimits kRecordingDataInput{"recording data file", std::uint64_t{16} << 40};

}  // namespace

namespace {

constexpr int kFormatVersion = 1;

// nlohmann's get<integer>() converts a floating-point value with a plain cast, which is undefined
// behaviour when the value does not fit (a fuzzed index had "ts": 7.8e39). Every integer field of
// the manifest and the index goes through this instead: an integer in T's range, or a
// json::exception-derived error the readers already turn into one located sentence.
struct FieldError : json::exception {
  explicit FieldError(const std::string& what) : json::exception(0, what.c_str()) {}
};

// One sentence for a json::exception: nlohmann's "[json.exception.type_error.304] cannot use at()
// with array" becomes "an entry has the wrong shape (cannot use at() with array)"; a FieldError
// (our own) is already a sentence.
std::string json_problem(const json::exception& e) {
  if (e.id == 0) return e.what();
  std::string text = e.what();
  if (text.rfind("[json.exception.", 0) == 0) {
    const std::size_t close = text.find("] ");
    if (close != std::string::npos) text.erase(0, close + 2);
  }
  if (e.id >= 300 && e.id < 400) return "an entry has the wrong shape (" + text + ")";
  if (e.id >= 400 && e.id < 500) return "an entry is missing or out of range (" + text + ")";
  return text;
}

template <typename T>
T integer(const json& v, const char* field) {
  static_assert(std::is_integral<T>::value, "integer fields only");
  if (v.is_number_unsigned()) {
    const std::uint64_t u = v.get<std::uint64_t>();
    if (u <= static_cast<std::uint64_t>(std::numeric_limits<T>::max())) return static_cast<T>(u);
  } else if (v.is_number_integer()) {
    const std::int64_t i = v.get<std::int64_t>();
    const bool fits = std::is_unsigned<T>::value
                          ? i >= 0 && static_cast<std::uint64_t>(i) <=
                                          static_cast<std::uint64_t>(std::numeric_limits<T>::max())
                          : i >= static_cast<std::int64_t>(std::numeric_limits<T>::min()) &&
                                i <= static_cast<std::int64_t>(std::numeric_limits<T>::max());
    if (fits) return static_cast<T>(i);
  } else {
    throw FieldError(std::string(field) + " is not an integer");
  }
  throw FieldError(std::string(field) + " is out of range");
}

Error io_error(const std::string& path, const std::string& what, int err) {
  return make_error(ErrorCode::kIo, path + ": " + what + ": " + std::strerror(err));
}

Status write_all(int fd, const void* data, std::size_t size, const std::string& path) {
  const auto* p = static_cast<const std::uint8_t*>(data);
  while (size > 0) {
    const ssize_t n = ::write(fd, p, size);
    if (n < 0) {
      if (errno == EINTR) continue;
      return io_error(path, "write failed", errno);
    }
    p += n;
    size -= static_cast<std::size_t>(n);
  }
  return {};
}

std::uint32_t crc32_of(const std::uint8_t* data, std::size_t size) {
  uLong crc = ::crc32(0L, Z_NULL, 0);
  while (size > 0) {  // zlib's length is a uInt
    const uInt chunk = static_cast<uInt>(std::min<std::size_t>(size, 1u << 30));
    crc = ::crc32(crc, data, chunk);
    data += chunk;
    size -= chunk;
  }
  return static_cast<std::uint32_t>(crc);
}

const char* extension(Codec codec) {
  return codec == Codec::kPng ? ".png.bin" : ".mjpeg";
}

}  // namespace

const char* to_string(Codec codec) {
  return codec == Codec::kPng ? "png" : "mjpeg";
}

Result<Codec> parse_codec(const std::string& name) {
  if (name == "png" || name == "lossless") return Codec::kPng;
  if (name == "mjpeg" || name == "jpeg") return Codec::kMjpeg;
  return make_error(ErrorCode::kInvalidInput,
                    "unknown codec '" + name + "' (use png for lossless or mjpeg)");
}

// ---------------------------------------------------------------------------------------------
// Recorder

Result<std::unique_ptr<Recorder>> Recorder::create(const std::string& dir,
                                                   const std::string& rig_name,
                                                   const std::string& rig_yaml,
                                                   const std::vector<std::string>& names,
                                                   const std::vector<FrameGeometry>& geometry,
                                                   const RecorderOptions& options) {
  std::error_code ec;
  if (fs::exists(dir, ec)) {
    if (!fs::is_directory(dir, ec)) {
      return make_error(ErrorCode::kInvalidInput, dir + ": exists and is not a directory");
    }
    if (!fs::is_empty(dir, ec)) {
      return make_error(ErrorCode::kInvalidInput,
                        dir + ": directory is not empty (refusing to overwrite a recording)");
    }
  } else if (!fs::create_directories(dir, ec)) {
    return make_error(ErrorCode::kIo, dir + ": cannot create directory: " + ec.message());
  }
  std::unique_ptr<Recorder> r(new Recorder());
  r->dir_ = dir;
  r->options_ = options;
  json manifest;
  manifest["format"] = "mvpd-recording";
  manifest["version"] = kFormatVersion;
  manifest["rig"] = rig_name;
  manifest["codec"] = to_string(options.codec);
  manifest["index"] = "index.jsonl";
  manifest["rig_yaml"] = "rig.yaml";
  json cams = json::array();
  for (std::size_t i = 0; i < names.size(); ++i) {
    RecordedCamera c;
    c.name = names[i];
    c.width = geometry[i].width;
    c.height = geometry[i].height;
    c.format = geometry[i].format;
    c.codec = options.codec;
    c.file = names[i] + extension(options.codec);
    cams.push_back({{"name", c.name},
                    {"width", c.width},
                    {"height", c.height},
                    {"pixel_format", to_string(c.format)},
                    {"codec", to_string(c.codec)},
                    {"file", c.file},
                    {"fps", geometry[i].fps}});
    const std::string path = dir + "/" + c.file;
    UniqueFd fd(::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_APPEND | O_CLOEXEC, 0644));
    if (!fd) return io_error(path, "cannot create", errno);
    r->fds_.push_back(std::move(fd));
    r->offsets_.push_back(0);
    r->cameras_.push_back(c);
  }
  manifest["cameras"] = cams;
  MVPD_TRY(write_file_atomically(dir + "/rig.yaml", rig_yaml));
  const std::string index_path = dir + "/index.jsonl";
  r->index_fd_ = UniqueFd(
      ::open(index_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_APPEND | O_CLOEXEC, 0644));
  if (!r->index_fd_) return io_error(index_path, "cannot create", errno);
  // The manifest last: a directory with a manifest is a recording.
  MVPD_TRY(write_file_atomically(dir + "/recording.json", manifest.dump(2) + "\n"));
  r->encoded_.resize(names.size());
  r->errors_.resize(names.size());
  r->last_sync_ns_ = monotonic_ns();
  const std::size_t cores = std::max(1u, std::thread::hardware_concurrency());
  const std::size_t workers = std::min(names.size(), cores) - 1;
  for (std::size_t i = 0; i < workers; ++i) {
    Recorder* self = r.get();
    r->workers_.emplace_back([self] { self->worker(); });
  }
  return r;
}

Recorder::~Recorder() {
  {
    std::lock_guard<std::mutex> lock(work_mutex_);
    quit_ = true;
  }
  work_cv_.notify_all();
  for (auto& t : workers_) t.join();
  Status s = finish();
  if (!s.ok()) spdlog::error("{}", s.error().message);
}

void Recorder::worker() {
  std::unique_lock<std::mutex> lock(work_mutex_);
  std::uint64_t seen = 0;
  for (;;) {
    work_cv_.wait(lock, [&] { return quit_ || generation_ != seen; });
    if (quit_) return;
    seen = generation_;
    while (current_ != nullptr && next_camera_ < cameras_.size()) {
      const std::size_t c = next_camera_++;
      const FrameSet* set = current_;
      lock.unlock();
      Status st = encode(*set, c);
      lock.lock();
      if (!st.ok()) errors_[c] = st.error().message;
      if (--pending_ == 0) done_cv_.notify_all();
    }
  }
}

Status Recorder::encode(const FrameSet& set, std::size_t c) {
  const Frame& f = set.frames[c];
  const RecordedCamera& cam = cameras_[c];
  if (f.empty())
    return make_error(ErrorCode::kInternal,
                      "camera '" + cam.name +
                          "' is absent from this frame set (sync.incomplete: partial); a "
                          "recording needs every view (sync.incomplete: drop)");
  if (f.width != cam.width || f.height != cam.height || f.format != cam.format) {
    return make_error(ErrorCode::kInternal,
                      "camera '" + cam.name + "': frame does not match the recording's " +
                          std::to_string(cam.width) + "x" + std::to_string(cam.height) + " " +
                          to_string(cam.format));
  }
  auto& out = encoded_[c];
  if (cam.codec == Codec::kPng) {
    const cv::Mat m(f.height, f.width, f.format == PixelFormat::kGray8 ? CV_8UC1 : CV_8UC3,
                    const_cast<std::uint8_t*>(f.data()), static_cast<std::size_t>(f.stride));
    try {
      if (!cv::imencode(".png", m, out, {cv::IMWRITE_PNG_COMPRESSION, options_.png_compression})) {
        return make_error(ErrorCode::kInternal, "camera '" + cam.name + "': PNG encoding failed");
      }
    } catch (const cv::Exception& e) {
      return make_error(ErrorCode::kInternal, std::string("PNG encoding failed: ") + e.what());
    }
    return {};
  }
  return encode_jpeg(f.data(), f.width, f.height, f.stride, f.format, options_.jpeg_quality, out);
}

Status Recorder::write(const FrameSet& set, const std::vector<PersonPose>* ground_truth) {
  const std::size_t n = cameras_.size();
  if (set.frames.size() != n) {
    return make_error(ErrorCode::kInternal, "frame set has " + std::to_string(set.frames.size()) +
                                                " frames, the recording " + std::to_string(n));
  }
  {
    std::unique_lock<std::mutex> lock(work_mutex_);
    current_ = &set;
    next_camera_ = 0;
    pending_ = n;
    for (auto& e : errors_) e.clear();
    ++generation_;
    work_cv_.notify_all();
    while (next_camera_ < n) {  // the calling thread encodes too
      const std::size_t c = next_camera_++;
      lock.unlock();
      Status st = encode(set, c);
      lock.lock();
      if (!st.ok()) errors_[c] = st.error().message;
      --pending_;
    }
    done_cv_.wait(lock, [&] { return pending_ == 0; });
    current_ = nullptr;
    for (const auto& e : errors_) {
      if (!e.empty()) return make_error(ErrorCode::kInternal, e);
    }
  }
  json frames = json::array();
  for (std::size_t c = 0; c < n; ++c) {
    const Frame& f = set.frames[c];
    const auto& bytes = encoded_[c];
    MVPD_TRY(write_all(fds_[c].get(), bytes.data(), bytes.size(), dir_ + "/" + cameras_[c].file));
    frames.push_back({f.seq, f.device_ts_ns, f.host_ts_ns, offsets_[c], bytes.size(),
                      crc32_of(bytes.data(), bytes.size())});
    offsets_[c] += bytes.size();
    bytes_ += bytes.size();
  }
  json line = {{"set", sets_},
               {"src", set.index},
               {"ts", set.timestamp_ns},
               {"skew", set.skew_ns},
               {"frames", frames}};
  if (ground_truth != nullptr) {
    json gt = json::array();
    for (const auto& p : *ground_truth) {
      json joints = json::array();
      for (const auto& j : p.joints) joints.push_back({j[0], j[1], j[2]});
      gt.push_back({{"id", p.id}, {"joints", joints}});
    }
    line["gt"] = gt;
  }
  line_ = line.dump();
  line_ += '\n';
  // One write() per line: after a kill the index ends with a whole line or a partial one, never
  // a line whose frames were not written yet.
  MVPD_TRY(write_all(index_fd_.get(), line_.data(), line_.size(), dir_ + "/index.jsonl"));
  ++sets_;
  const std::int64_t now = monotonic_ns();
  if (now - last_sync_ns_ > static_cast<std::int64_t>(options_.sync_interval_s * 1e9)) {
    for (auto& fd : fds_) ::fdatasync(fd.get());  // data before the index that refers to it
    ::fdatasync(index_fd_.get());
    last_sync_ns_ = now;
  }
  return {};
}

Status Recorder::finish() {
  if (finished_) return {};
  finished_ = true;
  for (std::size_t c = 0; c < fds_.size(); ++c) {
    if (::fdatasync(fds_[c].get()) != 0)
      return io_error(dir_ + "/" + cameras_[c].file, "fdatasync", errno);
  }
  if (index_fd_ && ::fdatasync(index_fd_.get()) != 0) {
    return io_error(dir_ + "/index.jsonl", "fdatasync", errno);
  }
  fds_.clear();
  index_fd_.reset();
  return {};
}

// ---------------------------------------------------------------------------------------------
// Recording (reader)

int Recording::camera_index(const std::string& name) const {
  for (std::size_t i = 0; i < cameras_.size(); ++i) {
    if (cameras_[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

Result<Recording> Recording::open(const std::string& dir_in) {
  Recording rec;
  std::string dir = dir_in;
  while (dir.size() > 1 && dir.back() == '/') dir.pop_back();
  rec.dir_ = dir;
  const std::string manifest_path = dir + "/recording.json";
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    return make_error(ErrorCode::kNotFound, dir + ": no such recording directory");
  }
  Result<std::string> manifest_text = read_input_file(manifest_path, kRecordingManifestInput);
  if (!manifest_text.ok()) {
    if (manifest_text.error().code == ErrorCode::kNotFound) {
      return make_error(ErrorCode::kNotFound,
                        manifest_path + ": missing (not a recording made by mvpctl record)");
    }
    return manifest_text.error();
  }
  ParsedJson parsed = parse_json(*manifest_text);
  if (parsed.error) {
    return make_error(ErrorCode::kInvalidInput,
                      manifest_path + ": not valid JSON: " + parsed.error->what);
  }
  json manifest = std::move(parsed.value);
  try {
    if (manifest.value("format", "") != "mvpd-recording") {
      return make_error(ErrorCode::kInvalidInput,
                        manifest_path + ": not an mvpd recording manifest");
    }
    if (integer<int>(manifest.value("version", json(0)), "version") != kFormatVersion) {
      return make_error(ErrorCode::kInvalidInput, manifest_path +
                                                      ": unsupported recording version " +
                                                      manifest.value("version", json(0)).dump());
    }
    rec.rig_name_ = manifest.value("rig", "");
    const auto& cams = manifest.at("cameras");
    if (!cams.is_array() || cams.empty()) {
      return make_error(ErrorCode::kInvalidInput,
                        manifest_path + ": 'cameras' must be a non-empty list");
    }
    for (std::size_t i = 0; i < cams.size(); ++i) {
      const auto& c = cams[i];
      RecordedCamera rc;
      rc.name = c.at("name").get<std::string>();
      rc.width = integer<int>(c.at("width"), "width");
      rc.height = integer<int>(c.at("height"), "height");
      auto fmt = parse_pixel_format(c.at("pixel_format").get<std::string>());
      auto codec = parse_codec(c.at("codec").get<std::string>());
      rc.file = c.at("file").get<std::string>();
      const std::string where = manifest_path + ": camera " + std::to_string(i) + ": ";
      if (!fmt.ok()) return make_error(ErrorCode::kInvalidInput, where + fmt.error().message);
      if (!codec.ok()) return make_error(ErrorCode::kInvalidInput, where + codec.error().message);
      rc.format = *fmt;
      rc.codec = *codec;
      if ((rc.format != PixelFormat::kBgr8 && rc.format != PixelFormat::kGray8) || rc.width <= 0 ||
          rc.height <= 0 || rc.width > 16384 || rc.height > 16384 ||
          rc.file.find('/') != std::string::npos) {
        return make_error(ErrorCode::kInvalidInput,
                          where + "invalid size, pixel format or file name");
      }
      for (std::size_t k = 0; k < rec.cameras_.size(); ++k) {
        if (rec.cameras_[k].name == rc.name || rec.cameras_[k].file == rc.file) {
          const bool same_name = rec.cameras_[k].name == rc.name;
          return make_error(ErrorCode::kInvalidInput,
                            where + (same_name ? "name '" + rc.name : "file '" + rc.file) +
                                "' is camera " + std::to_string(k) + "'s already");
        }
      }
      rec.cameras_.push_back(rc);
    }
  } catch (const json::exception& e) {
    return make_error(ErrorCode::kInvalidInput, manifest_path + ": " + json_problem(e));
  }

  const std::size_t n = rec.cameras_.size();
  std::vector<std::uint64_t> data_size(n);
  for (std::size_t c = 0; c < n; ++c) {
    const std::string path = dir + "/" + rec.cameras_[c].file;
    Result<InputFile> data = open_input_file(path, kRecordingDataInput);
    if (!data.ok()) {
      // The manifest names the file: a missing or unusable one is a corrupt recording (exit 2).
      return make_error(ErrorCode::kInvalidInput, data.error().message + " (camera '" +
                                                      rec.cameras_[c].name +
                                                      "' data file named in " + manifest_path +
                                                      "; the recording is damaged)");
    }
    data_size[c] = data->size;
    rec.fds_.push_back(std::move(data->fd));
  }

  const std::string index_path = dir + "/index.jsonl";
  Result<std::string> index_text = read_input_file(index_path, kRecordingIndexInput);
  if (!index_text.ok()) return index_text.error();
  const std::string& text = *index_text;
  bool all_crc = true;
  std::vector<std::uint64_t> expect_offset(n, 0);
  std::size_t pos = 0;
  int line_no = 0;
  while (pos < text.size()) {
    const std::size_t end = text.find('\n', pos);
    ++line_no;
    const std::string where = index_path + ":" + std::to_string(line_no) + ": ";
    if (end == std::string::npos) {
      rec.truncation_ = where + "partial last line ignored (recording was interrupted)";
      break;
    }
    const std::string line = text.substr(pos, end - pos);
    const bool last_line = end + 1 >= text.size();
    pos = end + 1;
    json j;
    try {
      j = json::parse(line);
    } catch (const json::exception&) {
      if (last_line) {
        rec.truncation_ = where + "damaged last line ignored";
        break;
      }
      return make_error(ErrorCode::kInvalidInput, where + "not a valid index line (corrupt index)");
    }
    if (!j.is_object()) {
      return make_error(ErrorCode::kInvalidInput, where + "index line is " +
                                                      std::string(j.type_name()) +
                                                      ", not an object (corrupt index)");
    }
    RecordedSet s;
    bool past_end = false;
    try {
      if (integer<std::uint64_t>(j.at("set"), "set") != rec.sets_.size()) {
        return make_error(ErrorCode::kInvalidInput,
                          where + "set number " +
                              std::to_string(integer<std::uint64_t>(j.at("set"), "set")) +
                              " out of order (expected " + std::to_string(rec.sets_.size()) + ")");
      }
      s.source_index = integer<std::uint64_t>(j.at("src"), "src");
      s.timestamp_ns = integer<std::int64_t>(j.at("ts"), "ts");
      s.skew_ns = integer<std::int64_t>(j.at("skew"), "skew");
      const auto& frames = j.at("frames");
      if (!frames.is_array() || frames.size() != n) {
        return make_error(ErrorCode::kInvalidInput,
                          where + "expected " + std::to_string(n) + " frames (one per camera)");
      }
      for (std::size_t c = 0; c < n; ++c) {
        const auto& f = frames[c];
        RecordedFrame rf;
        rf.seq = integer<std::uint64_t>(f.at(0), "frame seq");
        rf.device_ts_ns = integer<std::int64_t>(f.at(1), "frame device timestamp");
        rf.host_ts_ns = integer<std::int64_t>(f.at(2), "frame host timestamp");
        rf.offset = integer<std::uint64_t>(f.at(3), "frame offset");
        rf.size = integer<std::uint32_t>(f.at(4), "frame size");
        if (f.size() > 5) {
          rf.has_crc = true;
          rf.crc32 = integer<std::uint32_t>(f.at(5), "frame crc32");
        }
        all_crc = all_crc && rf.has_crc;
        if (rf.offset != expect_offset[c]) {
          return make_error(ErrorCode::kInvalidInput,
                            where + "camera '" + rec.cameras_[c].name + "' frame of set " +
                                std::to_string(rec.sets_.size()) + " at offset " +
                                std::to_string(rf.offset) + ", expected " +
                                std::to_string(expect_offset[c]) + " (corrupt index)");
        }
        expect_offset[c] += rf.size;
        if (rf.offset + rf.size > data_size[c]) past_end = true;
        s.frames.push_back(rf);
      }
      if (j.contains("gt")) {
        for (const auto& p : j.at("gt")) {
          PersonPose pose;
          pose.id = integer<int>(p.at("id"), "ground truth id");
          const auto& joints = p.at("joints");
          if (joints.size() != kNumJoints) {
            return make_error(ErrorCode::kInvalidInput, where + "ground truth needs 15 joints");
          }
          for (int k = 0; k < kNumJoints; ++k) {
            for (int a = 0; a < 3; ++a) pose.joints[k][a] = joints.at(k).at(a).get<double>();
          }
          s.ground_truth.push_back(pose);
        }
      }
    } catch (const json::exception& e) {
      return make_error(ErrorCode::kInvalidInput, where + json_problem(e) + " (corrupt index)");
    }
    if (past_end) {
      // Frame bytes missing: the data file was cut (power loss). Everything from here is gone.
      rec.truncation_ = where + "set " + std::to_string(rec.sets_.size()) +
                        " points past the end of a camera file; recording truncated there";
      break;
    }
    rec.sets_.push_back(std::move(s));
  }
  rec.has_checksums_ = all_crc && !rec.sets_.empty();
  return rec;
}

Status check_png_header(const std::uint8_t* data, std::size_t size, int width, int height) {
  // Signature (8), then the IHDR chunk first: length 13 (4, big-endian), "IHDR", width, height.
  static const std::uint8_t kPngSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  if (size < 8 || std::memcmp(data, kPngSignature, 8) != 0)
    return make_error(ErrorCode::kInvalidInput, "not a PNG image (corrupt data)");
  auto be32 = [&](std::size_t at) {
    return (std::uint32_t{data[at]} << 24) | (std::uint32_t{data[at + 1]} << 16) |
           (std::uint32_t{data[at + 2]} << 8) | std::uint32_t{data[at + 3]};
  };
  if (size < 8 + 8 + 13 || be32(8) != 13 || std::memcmp(data + 12, "IHDR", 4) != 0)
    return make_error(ErrorCode::kInvalidInput, "corrupt PNG image (no IHDR header)");
  const std::uint32_t w = be32(16), h = be32(20);
  if (w != static_cast<std::uint32_t>(width) || h != static_cast<std::uint32_t>(height)) {
    return make_error(ErrorCode::kInvalidInput,
                      "corrupt PNG image: its header declares " + std::to_string(w) + "x" +
                          std::to_string(h) + " pixels, the camera is " + std::to_string(width) +
                          "x" + std::to_string(height) + " (not decoded)");
  }
  return {};
}

Status Recording::read_frame(int camera, std::size_t set, std::uint8_t* out,
                             std::size_t out_bytes) {
  if (camera < 0 || camera >= static_cast<int>(cameras_.size()) || set >= sets_.size()) {
    return make_error(ErrorCode::kInternal, "read_frame: no such camera or set");
  }
  const RecordedCamera& cam = cameras_[static_cast<std::size_t>(camera)];
  const RecordedFrame& rf = sets_[set].frames[static_cast<std::size_t>(camera)];
  const std::string where = dir_ + "/" + cam.file + ": frame " + std::to_string(set) + " (set " +
                            std::to_string(set) + ", camera '" + cam.name + "'): ";
  const int bpp = bytes_per_pixel(cam.format);
  const std::size_t need = static_cast<std::size_t>(cam.width) * cam.height * bpp;
  if (out_bytes < need) return make_error(ErrorCode::kInternal, where + "output buffer too small");
  scratch_.resize(rf.size);
  std::size_t got = 0;
  while (got < rf.size) {
    const ssize_t r = ::pread(fds_[static_cast<std::size_t>(camera)].get(), scratch_.data() + got,
                              rf.size - got, static_cast<off_t>(rf.offset + got));
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) return io_error(where, "read failed", errno);
    if (r == 0)
      return make_error(ErrorCode::kInvalidInput, where + "data file ends inside the frame");
    got += static_cast<std::size_t>(r);
  }
  if (rf.has_crc) {
    const std::uint32_t crc = crc32_of(scratch_.data(), scratch_.size());
    if (crc != rf.crc32) {
      char text[64];
      std::snprintf(text, sizeof text, "CRC-32 %08x, the index says %08x", crc, rf.crc32);
      return make_error(ErrorCode::kInvalidInput,
                        where + "checksum mismatch (" + text + "): the frame's bytes are corrupt");
    }
  }
  if (cam.codec == Codec::kMjpeg) {
    Status s = decode_jpeg(scratch_.data(), scratch_.size(), cam.width, cam.height, cam.format, out,
                           cam.width * bpp);
    if (!s.ok()) return make_error(ErrorCode::kInvalidInput, where + s.error().message);
    return {};
  }
  static const std::uint8_t kPngSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  if (scratch_.size() < 8 || std::memcmp(scratch_.data(), kPngSignature, 8) != 0) {
    return make_error(ErrorCode::kInvalidInput, where + "not a PNG image (corrupt data)");
  }
  // The size the header declares, checked before decoding: a few bytes can declare 20000x20000
  // pixels (a decompression bomb), and OpenCV would allocate and inflate them before saying no.
  if (auto s = check_png_header(scratch_.data(), scratch_.size(), cam.width, cam.height); !s.ok()) {
    return make_error(ErrorCode::kInvalidInput, where + s.error().message);
  }
  cv::Mat img;
  try {
    img = cv::imdecode(cv::Mat(1, static_cast<int>(scratch_.size()), CV_8UC1, scratch_.data()),
                       cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    return make_error(ErrorCode::kInvalidInput, where + "PNG decoding failed: " + e.what());
  }
  const int want_type = cam.format == PixelFormat::kGray8 ? CV_8UC1 : CV_8UC3;
  if (img.empty() || img.cols != cam.width || img.rows != cam.height || img.type() != want_type) {
    return make_error(ErrorCode::kInvalidInput, where + "corrupt PNG image");
  }
  cv::Mat dst(cam.height, cam.width, want_type, out);
  img.copyTo(dst);
  return {};
}

}  // namespace mvpd::capture
