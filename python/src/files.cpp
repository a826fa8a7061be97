// mvpd._files: recordings (capture::Recording) and frames files (evaluation::load_eval_input)
// for Python, as numpy arrays. The C++ readers do all checking, so a Python user gets the same
// located sentence `mvpctl replay-info` / `mvpctl eval` print, as an mvpd.Error subclass.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <limits>
#include <mutex>
#include <optional>
#include <string>

#include "common.hpp"
#include "mvpd/capture/recording.hpp"
#include "mvpd/evaluation/input.hpp"

namespace mvpd::python {
namespace {

namespace cap = mvpd::capture;
namespace ev = mvpd::evaluation;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

py::object simple_namespace() {
  return py::module_::import("types").attr("SimpleNamespace");
}

// ---- recordings ------------------------------------------------------------------------------

struct PyCameraFrame {
  std::string camera;
  std::uint64_t seq = 0;
  std::int64_t device_ts_ns = 0, host_ts_ns = 0;
  py::object image;
};

struct PyFrameSet {
  std::size_t index = 0;
  std::uint64_t source_index = 0;
  std::int64_t stamp_ns = 0, skew_ns = 0;
  std::vector<PyCameraFrame> frames;
  py::object ground_truth_ids, ground_truth_mm;
};

class PyRecording {
 public:
  explicit PyRecording(const std::string& dir) {
    std::optional<Result<cap::Recording>> opened;
    {
      py::gil_scoped_release nogil;  // parses and checks the whole index
      opened.emplace(cap::Recording::open(dir));
    }
    rec_ = value_or_raise(std::move(*opened));
  }

  std::size_t size() const { return rec_.sets().size(); }

  // Decodes set `i` (negative: from the end), with the GIL released while decoding.
  PyFrameSet get(std::ptrdiff_t i) {
    const auto n = static_cast<std::ptrdiff_t>(size());
    if (i < 0) i += n;
    if (i < 0 || i >= n) throw py::index_error("recording set index out of range");
    const std::size_t s = static_cast<std::size_t>(i);
    const cap::RecordedSet& set = rec_.sets()[s];
    PyFrameSet out;
    out.index = s;
    out.source_index = set.source_index;
    out.stamp_ns = set.timestamp_ns;
    out.skew_ns = set.skew_ns;
    const auto& cams = rec_.cameras();
    for (std::size_t c = 0; c < cams.size(); ++c) {
      const cap::RecordedCamera& cam = cams[c];
      const cap::RecordedFrame& rf = set.frames[c];
      const bool gray = cam.format == cap::PixelFormat::kGray8;
      py::array_t<std::uint8_t> image = gray
                                            ? py::array_t<std::uint8_t>({cam.height, cam.width})
                                            : py::array_t<std::uint8_t>({cam.height, cam.width, 3});
      std::uint8_t* data = image.mutable_data();
      const auto bytes = static_cast<std::size_t>(image.nbytes());
      Status status;
      {
        py::gil_scoped_release nogil;
        std::lock_guard<std::mutex> lock(mutex_);  // read_frame: one thread at a time
        status = rec_.read_frame(static_cast<int>(c), s, data, bytes);
      }
      ok_or_raise(status);
      out.frames.push_back({cam.name, rf.seq, rf.device_ts_ns, rf.host_ts_ns, std::move(image)});
    }
    const auto persons = static_cast<py::ssize_t>(set.ground_truth.size());
    py::array_t<std::int64_t> ids({persons});
    py::array_t<double> joints({persons, py::ssize_t{cap::kNumJoints}, py::ssize_t{3}});
    auto id = ids.mutable_unchecked<1>();
    auto jt = joints.mutable_unchecked<3>();
    for (py::ssize_t p = 0; p < persons; ++p) {
      const cap::PersonPose& pose = set.ground_truth[static_cast<std::size_t>(p)];
      id(p) = pose.id;
      for (py::ssize_t j = 0; j < cap::kNumJoints; ++j)
        for (py::ssize_t k = 0; k < 3; ++k) jt(p, j, k) = pose.joints[j][k];
    }
    out.ground_truth_ids = std::move(ids);
    out.ground_truth_mm = std::move(joints);
    return out;
  }

  py::list cameras() const {
    py::list out;
    for (const cap::RecordedCamera& c : rec_.cameras()) {
      py::dict d;
      d["name"] = c.name;
      d["width"] = c.width;
      d["height"] = c.height;
      d["pixel_format"] = cap::to_string(c.format);
      d["codec"] = cap::to_string(c.codec);
      d["file"] = c.file;
      out.append(d);
    }
    return out;
  }

  const cap::Recording& recording() const { return rec_; }

