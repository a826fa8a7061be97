// mvpd._client: the pose stream for Python. A Subscriber owns a transport::PoseReader and one
// C++ thread that takes every frame, skeleton and status sample from DDS as it arrives, packs
// each frame into numpy-ready arrays (one memcpy per person) and queues it; Python threads take
// frames from that bounded queue with the GIL released while they wait. The C++ thread never
// touches Python, so it needs no GIL and cannot deadlock with the interpreter; the Python
// package (mvpd/__init__.py) adds the callback form on a Python thread of its own.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>

#include "common.hpp"
#include "mvpd/transport/options.hpp"
#include "mvpd/transport/subscriber.hpp"
#include "mvpd/transport/synthetic.hpp"
#include "mvpd/transport/types.hpp"

namespace mvpd::python {
namespace {

namespace tr = mvpd::transport;
static_assert(sizeof(tr::Joint) == 4 * sizeof(float), "a Joint is x, y, z, confidence");

// A received frame laid out as the Python Frame's arrays need it. The arrays point into it (no
// copy); a capsule owning it is their numpy base, so it lives as long as any of them.
struct Packed {
  std::string rig;
  std::uint64_t seq = 0;
  std::int64_t stamp_ns = 0, publish_ns = 0, receive_ns = 0;
  std::uint32_t skeleton_id = 0;
  std::size_t persons = 0, joints = 0;  // N, J
  std::vector<float> joint_data;        // N x J x 4
  std::vector<std::uint32_t> ids;
  std::vector<std::uint8_t> states;
  std::vector<float> ages, scores;
};

// Runs on the subscriber's C++ thread (no GIL). Persons with fewer joints than the most in the
// frame (the wire allows it, mvpd never sends it) are padded with NaN and confidence 0.
std::unique_ptr<Packed> pack(tr::ReceivedFrame&& received) {
  auto p = std::make_unique<Packed>();
  tr::PoseFrame& f = received.frame;
  p->rig = std::move(f.rig);
  p->seq = f.seq;
  p->stamp_ns = f.stamp_ns;
  p->publish_ns = f.publish_ns;
  p->receive_ns = received.receive_ns;
  p->skeleton_id = f.skeleton_id;
  const std::size_t n = f.persons.size();
  std::size_t j = 0;
  bool ragged = false;
  for (const tr::Person& person : f.persons) {
    if (j != 0 && person.joints.size() != j) ragged = true;
    j = std::max(j, person.joints.size());
  }
  p->persons = n;
  p->joints = j;
  if (ragged) {
    p->joint_data.assign(n * j * 4, std::numeric_limits<float>::quiet_NaN());
  } else {
    p->joint_data.resize(n * j * 4);
  }
  p->ids.resize(n);
  p->states.resize(n);
  p->ages.resize(n);
  p->scores.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const tr::Person& person = f.persons[i];
    float* dst = p->joint_data.data() + i * j * 4;
    std::memcpy(dst, person.joints.data(), person.joints.size() * sizeof(tr::Joint));
    for (std::size_t k = person.joints.size(); k < j; ++k) dst[k * 4 + 3] = 0.0f;
    p->ids[i] = person.id;
    p->states[i] = static_cast<std::uint8_t>(person.state);
    p->ages[i] = person.age_s;
    p->scores[i] = person.score;
  }
  return p;
}

// ---- Python-facing value types --------------------------------------------------------------

struct PySkeleton {
  std::string rig;
  std::uint32_t skeleton_id = 0;
  std::string name;
  std::vector<std::string> joint_names;
  std::vector<std::pair<int, int>> bones;
};

struct PyPerson {
  std::uint32_t id = 0;
  tr::TrackState state = tr::TrackState::kUntracked;
  float age_s = 0;
  float score = 0;
  py::object joints;  // J x 4 view into the frame's array
};

struct PyFrame {
  std::string rig;
  std::uint64_t seq = 0;
  std::int64_t stamp_ns = 0, publish_ns = 0, receive_ns = 0;
  std::uint32_t skeleton_id = 0;
  py::object joints, ids, states, age_s, scores;  // numpy arrays over one Packed
  py::object skeleton;                            // PySkeleton or None
  std::size_t persons = 0;

