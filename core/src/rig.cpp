// Loading, validating and writing rig configurations (TOML, toml++).
#include <bisector/rig.h>

#include <bisector/toml_util.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <set>
#include <sstream>

namespace bisector {
namespace {

using config_detail::get_number;
using config_detail::get_string;
using config_detail::key_error;
using config_detail::reject_unknown;

double unit_scale(const std::string& units, const std::string& source, const toml::node* n) {
  if (units == "m") return 1.0;
  if (units == "cm") return 0.01;
  if (units == "mm") return 0.001;
  if (units == "in") return 0.0254;
  throw key_error(source, "rig.units", "unknown unit '" + units + "' (m, cm, mm or in)", n);
}

Eigen::Vector3d get_vec3(const toml::table& t, const std::string& key, const std::string& path,
                         const std::string& source, double scale) {
  const toml::node* n = t.get(key);
  if (!n) return Eigen::Vector3d::Zero();
  const toml::array* a = n->as_array();
  if (!a || a->size() != 3) throw key_error(source, path + key, "expected [x, y, z]", n);
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) {
    auto d = (*a)[i].value<double>();
    if (!d || !std::isfinite(*d)) throw key_error(source, path + key, "expected finite numbers", n);
    v[i] = *d * scale;
  }
  return v;
}

Eigen::Quaterniond get_quat(const toml::table& t, const std::string& key, const std::string& path,
                            const std::string& source) {
  const toml::node* n = t.get(key);
  if (!n) return Eigen::Quaterniond::Identity();
  const toml::array* a = n->as_array();
  if (!a || a->size() != 4) throw key_error(source, path + key, "expected [w, x, y, z]", n);
  double c[4];
  for (int i = 0; i < 4; ++i) {
    auto d = (*a)[i].value<double>();
    if (!d || !std::isfinite(*d)) throw key_error(source, path + key, "expected finite numbers", n);
    c[i] = *d;
  }
  Eigen::Quaterniond q(c[0], c[1], c[2], c[3]);
  if (std::abs(q.norm() - 1.0) > 1e-3)
    throw key_error(source, path + key,
                    "quaternion is not unit length (norm " + std::to_string(q.norm()) + ")", n);
  // Keep an already-unit quaternion bit-exact (round trips); renormalise small drift.
  if (std::abs(q.squaredNorm() - 1.0) > 1e-14) q.normalize();
  return q;
}

uint16_t get_sensor_id(const toml::table& t, const std::string& key, const std::string& path,
                       const std::string& source) {
  const toml::node* n = t.get(key);
  auto v = n ? n->value<int64_t>() : std::nullopt;
  if (!v || *v < 0 || *v > 65535)
    throw key_error(source, path + key, "expected a sensor id (integer 0..65535)", n);
  return static_cast<uint16_t>(*v);
}

const toml::table& get_table(const toml::table& t, const std::string& key, const std::string& path,
                             const std::string& source) {
  const toml::node* n = t.get(key);
  if (!n) throw key_error(source, path + key, "missing table");
  if (!n->is_table()) throw key_error(source, path + key, "expected a table", n);
  return *n->as_table();
}

RigConfig parse_rig_or_throw(const toml::table& root, const std::string& source,
                             const std::string& base_dir) {
  static const char* kTop[] = {"rig", "subject", "skeleton", "bones", "object"};
  reject_unknown(root, kTop, "", source);
  RigConfig rig;
  rig.source = source;
  rig.base_dir = base_dir;
  double scale = 1.0;
  if (const toml::table* r = root["rig"].as_table()) {
    static const char* k[] = {"name", "units"};
    reject_unknown(*r, k, "rig.", source);
    rig.name = get_string(*r, "name", "rig.", source).value_or("unnamed");
    scale = unit_scale(get_string(*r, "units", "rig.", source).value_or("m"), source, r->get("units"));
  }
  if (const toml::table* s = root["subject"].as_table()) {
    static const char* k[] = {"name", "height"};
    reject_unknown(*s, k, "subject.", source);
    rig.subject = get_string(*s, "name", "subject.", source).value_or("");
    rig.height = get_number(*s, "height", "subject.", source).value_or(rig.height / scale) * scale;
  }
  if (const toml::table* s = root["skeleton"].as_table()) {
    static const char* k[] = {"shoulder_half_width", "shoulder_drop", "hip_half_width"};
    reject_unknown(*s, k, "skeleton.", source);
    auto& sk = rig.skeleton;
    sk.shoulder_half_width =
        get_number(*s, "shoulder_half_width", "skeleton.", source).value_or(sk.shoulder_half_width / scale) * scale;
    sk.shoulder_drop = get_number(*s, "shoulder_drop", "skeleton.", source).value_or(sk.shoulder_drop / scale) * scale;
    sk.hip_half_width = get_number(*s, "hip_half_width", "skeleton.", source).value_or(sk.hip_half_width / scale) * scale;
  }

  const toml::table& bones = get_table(root, "bones", "", source);
  std::set<uint16_t> ids;
  auto claim_id = [&](uint16_t id, const std::string& key, const toml::node* n) {
    if (!ids.insert(id).second)
      throw key_error(source, key, "duplicate sensor id " + std::to_string(id), n);
  };
  std::array<bool, kBoneCount> seen{};
  for (auto&& [k, v] : bones) {
    const std::string name(k.str());
    const std::string path = "bones." + name + ".";
    auto b = bone_from_name(name);
    if (!b)
      throw key_error(source, "bones." + name,
                      "unknown bone (expected one of head, torso, left_/right_ upper_arm, "
                      "forearm, hand, thigh, shin, foot)",
                      &v);
    const toml::table* t = v.as_table();
    if (!t) throw key_error(source, "bones." + name, "expected a table", &v);
    static const char* kb[] = {"length", "radius", "sensor", "sensor_position", "sensor_orientation"};
    reject_unknown(*t, kb, path, source);
    BoneSpec& spec = rig.bone(*b);
    auto len = get_number(*t, "length", path, source);
    auto rad = get_number(*t, "radius", path, source);
    if (!len) throw key_error(source, path + "length", "missing", t);
    if (!rad) throw key_error(source, path + "radius", "missing", t);
    if (!(*len > 0) || !std::isfinite(*len)) throw key_error(source, path + "length", "must be > 0", t->get("length"));
    if (!(*rad > 0) || !std::isfinite(*rad)) throw key_error(source, path + "radius", "must be > 0", t->get("radius"));
    spec.length = *len * scale;
    spec.radius = *rad * scale;
    if (t->contains("sensor")) {
      spec.sensor = get_sensor_id(*t, "sensor", path, source);
      claim_id(*spec.sensor, path + "sensor", t->get("sensor"));
    }
    spec.sensor_in_bone.position = get_vec3(*t, "sensor_position", path, source, scale);
    spec.sensor_in_bone.orientation = get_quat(*t, "sensor_orientation", path, source);
    seen[static_cast<int>(*b)] = true;
  }
  for (int i = 0; i < kBoneCount; ++i)
    if (!seen[i]) throw key_error(source, "bones." + std::string(kBoneNames[i]), "missing bone");

  if (const toml::table* o = root["object"].as_table()) {
    static const char* ko[] = {"name", "mesh", "mesh_scale", "sensors"};
    reject_unknown(*o, ko, "object.", source);
    ObjectSpec obj;
    obj.name = get_string(*o, "name", "object.", source).value_or("object");
    auto mesh = get_string(*o, "mesh", "object.", source);
    if (!mesh) throw key_error(source, "object.mesh", "missing (path of the object's mesh)", o);
    obj.mesh = *mesh;
    obj.mesh_scale = get_number(*o, "mesh_scale", "object.", source).value_or(1.0);
    if (!(obj.mesh_scale > 0)) throw key_error(source, "object.mesh_scale", "must be > 0", o->get("mesh_scale"));
    if (const toml::node* sn = o->get("sensors")) {
      const toml::array* arr = sn->as_array();
      if (!arr) throw key_error(source, "object.sensors", "expected an array of tables ([[object.sensors]])", sn);
      for (size_t i = 0; i < arr->size(); ++i) {
        const std::string path = "object.sensors[" + std::to_string(i) + "].";
        const toml::table* st = (*arr)[i].as_table();
        if (!st) throw key_error(source, path, "expected a table", &(*arr)[i]);
        static const char* ks[] = {"id", "position", "orientation"};
        reject_unknown(*st, ks, path, source);
        ObjectSensor os;
        os.id = get_sensor_id(*st, "id", path, source);
        claim_id(os.id, path + "id", st->get("id"));
        os.sensor_in_object.position = get_vec3(*st, "position", path, source, scale);
        os.sensor_in_object.orientation = get_quat(*st, "orientation", path, source);
        obj.sensors.push_back(os);
      }
    }
    rig.object = obj;
  }
  return rig;
}

std::string fmt_num(double v) {
  std::ostringstream os;
  os << std::setprecision(17) << v;
  std::string s = os.str();
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

std::string fmt_vec(const Eigen::Vector3d& v) {
  return "[" + fmt_num(v.x()) + ", " + fmt_num(v.y()) + ", " + fmt_num(v.z()) + "]";
}
std::string fmt_quat(const Eigen::Quaterniond& q) {
  return "[" + fmt_num(q.w()) + ", " + fmt_num(q.x()) + ", " + fmt_num(q.y()) + ", " + fmt_num(q.z()) + "]";
}
std::string quote(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (c == '\n') { out += "\\n"; continue; }
    out += c;
  }
  return out + "\"";
}

}  // namespace

