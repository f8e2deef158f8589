// A live Polhemus tracker as a Source: the device thread runs the start-up sequence, streams
// through the codec, and treats faults as states: silence -> watchdog -> close, reopen and
// reset with backoff; a lost device -> reconnect when it is back, the gap on the stream as
// disconnected/reconnected events; a unit that does not answer -> escalating reset.
#pragma once

#include <bisector/drivers/polhemus/codec.h>
#include <bisector/drivers/source.h>
#include <bisector/drivers/transport.h>

#include <chrono>
#include <memory>
#include <optional>
#include <string>

namespace bisector::drivers::polhemus {

struct PolhemusOptions {
  std::string name = "polhemus";               ///< for describe() and messages
  std::optional<std::string> hemisphere;       ///< "x,y,z" for H*,x,y,z; none keeps the unit's
  std::chrono::milliseconds drain_quiet{150};  ///< silence that ends the drain after P
  std::chrono::milliseconds drain_max{1500};
  std::chrono::milliseconds reply_timeout{600};  ///< wait for the ^U0 answer
  std::chrono::milliseconds reinit_wait{3000};   ///< after ^Y the unit boots
  std::chrono::milliseconds watchdog{2000};      ///< VRPN: 2 s without a record
  std::chrono::milliseconds backoff_initial{100};
  std::chrono::milliseconds backoff_max{5000};
  int max_reset_level = 3;
  CodecOptions codec;
};

class PolhemusSource : public Source {
 public:
  /// Starts the device thread. `factory` (re)opens the transport.
  PolhemusSource(ByteTransportFactory factory, PolhemusOptions opts = {});
  /// The same, with the first transport already open (so a missing device is an error
  /// at open time rather than a silent wait).
  PolhemusSource(ByteTransportFactory factory, std::unique_ptr<ByteTransport> first,
                 PolhemusOptions opts = {});
  ~PolhemusSource() override;

  std::string describe() const override;
  bool is_live() const override { return true; }
  double nominal_rate() const override { return 240.0; }
  ReadStatus read(SampleBatch& out, std::chrono::milliseconds timeout) override;
  void stop() override;
  double now() const override { return steady_seconds(); }
  SourceStats stats() const override;

  /// The stations the last start-up found active (1-based), empty before.
  std::vector<int> stations() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace bisector::drivers::polhemus
