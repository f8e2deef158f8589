// The libusb-1.0 adapter (the only file that includes libusb.h). One libusb context per open
// unit; an event thread keeps `transfers` bulk IN transfers in flight and hands their bytes
// to read(); writes are synchronous bulk OUT transfers, followed by a zero-length packet
// when their length is a multiple of wMaxPacketSize (else the unit waits for more).
#include <bisector/drivers/usb_transport.h>

#include <bisector/drivers/polhemus/usb_ids.h>

#if BISECTOR_WITH_LIBUSB
#include <libusb.h>
#endif

#include <atomic>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <thread>

namespace bisector::drivers {

using polhemus::kPolhemusVendor;
using polhemus::polhemus_product;

#if BISECTOR_WITH_LIBUSB

namespace {

std::string usb_err(int rc) {
  return std::string(libusb_error_name(rc)) + " (" +
         libusb_strerror(static_cast<libusb_error>(rc)) + ")";
}

std::string where_of(libusb_device* d, uint16_t pid) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "usb %03d/%03d %04x:%04x", libusb_get_bus_number(d),
                libusb_get_device_address(d), kPolhemusVendor, pid);
  return buf;
}

struct Endpoints {
  int interface = -1;
  uint8_t in = 0, out = 0;
  uint16_t out_mps = 64;
  int configuration = 1;
};

// The first interface with a bulk IN and a bulk OUT endpoint.
std::optional<Endpoints> find_endpoints(libusb_device* d) {
  libusb_config_descriptor* cfg = nullptr;
  if (libusb_get_active_config_descriptor(d, &cfg) != 0 &&
      libusb_get_config_descriptor(d, 0, &cfg) != 0)
    return std::nullopt;
  std::optional<Endpoints> found;
  for (int i = 0; i < cfg->bNumInterfaces && !found; ++i) {
    for (int a = 0; a < cfg->interface[i].num_altsetting && !found; ++a) {
      const libusb_interface_descriptor& id = cfg->interface[i].altsetting[a];
      Endpoints e;
      e.interface = id.bInterfaceNumber;
      e.configuration = cfg->bConfigurationValue;
      for (int k = 0; k < id.bNumEndpoints; ++k) {
        const libusb_endpoint_descriptor& ep = id.endpoint[k];
        if ((ep.bmAttributes & 0x3) != LIBUSB_TRANSFER_TYPE_BULK) continue;
        if (ep.bEndpointAddress & LIBUSB_ENDPOINT_IN) {
          if (!e.in) e.in = ep.bEndpointAddress;
        } else if (!e.out) {
          e.out = ep.bEndpointAddress;
          e.out_mps = ep.wMaxPacketSize;
        }
      }
      if (e.in && e.out) found = e;
    }
  }
  libusb_free_config_descriptor(cfg);
  return found;
}

std::string serial_of(libusb_device_handle* h, const libusb_device_descriptor& dd) {
  if (!dd.iSerialNumber) return {};
  unsigned char buf[128];
  const int n = libusb_get_string_descriptor_ascii(h, dd.iSerialNumber, buf, sizeof buf);
  return n > 0 ? std::string(reinterpret_cast<char*>(buf), static_cast<size_t>(n)) : std::string();
}

class UsbTransport final : public ByteTransport {
 public:
  ~UsbTransport() override { close(); }

  std::string describe() const override { return desc_; }

  Status write(std::string_view bytes) override {
    if (gone_) return Error{"device gone: " + gone_msg(), desc_, {}, {}};
    std::vector<unsigned char> data(bytes.begin(), bytes.end());
    size_t off = 0;
    while (off < data.size()) {
      int sent = 0;
      const int rc =
          libusb_bulk_transfer(h_, ep_.out, data.data() + off, static_cast<int>(data.size() - off),
                               &sent, write_timeout_);
      if (rc != 0) return Error{"USB write failed: " + usb_err(rc), desc_, {}, {}};
      off += static_cast<size_t>(sent);
    }
    if (!data.empty() && data.size() % ep_.out_mps == 0) {
      int sent = 0;
      const int rc = libusb_bulk_transfer(h_, ep_.out, nullptr, 0, &sent, write_timeout_);
      if (rc != 0) return Error{"USB zero-length packet failed: " + usb_err(rc), desc_, {}, {}};
    }
    return {};
  }

