// Errors that a user can cause (bad files, bad arguments, states outside a model's domain).
//
// Every such error is a scara::Error carrying a message that says what was expected and what came,
// in the spirit of Drake's DRAKE_THROW_UNLESS: the command line prints it and exits non-zero.
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

namespace scara {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(what) {}
};

namespace internal {
[[noreturn]] void ThrowError(const char* condition, const std::string& message, const char* file, int line);
}  // namespace internal

}  // namespace scara

// Throws scara::Error with `message` (a stream expression) unless `condition` holds.
#define SCARA_THROW_UNLESS(condition, message)                                                        \
  do {                                                                                                \
    if (!(condition)) {                                                                               \
      std::ostringstream scara_throw_unless_stream;                                                   \
      scara_throw_unless_stream << message;                                                           \
      ::scara::internal::ThrowError(#condition, scara_throw_unless_stream.str(), __FILE__, __LINE__); \
    }                                                                                                 \
  } while (false)
