// Text to numbers for command-line values and CSV fields: the whole text must be one finite number.
#pragma once

#include <optional>
#include <string>

namespace scara {

// The number `text` spells, or nothing when it is empty, has trailing characters, or is not finite.
std::optional<double> ParseFiniteNumber(const std::string& text);

}  // namespace scara