  Result<size_t> read(std::vector<uint8_t>& out, std::chrono::milliseconds timeout) override {
    std::unique_lock lock(mu_);
    cv_.wait_for(lock, timeout, [&] { return !rx_.empty() || gone_; });
    if (rx_.empty() && gone_) return Error{"device gone: " + gone_msg_, desc_, {}, {}};
    const size_t n = rx_.size();
    out.insert(out.end(), rx_.begin(), rx_.end());
    rx_.clear();
    return n;
  }

  Status open(const UsbOptions& o) {
    write_timeout_ = static_cast<unsigned>(o.write_timeout_ms);
    int rc = libusb_init(&ctx_);
    if (rc != 0) return Error{"libusb_init failed: " + usb_err(rc), "usb", {}, {}};
    libusb_device** list = nullptr;
    const ssize_t n = libusb_get_device_list(ctx_, &list);
    if (n < 0)
      return Error{"cannot list USB devices: " + usb_err(static_cast<int>(n)), "usb", {}, {}};
    std::string firmware_msg, open_msg;
    for (ssize_t i = 0; i < n && !h_; ++i) {
      libusb_device* d = list[i];
      libusb_device_descriptor dd;
      if (libusb_get_device_descriptor(d, &dd) != 0 || dd.idVendor != kPolhemusVendor) continue;
      const auto prod = polhemus_product(dd.idProduct);
      const std::string where = where_of(d, dd.idProduct);
      if (prod && prod->needs_firmware) {
        firmware_msg = "found a " + std::string(prod->name) + " at " + where +
                       ": its firmware is not loaded (load it with fxload, see docs/rig-setup.md)";
        continue;
      }
      libusb_device_handle* h = nullptr;
      rc = libusb_open(d, &h);
      if (rc != 0) {
        open_msg =
            "cannot open " + where + ": " + usb_err(rc) +
            (rc == LIBUSB_ERROR_ACCESS ? " - install the udev rule in docs/rig-setup.md" : "");
        continue;
      }
      const std::string serial = serial_of(h, dd);
      if (!o.serial.empty() && serial != o.serial) {
        libusb_close(h);
        continue;
      }
      const auto ep = find_endpoints(d);
      if (!ep) {
        libusb_close(h);
        open_msg = where + " has no bulk IN/OUT endpoint pair";
        continue;
      }
      h_ = h;
      ep_ = *ep;
      desc_ = std::string(prod ? prod->name : "Polhemus (unknown product)") + " " + where +
              (serial.empty() ? "" : " serial " + serial);
      pid_ = dd.idProduct;
      bus_ = libusb_get_bus_number(d);
      address_ = libusb_get_device_address(d);
    }
    libusb_free_device_list(list, 1);
    if (!h_) {
      if (!open_msg.empty()) return Error{open_msg, "usb", {}, {}};
      if (!firmware_msg.empty()) return Error{firmware_msg, "usb", {}, {}};
      return Error{o.serial.empty() ? "no Polhemus device (vendor 0f44) on USB"
                                    : "no Polhemus device with serial " + o.serial + " on USB",
                   "usb",
                   {},
                   {}};
    }
    int current = 0;
    if (libusb_get_configuration(h_, &current) == 0 && current != ep_.configuration)
      libusb_set_configuration(h_, ep_.configuration);
    libusb_set_auto_detach_kernel_driver(h_, 1);
    rc = libusb_claim_interface(h_, ep_.interface);
    if (rc != 0)
      return Error{"cannot claim interface: " + usb_err(rc) +
                       (rc == LIBUSB_ERROR_BUSY ? " (another program has the unit)" : ""),
                   desc_,
                   {},
                   {}};
    claimed_ = true;
    if (libusb_has_capability(LIBUSB_CAP_HAS_HOTPLUG)) {
      libusb_hotplug_register_callback(ctx_, LIBUSB_HOTPLUG_EVENT_DEVICE_LEFT, 0, kPolhemusVendor,
                                       pid_, LIBUSB_HOTPLUG_MATCH_ANY, &UsbTransport::on_hotplug,
                                       this, &hotplug_);
    }
    for (unsigned k = 0; k < o.transfers; ++k) {
      libusb_transfer* x = libusb_alloc_transfer(0);
      // LIBUSB_TRANSFER_FREE_BUFFER makes libusb free() the buffer: it must come from malloc.
      auto* buf = static_cast<unsigned char*>(std::malloc(o.transfer_size));
      if (!x || !buf) {
        libusb_free_transfer(x);
        std::free(buf);
        throw BisectorError("cannot allocate a USB transfer of " + std::to_string(o.transfer_size) + " bytes");
      }
      libusb_fill_bulk_transfer(x, h_, ep_.in, buf, static_cast<int>(o.transfer_size),
                                &UsbTransport::on_transfer, this, 0);
      x->flags |= LIBUSB_TRANSFER_FREE_BUFFER;
      xfers_.push_back(x);
      if ((rc = libusb_submit_transfer(x)) == 0)
        ++in_flight_;
      else
        return Error{"cannot start bulk reads: " + usb_err(rc), desc_, {}, {}};
    }
    events_ = std::thread([this] {
      while (!closing_ || in_flight_ > 0) {
        timeval tv{0, 50000};
        libusb_handle_events_timeout_completed(ctx_, &tv, nullptr);
        recover_stalls();
        // A transfer resubmitted just as close() cancelled the others is cancelled here.
        if (closing_)
          for (auto* x : xfers_) libusb_cancel_transfer(x);
      }
    });
    return {};
  }

