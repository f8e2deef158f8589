// The monitor's command-line plumbing (setup.h).
#include <bisector/monitor/setup.h>

#include <bisector/replay/session.h>

#include <charconv>
#include <cstdio>
#include <cstdlib>
#include <fstream>

namespace bisector::monitor {

Result<ServerOptions> parse_listen(const std::string& spec) {
  ServerOptions o;
  std::string port = spec;
  if (const auto colon = spec.rfind(':'); colon != std::string::npos) {
    std::string addr = spec.substr(0, colon);
    if (addr.size() >= 2 && addr.front() == '[' && addr.back() == ']') addr = addr.substr(1, addr.size() - 2);
    if (addr.empty()) return Error{"no address before ':' in '" + spec + "'", "--monitor", {}, {}};
    o.address = addr;
    port = spec.substr(colon + 1);
  }
  unsigned v = 0;
  const auto [p, ec] = std::from_chars(port.data(), port.data() + port.size(), v);
  if (port.empty() || ec != std::errc() || p != port.data() + port.size() || v > 65535)
    return Error{"'" + port + "' is not a port (0..65535; 0: any free one)", "--monitor", {}, {}};
  o.port = static_cast<uint16_t>(v);
  return o;
}

ServerOptions server_options(const std::string& spec, const std::string& token_file, bool* generated) {
  if (generated) *generated = false;
  auto o = parse_listen(spec);
  if (!o) throw BisectorError(o.error());
  if (!token_file.empty()) {
    std::ifstream in(token_file);
    if (!in) throw BisectorError(Error{"cannot read the token file", token_file, {}, {}});
    std::getline(in, o->token);
    while (!o->token.empty() && (o->token.back() == '\r' || o->token.back() == ' ')) o->token.pop_back();
    if (o->token.size() < 16) throw BisectorError(Error{"the token must have at least 16 characters", token_file, {}, {}});
  } else if (const char* e = std::getenv("BISECTOR_MONITOR_TOKEN"); e && *e) {
    o->token = e;
  } else if (!is_loopback(o->address)) {
    o->token = generate_token();
    if (generated) *generated = true;
  }
  o->web_dir = find_web_dir();
  return *o;
}

RigConfig rig_for_source(const std::string& source, const std::string& rig_path) {
  if (!rig_path.empty()) {
    auto r = load_rig(rig_path);
    if (!r) throw BisectorError(r.error());
    return *r;
  }
  const std::string prefix = "replay:";
  if (source.rfind(prefix, 0) == 0) {
    const std::string file = source.substr(prefix.size(), source.find('?') - prefix.size());
    auto reader = replay::SessionReader::open(file);
    if (!reader) throw BisectorError(reader.error());
    return (*reader)->header().rig;
  }
  return default_rig();
}

void announce(const Server& s, bool token_generated, const std::string& mode) {
  std::string url = s.url();
  if (!token_generated) url = url.substr(0, url.find('?'));
  std::fprintf(stderr, "monitor (%s): open %s\n", mode.c_str(), url.c_str());
  if (!token_generated && url != s.url()) std::fprintf(stderr, "monitor: add ?token=<your token> to open it\n");
  std::fflush(stderr);
}

}  // namespace bisector::monitor
