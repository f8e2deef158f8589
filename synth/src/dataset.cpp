// The default dataset: the (object, class) assignment table, the clip specs drawn from a
// seed, the parallel writer and the manifest.
#include <bisector/decimal.h>
#include <bisector/result.h>
#include <bisector/synth/generator.h>

#include "rng.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

namespace bisector::synth {

namespace {
using IC = InteractionClass;
}

const std::vector<TableCell>& dataset_table() {
  // Rows: Table 1 of the paper (per-object counts); columns: its class counts
  // (39 pick up, 33 put down, 34 hold, 18 step over, 61 others). docs/synthetic-dataset.md.
  static const std::vector<TableCell> t = [] {
    struct Row {
      const char* obj;
      int n[5];
    };
    const Row rows[] = {
        {"large_bin", {4, 4, 4, 0, 7}}, {"small_bin", {5, 5, 4, 3, 5}}, {"box", {6, 5, 5, 6, 3}},
        {"chair", {1, 1, 2, 0, 8}},     {"table", {5, 4, 3, 0, 13}},    {"broom", {2, 2, 5, 0, 8}},
        {"tube", {3, 4, 3, 3, 1}},      {"hula_hoop", {6, 5, 3, 6, 10}}, {"pistol", {1, 0, 2, 0, 0}},
        {"rifle", {1, 1, 3, 0, 0}},     {"ball", {3, 2, 0, 0, 2}},      {"book", {1, 0, 0, 0, 1}},
        {"cup", {1, 0, 0, 0, 2}},       {"hat", {0, 0, 0, 0, 1}}};
    std::vector<TableCell> out;
    for (const Row& r : rows)
      for (int c = 0; c < kClassCount; ++c)
        if (r.n[c] > 0) out.push_back({r.obj, static_cast<IC>(c), r.n[c]});
    return out;
  }();
  return t;
}

std::vector<std::string> variants_for(const std::string& o, InteractionClass cls, bool side_carry) {
  const bool small = o == "pistol" || o == "rifle" || o == "book" || o == "cup" || o == "ball" || o == "hat";
  // Bins are also carried at the side in one hand, like a toolbox (picked up beside the foot,
  // put down there): the carry of the real one-handed case (CMU 143_10, docs/real-motion.md).
  const bool bin = side_carry && (o == "small_bin" || o == "large_bin");
  switch (cls) {
    case IC::pick_up:
      if (bin) return {"pick_floor", "pick_side"};
      return small ? std::vector<std::string>{"pick_table", "pick_floor"} : std::vector<std::string>{"pick_floor"};
    case IC::put_down:
      if (bin) return {"put_floor", "put_side"};
      return {"put_floor"};
    case IC::hold:
      if (bin) return {"carry_front", "carry_side"};
      if (o == "broom") return {"sweep", "carry_shoulder"};
      if (o == "tube") return {"carry_shoulder"};
      if (o == "hula_hoop") return {"hula"};
      if (o == "pistol" || o == "rifle") return {"aim"};
      return {"carry_front"};
    case IC::step_over: return {"step_over"};
    case IC::other:
      if (o == "large_bin") return {"push", "lean_into"};
      if (o == "small_bin") return {"push", "lean_into", "kick"};
      if (o == "box") return {"sit", "push"};
      if (o == "chair") return {"sit", "push", "lean_on"};
      if (o == "table") return {"lean_on", "push"};
      if (o == "broom") return {"ride"};
      if (o == "tube") return {"kick"};
      if (o == "hula_hoop") return {"jump_in"};
      if (o == "ball") return {"kick"};
      if (o == "book") return {"read"};
      if (o == "cup") return {"drink"};
      if (o == "hat") return {"put_on"};
      return {"aim"};
  }
  return {};
}

SensorRealism without_sensor_variation(SensorRealism r) {
  r.slip_sigma = r.slip_angle_sigma_deg = 0.0;
  r.distortion_gain = r.distortion_angle_gain_deg = 0.0;
  r.time_jitter = 0.0;
  return r;
}

std::vector<ClipSpec> default_dataset_specs(uint64_t seed, int n, double rate, Variation variation) {
  const bool shape_variation = variation.shape;
  if (n <= 0) throw BisectorError("synthetic dataset: the number of clips must be positive");
  // The table expanded to 185 (object, class, variant) entries.
  struct Entry {
    std::string obj;
    IC cls;
    std::string variant;
  };
  std::vector<Entry> base;
  for (const TableCell& c : dataset_table()) {
    const auto vs = variants_for(c.object, c.cls, variation.side_carry);
    for (int k = 0; k < c.count; ++k) base.push_back({c.object, c.cls, vs[k % vs.size()]});
  }
  // A small pool of subjects, as in a lab.
  Rng srng(mix_seed(seed, 7)), shape(mix_seed(seed, 8));
  std::vector<SubjectSpec> subjects;
  for (int i = 0; i < 8; ++i) {
    SubjectSpec s;
    s.name = fmt::format("S{:02d}", i + 1);
    s.height = 1.50 + 0.45 * (i + srng.uniform()) / 8.0;
    s.build = srng.uniform(0.9, 1.1);
    s.left_handed = srng.chance(0.25);
    for (double& v : s.proportions) v = std::clamp(1.0 + kProportionSigma * shape.normal(), 0.9, 1.1);
    for (double& v : s.girth) v = std::clamp(1.0 + kGirthSigma * shape.normal(), 0.8, 1.2);
    if (!shape_variation) s.proportions.fill(1.0), s.girth.fill(1.0);
    subjects.push_back(s);
  }
  const int total = static_cast<int>(base.size());
  std::vector<ClipSpec> out;
  for (int i = 0; i < n; ++i) {
    const int e = n <= total ? static_cast<int>((static_cast<long>(i) * total) / n) : i % total;
    Rng r(mix_seed(seed, 1000 + i));
    ClipSpec c;
    c.id = fmt::format("clip_{:03d}", i);
    c.cls = base[e].cls;
    c.object = base[e].obj;
    c.variant = base[e].variant;
    c.subject = subjects[r.pick(static_cast<int>(subjects.size()))];
    c.speed = r.uniform(0.7, 1.4);
    c.amplitude = r.uniform(0.8, 1.2);
    c.start_yaw_deg = r.uniform(-180, 180);
    c.approach_deg = r.uniform(-60, 60);
    c.approach_dist = r.chance(0.5) ? r.uniform(0.3, 0.9) : 0.0;
    c.object_offset = r.uniform(-0.08, 0.08);
    c.object_spin_deg = r.uniform(-180, 180);
    c.two_hands = r.chance(0.6);
    c.squat = r.chance(0.4);
    c.on_table = c.variant == "pick_table";
    c.rate = rate;
    c.seed = mix_seed(seed, 50000 + i);
    if (!variation.sensors) c.realism = without_sensor_variation(c.realism);
    out.push_back(c);
  }
  return out;
}

namespace {


}  // namespace

std::string manifest_tsv(const std::vector<ManifestRow>& rows) {
  std::string out =
      "id\tfile\tclass\tobject\tvariant\tsubject\theight\thandedness\tbuild\tspeed\tamplitude\t"
      "approach_deg\tapproach_dist\ttwo_hands\tsquat\tsupport\tseed\trate\tduration\t"
      "segment_start\tsegment_end\tsamples\tpenetration_mm\tgrip_miss_mm\tplans\n";
  for (const auto& r : rows) {
    const ClipSpec& c = r.spec;
    out += fmt::format(
        "{}\t{}\t{}\t{}\t{}\t{}\t{:.3f}\t{}\t{:.3f}\t{:.3f}\t{:.3f}\t{:.1f}\t{:.3f}\t{}\t{}\t{}\t{}\t{:g}\t"
        "{:.4f}\t{:.4f}\t{:.4f}\t{}\t{:.1f}\t{:.1f}\t{}\n",
        c.id, r.file, class_label(c.cls), c.object, c.variant, c.subject.name, c.subject.height,
        c.subject.left_handed ? "left" : "right", c.subject.build, c.speed, c.amplitude,
        c.approach_deg, c.approach_dist, c.two_hands ? 1 : 0, c.squat ? 1 : 0,
        c.on_table ? "table" : "floor", c.seed, c.rate, r.duration, r.segment_start,
        r.segment_end, r.samples, 1000 * r.max_penetration, 1000 * r.max_grip_miss, r.attempts);
  }
  return out;
}

std::string manifest_json(const std::vector<ManifestRow>& rows) {
  using Json = nlohmann::ordered_json;
  // Rounded as the TSV manifest is: the JSON says what the TSV says.
  Json clips = Json::array();
  for (const auto& r : rows) {
    const ClipSpec& c = r.spec;
    Json j;
    j["id"] = c.id;
    j["file"] = r.file;
    j["class"] = std::string(class_label(c.cls));
    j["object"] = c.object;
    j["variant"] = c.variant;
    j["subject"] = c.subject.name;
    j["height"] = rounded(c.subject.height, 3);
    j["handedness"] = c.subject.left_handed ? "left" : "right";
    j["build"] = rounded(c.subject.build, 3);
    j["speed"] = rounded(c.speed, 3);
    j["amplitude"] = rounded(c.amplitude, 3);
    j["approach_deg"] = rounded(c.approach_deg, 1);
    j["approach_dist"] = rounded(c.approach_dist, 3);
    j["two_hands"] = c.two_hands;
    j["squat"] = c.squat;
    j["support"] = c.on_table ? "table" : "floor";
    j["seed"] = c.seed;
    j["rate"] = c.rate;
    j["duration"] = rounded(r.duration, 4);
    j["segment"] = {rounded(r.segment_start, 4), rounded(r.segment_end, 4)};
    j["samples"] = r.samples;
    j["penetration_mm"] = rounded(1000 * r.max_penetration, 1);
    j["grip_miss_mm"] = rounded(1000 * r.max_grip_miss, 1);
    j["plans"] = r.attempts;
    clips.push_back(std::move(j));
  }
  Json doc;
  doc["generator"] = "bisector synth";
  doc["clips"] = std::move(clips);
  return doc.dump(2, ' ', false, Json::error_handler_t::replace) + "\n";
}

namespace {
void write_text(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(text.data(), static_cast<std::streamsize>(text.size()));
  if (!f) throw BisectorError(Error{"cannot write file", path, {}, {}});
}
}  // namespace

DatasetReport generate_dataset(const std::string& dir, const DatasetOptions& opts,
                               const std::function<void(int, int)>& progress) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (!std::filesystem::is_directory(dir))
    throw BisectorError(Error{"cannot create the output directory", dir, {}, {}});
  const auto specs = default_dataset_specs(opts.seed, opts.clips, opts.rate, opts.variation);
  const int total = static_cast<int>(specs.size());
  DatasetReport rep;
  rep.rows.resize(total);
  std::atomic<int> next{0}, done{0};
  std::mutex err_mu;
  std::string error;
  auto work = [&] {
    for (;;) {
      const int i = next.fetch_add(1);
      if (i >= total) return;
      try {
        const SynthClip clip = simulate_clip(specs[i]);
        ManifestRow& row = rep.rows[i];
        row.spec = specs[i];
        row.file = specs[i].id + ".bsn";
        write_session((std::filesystem::path(dir) / row.file).string(), clip.session);
        row.duration = clip.truth.empty() ? 0.0 : clip.truth.back().time;
        if (!clip.session.annotations.empty()) {
          row.segment_start = clip.session.annotations.front().start;
          row.segment_end = clip.session.annotations.front().end;
        }
        row.samples = clip.session.samples.size();
        row.max_penetration = clip.max_penetration;
        row.max_grip_miss = clip.max_grip_miss;
        row.attempts = clip.attempts;
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lk(err_mu);
        if (error.empty()) error = specs[i].id + ": " + e.what();
        next.store(total);
      }
      done.fetch_add(1);
    }
  };
  const int nthreads = std::clamp(opts.threads, 1, 16);
  std::vector<std::thread> pool;
  for (int t = 1; t < nthreads; ++t) pool.emplace_back(work);
  std::thread main_worker(work);
  int reported = -1;
  while (done.load() < total && error.empty()) {
    const int d = done.load();
    if (progress && d != reported) progress(reported = d, total);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  main_worker.join();
  for (auto& t : pool) t.join();
  if (!error.empty()) throw BisectorError("synthetic dataset: " + error);
  if (progress) progress(total, total);
  for (const auto& r : rep.rows) {
    rep.session_seconds += r.duration;
    rep.bytes += std::filesystem::file_size(std::filesystem::path(dir) / r.file, ec);
  }
  write_text((std::filesystem::path(dir) / "manifest.tsv").string(), manifest_tsv(rep.rows));
  write_text((std::filesystem::path(dir) / "manifest.json").string(), manifest_json(rep.rows));
  return rep;
}

}  // namespace bisector::synth