 private:
  static void LIBUSB_CALL on_transfer(libusb_transfer* x) {
    auto* self = static_cast<UsbTransport*>(x->user_data);
    self->transfer_done(x);
  }
  // Called for every unit of our vendor and product that leaves: only ours is gone (a second
  // identical unit unplugged is not this one). libusb keeps one libusb_device per attached
  // device in a context, so the pointer names it; bus number and address say the same.
  static int LIBUSB_CALL on_hotplug(libusb_context*, libusb_device* d, libusb_hotplug_event,
                                    void* user) {
    auto* self = static_cast<UsbTransport*>(user);
    if (self->is_this_unit(d)) self->mark_gone("unplugged");
    return 0;
  }
  bool is_this_unit(libusb_device* d) const {
    if (!h_ || !d) return false;
    libusb_device* mine = libusb_get_device(h_);
    return d == mine || (libusb_get_bus_number(d) == bus_ && libusb_get_device_address(d) == address_);
  }

  void transfer_done(libusb_transfer* x) {
    switch (x->status) {
      case LIBUSB_TRANSFER_COMPLETED:
        if (x->actual_length > 0) {
          std::lock_guard lock(mu_);
          rx_.insert(rx_.end(), x->buffer, x->buffer + x->actual_length);
        }
        cv_.notify_all();
        break;
      case LIBUSB_TRANSFER_TIMED_OUT:
        break;
      case LIBUSB_TRANSFER_CANCELLED:
        --in_flight_;
        return;
      case LIBUSB_TRANSFER_STALL:
        // libusb_clear_halt is a blocking control request: not from a callback (it would
        // hold up event handling). The event thread clears the halt after this returns and
        // resubmits the transfer (recover_stalls); until then it stays counted in flight.
        stalled_.push_back(x);
        return;
      default:  // NO_DEVICE, ERROR, OVERFLOW
        mark_gone(x->status == LIBUSB_TRANSFER_NO_DEVICE ? "unplugged" : "transfer error");
        --in_flight_;
        return;
    }
    if (closing_ || libusb_submit_transfer(x) != 0) {
      if (!closing_) mark_gone("cannot resubmit bulk read");
      --in_flight_;
    }
  }

  // On the event thread, between event handling calls: clears the IN endpoint's halt once for
  // the transfers that stalled, then resubmits them.
  void recover_stalls() {
    if (stalled_.empty()) return;
    std::vector<libusb_transfer*> xs;
    xs.swap(stalled_);
    if (!closing_) {
      if (const int rc = libusb_clear_halt(h_, ep_.in); rc != 0) {
        mark_gone(rc == LIBUSB_ERROR_NO_DEVICE ? "unplugged" : "cannot clear a stalled endpoint");
        in_flight_ -= static_cast<int>(xs.size());
        return;
      }
    }
    for (libusb_transfer* x : xs) {
      if (closing_ || libusb_submit_transfer(x) != 0) {
        if (!closing_) mark_gone("cannot resubmit bulk read");
        --in_flight_;
      }
    }
  }