  py::list person_list() const {
    py::list out;
    auto id = ids.cast<py::array_t<std::uint32_t>>().unchecked<1>();
    auto st = states.cast<py::array_t<std::uint8_t>>().unchecked<1>();
    auto age = age_s.cast<py::array_t<float>>().unchecked<1>();
    auto sc = scores.cast<py::array_t<float>>().unchecked<1>();
    for (std::size_t i = 0; i < persons; ++i) {
      PyPerson p;
      p.id = id(i);
      p.state = static_cast<tr::TrackState>(st(i));
      p.age_s = age(i);
      p.score = sc(i);
      p.joints = joints[py::int_(i)];
      out.append(py::cast(std::move(p)));
    }
    return out;
  }
};

py::dict status_dict(const tr::PipelineStatus& s) {
  py::list cameras;
  for (const tr::CameraStatus& c : s.cameras) {
    py::dict cam;
    cam["name"] = c.name;
    cam["fps"] = c.fps;
    cam["frames"] = c.frames;
    cam["drops"] = c.drops;
    cam["state"] = c.state;
    cam["clock_offset_ms"] = c.clock_offset_ms;
    cam["source_host"] = c.source_host;
    cam["source_pid"] = c.source_pid;
    cameras.append(cam);
  }
  py::dict d;
  d["rig"] = s.rig;
  d["stamp_ns"] = s.stamp_ns;
  d["state"] = s.state;
  d["cameras"] = cameras;
  d["sync_drops"] = s.sync_drops;
  d["inference_fps"] = s.inference_fps;
  d["inference_p50_ms"] = s.inference_p50_ms;
  d["inference_p99_ms"] = s.inference_p99_ms;
  d["frames_published"] = s.frames_published;
  d["publish_drops"] = s.publish_drops;
  return d;
}

// GIL held. The Python Frame over `p` (which its arrays then own); `skeleton` (a Skeleton or
// None) is attached when its id is the frame's.
py::object make_frame(std::unique_ptr<Packed> p, py::object skeleton) {
  PyFrame f;
  if (!skeleton.is_none() && skeleton.cast<const PySkeleton&>().skeleton_id == p->skeleton_id) {
    f.skeleton = skeleton;
    // An empty frame still has the skeleton's joint count: (0, J, 4) reshapes like the rest.
    if (p->persons == 0) p->joints = skeleton.cast<const PySkeleton&>().joint_names.size();
  } else {
    f.skeleton = py::none();
  }
  f.rig = p->rig;
  f.seq = p->seq;
  f.stamp_ns = p->stamp_ns;
  f.publish_ns = p->publish_ns;
  f.receive_ns = p->receive_ns;
  f.skeleton_id = p->skeleton_id;
  f.persons = p->persons;
  const auto n = static_cast<py::ssize_t>(p->persons);
  const auto j = static_cast<py::ssize_t>(p->joints);
  Packed* raw = p.release();
  py::capsule owner(raw, [](void* v) { delete static_cast<Packed*>(v); });
  f.joints = py::array_t<float>({n, j, py::ssize_t{4}}, raw->joint_data.data(), owner);
  f.ids = py::array_t<std::uint32_t>({n}, raw->ids.data(), owner);
  f.states = py::array_t<std::uint8_t>({n}, raw->states.data(), owner);
  f.age_s = py::array_t<float>({n}, raw->ages.data(), owner);
  f.scores = py::array_t<float>({n}, raw->scores.data(), owner);
  return py::cast(std::move(f));
}

// ---- the subscriber -------------------------------------------------------------------------

class Subscriber;
// Open subscribers, for close_all() at interpreter exit. Touched only with the GIL held.
std::set<Subscriber*>& open_subscribers() {
  static auto* set = new std::set<Subscriber*>();  // never destroyed: used during finalization
  return *set;
}

inline constexpr std::size_t kMaxQueue = 100000;

class Subscriber {
 public:
  // GIL held. Creating the reader (DDS participant, discovery start) takes tens of ms: done
  // with the GIL released.
  Subscriber(const tr::Options& options, std::size_t queue_depth) : depth_(queue_depth) {
    if (depth_ < 1 || depth_ > kMaxQueue) {
      raise_error(make_error(
          ErrorCode::kInvalidInput,
          "queue must be 1.." + std::to_string(kMaxQueue) + ", not " + std::to_string(depth_)));
    }
    tr::ReaderTopics topics;
    topics.skeleton = true;
    topics.status = true;
    std::optional<Result<std::unique_ptr<tr::PoseReader>>> created;
    {
      py::gil_scoped_release nogil;  // safe here: never runs while the interpreter finalizes
      created.emplace(tr::PoseReader::create(options, topics));
    }
    reader_ = value_or_raise(std::move(*created));
    worker_ = std::thread([this] { run(); });
    open_subscribers().insert(this);
  }

