// BVH mapping tables: the built-in CMU conventions and the TOML loader for --map (through
// the config module's TOML adapter, bisector/toml_util.h).
#include <bisector/replay/bvh_import.h>

#include <bisector/toml_util.h>

#include <fstream>
#include <sstream>

namespace bisector::replay {

namespace {

BvhMapping make_map(std::string name, std::vector<std::string> detect,
                    std::vector<std::pair<Bone, BvhBoneMap>> bones) {
  BvhMapping m;
  m.name = std::move(name);
  m.detect = std::move(detect);
  m.anterior = "+z";
  m.source = "built-in";
  for (auto& [b, bm] : bones) m.bones[static_cast<int>(b)] = std::move(bm);
  return m;
}

// Limb bones on one side: "{side}" in the names is replaced with Left/Right.
void add_side(std::vector<std::pair<Bone, BvhBoneMap>>& out, bool left,
              const std::array<BvhBoneMap, 6>& t) {
  auto sub = [&](std::string s) {
    const std::string pat = "{side}", rep = left ? "Left" : "Right";
    for (size_t p; (p = s.find(pat)) != std::string::npos;) s.replace(p, pat.size(), rep);
    return s;
  };
  const Bone bones_l[6] = {Bone::left_upper_arm, Bone::left_forearm, Bone::left_hand,
                           Bone::left_thigh,     Bone::left_shin,    Bone::left_foot};
  for (int i = 0; i < 6; ++i) {
    BvhBoneMap m{sub(t[i].proximal), sub(t[i].distal), sub(t[i].orient), t[i].aim};
    out.emplace_back(left ? bones_l[i] : mirror_bone(bones_l[i]), m);
  }
}

std::vector<BvhMapping> make_builtins() {
  std::vector<BvhMapping> maps;
  {
    std::vector<std::pair<Bone, BvhBoneMap>> b = {
        {Bone::head, {"Neck1", "Head.end", "Head", true}},
        {Bone::torso, {"Hips", "Neck1", "Spine1", true}},
    };
    const std::array<BvhBoneMap, 6> side = {{
        {"{side}Arm", "{side}ForeArm", "", false},
        {"{side}ForeArm", "{side}Hand", "", false},
        {"{side}Hand", "{side}HandIndex1.end", "", false},
        {"{side}UpLeg", "{side}Leg", "", false},
        {"{side}Leg", "{side}Foot", "", false},
        {"{side}Foot", "{side}ToeBase.end", "", false},
    }};
    add_side(b, true, side);
    add_side(b, false, side);
    maps.push_back(make_map("cmu-motionbuilder",
                            {"LeftUpLeg", "LeftLeg", "LeftForeArm", "Spine1", "Neck1"}, b));
  }
  {
    std::vector<std::pair<Bone, BvhBoneMap>> b = {
        {Bone::head, {"Neck", "Head.end", "Head", true}},
        {Bone::torso, {"Hips", "Neck", "Chest2", true}},
    };
    std::array<BvhBoneMap, 6> side = {{
        {"{side}Shoulder", "{side}Elbow", "", false},
        {"{side}Elbow", "{side}Wrist", "", false},
        {"{side}Wrist", "LFingers.end", "", false},
        {"{side}Hip", "{side}Knee", "", false},
        {"{side}Knee", "{side}Ankle", "", false},
        {"{side}Ankle", "{side}Toe.end", "", false},
    }};
    add_side(b, true, side);
    side[2].distal = "RFingers.end";
    add_side(b, false, side);
    maps.push_back(
        make_map("cmu-3dsmax", {"LeftHip", "LeftKnee", "LeftElbow", "Chest2", "lowerneck"}, b));
  }
  return maps;
}

// The adapter's key error, returned rather than thrown.
Error key_error(const std::string& source, const std::string& key, const std::string& what,
                const toml::node* n) {
  return config_detail::key_error(source, key, what, n).error();
}

}  // namespace

const std::vector<BvhMapping>& builtin_bvh_maps() {
  static const std::vector<BvhMapping> maps = make_builtins();
  return maps;
}

Result<BvhMapping> detect_bvh_map(const BvhSkeleton& skel, const std::string& source) {
  std::string tried;
  for (const BvhMapping& m : builtin_bvh_maps()) {
    std::string missing;
    for (const std::string& j : m.detect)
      if (skel.find(j) < 0) missing += (missing.empty() ? "" : ", ") + j;
    if (missing.empty()) return m;
    tried += "; " + m.name + " needs " + missing;
  }
  return Error{"joint names match no built-in mapping (" + tried.substr(2) +
                   "); give one with --map MAP.toml (see config/bvh/)",
               source,
               {},
               {}};
}

Result<BvhMapping> parse_bvh_map(const std::string& toml_text, const std::string& source) {
  toml::table tbl;
  try {
    tbl = toml::parse(toml_text, source);
  } catch (const toml::parse_error& e) {
    return config_detail::parse_error(e, source);
  }
  BvhMapping m;
  m.source = source;
  for (auto&& [k, v] : tbl) {
    const std::string key(k.str());
    if (key == "name") {
      auto s = v.value<std::string>();
      if (!s) return key_error(source, key, "expected a string", &v);
      m.name = *s;
    } else if (key == "anterior") {
      auto s = v.value<std::string>();
      static const std::vector<std::string> axes = {"+x", "-x", "+y", "-y", "+z", "-z"};
      if (!s || std::find(axes.begin(), axes.end(), *s) == axes.end())
        return key_error(source, key, "expected one of +x -x +y -y +z -z", &v);
      m.anterior = *s;
    } else if (key == "detect") {
      const toml::array* a = v.as_array();
      if (!a) return key_error(source, key, "expected an array of joint names", &v);
      for (auto&& e : *a) {
        auto s = e.value<std::string>();
        if (!s) return key_error(source, key, "expected joint names (strings)", &e);
        m.detect.push_back(*s);
      }
    } else if (key == "bones") {
      const toml::table* bt = v.as_table();
      if (!bt) return key_error(source, key, "expected a table of bones", &v);
      std::array<bool, kBoneCount> seen{};
      for (auto&& [bk, bv] : *bt) {
        const std::string bname(bk.str());
        const std::string path = "bones." + bname;
        const auto bone = bone_from_name(bname);
        if (!bone)
          return key_error(source, path,
                           "unknown bone (expected one of head, torso, "
                           "left_upper_arm, ... right_foot)",
                           &bv);
        const toml::table* e = bv.as_table();
        if (!e) return key_error(source, path, "expected a table", &bv);
        BvhBoneMap& bm = m.bones[static_cast<int>(*bone)];
        seen[static_cast<int>(*bone)] = true;
        for (auto&& [fk, fv] : *e) {
          const std::string f(fk.str());
          if (f == "proximal" || f == "distal" || f == "orient") {
            auto s = fv.value<std::string>();
            if (!s || s->empty())
              return key_error(source, path + "." + f, "expected a joint name", &fv);
            (f == "proximal" ? bm.proximal : f == "distal" ? bm.distal : bm.orient) = *s;
          } else if (f == "aim") {
            auto b = fv.value<bool>();
            if (!b) return key_error(source, path + ".aim", "expected true or false", &fv);
            bm.aim = *b;
          } else {
            return key_error(source, path + "." + f, "unknown key", &fv);
          }
        }
        if (bm.proximal.empty() || bm.distal.empty())
          return key_error(source, path, "needs both 'proximal' and 'distal'", &bv);
      }
      for (int i = 0; i < kBoneCount; ++i)
        if (!seen[i])
          return key_error(source, "bones." + std::string(kBoneNames[i]), "missing", bt);
    } else {
      return key_error(source, key, "unknown key", &v);
    }
  }
  if (!tbl.contains("bones")) return key_error(source, "bones", "missing", nullptr);
  if (m.name.empty()) m.name = source;
  return m;
}

Result<BvhMapping> load_bvh_map(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{"cannot open mapping file", path, {}, {}};
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_bvh_map(ss.str(), path);
}

}  // namespace bisector::replay
