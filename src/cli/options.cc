#include <cmath>
#include <sstream>

#include "commands.h"
#include "scara/common/error.h"
#include "scara/common/parse.h"

namespace scara::cli {

std::vector<double> ParseNumberList(const std::string& text, const std::string& option, double min,
                                    double max_exclusive, const std::string& unit) {
  std::vector<double> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const std::optional<double> v = ParseFiniteNumber(item);
    std::ostringstream range;
    if (std::isinf(max_exclusive)) {
      range << ">= " << min;
    } else {
      range << "in [" << min << ", " << max_exclusive << ")";
    }
    SCARA_THROW_UNLESS(v && *v >= min && *v < max_exclusive,
                       option << ": expected comma-separated values " << range.str()
                              << (unit.empty() ? "" : " " + unit) << ", got '" << item << "'");
    out.push_back(*v);
  }
  SCARA_THROW_UNLESS(!out.empty(), option << ": expected at least one value");
  return out;
}

}  // namespace scara::cli