  ~Subscriber() { close(); }
  Subscriber(const Subscriber&) = delete;
  Subscriber& operator=(const Subscriber&) = delete;

  // The next frame, waiting up to timeout_s (None: until one comes). None when the time passed.
  py::object next(std::optional<double> timeout_s) {
    std::unique_ptr<Packed> p = take(deadline_of(timeout_s), /*stop_iteration=*/false);
    return p ? make_frame(std::move(p), skeleton_object()) : py::none();
  }

  // __next__: waits until a frame comes; StopIteration once closed.
  py::object iter_next() {
    std::unique_ptr<Packed> p = take(std::nullopt, /*stop_iteration=*/true);
    return make_frame(std::move(p), skeleton_object());
  }

  // Calls `callback(frame)` for every frame until closed (the callback form; mvpd/__init__.py
  // runs it on a thread of its own). An exception in the callback goes to sys.unraisablehook
  // and is counted; delivery goes on, as the C++ PoseSubscriber does.
  void deliver_to(py::object callback) {
    while (true) {
      std::unique_ptr<Packed> p;
      try {
        p = take(std::nullopt, /*stop_iteration=*/true);
      } catch (py::stop_iteration&) {
        return;
      }
      py::object frame = make_frame(std::move(p), skeleton_object());
      try {
        callback(frame);
      } catch (py::error_already_set& e) {
        ++callback_errors_;
        e.restore();
        PyErr_WriteUnraisable(callback.ptr());
      }
    }
  }

  // The latest skeleton (waiting up to timeout_s for the first); None if none came.
  py::object skeleton(std::optional<double> timeout_s) {
    const auto deadline = deadline_of(timeout_s);  // checks the value even when it is 0
    if (timeout_s.value_or(1) > 0) wait_for([this] { return skeleton_ != nullptr; }, deadline);
    return skeleton_object();
  }

  // The latest PipelineStatus as a dict (waiting up to timeout_s for the first); None if none.
  py::object status(std::optional<double> timeout_s) {
    const auto deadline = deadline_of(timeout_s);
    if (timeout_s.value_or(1) > 0) wait_for([this] { return status_.has_value(); }, deadline);
    std::optional<tr::PipelineStatus> copy;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      copy = status_;
    }
    return copy ? py::object(status_dict(*copy)) : py::none();
  }

