// `bisector export csv FILE [-o OUT]`: a session's samples as CSV, one row per sample, with
// every value printed so that it reads back bit-exact (%.17g).
#include <bisector/replay/session.h>

#include <spdlog/spdlog.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>

#include "commands.h"

namespace bisector::apps {
namespace {

void write_csv(const replay::Session& s, std::FILE* out, const std::string& name) {
  std::fputs("sensor_id,status,quality,frame_no,device_time,host_time,x,y,z,qw,qx,qy,qz\n", out);
  for (const SensorSample& x : s.samples) {
    std::fprintf(out, "%u,%s,%.9g,%llu,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n",
                 unsigned(x.sensor_id), std::string(status_name(x.status)).c_str(),
                 double(x.quality), (unsigned long long)x.frame_no, x.device_time, x.host_time,
                 x.position.x(), x.position.y(), x.position.z(), x.orientation.w(),
                 x.orientation.x(), x.orientation.y(), x.orientation.z());
  }
  if (std::ferror(out)) throw BisectorError(Error{"write failed", name, {}, {}});
}

}  // namespace

void register_export(CLI::App& app) {
  auto* cmd = app.add_subcommand("export", "Convert a session to another format");
  cmd->require_subcommand(1);
  auto* csv = cmd->add_subcommand(
      "csv",
      "Write every sample as one CSV row (header row: sensor_id,status,quality,frame_no,"
      "device_time,host_time,x,y,z,qw,qx,qy,qz; metres, seconds, quaternion w,x,y,z "
      "world-from-sensor; values exact to the last bit)");
  auto file = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  csv->add_option("FILE", *file, "The session file (.bsn) to export")->required();
  csv->add_option("-o,--output", *out, "Where to write the CSV (default: standard output)");
  csv->callback([file, out] {
    auto rs = replay::read_session(*file);
    if (!rs.ok()) throw BisectorError(rs.error());
    if (rs->damage)
      spdlog::warn("{}: byte {}: {}; exporting the {} samples before it", rs->path,
                   rs->damage->offset, rs->damage->reason, rs->session.samples.size());
    if (out->empty() || *out == "-") {
      write_csv(rs->session, stdout, "standard output");
      std::fflush(stdout);
      return;
    }
    std::unique_ptr<std::FILE, int (*)(std::FILE*)> f(std::fopen(out->c_str(), "w"), &std::fclose);
    if (!f)
      throw BisectorError(
          Error{std::string("cannot create: ") + std::strerror(errno), *out, {}, {}});
    write_csv(rs->session, f.get(), *out);
    if (std::fclose(f.release()) != 0) throw BisectorError(Error{"write failed", *out, {}, {}});
    spdlog::info("wrote {} samples to {}", rs->session.samples.size(), *out);
  });
}

}  // namespace bisector::apps