std::optional<Bone> RigConfig::bone_for_sensor(uint16_t id) const {
  for (int i = 0; i < kBoneCount; ++i)
    if (bones[i].sensor && *bones[i].sensor == id) return static_cast<Bone>(i);
  return std::nullopt;
}

const ObjectSensor* RigConfig::object_sensor(uint16_t id) const {
  if (!object) return nullptr;
  for (const auto& s : object->sensors)
    if (s.id == id) return &s;
  return nullptr;
}

std::vector<uint16_t> RigConfig::sensor_ids() const {
  std::vector<uint16_t> ids;
  for (const auto& b : bones)
    if (b.sensor) ids.push_back(*b.sensor);
  if (object)
    for (const auto& s : object->sensors) ids.push_back(s.id);
  return ids;
}

Result<RigConfig> parse_rig(const std::string& toml_text, const std::string& source,
                            const std::string& base_dir) {
  try {
    toml::table root = toml::parse(toml_text, source);
    return parse_rig_or_throw(root, source, base_dir);
  } catch (const toml::parse_error& e) {
    return config_detail::parse_error(e, source);
  } catch (const BisectorError& e) {
    return e.error();
  }
}

Result<RigConfig> load_rig(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{"cannot open rig config", path, {}, {}};
  std::stringstream ss;
  ss << in.rdbuf();
  std::string base = std::filesystem::path(path).parent_path().string();
  return parse_rig(ss.str(), path, base.empty() ? "." : base);
}

