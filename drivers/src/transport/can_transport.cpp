// The SocketCAN adapter (linux/can.h) over a Boost.Asio stream descriptor.
#include <bisector/drivers/can_transport.h>

#include <boost/asio/io_context.hpp>
#include <boost/asio/posix/stream_descriptor.hpp>

#include <linux/can.h>
#if BISECTOR_WITH_SOCKETCAN
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/ioctl.h>
#endif
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace bisector::drivers {

namespace asio = boost::asio;
using canhub::CanFrame;

void to_wire(const CanFrame& f, unsigned char out[16]) {
  can_frame cf{};
  cf.can_id = f.id;
  if (f.error)
    cf.can_id = (f.id & CAN_ERR_MASK) | CAN_ERR_FLAG;
  else if (f.extended)
    cf.can_id = (f.id & CAN_EFF_MASK) | CAN_EFF_FLAG;
  else
    cf.can_id = f.id & CAN_SFF_MASK;
  if (f.rtr) cf.can_id |= CAN_RTR_FLAG;
  cf.can_dlc = f.dlc > 8 ? 8 : f.dlc;
  std::memcpy(cf.data, f.data.data(), 8);
  static_assert(sizeof(can_frame) == 16);
  std::memcpy(out, &cf, 16);
}

CanFrame from_wire(const unsigned char in[16]) {
  can_frame cf;
  std::memcpy(&cf, in, 16);
  CanFrame f;
  f.error = cf.can_id & CAN_ERR_FLAG;
  f.extended = !f.error && (cf.can_id & CAN_EFF_FLAG);
  f.rtr = cf.can_id & CAN_RTR_FLAG;
  f.id = f.error      ? (cf.can_id & CAN_ERR_MASK)
         : f.extended ? (cf.can_id & CAN_EFF_MASK)
                      : (cf.can_id & CAN_SFF_MASK);
  f.dlc = cf.can_dlc > 8 ? 8 : cf.can_dlc;
  std::memcpy(f.data.data(), cf.data, 8);
  return f;
}

namespace {

class DescriptorCan final : public CanTransport {
 public:
  DescriptorCan(int fd, std::string name) : sd_(io_, fd), name_(std::move(name)) {
    sd_.non_blocking(true);
  }

  std::string describe() const override { return name_; }

  Result<size_t> read(std::vector<CanFrame>& out, std::chrono::milliseconds timeout) override {
    size_t got = 0;
    boost::system::error_code ec;
    // Take what is already there without touching the reactor.
    if (drain(out, got, ec)) return got;
    if (ec) return gone(ec);
    boost::system::error_code wait_ec = asio::error::would_block;
    sd_.async_wait(asio::posix::stream_descriptor::wait_read,
                   [&](const boost::system::error_code& e) { wait_ec = e; });
    io_.restart();
    io_.run_for(timeout);
    if (wait_ec == asio::error::would_block) {
      sd_.cancel();
      io_.restart();
      io_.run();
      return size_t{0};
    }
    if (wait_ec) return gone(wait_ec);
    drain(out, got, ec);
    if (got == 0 && ec) return gone(ec);
    return got;
  }

  Status write(const CanFrame& f) override {
    unsigned char w[16];
    to_wire(f, w);
    boost::system::error_code ec;
    sd_.write_some(asio::buffer(w, 16), ec);
    if (ec) return Error{"CAN write failed: " + ec.message(), name_, {}, {}};
    return {};
  }

 private:
  // Reads every frame already queued; true if any. One read is one frame (SocketCAN and
  // SOCK_SEQPACKET keep record boundaries).
  bool drain(std::vector<CanFrame>& out, size_t& got, boost::system::error_code& ec) {
    unsigned char buf[16];
    for (int i = 0; i < 4096; ++i) {
      const size_t n = sd_.read_some(asio::buffer(buf, sizeof buf), ec);
      if (ec) {
        if (ec == asio::error::would_block || ec == asio::error::try_again) ec = {};
        break;
      }
      if (n == 0) {
        ec = asio::error::eof;
        break;
      }
      if (n != 16) continue;  // not a classic can_frame (CAN FD MTU): not ours
      out.push_back(from_wire(buf));
      ++got;
    }
    return got > 0;
  }
  Error gone(const boost::system::error_code& ec) {
    return Error{"CAN read failed (interface down or peer gone): " + ec.message(), name_, {}, {}};
  }

  asio::io_context io_;
  asio::posix::stream_descriptor sd_;
  std::string name_;
};

}  // namespace

std::unique_ptr<CanTransport> adopt_can_descriptor(int fd, std::string name) {
  return std::make_unique<DescriptorCan>(fd, std::move(name));
}

bool socketcan_available() {
#if BISECTOR_WITH_SOCKETCAN
  const int s = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (s < 0) return false;
  ::close(s);
  return true;
#else
  return false;
#endif
}

Result<std::unique_ptr<CanTransport>> open_socketcan(const std::string& iface) {
#if BISECTOR_WITH_SOCKETCAN
  const int s = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (s < 0)
    return Error{std::string("cannot create a SocketCAN socket (does this kernel have AF_CAN? "
                             "modprobe can_raw): ") +
                     std::strerror(errno),
                 iface,
                 {},
                 {}};
  const can_filter filters[] = {
      {0x080, CAN_SFF_MASK | CAN_EFF_FLAG},
      {0x180, 0x7F0 | CAN_EFF_FLAG},
      {0x280, 0x7F0 | CAN_EFF_FLAG},
      {0x700, 0x780 | CAN_EFF_FLAG},
  };
  const can_err_mask_t err_mask = CAN_ERR_MASK;
  ifreq ifr{};
  std::strncpy(ifr.ifr_name, iface.c_str(), IFNAMSIZ - 1);
  if (::setsockopt(s, SOL_CAN_RAW, CAN_RAW_FILTER, filters, sizeof filters) != 0 ||
      ::setsockopt(s, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof err_mask) != 0 ||
      ::ioctl(s, SIOCGIFINDEX, &ifr) != 0) {
    const int e = errno;
    ::close(s);
    return Error{std::string("cannot set up CAN interface: ") + std::strerror(e), iface, {}, {}};
  }
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifr.ifr_ifindex;
  if (::bind(s, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    const int e = errno;
    ::close(s);
    return Error{std::string("cannot bind CAN socket: ") + std::strerror(e), iface, {}, {}};
  }
  return adopt_can_descriptor(s, "can:" + iface);
#else
  return Error{"this build has no SocketCAN support (BISECTOR_WITH_SOCKETCAN=OFF)", iface, {}, {}};
#endif
}

}  // namespace bisector::drivers