 private:
  cap::Recording rec_;
  std::mutex mutex_;
};

// Iteration over a recording: holds it (a Python reference) and the next set's number.
struct RecordingIterator {
  py::object recording;
  std::size_t next = 0;
};

// ---- frames files ------------------------------------------------------------------------------

// A frame's ground truth as arrays (G persons, J joints); absent Shelf/Campus actors are NaN rows.
py::object gt_arrays(const std::vector<ev::GtPerson>& gt, std::size_t joints) {
  const auto g = static_cast<py::ssize_t>(gt.size());
  const auto j = static_cast<py::ssize_t>(joints);
  py::array_t<double> xyz({g, j, py::ssize_t{3}});
  py::array_t<bool> visible({g, j});
  py::array_t<bool> present({g});
  py::array_t<std::int64_t> ids({g}), actors({g});
  auto x = xyz.mutable_unchecked<3>();
  auto v = visible.mutable_unchecked<2>();
  auto pr = present.mutable_unchecked<1>();
  auto id = ids.mutable_unchecked<1>();
  auto ac = actors.mutable_unchecked<1>();
  for (py::ssize_t p = 0; p < g; ++p) {
    const ev::GtPerson& person = gt[static_cast<std::size_t>(p)];
    pr(p) = person.present();
    id(p) = person.id;
    ac(p) = person.actor;
    for (py::ssize_t k = 0; k < j; ++k) {
      const auto kk = static_cast<std::size_t>(k);
      for (py::ssize_t c = 0; c < 3; ++c)
        x(p, k, c) = person.present() ? person.joints_mm[kk][c] : kNaN;
      v(p, k) = person.present() && (person.visible.empty() || person.visible[kk] != 0);
    }
  }
  py::object ns = simple_namespace()();
  ns.attr("joints_mm") = xyz;
  ns.attr("visible") = visible;
  ns.attr("present") = present;
  ns.attr("ids") = ids;
  ns.attr("actors") = actors;
  return ns;
}

// A frame's predicted rows as arrays. joint_scores (P x J) and appearance (P x K) are None when
// no row has them; a row without them is NaN there.
py::object pred_arrays(const std::vector<ev::PredRow>& pred, std::size_t joints) {
  const auto p = static_cast<py::ssize_t>(pred.size());
  const auto j = static_cast<py::ssize_t>(joints);
  py::array_t<double> xyz({p, j, py::ssize_t{3}});
  py::array_t<double> scores({p}), valid({p});
  py::array_t<std::int64_t> ids({p});
  auto x = xyz.mutable_unchecked<3>();
  auto sc = scores.mutable_unchecked<1>();
  auto va = valid.mutable_unchecked<1>();
  auto id = ids.mutable_unchecked<1>();
  std::size_t score_cols = 0, appearance_cols = 0;
  for (py::ssize_t r = 0; r < p; ++r) {
    const ev::PredRow& row = pred[static_cast<std::size_t>(r)];
    sc(r) = row.score;
    va(r) = row.valid;
    id(r) = row.id;
    for (py::ssize_t k = 0; k < j; ++k)
      for (py::ssize_t c = 0; c < 3; ++c)
        x(r, k, c) = row.joints_mm[static_cast<std::size_t>(k)][c];
    score_cols = std::max(score_cols, row.joint_scores.size());
    appearance_cols = std::max(appearance_cols, row.appearance.size());
  }
  auto table = [&](std::size_t cols, auto member) -> py::object {
    if (cols == 0) return py::none();
    py::array_t<double> a({p, static_cast<py::ssize_t>(cols)});
    auto m = a.mutable_unchecked<2>();
    for (py::ssize_t r = 0; r < p; ++r) {
      const std::vector<double>& values = pred[static_cast<std::size_t>(r)].*member;
      for (std::size_t c = 0; c < cols; ++c)
        m(r, static_cast<py::ssize_t>(c)) = c < values.size() ? values[c] : kNaN;
    }
    return std::move(a);
  };
  py::object ns = simple_namespace()();
  ns.attr("joints_mm") = xyz;
  ns.attr("scores") = scores;
  ns.attr("valid") = valid;
  ns.attr("ids") = ids;
  ns.attr("joint_scores") = table(score_cols, &ev::PredRow::joint_scores);
  ns.attr("appearance") = table(appearance_cols, &ev::PredRow::appearance);
  return ns;
}

py::object read_frames(const std::string& path, std::optional<std::string> format) {
  ev::InputOptions options;
  if (format) options.style = value_or_raise(ev::parse_style(*format));
  std::optional<Result<ev::EvalInput>> loaded;
  {
    py::gil_scoped_release nogil;
    loaded.emplace(ev::load_eval_input(path, options));
  }
  ev::EvalInput input = value_or_raise(std::move(*loaded));
  py::list frames;
  for (const ev::Frame& f : input.frames) {
    py::object frame = simple_namespace()();
    frame.attr("frame") = f.frame;
    frame.attr("stamp_ns") = f.stamp_ns >= 0 ? py::object(py::int_(f.stamp_ns)) : py::none();
    frame.attr("gt") = gt_arrays(f.gt, input.num_joints);
    frame.attr("pred") = pred_arrays(f.pred, input.num_joints);
    frames.append(frame);
  }
  py::object out = simple_namespace()();
  out.attr("path") = path;
  out.attr("format") = ev::style_name(input.style);
  out.attr("num_joints") = input.num_joints;
  out.attr("num_actors") = input.num_actors;
  out.attr("frames") = frames;
  return out;
}

}  // namespace
}  // namespace mvpd::python

