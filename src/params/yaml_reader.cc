#include "yaml_reader.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "scara/common/error.h"

namespace scara::internal {

std::string YamlValue::Location() const {
  std::ostringstream os;
  os << file_;
  const YAML::Mark mark = node_.Mark();
  if (mark.line >= 0) os << ":" << mark.line + 1;
  return os.str();
}

std::string YamlValue::Shown() const {
  if (!node_.IsDefined() || node_.IsNull()) return "nothing";
  if (node_.IsScalar()) return "'" + node_.Scalar() + "'";
  YAML::Emitter out;
  out << YAML::Flow << node_;
  std::string s = out.c_str();
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  return (node_.IsMap() ? "the mapping " : "the sequence ") + s;
}

void YamlValue::Fail(const std::string& rule) const {
  throw Error(Location() + ": key '" + (path_.empty() ? "<root>" : path_) + "': " + rule + ", got " +
              Shown());
}

bool YamlValue::Has(const std::string& key) const { return node_.IsMap() && node_[key].IsDefined(); }

YamlValue YamlValue::At(const std::string& key) const {
  if (!node_.IsMap()) Fail("expected a mapping with the key '" + key + "'");
  const std::string child_path = path_.empty() ? key : path_ + "." + key;
  YAML::Node child = node_[key];
  if (!child.IsDefined()) {
    throw Error(Location() + ": missing key '" + child_path + "'");
  }
  return YamlValue(child, file_, child_path);
}

YamlValue YamlValue::Index(std::size_t i, std::size_t size, const std::string& what) const {
  if (!node_.IsSequence() || node_.size() != size) {
    Fail("expected a sequence of " + std::to_string(size) + " entries (" + what + ")");
  }
  return YamlValue(node_[i], file_, path_ + "[" + std::to_string(i) + "]");
}

void YamlValue::AllowOnly(std::initializer_list<const char*> allowed) const {
  if (!node_.IsMap()) Fail("expected a mapping");
  std::vector<std::string> seen;
  for (const auto& entry : node_) {
    const std::string key = entry.first.as<std::string>();
    const std::string key_path = path_.empty() ? key : path_ + "." + key;
    // yaml-cpp keeps the first of two equal keys silently; a repeated key is almost always a mistake.
    if (std::find(seen.begin(), seen.end(), key) != seen.end()) {
      throw Error(YamlValue(entry.first, file_, key_path).Location() + ": key '" + key_path +
                  "' is given twice");
    }
    seen.push_back(key);
    bool known = false;
    for (const char* a : allowed) known = known || key == a;
    if (!known) {
      std::string list;
      for (const char* a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
      const std::string child_path = path_.empty() ? key : path_ + "." + key;
      throw Error(YamlValue(entry.first, file_, child_path).Location() + ": unknown key '" + child_path +
                  "' (expected one of: " + list + ")");
    }
  }
}

bool YamlValue::IsWord(const std::string& word) const { return node_.IsScalar() && node_.Scalar() == word; }

double YamlValue::Number() const {
  if (!node_.IsScalar()) Fail("expected a number");
  if (node_.Tag() == "!") Fail("expected a number, not a quoted string");
  double value = 0;
  try {
    value = node_.as<double>();
  } catch (const YAML::Exception&) {
    Fail("expected a number");
  }
  if (!std::isfinite(value)) Fail("expected a finite number");
  return value;
}

double YamlValue::Positive() const {
  const double v = Number();
  if (!(v > 0)) Fail("must be > 0");
  return v;
}

double YamlValue::NonNegative() const {
  const double v = Number();
  if (!(v >= 0)) Fail("must be >= 0");
  return v;
}

std::int64_t YamlValue::Integer() const {
  const double v = Number();
  if (v != std::floor(v) || std::fabs(v) > 9.0e15) Fail("expected a whole number");
  return static_cast<std::int64_t>(v);
}

bool YamlValue::Bool() const {
  if (!node_.IsScalar() || (node_.Scalar() != "true" && node_.Scalar() != "false")) {
    Fail("expected true or false");
  }
  return node_.Scalar() == "true";
}

std::string YamlValue::String() const {
  if (!node_.IsScalar()) Fail("expected a word");
  return node_.Scalar();
}

std::vector<double> YamlValue::Numbers() const {
  if (!node_.IsSequence()) Fail("expected a sequence of numbers");
  std::vector<double> out;
  for (std::size_t i = 0; i < node_.size(); ++i) {
    out.push_back(YamlValue(node_[i], file_, path_ + "[" + std::to_string(i) + "]").Number());
  }
  return out;
}

Eigen::Vector2d YamlValue::Vector2() const {
  if (!node_.IsSequence() || node_.size() != 2) Fail("expected a sequence of 2 numbers (one per joint)");
  const std::vector<double> v = Numbers();
  return {v[0], v[1]};
}

Eigen::Vector2d YamlValue::PositiveVector2() const {
  const Eigen::Vector2d v = Vector2();
  if (!(v.array() > 0).all()) Fail("both entries must be > 0");
  return v;
}

Eigen::Vector2d YamlValue::NonNegativeVector2() const {
  const Eigen::Vector2d v = Vector2();
  if (!(v.array() >= 0).all()) Fail("both entries must be >= 0");
  return v;
}

YamlValue ParseYaml(const std::string& text, const std::string& file) {
  try {
    YAML::Node root = YAML::Load(text);
    if (!root.IsMap()) throw Error(file + ": expected a YAML mapping at the top level");
    return YamlValue(root, file);
  } catch (const YAML::Exception& e) {
    throw Error(file + ":" + std::to_string(e.mark.line + 1) + ": not valid YAML: " + e.msg);
  }
}

std::string ReadTextFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(path + ": cannot read the file");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

YamlValue LoadYamlFile(const std::string& path) { return ParseYaml(ReadTextFile(path), path); }

}  // namespace scara::internal
