// Recorded device data as a Source: `polhemus-raw:FILE` (the bytes a Polhemus sent, as
// dumped from its port) and `candump:FILE` (a can-utils log of the CAN hub). They go through
// the same codecs as live data. Not live: nothing is dropped, and host time is recording
// time (device time for raw dumps, which carry no host clock; the log's clock re-based to
// the first line for candump logs).
#pragma once

#include <bisector/drivers/source.h>
#include <bisector/result.h>

#include <memory>
#include <string>

namespace bisector::drivers {

struct OfflineOptions {
  double factor = 1.0;  ///< playback speed: 1 real time, 0 as fast as the consumer reads
  /// candump only: also copy every frame read to this log (candump -l format, as the live
  /// CAN source's candump= option does), for `bisector record --candump`.
  std::string candump_path;
};

/// Opens a raw Polhemus byte dump; an Error naming the file if it cannot be read.
Result<std::unique_ptr<Source>> open_polhemus_raw(const std::string& path, OfflineOptions o = {});
/// Opens a candump log; an Error naming the file if it cannot be read (or `candump_path`
/// cannot be created). A malformed line later ends the stream with an info event naming the
/// file and line.
Result<std::unique_ptr<Source>> open_candump(const std::string& path, OfflineOptions o = {});

}  // namespace bisector::drivers
