// --source specs for hardware and device logs (see open.h), and the driver source table.
#include <bisector/drivers/open.h>

#include <bisector/drivers/canhub/can_source.h>
#include <bisector/drivers/offline_sources.h>
#include <bisector/drivers/polhemus/polhemus_source.h>
#include <bisector/drivers/serial_transport.h>
#include <bisector/drivers/usb_transport.h>

#include <cstdlib>

namespace bisector::drivers {

Result<ParsedSpec> parse_spec(const std::string& spec, const std::string& prefix) {
  if (spec.rfind(prefix, 0) != 0) return Error{"expected a '" + prefix + "' source", spec, {}, {}};
  std::string rest = spec.substr(prefix.size());
  if (!rest.empty() && rest[0] == ':') rest.erase(0, 1);
  ParsedSpec p;
  const auto q = rest.find('?');
  p.body = rest.substr(0, q);
  if (q == std::string::npos) return p;
  std::string opts = rest.substr(q + 1);
  size_t i = 0;
  while (i <= opts.size()) {
    const size_t amp = std::min(opts.find('&', i), opts.size());
    const std::string kv = opts.substr(i, amp - i);
    if (!kv.empty()) {
      const auto eq = kv.find('=');
      if (eq == std::string::npos || eq == 0)
        return Error{"option '" + kv + "' is not key=value", spec, {}, {}};
      p.options[kv.substr(0, eq)] = kv.substr(eq + 1);
    }
    i = amp + 1;
  }
  return p;
}

namespace {

Result<double> number(const ParsedSpec& p, const std::string& key, double def,
                      const std::string& spec) {
  auto it = p.options.find(key);
  if (it == p.options.end()) return def;
  char* end = nullptr;
  const double v = std::strtod(it->second.c_str(), &end);
  if (end == it->second.c_str() || *end != '\0' || v < 0)
    return Error{
        "option " + key + "=" + it->second + " is not a non-negative number", spec, {}, {}};
  return v;
}

Status only(const ParsedSpec& p, std::initializer_list<const char*> keys, const std::string& spec) {
  for (const auto& [k, v] : p.options) {
    bool ok = false;
    for (const char* a : keys) ok = ok || k == a;
    if (!ok) return Error{"unknown option '" + k + "'", spec, {}, {}};
  }
  return {};
}

}  // namespace

Result<std::unique_ptr<Source>> open_polhemus_usb_spec(const std::string& spec) {
  auto p = parse_spec(spec, "polhemus-usb");
  if (!p) return p.error();
  if (Status s = only(*p, {}, spec); !s) return s.error();
  UsbOptions o;
  o.serial = p->body;
  auto first = open_polhemus_usb(o);
  if (!first) return first.error();
  polhemus::PolhemusOptions po;
  po.name = "polhemus-usb" + (o.serial.empty() ? "" : ":" + o.serial);
  return std::unique_ptr<Source>(
      new polhemus::PolhemusSource([o] { return open_polhemus_usb(o); }, std::move(*first), po));
}

Result<std::unique_ptr<Source>> open_polhemus_serial_spec(const std::string& spec) {
  auto p = parse_spec(spec, "polhemus-serial");
  if (!p) return p.error();
  if (Status s = only(*p, {"baud"}, spec); !s) return s.error();
  if (p->body.empty())
    return Error{"polhemus-serial needs a port: polhemus-serial:/dev/ttyUSB0", spec, {}, {}};
  auto baud = number(*p, "baud", 115200, spec);
  if (!baud) return baud.error();
  SerialOptions so{p->body, static_cast<unsigned>(*baud)};
  auto first = open_serial(so);
  if (!first) return first.error();
  polhemus::PolhemusOptions po;
  po.name = "polhemus-serial:" + so.path;
  return std::unique_ptr<Source>(
      new polhemus::PolhemusSource([so] { return open_serial(so); }, std::move(*first), po));
}

Result<std::unique_ptr<Source>> open_can_spec(const std::string& spec) {
  auto p = parse_spec(spec, "can");
  if (!p) return p.error();
  if (Status s = only(*p, {"candump"}, spec); !s) return s.error();
  if (p->body.empty()) return Error{"can needs an interface: can:can0", spec, {}, {}};
  const std::string iface = p->body;
  auto first = open_socketcan(iface);
  if (!first) return first.error();
  canhub::CanHubOptions co;
  co.name = "can:" + iface;
  co.iface = iface;
  if (auto it = p->options.find("candump"); it != p->options.end()) co.candump_path = it->second;
  try {
    return std::unique_ptr<Source>(
        new canhub::CanHubSource([iface] { return open_socketcan(iface); }, std::move(*first), co));
  } catch (const BisectorError& e) {
    return e.error();
  }
}

Result<std::unique_ptr<Source>> open_polhemus_raw_spec(const std::string& spec) {
  auto p = parse_spec(spec, "polhemus-raw");
  if (!p) return p.error();
  if (Status s = only(*p, {"factor"}, spec); !s) return s.error();
  auto f = number(*p, "factor", 1.0, spec);
  if (!f) return f.error();
  return open_polhemus_raw(p->body, {*f, {}});
}

Result<std::unique_ptr<Source>> open_candump_spec(const std::string& spec) {
  auto p = parse_spec(spec, "candump");
  if (!p) return p.error();
  if (Status s = only(*p, {"factor", "candump"}, spec); !s) return s.error();
  auto f = number(*p, "factor", 1.0, spec);
  if (!f) return f.error();
  OfflineOptions o{*f, {}};
  if (auto it = p->options.find("candump"); it != p->options.end()) o.candump_path = it->second;
  return open_candump(p->body, o);
}

Result<std::string> with_candump_log(const std::string& spec, const std::string& log_path) {
  if (spec.rfind("can:", 0) != 0 && spec.rfind("candump:", 0) != 0)
    return Error{
        "a candump log can only be written from a CAN source (can:IFACE or "
        "candump:FILE)",
        spec,
        {},
        {}};
  if (log_path.empty() || log_path.find_first_of("&?") != std::string::npos)
    return Error{"the candump log path must be non-empty, without '&' or '?'", log_path, {}, {}};
  auto p = parse_spec(spec, spec.rfind("can:", 0) == 0 ? "can" : "candump");
  if (!p) return p.error();
  if (p->options.count("candump"))
    return Error{
        "the source already names a candump log (candump=" + p->options.at("candump") + ")",
        spec,
        {},
        {}};
  return spec + (spec.find('?') == std::string::npos ? "?" : "&") + "candump=" + log_path;
}

const std::vector<DriverSourceKind>& driver_source_kinds() {
  static const std::vector<DriverSourceKind> kinds = {
      {"polhemus-usb",
       "polhemus-usb[:SERIAL]  a Polhemus Liberty/Patriot/Latus on USB (vendor 0f44)",
       &open_polhemus_usb_spec},
      {"polhemus-serial:",
       "polhemus-serial:PORT[?baud=115200]  a Polhemus on RS-232 (e.g. /dev/ttyUSB0)",
       &open_polhemus_serial_spec},
      {"polhemus-raw:", "polhemus-raw:FILE[?factor=F]  a raw byte dump of a Polhemus (offline)",
       &open_polhemus_raw_spec},
      {"can:",
       "can:IFACE[?candump=LOG]  the CAN sensor hub on SocketCAN (candump= also logs the frames)",
       &open_can_spec},
      {"candump:",
       "candump:FILE[?factor=F&candump=LOG]  a can-utils candump -l log of the hub (offline; "
       "candump= copies the frames read)",
       &open_candump_spec},
  };
  return kinds;
}

Result<std::unique_ptr<Source>> open_driver_source(const std::string& spec) {
  for (const auto& k : driver_source_kinds())
    if (spec.rfind(k.prefix, 0) == 0) return k.open(spec);
  return Error{
      "not a driver source (polhemus-usb, polhemus-serial:, polhemus-raw:, can:, candump:)",
      spec,
      {},
      {}};
}

}  // namespace bisector::drivers