PYBIND11_MODULE(_files, m) {
  using namespace mvpd::python;
  m.doc() = "mvpd recordings and frames files for Python; use the `mvpd` package.";
  // pybind11 initialises its numpy API table in a function-local static on first use; done from
  // two threads at once, one waits in the static's guard holding the GIL while the other needs
  // the GIL to import numpy: a deadlock. So it is done here, while the import runs alone.
  py::array_t<float> warm_up(0);

  py::class_<PyCameraFrame>(m, "CameraFrame", "One camera's decoded frame of a recorded set.")
      .def_readonly("camera", &PyCameraFrame::camera)
      .def_readonly("seq", &PyCameraFrame::seq)
      .def_readonly("device_ts_ns", &PyCameraFrame::device_ts_ns)
      .def_readonly("host_ts_ns", &PyCameraFrame::host_ts_ns)
      .def_readonly("image", &PyCameraFrame::image, "uint8 H x W x 3 (BGR) or H x W (gray)")
      .def("__repr__", [](const PyCameraFrame& f) {
        return "<mvpd.CameraFrame " + f.camera + " seq " + std::to_string(f.seq) + ">";
      });

  py::class_<PyFrameSet>(m, "FrameSet", "One recorded frame set: a frame per camera.")
      .def_readonly("index", &PyFrameSet::index)
      .def_readonly("source_index", &PyFrameSet::source_index)
      .def_readonly("stamp_ns", &PyFrameSet::stamp_ns)
      .def_readonly("skew_ns", &PyFrameSet::skew_ns)
      .def_readonly("frames", &PyFrameSet::frames)
      .def_readonly("ground_truth_ids", &PyFrameSet::ground_truth_ids)
      .def_readonly("ground_truth_mm", &PyFrameSet::ground_truth_mm,
                    "float64 P x 15 x 3, millimetres (synthetic rigs)")
      .def(
          "__getitem__",
          [](const PyFrameSet& s, const std::string& camera) -> const PyCameraFrame& {
            for (const PyCameraFrame& f : s.frames)
              if (f.camera == camera) return f;
            throw py::key_error("no camera '" + camera + "' in this frame set");
          },
          py::return_value_policy::reference_internal)
      .def("__len__", [](const PyFrameSet& s) { return s.frames.size(); })
      .def("__repr__", [](const PyFrameSet& s) {
        return "<mvpd.FrameSet " + std::to_string(s.index) + ", " +
               std::to_string(s.frames.size()) + " cameras>";
      });

  py::class_<PyRecording>(m, "Recording")
      .def(py::init<const std::string&>(), py::arg("directory"))
      .def_property_readonly("dir", [](const PyRecording& r) { return r.recording().dir(); })
      .def_property_readonly("rig", [](const PyRecording& r) { return r.recording().rig_name(); })
      .def_property_readonly("cameras", &PyRecording::cameras)
      .def_property_readonly("truncation_note",
                             [](const PyRecording& r) { return r.recording().truncation_note(); })
      .def_property_readonly("has_checksums",
                             [](const PyRecording& r) { return r.recording().has_checksums(); })
      .def("__len__", &PyRecording::size)
      .def("__getitem__", &PyRecording::get)
      .def("__iter__", [](py::object self) {
        return RecordingIterator{self, 0};
      });

  py::class_<RecordingIterator>(m, "RecordingIterator")
      .def("__iter__", [](py::object self) { return self; })
      .def("__next__", [](RecordingIterator& it) {
        PyRecording& rec = it.recording.cast<PyRecording&>();
        if (it.next >= rec.size()) throw py::stop_iteration();
        PyFrameSet set = rec.get(static_cast<std::ptrdiff_t>(it.next));
        ++it.next;
        return set;
      });

  m.def("read_frames", &read_frames, py::arg("path"), py::arg("format") = py::none());
}