RigConfig default_rig() {
  auto r = load_rig(config_dir() + "/rig/default.toml");
  if (!r) throw BisectorError(r.error());
  return std::move(r).value();
}

std::string rig_to_toml(const RigConfig& rig) {
  std::ostringstream os;
  os << "[rig]\nname = " << quote(rig.name) << "\nunits = \"m\"\n\n";
  os << "[subject]\nname = " << quote(rig.subject) << "\nheight = " << fmt_num(rig.height) << "\n\n";
  os << "[skeleton]\nshoulder_half_width = " << fmt_num(rig.skeleton.shoulder_half_width)
     << "\nshoulder_drop = " << fmt_num(rig.skeleton.shoulder_drop)
     << "\nhip_half_width = " << fmt_num(rig.skeleton.hip_half_width) << "\n\n";
  for (int i = 0; i < kBoneCount; ++i) {
    const BoneSpec& b = rig.bones[i];
    os << "[bones." << kBoneNames[i] << "]\nlength = " << fmt_num(b.length)
       << "\nradius = " << fmt_num(b.radius) << "\n";
    if (b.sensor) os << "sensor = " << *b.sensor << "\n";
    os << "sensor_position = " << fmt_vec(b.sensor_in_bone.position)
       << "\nsensor_orientation = " << fmt_quat(b.sensor_in_bone.orientation) << "\n\n";
  }
  if (rig.object) {
    os << "[object]\nname = " << quote(rig.object->name) << "\nmesh = " << quote(rig.object->mesh)
       << "\nmesh_scale = " << fmt_num(rig.object->mesh_scale) << "\n\n";
    for (const auto& s : rig.object->sensors)
      os << "[[object.sensors]]\nid = " << s.id << "\nposition = " << fmt_vec(s.sensor_in_object.position)
         << "\norientation = " << fmt_quat(s.sensor_in_object.orientation) << "\n\n";
  }
  return os.str();
}

std::string resolve_mesh(const RigConfig& rig) {
  namespace fs = std::filesystem;
  if (!rig.object) return {};
  fs::path p(rig.object->mesh);
  if (p.is_absolute()) return p.string();
  fs::path a = fs::path(rig.base_dir.empty() ? "." : rig.base_dir) / p;
  if (fs::exists(a)) return a.string();
  for (fs::path b : {fs::path(config_dir()) / "objects" / p, fs::path(config_dir()) / p})
    if (fs::exists(b)) return b.string();
  return a.string();
}

}  // namespace bisector