  // Stops the C++ thread and joins it, wakes every Python thread waiting on this subscriber and
  // waits (at most 2 s) until they have left, then deletes the DDS entities. Idempotent. GIL held.
  void close() {
    if (closed_) return;
    closed_ = true;
    open_subscribers().erase(this);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      closing_ = true;
    }
    cv_.notify_all();
    reader_->interrupt();
    PyThreadState* state = PyEval_SaveThread();
    worker_.join();
    {
      std::unique_lock<std::mutex> lock(mutex_);
      // Waiters re-take the GIL to leave: it is free now. Bounded: a waiter stuck behind another
      // thread holding the GIL must not hang close().
      cv_.wait_for(lock, std::chrono::seconds(2), [this] { return waiters_ == 0; });
    }
    PyEval_RestoreThread(state);
    // With the GIL held again, so that no other Python thread reads reader_ meanwhile.
    rejected_at_close_ = reader_->rejected_frames();
    reader_.reset();
    std::deque<std::unique_ptr<Packed>> unread;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      unread.swap(queue_);
    }
    skeleton_py_ = py::object();
  }

  bool closed() const { return closed_; }

  std::uint64_t received() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return received_;
  }
  std::uint64_t dropped() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return dropped_;
  }
  std::size_t pending() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return queue_.size();
  }
  std::uint64_t rejected() const {
    return reader_ ? reader_->rejected_frames() : rejected_at_close_;
  }
  int matched_publishers() const { return reader_ ? reader_->matched_publishers() : 0; }
  std::uint64_t callback_errors() const { return callback_errors_; }
  std::size_t depth() const { return depth_; }

 private:
  // GIL held. Counts the caller among the waiters while it waits, so close() knows when every
  // Python thread has left this object's waits.
  template <typename Ready>
  bool wait_for(Ready ready, std::optional<std::chrono::steady_clock::time_point> deadline) {
    if (closed_) raise_closed();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      ++waiters_;
    }
    struct Leave {  // runs with the GIL held, after the wait re-took it
      Subscriber* self;
      ~Leave() {
        {
          std::lock_guard<std::mutex> lock(self->mutex_);
          --self->waiters_;
        }
        self->cv_.notify_all();
      }
    } leave{this};
    return wait_interruptibly(
        mutex_, cv_, [&] { return ready() || closing_ || failure_.has_value(); }, deadline);
  }

  std::unique_ptr<Packed> take(std::optional<std::chrono::steady_clock::time_point> deadline,
                               bool stop_iteration) {
    if (closed_) {
      if (stop_iteration) throw py::stop_iteration();
      raise_closed();
    }
    std::unique_ptr<Packed> got;
    wait_for(
        [&] {
          if (queue_.empty()) return false;
          got = std::move(queue_.front());
          queue_.pop_front();
          return true;
        },
        deadline);
    if (got) return got;
    std::optional<Error> failure;
    bool closing = false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      failure = failure_;
      closing = closing_;
    }
    if (failure) raise_error(*failure);
    if (closing) {
      if (stop_iteration) throw py::stop_iteration();
      raise_closed();
    }
    return nullptr;  // deadline passed
  }

  [[noreturn]] void raise_closed() {
    raise_error(make_error(ErrorCode::kCancelled, "this mvpd.Subscriber is closed"));
  }

  // GIL held. The Python Skeleton of the latest skeleton sample, made once per sample.
  py::object skeleton_object() {
    std::shared_ptr<const tr::Skeleton> latest;
    std::uint64_t version = 0;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      latest = skeleton_;
      version = skeleton_version_;
    }
    if (!latest) return py::none();
    if (version != skeleton_py_version_ || !skeleton_py_) {
      PySkeleton s;
      s.rig = latest->rig;
      s.skeleton_id = latest->skeleton_id;
      s.name = latest->name;
      s.joint_names = latest->joint_names;
      for (const tr::Bone& b : latest->bones) s.bones.emplace_back(b.joint_a, b.joint_b);
      skeleton_py_ = py::cast(std::move(s));
      skeleton_py_version_ = version;
    }
    return skeleton_py_;
  }

  // The C++ thread: everything DDS delivers goes into this object's state; never touches Python.
  void run() {
    constexpr auto kNoWait = std::chrono::nanoseconds::zero();
    while (true) {
      auto woke = reader_->wait(std::chrono::nanoseconds::max());
      if (!woke.ok()) return fail(woke.error());
      if (!*woke) {
        if (reader_->interrupted()) return;
        continue;
      }
      while (true) {
        auto s = reader_->take_skeleton(kNoWait);
        if (!s.ok()) return fail(s.error());
        if (!*s) break;
        auto latest = std::make_shared<const tr::Skeleton>(std::move(**s));
        std::lock_guard<std::mutex> lock(mutex_);
        skeleton_ = std::move(latest);
        ++skeleton_version_;
      }
      while (true) {
        auto s = reader_->take_status(kNoWait);
        if (!s.ok()) return fail(s.error());
        if (!*s) break;
        std::lock_guard<std::mutex> lock(mutex_);
        status_ = std::move(**s);
      }
      while (true) {
        auto f = reader_->take_frame(kNoWait);
        if (!f.ok()) return fail(f.error());
        if (!*f) break;
        std::unique_ptr<Packed> packed = pack(std::move(**f));
        std::unique_ptr<Packed> evicted;  // freed outside the lock
        {
          std::lock_guard<std::mutex> lock(mutex_);
          if (queue_.size() >= depth_) {  // drop-oldest: a live stream wants the newest frame
            evicted = std::move(queue_.front());
            queue_.pop_front();
            ++dropped_;
          }
          queue_.push_back(std::move(packed));
          ++received_;
        }
        cv_.notify_all();
      }
      cv_.notify_all();  // skeleton/status waiters
    }
  }

  void fail(const Error& error) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      failure_ = error;
    }
    cv_.notify_all();
  }

  const std::size_t depth_;
  std::unique_ptr<tr::PoseReader> reader_;
  std::thread worker_;

  mutable std::mutex mutex_;  // guards everything below up to waiters_
  std::condition_variable cv_;
  std::deque<std::unique_ptr<Packed>> queue_;  // bounded by depth_, drop-oldest
  std::uint64_t received_ = 0, dropped_ = 0;
  std::shared_ptr<const tr::Skeleton> skeleton_;
  std::uint64_t skeleton_version_ = 0;
  std::optional<tr::PipelineStatus> status_;
  std::optional<Error> failure_;  // the C++ thread stopped on this DDS error
  bool closing_ = false;
  int waiters_ = 0;  // Python threads inside wait_for()

  // GIL-guarded.
  bool closed_ = false;
  py::object skeleton_py_;
  std::uint64_t skeleton_py_version_ = 0;
  std::uint64_t callback_errors_ = 0;
  std::uint64_t rejected_at_close_ = 0;
};

