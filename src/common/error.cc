#include "scara/common/error.h"

namespace scara::internal {

void ThrowError(const char* /*condition*/, const std::string& message, const char* /*file*/, int /*line*/) {
  // The message is written for the user; the failed expression and source location would only be noise
  // for someone who mistyped a parameter file, so they are not appended.
  throw Error(message);
}

}  // namespace scara::internal
