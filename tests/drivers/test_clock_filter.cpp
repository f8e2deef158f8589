// ClockFilter: host times of device measurements, free of transport jitter and corrected for
// clock drift; never decreasing; reset forgets.
#include <bisector/drivers/clock_filter.h>

#include <catch2/catch.hpp>

#include <random>

using bisector::drivers::ClockFilter;

namespace {
// A device clock 5 s behind the host's and 100 ppm slow; each sample arrives after a transport
// delay of at least 0.5 ms plus exponential jitter (mean 2 ms): USB/serial as seen on a host.
struct Link {
  std::mt19937 rng{42};
  std::exponential_distribution<double> jitter{1.0 / 0.002};
  double true_host(double device) const { return 5.0 + device * (1.0 + 1e-4); }
  double arrival(double device) { return true_host(device) + 0.0005 + jitter(rng); }
};
}  // namespace

TEST_CASE("host times within a millisecond of the truth despite jitter, drift estimated",
          "[clock]") {
  ClockFilter f(2048);
  Link link;
  double worst = 0, raw_worst = 0;
  for (int i = 0; i < 240 * 30; ++i) {  // 30 s at 240 Hz
    const double d = i / 240.0;
    const double h = link.arrival(d);
    const double t = f.update(d, h);
    if (i > 240 * 5) {  // after 5 s of history
      worst = std::max(worst, std::abs(t - link.true_host(d)));
      raw_worst = std::max(raw_worst, std::abs(h - link.true_host(d)));
    }
  }
  CHECK(worst < 1e-3);        // the goal: sub-millisecond host stamps
  CHECK(raw_worst > 5e-3);    // (the raw arrival times are far worse: the test is not trivial)
  CHECK(f.drift() == Approx(1e-4).margin(2e-5));
  CHECK(f.size() == 2048);    // the window bounds the history
  CHECK(std::abs(f.map(31.0) - link.true_host(31.0)) < 1e-3);  // extrapolates the fit
}

TEST_CASE("filtered times never decrease, even when arrivals do", "[clock]") {
  ClockFilter f(256);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 0.02);
  double last = -1e9;
  for (int i = 0; i < 5000; ++i) {
    const double d = i / 240.0;
    const double t = f.update(d, 100.0 + d + u(rng));  // arrivals out of order by up to 20 ms
    CHECK(t >= last);
    last = t;
  }
}

TEST_CASE("reset forgets: a device clock that restarts at zero is followed again", "[clock]") {
  ClockFilter f(512);
  Link link;
  for (int i = 0; i < 2000; ++i) f.update(i / 240.0, link.arrival(i / 240.0));
  f.reset();
  CHECK(f.size() == 0);
  // The device restarted: its clock is at 0 again while the host's went on (now 20 s ahead).
  double worst = 0;
  for (int i = 0; i < 2000; ++i) {
    const double d = i / 240.0;
    const double t = f.update(d, 20.0 + link.arrival(d));
    if (i > 500) worst = std::max(worst, std::abs(t - (20.0 + link.true_host(d))));
  }
  CHECK(worst < 1e-3);
}
