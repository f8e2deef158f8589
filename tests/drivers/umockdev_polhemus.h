// The emulated Polhemus behind the real libusb code: a umockdev test bed with a USB device
// (vendor 0f44, product ff12 or a pre-firmware id, bulk OUT 0x04 / IN 0x88) whose usbfs
// ioctls (SUBMITURB, REAPURB, DISCARDURB, ...) are answered by an EmulatedPolhemus, after
// libusb's own tests/umockdev.c. The test binary must load libumockdev-preload (see
// extra.cmake).
#pragma once

#include <bisector/drivers/emulators/polhemus_device.h>
#include <bisector/drivers/source.h>

#include <glib.h>
#include <linux/ioctl.h>
#include <linux/usbdevice_fs.h>
#include <umockdev.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <deque>
#include <memory>
#include <mutex>
#include <string>

namespace bisector::drivers::test {

/// Where an emulated unit sits: device number `devnum` on bus 1, port `port`, with this serial.
/// A second unit shares the first one's test bed (`same_bus_as`).
struct UsbUnit {
  int devnum = 2;
  int port = 1;
  std::string serial = "LY0042";
};

class UmockdevPolhemus {
 public:
  explicit UmockdevPolhemus(std::shared_ptr<emulators::EmulatedPolhemus> dev, uint16_t pid = 0xff12,
                            UsbUnit unit = {}, UmockdevPolhemus* same_bus_as = nullptr)
      : dev_(std::move(dev)), pid_(pid), unit_(std::move(unit)) {
    char node[32];
    std::snprintf(node, sizeof node, "/dev/bus/usb/001/%03d", unit_.devnum);
    devnode_ = node;
    testbed_ = same_bus_as ? UMOCKDEV_TESTBED(g_object_ref(same_bus_as->testbed_)) : umockdev_testbed_new();
    handler_ = umockdev_ioctl_base_new();
    g_signal_connect_after(handler_, "handle-ioctl", G_CALLBACK(&UmockdevPolhemus::on_ioctl), this);
    plug();
  }
  ~UmockdevPolhemus() {
    unplug();
    g_clear_object(&handler_);
    g_clear_object(&testbed_);
  }

  /// The unit disappears: pending and future URBs fail with ENODEV, the device is removed.
  void unplug() {
    {
      std::lock_guard lock(mu_);
      if (gone_) return;
      gone_ = true;
    }
    umockdev_testbed_uevent(testbed_, syspath_.c_str(), "remove");
    umockdev_testbed_remove_device(testbed_, syspath_.c_str());
    umockdev_testbed_detach_ioctl(testbed_, devnode_.c_str(), nullptr);
  }
  /// The unit comes back (power-on defaults).
  void plug() {
    {
      std::lock_guard lock(mu_);
      for (auto* q : {&flying_in_, &done_, &discarded_}) {
        for (auto* d : *q) g_object_unref(d);
        q->clear();
      }
      pending_.clear();
      gone_ = false;
    }
    dev_->power_cycle();
    umockdev_testbed_attach_ioctl(testbed_, devnode_.c_str(), handler_, nullptr);
    char pid[5];
    std::snprintf(pid, sizeof pid, "%02x%02x", pid_ & 0xff, pid_ >> 8);
    // Device: USB 2.0, ep0 64, vid 0f44, pid, iSerialNumber 3, one configuration;
    // configuration 1: interface 0 (vendor class) with bulk OUT 0x04 and IN 0x88, 64 bytes.
    std::string d = "1201000200000040440f" + std::string(pid) +
                    "0001010203010902200001010080320904000002ff0000000705040240000007058802400000";
    char num[4];
    std::snprintf(num, sizeof num, "%03d", unit_.devnum);
    const std::string sys = "/devices/usb1/1-" + std::to_string(unit_.port);
    const std::string s =
        "P: " + sys + "\nN: bus/usb/001/" + num + "\nE: SUBSYSTEM=usb\nE: DRIVER=usb\nE: BUSNUM=001\n"
        "E: DEVNUM=" + num + "\nE: DEVNAME=" + devnode_ + "\nE: DEVTYPE=usb_device\n"
        "A: bConfigurationValue=1\\n\nA: busnum=1\\n\nA: devnum=" + std::to_string(unit_.devnum) +
        "\\n\nA: speed=12\\n\nH: descriptors=" + d + "\n";
    umockdev_testbed_add_from_string(testbed_, s.c_str(), nullptr);
    syspath_ = "/sys" + sys;
  }

