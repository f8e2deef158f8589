// The Boost.Asio serial adapter. Reads run the io_context for at most the timeout, so a
// read never blocks past it and a vanished device (EIO, hang-up) comes back as an Error.
#include <bisector/drivers/serial_transport.h>

#include <boost/asio/io_context.hpp>
#include <boost/asio/serial_port.hpp>
#include <boost/asio/write.hpp>

#include <array>

namespace bisector::drivers {

namespace {

namespace asio = boost::asio;

class SerialTransport final : public ByteTransport {
 public:
  SerialTransport(const SerialOptions& o) : opts_(o), port_(io_) {}

  Status open() {
    boost::system::error_code ec;
    port_.open(opts_.path, ec);
    if (ec) return Error{"cannot open serial port: " + ec.message(), opts_.path, {}, {}};
    port_.set_option(asio::serial_port::baud_rate(opts_.baud), ec);
    if (!ec) port_.set_option(asio::serial_port::character_size(8), ec);
    if (!ec) port_.set_option(asio::serial_port::parity(asio::serial_port::parity::none), ec);
    if (!ec) port_.set_option(asio::serial_port::stop_bits(asio::serial_port::stop_bits::one), ec);
    if (!ec)
      port_.set_option(asio::serial_port::flow_control(asio::serial_port::flow_control::none), ec);
    if (ec) return Error{"cannot configure serial port: " + ec.message(), opts_.path, {}, {}};
    return {};
  }

  std::string describe() const override {
    return opts_.path + " " + std::to_string(opts_.baud) + " baud";
  }

  Status write(std::string_view bytes) override {
    boost::system::error_code ec;
    asio::write(port_, asio::buffer(bytes.data(), bytes.size()), ec);
    if (ec) return Error{"serial write failed: " + ec.message(), opts_.path, {}, {}};
    return {};
  }

  Result<size_t> read(std::vector<uint8_t>& out, std::chrono::milliseconds timeout) override {
    boost::system::error_code result = asio::error::would_block;
    size_t got = 0;
    port_.async_read_some(asio::buffer(buf_), [&](const boost::system::error_code& ec, size_t n) {
      result = ec;
      got = n;
    });
    io_.restart();
    io_.run_for(timeout);
    if (result == asio::error::would_block) {
      // Timed out: cancel and let the handler run before buf_ and the locals go away.
      port_.cancel();
      io_.restart();
      io_.run();
      if (result == asio::error::operation_aborted || result == asio::error::would_block) {
        out.insert(out.end(), buf_.begin(), buf_.begin() + static_cast<std::ptrdiff_t>(got));
        return got;
      }
    }
    if (result && got == 0)
      return Error{"serial read failed (device gone?): " + result.message(), opts_.path, {}, {}};
    out.insert(out.end(), buf_.begin(), buf_.begin() + static_cast<std::ptrdiff_t>(got));
    return got;
  }

 private:
  SerialOptions opts_;
  asio::io_context io_;
  asio::serial_port port_;
  std::array<uint8_t, 4096> buf_{};
};

}  // namespace

Result<std::unique_ptr<ByteTransport>> open_serial(const SerialOptions& opts) {
  auto t = std::make_unique<SerialTransport>(opts);
  if (Status s = t->open(); !s) return s.error();
  return std::unique_ptr<ByteTransport>(std::move(t));
}

}  // namespace bisector::drivers
