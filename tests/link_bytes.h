// Hand-made robot-link datagrams for the tests.
#pragma once

#include <cstdint>
#include <span>

#include "scara/hw/robot_link.h"

namespace scara::testing {

// Rewrites the last four bytes of a (possibly mutated) full-size datagram as the CRC-32 of the bytes before
// them, so that it passes the CRC check and reaches the checks of its fields.
inline void FixCrc(std::span<std::uint8_t> d) {
  const std::uint32_t crc = link::Crc32(d.first(d.size() - 4));
  for (int i = 0; i < 4; ++i) d[d.size() - 4 + i] = static_cast<std::uint8_t>(crc >> (8 * i));
}

}  // namespace scara::testing