  size_t zero_length_packets() const {
    std::lock_guard lock(mu_);
    return zlps_;
  }
  size_t out_bytes() const {
    std::lock_guard lock(mu_);
    return out_bytes_;
  }
  /// The next bulk IN read ends in a stall (the endpoint halts) until the host clears it.
  void stall_next_in() {
    std::lock_guard lock(mu_);
    stall_in_ = true;
  }
  /// CLEAR_HALT requests the host sent while the unit was plugged in.
  size_t halts_cleared() const {
    std::lock_guard lock(mu_);
    return clear_halts_;
  }

 private:
  static gboolean on_ioctl(UMockdevIoctlBase*, UMockdevIoctlClient* client, gpointer self) {
    return static_cast<UmockdevPolhemus*>(self)->handle(client);
  }

  static int reap(UMockdevIoctlClient* client, UMockdevIoctlData* arg,
                  UMockdevIoctlData* urb_data) {
    UMockdevIoctlData* ptr = umockdev_ioctl_data_resolve(arg, 0, sizeof(gpointer), nullptr);
    umockdev_ioctl_data_set_ptr(ptr, 0, urb_data);
    umockdev_ioctl_client_complete(client, 0, 0);
    g_object_unref(ptr);
    g_object_unref(urb_data);
    return TRUE;
  }

  gboolean handle(UMockdevIoctlClient* client) {
    std::lock_guard lock(mu_);
    const gulong request = umockdev_ioctl_client_get_request(client);
    UMockdevIoctlData* arg = umockdev_ioctl_client_get_arg(client);
    switch (request) {
      case USBDEVFS_GET_CAPABILITIES: {
        UMockdevIoctlData* d = umockdev_ioctl_data_resolve(arg, 0, sizeof(guint32), nullptr);
        *reinterpret_cast<guint32*>(d->data) =
            USBDEVFS_CAP_BULK_CONTINUATION | USBDEVFS_CAP_NO_PACKET_SIZE_LIM |
            USBDEVFS_CAP_REAP_AFTER_DISCONNECT | USBDEVFS_CAP_ZERO_PACKET;
        umockdev_ioctl_client_complete(client, 0, 0);
        g_object_unref(d);
        return TRUE;
      }
      case USBDEVFS_CLEAR_HALT:
        if (!gone_) {
          ++clear_halts_;
          halted_ = false;
        }
        [[fallthrough]];
      case USBDEVFS_CLAIMINTERFACE:
      case USBDEVFS_RELEASEINTERFACE:
      case USBDEVFS_RESET:
      case USBDEVFS_RESETEP:
      case USBDEVFS_DISCONNECT_CLAIM:
      case USBDEVFS_IOCTL:
        if (gone_)
          umockdev_ioctl_client_complete(client, -1, ENODEV);
        else
          umockdev_ioctl_client_complete(client, 0, 0);
        return TRUE;
      case USBDEVFS_GETDRIVER:
        umockdev_ioctl_client_complete(client, -1, ENODATA);
        return TRUE;
      case USBDEVFS_SUBMITURB: {
        if (gone_) {
          umockdev_ioctl_client_complete(client, -1, ENODEV);
          return TRUE;
        }
        UMockdevIoctlData* urb_data =
            umockdev_ioctl_data_resolve(arg, 0, sizeof(usbdevfs_urb), nullptr);
        if (!urb_data) {
          umockdev_ioctl_client_complete(client, -1, EFAULT);
          return TRUE;
        }
        auto* urb = reinterpret_cast<usbdevfs_urb*>(urb_data->data);
        // A zero-length packet has no buffer to resolve.
        UMockdevIoctlData* buf =
            urb->buffer_length > 0
                ? umockdev_ioctl_data_resolve(urb_data, G_STRUCT_OFFSET(usbdevfs_urb, buffer),
                                              static_cast<gsize>(urb->buffer_length), nullptr)
                : nullptr;
        if (urb->type == USBDEVFS_URB_TYPE_CONTROL) {
          if (buf) answer_control(urb, buf->data);
          done_.push_back(urb_data);
        } else if (!(urb->endpoint & 0x80)) {
          if (urb->buffer_length == 0) ++zlps_;
          out_bytes_ += static_cast<size_t>(urb->buffer_length);
          if (buf)
            dev_->receive({buf->data, static_cast<size_t>(urb->buffer_length)}, steady_seconds());
          urb->actual_length = urb->buffer_length;
          urb->status = 0;
          done_.push_back(urb_data);
        } else {
          flying_in_.push_back(urb_data);
        }
        if (buf) g_object_unref(buf);
        umockdev_ioctl_client_complete(client, 0, 0);
        return TRUE;
      }
      case USBDEVFS_REAPURB:
      case USBDEVFS_REAPURBNDELAY: {
        if (!done_.empty()) {
          UMockdevIoctlData* u = done_.front();
          done_.pop_front();
          return reap(client, arg, u);
        }
        if (!discarded_.empty()) {
          UMockdevIoctlData* u = discarded_.front();
          discarded_.pop_front();
          reinterpret_cast<usbdevfs_urb*>(u->data)->status = -ENOENT;
          return reap(client, arg, u);
        }
        if (gone_ && !flying_in_.empty()) {
          UMockdevIoctlData* u = flying_in_.front();
          flying_in_.pop_front();
          reinterpret_cast<usbdevfs_urb*>(u->data)->status = -ESHUTDOWN;
          return reap(client, arg, u);
        }
        if (gone_) {
          umockdev_ioctl_client_complete(client, -1, ENODEV);
          return TRUE;
        }
        if (!flying_in_.empty() && stall_in_) {
          // A halted bulk endpoint: the read ends with -EPIPE (libusb: TRANSFER_STALL).
          stall_in_ = false;
          halted_ = true;
          UMockdevIoctlData* u = flying_in_.front();
          flying_in_.pop_front();
          auto* urb = reinterpret_cast<usbdevfs_urb*>(u->data);
          urb->actual_length = 0;
          urb->status = -EPIPE;
          return reap(client, arg, u);
        }
        if (!flying_in_.empty() && !halted_) {
          const auto more = dev_->poll(steady_seconds());
          pending_.insert(pending_.end(), more.begin(), more.end());
          if (!pending_.empty()) {
            UMockdevIoctlData* u = flying_in_.front();
            flying_in_.pop_front();
            auto* urb = reinterpret_cast<usbdevfs_urb*>(u->data);
            const size_t n = std::min(pending_.size(), static_cast<size_t>(urb->buffer_length));
            // Same address space: the URB's buffer pointer is the caller's memory.
            std::copy(pending_.begin(), pending_.begin() + static_cast<std::ptrdiff_t>(n),
                      static_cast<unsigned char*>(urb->buffer));
            pending_.erase(pending_.begin(), pending_.begin() + static_cast<std::ptrdiff_t>(n));
            urb->actual_length = static_cast<int>(n);
            urb->status = 0;
            return reap(client, arg, u);
          }
        }
        umockdev_ioctl_client_complete(client, -1, EAGAIN);
        return TRUE;
      }
      case USBDEVFS_DISCARDURB: {
        const gulong addr = reinterpret_cast<gulong>(*reinterpret_cast<void**>(arg->data));
        auto it = std::find_if(flying_in_.begin(), flying_in_.end(),
                               [&](UMockdevIoctlData* d) { return d->client_addr == addr; });
        if (it != flying_in_.end()) {
          discarded_.push_back(*it);
          flying_in_.erase(it);
          umockdev_ioctl_client_complete(client, 0, 0);
        } else {
          umockdev_ioctl_client_complete(client, -1, EINVAL);
        }
        return TRUE;
      }
      default:
        return FALSE;
    }
  }

