// bisector.live(): the live pipeline (live/run.h) on a thread of its own, its
// events handed to Python through a bounded queue. The pipeline never touches Python; the
// iterator waits for events with the GIL released, so other Python threads run meanwhile.
#include <bisector/live/run.h>

#include <condition_variable>
#include <deque>
#include <exception>
#include <mutex>
#include <thread>
#include <variant>

#include "common.h"

namespace bisector::python {
namespace {

py::dict event_dict(const recognizer::InteractionEvent& e) {
  py::dict d;
  d["type"] = "interaction";
  d["class"] = e.label;
  d["object"] = e.object;
  d["start"] = e.start_time;
  d["end"] = e.end_time;
  d["emitted_at"] = e.emitted_at;
  d["distance"] = e.distance;
  d["score"] = e.score;
  d["best_clip"] = e.best_clip;
  d["start_frame"] = e.start_frame;
  d["end_frame"] = e.end_frame;
  d["keyframes"] = e.keyframes.size();
  return d;
}

py::dict counters_dict(const live::LiveCounters& c) {
  py::dict d;
  d["samples"] = c.samples, d["frames"] = c.frames, d["invalid_frames"] = c.invalid_frames;
  d["rejected_poses"] = c.rejected_poses, d["held_poses"] = c.held_poses,
  d["decimated"] = c.decimated;
  d["dropped"] = c.dropped, d["features"] = c.features, d["invalid_features"] = c.invalid_features;
  d["keyframes"] = c.keyframes, d["events"] = c.events, d["resyncs"] = c.resyncs;
  d["device_dropped_frames"] = c.device_dropped_frames, d["stream_seconds"] = c.stream_seconds;
  d["wall_seconds"] = c.wall_seconds;
  return d;
}

class Live : public live::EventSink {
 public:
  using Item = std::variant<recognizer::InteractionEvent, pipeline::FrameFeature>;

  Live(live::OnlineRunOptions opts, bool features) : features_(features) {
    opts.sinks = {this};
    opts.on_start = [this](live::OnlinePipeline& p) {
      std::lock_guard lock(mu_);
      pipeline_ = &p;
      if (stop_requested_) p.stop();
    };
    thread_ = std::thread([this, opts = std::move(opts)] {
      std::exception_ptr err;
      live::OnlineRunResult r;
      try {
        r = live::run_online(opts);
      } catch (...) {
        err = std::current_exception();
      }
      std::lock_guard lock(mu_);
      pipeline_ = nullptr;
      error_ = err;
      if (!err) counters_ = r.counters;
      done_ = true;
      cv_.notify_all();
    });
  }
  ~Live() override { shutdown(); }

  // EventSink, on the pipeline's recognizer thread: waits while the queue is full (replay
  // then waits too: nothing is lost), unless Python stopped the run.
  void on_event(const recognizer::InteractionEvent& e) override { push(e); }
  void on_feature(const pipeline::FrameFeature& f) override {
    if (features_) push(f);
  }
  void close(const live::LiveCounters&) override {
    std::lock_guard lock(mu_);
    pipeline_ = nullptr;  // run() is about to return: no stop() past this point
  }

  // The next item, waiting with the GIL released; None at the end of the stream.
  py::object next() {
    std::optional<Item> item;
    std::exception_ptr err;
    {
      py::gil_scoped_release nogil;
      std::unique_lock lock(mu_);
      cv_.wait(lock, [&] { return !queue_.empty() || done_; });
      if (!queue_.empty()) {
        item = std::move(queue_.front());
        queue_.pop_front();
        cv_.notify_all();
      } else if (error_) {
        err = std::exchange(error_, nullptr);
      }
    }
    if (err) std::rethrow_exception(err);
    if (!item) throw py::stop_iteration();
    if (auto* e = std::get_if<recognizer::InteractionEvent>(&*item)) return event_dict(*e);
    py::dict d;
    const auto& f = std::get<pipeline::FrameFeature>(*item);
    d["type"] = "feature";
    d["feature"] = Feature{f, Frame{RigFrame{}, nullptr}};
    d["time"] = f.time;
    d["frame_no"] = f.frame_no;
    return d;
  }

  // Stops the stream (the pipeline drains) and joins its thread.
  void shutdown() {
    {
      std::lock_guard lock(mu_);
      stop_requested_ = true;
      if (pipeline_) pipeline_->stop();
      cv_.notify_all();
    }
    if (thread_.joinable()) {
      py::gil_scoped_release nogil;
      thread_.join();
    }
  }

  py::object counters() {
    std::lock_guard lock(mu_);
    if (!done_) return py::none();
    return counters_dict(counters_);
  }
  bool running() {
    std::lock_guard lock(mu_);
    return !done_;
  }

 private:
  template <typename T>
  void push(const T& x) {
    std::unique_lock lock(mu_);
    cv_.wait(lock, [&] { return queue_.size() < kQueueSize || stop_requested_; });
    if (stop_requested_) return;
    queue_.emplace_back(x);
    cv_.notify_all();
  }

  static constexpr size_t kQueueSize = 256;
  bool features_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::deque<Item> queue_;
  bool done_ = false, stop_requested_ = false;
  std::exception_ptr error_;
  live::LiveCounters counters_;
  live::OnlinePipeline* pipeline_ = nullptr;
  std::thread thread_;
};

}  // namespace

void init_live(py::module_& m) {
  py::class_<Live, std::shared_ptr<Live>>(
      m, "Live", "An iterator of the live pipeline's events (dicts); bisector.live() makes one.")
      .def("__iter__", [](py::object self) { return self; })
      .def("__next__", &Live::next)
      .def("close", &Live::shutdown, "Stop the stream (the pipeline drains) and wait for it")
      .def("__enter__", [](py::object self) { return self; })
      .def("__exit__", [](Live& l, py::args) { l.shutdown(); })
      .def_property_readonly("counters", &Live::counters,
                             "The run's counters (dict) once the stream has ended, else None")
      .def_property_readonly("running", &Live::running);

  m.def(
      "live",
      [](const std::string& source, const std::string& db, const ConfigPtr& cfg,
         const std::string& rig, const std::string& object, const std::string& record, bool log,
         bool features) {
        live::OnlineRunOptions o;
        o.source = source;
        o.db_path = db;
        o.cfg = config_or_default(cfg)->cfg;
        o.rig_path = rig;
        o.object = object;
        o.record_path = record;
        o.console = false;
        o.log_to_db = log;
        o.handle_signals = false;  // Python's own (KeyboardInterrupt) stop the loop; close() drains
        return std::make_shared<Live>(std::move(o), features);
      },
      py::arg("source"), py::arg("db") = "", py::arg("config") = nullptr, py::arg("rig") = "",
      py::arg("object") = "", py::arg("record") = "", py::arg("log") = true,
      py::arg("features") = false,
      "Runs the live pipeline on a source spec (as `bisector live --source`: "
      "'replay:FILE?factor=0', "
      "'polhemus-usb', 'can:can0', ...) and iterates over its events: dicts with type "
      "'interaction' (class, object, start, end, emitted_at, distance, score, best_clip, ...) and, "
      "with features=True, type 'feature' per feature frame. Without db only features run. The "
      "pipeline runs on its own threads; waiting for the next event releases the GIL. Errors "
      "(bad spec, missing database) are raised by the iteration as bisector.Error.");
}

}  // namespace bisector::python
