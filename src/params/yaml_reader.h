// A thin, strict reader over yaml-cpp: every value is addressed by its dotted key path, and every problem
// (missing key, unknown key, wrong type, non-finite number, broken rule) throws a scara::Error of the form
//   <file>:<line>: key '<a.b.c>': <what was expected>, got <what came>
// Private to the library (yaml-cpp is not part of the public interface).
#pragma once

#include <cstdint>
#include <initializer_list>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>
#include <Eigen/Core>

namespace scara::internal {

class YamlValue {
 public:
  // The document root of `file` (already parsed).
  YamlValue(YAML::Node node, std::string file) : node_(std::move(node)), file_(std::move(file)) {}

  const std::string& path() const { return path_; }
  const std::string& file() const { return file_; }
  const YAML::Node& node() const { return node_; }

  bool IsMap() const { return node_.IsMap(); }
  bool Has(const std::string& key) const;
  // The required child `key` of this mapping.
  YamlValue At(const std::string& key) const;
  // The element `i` of this sequence of exactly `size` elements (`what` describes one element).
  YamlValue Index(std::size_t i, std::size_t size, const std::string& what) const;
  // Rejects keys other than `allowed` (catches typos that would otherwise be silently ignored).
  void AllowOnly(std::initializer_list<const char*> allowed) const;
  // True when this value is the plain word `word` (e.g. "none").
  bool IsWord(const std::string& word) const;

  double Number() const;         // a finite number
  double Positive() const;       // > 0
  double NonNegative() const;    // >= 0
  std::int64_t Integer() const;  // a whole number
  std::string String() const;
  bool Bool() const;  // the word true or false
  Eigen::Vector2d Vector2() const;  // a sequence of two finite numbers
  Eigen::Vector2d PositiveVector2() const;
  Eigen::Vector2d NonNegativeVector2() const;
  std::vector<double> Numbers() const;  // a sequence of finite numbers of any length

  // Throws "<file>:<line>: key '<path>': <rule>, got <value>".
  [[noreturn]] void Fail(const std::string& rule) const;

 private:
  YamlValue(YAML::Node node, std::string file, std::string path)
      : node_(std::move(node)), file_(std::move(file)), path_(std::move(path)) {}
  std::string Location() const;
  std::string Shown() const;

  YAML::Node node_;
  std::string file_;
  std::string path_;
};

// Parses `text` (named `file` in errors); a YAML syntax error becomes a scara::Error naming file and line.
YamlValue ParseYaml(const std::string& text, const std::string& file);
// Reads and parses `path`; an unreadable file is a scara::Error naming it.
YamlValue LoadYamlFile(const std::string& path);
// The whole text of `path`; an unreadable file is a scara::Error naming it.
std::string ReadTextFile(const std::string& path);

}  // namespace scara::internal