void close_all() {
  std::vector<Subscriber*> open(open_subscribers().begin(), open_subscribers().end());
  for (Subscriber* s : open) s->close();
}

tr::Options make_options(int domain, const std::string& topic, bool loopback,
                         const std::string& skeleton_topic, const std::string& status_topic,
                         const std::string& reliability, int history,
                         const std::string& cyclonedds_xml, bool ros2) {
  tr::Options o;
  o.domain = domain;
  o.pose_topic = topic;
  o.skeleton_topic = skeleton_topic;
  o.status_topic = status_topic;
  o.qos.reliability = value_or_raise(tr::parse_reliability(reliability));
  o.qos.history_depth = history;
  o.ros2_compatible = ros2;
  if (loopback && !cyclonedds_xml.empty()) {
    raise_error(make_error(ErrorCode::kInvalidInput,
                           "give either loopback=True or cyclonedds_xml, not both"));
  }
  o.cyclonedds_xml = loopback ? std::string(tr::kLoopbackXml) : cyclonedds_xml;
  ok_or_raise(tr::validate(o));
  return o;
}

}  // namespace
}  // namespace mvpd::python

PYBIND11_MODULE(_client, m) {
  using namespace mvpd::python;
  namespace tr = mvpd::transport;
  m.doc() = "mvpd's pose stream (Cyclone DDS) for Python; use the `mvpd` package.";
  // pybind11 initialises its numpy API table in a function-local static on first use; done from
  // two threads at once, one waits in the static's guard holding the GIL while the other needs
  // the GIL to import numpy: a deadlock. So it is done here, while the import runs alone.
  py::array_t<float> warm_up(0);

  py::enum_<tr::TrackState>(m, "TrackState", "A person's track state (docs/transport.md).")
      .value("UNTRACKED", tr::TrackState::kUntracked)
      .value("TENTATIVE", tr::TrackState::kTentative)
      .value("CONFIRMED", tr::TrackState::kConfirmed)
      .value("COASTING", tr::TrackState::kCoasting);

  py::class_<PySkeleton>(m, "Skeleton", "The skeleton the frames' joint indices follow.")
      .def_readonly("rig", &PySkeleton::rig)
      .def_readonly("skeleton_id", &PySkeleton::skeleton_id)
      .def_readonly("name", &PySkeleton::name)
      .def_readonly("joint_names", &PySkeleton::joint_names)
      .def_readonly("bones", &PySkeleton::bones, "pairs (a, b) of joint indices")
      .def("__repr__", [](const PySkeleton& s) {
        return "<mvpd.Skeleton " + s.name + ": " + std::to_string(s.joint_names.size()) +
               " joints, " + std::to_string(s.bones.size()) + " bones>";
      });

  py::class_<PyPerson>(m, "Person", "One person of a frame; joints is a view (J x 4).")
      .def_readonly("id", &PyPerson::id)
      .def_readonly("state", &PyPerson::state)
      .def_readonly("age_s", &PyPerson::age_s)
      .def_readonly("score", &PyPerson::score)
      .def_readonly("joints", &PyPerson::joints)
      .def("__repr__", [](const PyPerson& p) {
        return "<mvpd.Person id " + std::to_string(p.id) + " " + tr::to_string(p.state) + ">";
      });

  py::class_<PyFrame>(m, "Frame",
                      "One pose frame: per-person arrays over one buffer (no copy per joint).")
      .def_readonly("rig", &PyFrame::rig)
      .def_readonly("seq", &PyFrame::seq)
      .def_readonly("stamp_ns", &PyFrame::stamp_ns)
      .def_readonly("publish_ns", &PyFrame::publish_ns)
      .def_readonly("receive_ns", &PyFrame::receive_ns,
                    "CLOCK_MONOTONIC when the C++ client took the frame from DDS")
      .def_readonly("skeleton_id", &PyFrame::skeleton_id)
      .def_readonly("skeleton", &PyFrame::skeleton)
      .def_readonly("joints", &PyFrame::joints, "float32 N x J x 4: x, y, z (m), confidence")
      .def_readonly("ids", &PyFrame::ids, "uint32 N: track ids (0 = untracked)")
      .def_readonly("states", &PyFrame::states, "uint8 N: TrackState values")
      .def_readonly("age_s", &PyFrame::age_s, "float32 N: seconds since each track began")
      .def_readonly("scores", &PyFrame::scores, "float32 N: person confidences")
      .def_property_readonly("persons", &PyFrame::person_list)
      .def("__len__", [](const PyFrame& f) { return f.persons; })
      .def("__repr__", [](const PyFrame& f) {
        return "<mvpd.Frame seq " + std::to_string(f.seq) + ", " + std::to_string(f.persons) +
               " persons>";
      });

  py::class_<Subscriber>(m, "Subscriber")
      .def(py::init([](int domain, const std::string& topic, bool loopback,
                       const std::string& skeleton_topic, const std::string& status_topic,
                       const std::string& reliability, int history,
                       const std::string& cyclonedds_xml, bool ros2, std::size_t queue) {
             return std::make_unique<Subscriber>(
                 make_options(domain, topic, loopback, skeleton_topic, status_topic, reliability,
                              history, cyclonedds_xml, ros2),
                 queue);
           }),
           py::arg("domain") = 0, py::arg("topic") = "mvpd/poses", py::arg("loopback") = false,
           py::kw_only(), py::arg("skeleton_topic") = "mvpd/skeleton",
           py::arg("status_topic") = "mvpd/status", py::arg("reliability") = "best_effort",
           py::arg("history") = 1, py::arg("cyclonedds_xml") = "", py::arg("ros2") = false,
           py::arg("queue") = 256)
      .def("next", &Subscriber::next, py::arg("timeout_s") = py::none())
      .def("__iter__", [](py::object self) { return self; })
      .def("__next__", &Subscriber::iter_next)
      .def("_deliver_to", &Subscriber::deliver_to, py::arg("callback"))
      .def("skeleton", &Subscriber::skeleton, py::arg("timeout_s") = 0.0)
      .def("status", &Subscriber::status, py::arg("timeout_s") = 0.0)
      .def("close", &Subscriber::close)
      .def_property_readonly("closed", &Subscriber::closed)
      .def_property_readonly("received", &Subscriber::received)
      .def_property_readonly("dropped", &Subscriber::dropped)
      .def_property_readonly("pending", &Subscriber::pending)
      .def_property_readonly("rejected", &Subscriber::rejected)
      .def_property_readonly("matched_publishers", &Subscriber::matched_publishers)
      .def_property_readonly("callback_errors", &Subscriber::callback_errors)
      .def_property_readonly("queue", &Subscriber::depth);

  m.def(
      "synthetic_frame",
      [](std::uint64_t seq, int persons, const std::string& rig, std::int64_t stamp_ns) {
        if (persons < 0 || persons > 10000) {
          raise_error(mvpd::make_error(mvpd::ErrorCode::kInvalidInput,
                                       "persons must be 0..10000, not " + std::to_string(persons)));
        }
        tr::ReceivedFrame r{tr::make_synthetic_frame(rig, seq, persons, stamp_ns), 0};
        return make_frame(pack(std::move(r)), py::none());
      },
      py::arg("seq"), py::arg("persons"), py::arg("rig") = "synthetic", py::arg("stamp_ns") = 0,
      "The frame `mvpctl pub --synthetic --persons N` sends as `seq` (publish_ns 0): for client "
      "development and tests.");
  m.def("_close_all", &close_all, "Closes every open Subscriber (registered with atexit).");
}
