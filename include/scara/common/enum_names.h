// Names of enumerations, written once per enumeration: the robot file, the command line, the logs and the
// JSON summaries all read the same table. An enumeration E gets its table by a specialisation
//   template <> struct EnumNames<E> { static constexpr std::array<std::pair<E, const char*>, N> kNames{...}; };
// beside its declaration; ToString, ParseEnum and EnumNameList then work for it.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace scara {

template <typename E>
struct EnumNames;  // specialised per enumeration, beside it

// The name of `value` ("" for a value the table does not list, which a complete table never has).
template <typename E>
const char* ToString(E value) {
  for (const auto& [v, name] : EnumNames<E>::kNames) {
    if (v == value) return name;
  }
  return "";
}

// The value called `name`, or nullopt.
template <typename E>
std::optional<E> ParseEnum(std::string_view name) {
  for (const auto& [v, n] : EnumNames<E>::kNames) {
    if (name == n) return v;
  }
  return std::nullopt;
}

// Every name, in the table's order.
template <typename E>
std::vector<std::string> EnumNameList() {
  std::vector<std::string> out;
  for (const auto& entry : EnumNames<E>::kNames) out.emplace_back(entry.second);
  return out;
}

// "'a', 'b' or 'c'": the names as an error message lists them.
template <typename E>
std::string EnumNameChoice() {
  std::string out;
  const auto& names = EnumNames<E>::kNames;
  for (std::size_t i = 0; i < names.size(); ++i) {
    out += std::string(i == 0 ? "'" : i + 1 == names.size() ? " or '" : ", '") + names[i].second + "'";
  }
  return out;
}

}  // namespace scara