  // GET_DESCRIPTOR(string): language 0x0409, 1 "Polhemus", 2 "Liberty", 3 serial.
  void answer_control(usbdevfs_urb* urb, unsigned char* buf) {
    const unsigned char* setup = buf;
    const int wlen = setup[6] | (setup[7] << 8);
    std::vector<unsigned char> reply;
    if (setup[1] == 6 && setup[3] == 3) {
      const int idx = setup[2];
      if (idx == 0) {
        reply = {4, 3, 0x09, 0x04};
      } else {
        const char* s = idx == 1 ? "Polhemus" : idx == 2 ? "Liberty" : unit_.serial.c_str();
        reply.push_back(static_cast<unsigned char>(2 + 2 * std::strlen(s)));
        reply.push_back(3);
        for (const char* p = s; *p; ++p) {
          reply.push_back(static_cast<unsigned char>(*p));
          reply.push_back(0);
        }
      }
    }
    const size_t n = std::min(reply.size(), static_cast<size_t>(wlen));
    std::memcpy(static_cast<unsigned char*>(urb->buffer) + 8, reply.data(), n);
    urb->actual_length = static_cast<int>(n);
    urb->status = reply.empty() ? -EPIPE : 0;
  }

  std::shared_ptr<emulators::EmulatedPolhemus> dev_;
  uint16_t pid_;
  UsbUnit unit_;
  std::string devnode_;
  UMockdevTestbed* testbed_ = nullptr;
  UMockdevIoctlBase* handler_ = nullptr;
  std::string syspath_;
  mutable std::mutex mu_;
  bool gone_ = true;
  std::deque<UMockdevIoctlData*> flying_in_, done_, discarded_;
  std::vector<uint8_t> pending_;
  size_t zlps_ = 0, out_bytes_ = 0;
  bool stall_in_ = false, halted_ = false;
  size_t clear_halts_ = 0;
};

}  // namespace bisector::drivers::test