  void mark_gone(const char* why) {
    {
      std::lock_guard lock(mu_);
      if (!gone_) gone_msg_ = why;
      gone_ = true;
    }
    cv_.notify_all();
  }
  std::string gone_msg() {
    std::lock_guard lock(mu_);
    return gone_msg_;
  }

  void close() {
    if (!ctx_) return;
    closing_ = true;
    for (auto* x : xfers_) libusb_cancel_transfer(x);
    if (events_.joinable()) events_.join();
    for (int i = 0; i < 40 && in_flight_ > 0; ++i) {  // open failed before the event thread
      timeval tv{0, 50000};
      libusb_handle_events_timeout_completed(ctx_, &tv, nullptr);
      recover_stalls();
    }
    for (auto* x : xfers_) libusb_free_transfer(x);
    xfers_.clear();
    if (hotplug_) libusb_hotplug_deregister_callback(ctx_, hotplug_);
    if (h_) {
      if (claimed_) libusb_release_interface(h_, ep_.interface);
      libusb_close(h_);
    }
    libusb_exit(ctx_);
    ctx_ = nullptr;
    h_ = nullptr;
  }

  libusb_context* ctx_ = nullptr;
  libusb_device_handle* h_ = nullptr;
  Endpoints ep_;
  uint16_t pid_ = 0;
  uint8_t bus_ = 0, address_ = 0;
  std::vector<libusb_transfer*> stalled_;  // event thread only: waiting for the halt to clear
  unsigned write_timeout_ = 1000;
  bool claimed_ = false;
  libusb_hotplug_callback_handle hotplug_ = 0;
  std::vector<libusb_transfer*> xfers_;
  std::atomic<int> in_flight_{0};
  std::atomic<bool> closing_{false};
  std::thread events_;
  std::string desc_ = "usb";
  std::mutex mu_;
  std::condition_variable cv_;
  std::vector<uint8_t> rx_;
  bool gone_ = false;
  std::string gone_msg_;
};

}  // namespace

bool usb_backend_available() { return true; }

Result<std::vector<UsbDeviceInfo>> list_polhemus_usb() {
  libusb_context* ctx = nullptr;
  if (int rc = libusb_init(&ctx); rc != 0)
    return Error{"libusb_init failed: " + usb_err(rc), "usb", {}, {}};
  libusb_device** list = nullptr;
  const ssize_t n = libusb_get_device_list(ctx, &list);
  std::vector<UsbDeviceInfo> out;
  for (ssize_t i = 0; i < n; ++i) {
    libusb_device_descriptor dd;
    if (libusb_get_device_descriptor(list[i], &dd) != 0 || dd.idVendor != kPolhemusVendor) continue;
    UsbDeviceInfo info;
    info.vendor_id = dd.idVendor;
    info.product_id = dd.idProduct;
    const auto p = polhemus_product(dd.idProduct);
    info.product = p ? std::string(p->name) : "unknown Polhemus product";
    info.needs_firmware = p && p->needs_firmware;
    info.bus = libusb_get_bus_number(list[i]);
    info.address = libusb_get_device_address(list[i]);
    libusb_device_handle* h = nullptr;
    if (libusb_open(list[i], &h) == 0) {
      info.serial = serial_of(h, dd);
      libusb_close(h);
    }
    out.push_back(info);
  }
  if (n >= 0) libusb_free_device_list(list, 1);
  libusb_exit(ctx);
  return out;
}

Result<std::unique_ptr<ByteTransport>> open_polhemus_usb(const UsbOptions& opts) {
  auto t = std::make_unique<UsbTransport>();
  if (Status s = t->open(opts); !s) return s.error();
  return std::unique_ptr<ByteTransport>(std::move(t));
}

#else  // no libusb

bool usb_backend_available() { return false; }
Result<std::vector<UsbDeviceInfo>> list_polhemus_usb() {
  return Error{"this build has no USB support (BISECTOR_WITH_LIBUSB=OFF)", "usb", {}, {}};
}
Result<std::unique_ptr<ByteTransport>> open_polhemus_usb(const UsbOptions&) {
  return Error{"this build has no USB support (BISECTOR_WITH_LIBUSB=OFF)", "usb", {}, {}};
}

#endif

}  // namespace bisector::drivers
