// A live CAN sensor hub as a Source: the device thread reads frames from a CanTransport,
// decodes them, and treats faults as states (no SYNC for the watchdog period, or the
// interface gone -> disconnected, reopen with backoff -> reconnected, gap recorded). Every
// raw frame can also be written to a candump log (for `bisector record --candump`).
#pragma once

#include <bisector/drivers/can_transport.h>
#include <bisector/drivers/canhub/codec.h>
#include <bisector/drivers/source.h>

#include <chrono>
#include <functional>
#include <memory>
#include <string>

namespace bisector::drivers::canhub {

using CanTransportFactory = std::function<Result<std::unique_ptr<CanTransport>>()>;

struct CanHubOptions {
  std::string name = "can";
  std::string iface = "can0";  ///< interface name written into the candump log
  std::string candump_path;    ///< if set, every frame is logged there (candump -l format)
  std::chrono::milliseconds watchdog{2000};
  std::chrono::milliseconds backoff_initial{100};
  std::chrono::milliseconds backoff_max{5000};
  HubCodecOptions codec;
};

class CanHubSource : public Source {
 public:
  /// Starts the device thread. Throws BisectorError if the candump log cannot be created.
  CanHubSource(CanTransportFactory factory, std::unique_ptr<CanTransport> first,
               CanHubOptions opts = {});
  ~CanHubSource() override;

  std::string describe() const override;
  bool is_live() const override { return true; }
  double nominal_rate() const override;
  ReadStatus read(SampleBatch& out, std::chrono::milliseconds timeout) override;
  void stop() override;
  double now() const override { return steady_seconds(); }
  SourceStats stats() const override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace bisector::drivers::canhub
