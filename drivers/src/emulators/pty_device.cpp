// The pty runner: poll the master for commands every millisecond, write the device's output.
#include <bisector/drivers/emulators/pty_device.h>

#include <bisector/drivers/source.h>
#include <bisector/result.h>

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <vector>

namespace bisector::drivers::emulators {

namespace {
std::mutex pty_mu;  // serialises open/close against the runner thread
}

PtyPolhemus::PtyPolhemus(std::shared_ptr<EmulatedPolhemus> device, std::string link_path,
                         bool flow_control)
    : device_(std::move(device)), link_(std::move(link_path)), flow_control_(flow_control) {
  open_pty();
  thread_ = std::thread([this] { run(); });
}

PtyPolhemus::~PtyPolhemus() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
  close_pty();
}

void PtyPolhemus::open_pty() {
  std::lock_guard lock(pty_mu);
  const int m = posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK);
  if (m < 0 || grantpt(m) != 0 || unlockpt(m) != 0)
    throw BisectorError(std::string("cannot create a pseudo-terminal: ") + std::strerror(errno));
  const char* name = ptsname(m);
  if (!name) throw BisectorError("ptsname failed");
  const std::string slave = name;
  slave_keep_ = ::open(slave.c_str(), O_RDWR | O_NOCTTY);
  if (slave_keep_ >= 0) {
    // Raw: a CR in binary data must not become NL on its way to the host.
    termios tio{};
    tcgetattr(slave_keep_, &tio);
    cfmakeraw(&tio);
    tcsetattr(slave_keep_, TCSANOW, &tio);
  }
  ::unlink(link_.c_str());
  if (::symlink(slave.c_str(), link_.c_str()) != 0)
    throw BisectorError(
        Error{std::string("cannot create link: ") + std::strerror(errno), link_, {}, {}});
  master_ = m;
}

void PtyPolhemus::close_pty() {
  std::lock_guard lock(pty_mu);
  ::unlink(link_.c_str());
  const int m = master_.exchange(-1);
  if (m >= 0) ::close(m);
  if (slave_keep_ >= 0) ::close(slave_keep_);
  slave_keep_ = -1;
}

void PtyPolhemus::unplug() { close_pty(); }

void PtyPolhemus::replug() {
  device_->power_cycle();
  open_pty();
}

void PtyPolhemus::run() {
  uint8_t buf[1024];
  std::vector<uint8_t> out;  // device output not yet written
  while (!stop_) {
    std::unique_lock lock(pty_mu);
    const int m = master_;
    if (m < 0) {
      out.clear();  // unplugged: what was in flight is gone
      lock.unlock();
      ::usleep(1000);
      continue;
    }
    pollfd p{m, POLLIN, 0};
    lock.unlock();
    ::poll(&p, 1, 1);
    lock.lock();
    if (master_ != m) continue;
    const double t = steady_seconds();
    for (;;) {
      const ssize_t n = ::read(m, buf, sizeof buf);
      if (n <= 0) break;
      device_->receive({buf, static_cast<size_t>(n)}, t);
    }
    const std::vector<uint8_t> fresh = device_->poll(t);
    out.insert(out.end(), fresh.begin(), fresh.end());
    size_t off = 0;
    while (off < out.size()) {
      const ssize_t n = ::write(m, out.data() + off, out.size() - off);
      if (n <= 0) break;  // the host's buffer is full
      off += static_cast<size_t>(n);
    }
    out.erase(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(off));
    // No handshake: the rest is lost, as on a UART. With one, it waits, up to a bound.
    if (!flow_control_)
      out.clear();
    else if (out.size() > kFlowControlBuffer)
      out.erase(out.begin(), out.end() - static_cast<std::ptrdiff_t>(kFlowControlBuffer));
  }
}

}  // namespace bisector::drivers::emulators
