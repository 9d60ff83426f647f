// The transfer CRC of DroneCAN multi-frame transfers (DroneCAN specification, "CAN bus
// transport layer", section "Transfer CRC"): CRC-16-CCITT-FALSE — polynomial 0x1021, initial
// value 0xFFFF, no reflection, no final XOR; check value 0x29B1 over "123456789".
//
// It runs over the data type signature (8 bytes, little-endian) and then the payload, so a
// receiver that has a different definition of the type (another signature) rejects the
// transfer even when the bytes happen to parse. The CRC of the signature alone is a constant
// per type (the "seed" or base CRC); transfers start from it.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

namespace lqdg::dronecan {

inline constexpr std::uint16_t kCrcInitial = 0xFFFFU;

namespace crc_detail {
// 256 entries of 16 bits (512 bytes of flash), built at compile time.
constexpr std::array<std::uint16_t, 256> make_table() {
  std::array<std::uint16_t, 256> t{};
  for (unsigned i = 0; i < 256U; ++i) {
    auto c = static_cast<std::uint16_t>(i << 8);
    for (int b = 0; b < 8; ++b) {
      c = static_cast<std::uint16_t>((c & 0x8000U) != 0U ? (c << 1) ^ 0x1021U : c << 1);
    }
    t[i] = c;
  }
  return t;
}
inline constexpr std::array<std::uint16_t, 256> kTable = make_table();

// Two bytes per step ("slicing by 2"). The table step is linear over XOR (T[a ^ b] = T[a] ^
// T[b]), so for c' = after b0 and c'' = after b1:
//   c'' = T[(c & 0xFF) ^ b1] ^ T2[(c >> 8) ^ b0],  T2[i] = (T[i] << 8) ^ T[T[i] >> 8]
// (16-bit arithmetic): T2 is the table of a byte followed by a zero byte. 512 more bytes of
// flash; half the dependent steps. tests/dronecan/test_crc.cpp checks it against the byte
// loop on every length and offset.
constexpr std::array<std::uint16_t, 256> make_table2(const std::array<std::uint16_t, 256>& t) {
  std::array<std::uint16_t, 256> t2{};
  for (unsigned i = 0; i < 256U; ++i) {
    t2[i] = static_cast<std::uint16_t>(((t[i] << 8) & 0xFFFFU) ^ t[t[i] >> 8]);
  }
  return t2;
}
inline constexpr std::array<std::uint16_t, 256> kTable2 = make_table2(kTable);
}  // namespace crc_detail

[[nodiscard]] constexpr std::uint16_t crc16_add(std::uint16_t crc, std::uint8_t byte) {
  return static_cast<std::uint16_t>((crc << 8) ^ crc_detail::kTable[((crc >> 8) ^ byte) & 0xFFU]);
}

[[nodiscard]] constexpr std::uint16_t crc16_add(std::uint16_t crc,
                                                std::span<const std::uint8_t> bytes) {
  const std::size_t n = bytes.size();
  std::size_t i = 0;
  for (; i + 1U < n; i += 2U) {
    crc = static_cast<std::uint16_t>(crc_detail::kTable[(crc & 0xFFU) ^ bytes[i + 1U]] ^
                                     crc_detail::kTable2[(crc >> 8) ^ bytes[i]]);
  }
  if (i < n) crc = crc16_add(crc, bytes[i]);
  return crc;
}

/// The CRC of the data type signature alone: where every transfer CRC of that type starts.
[[nodiscard]] constexpr std::uint16_t crc16_of_signature(std::uint64_t signature) {
  std::uint16_t crc = kCrcInitial;
  for (unsigned i = 0; i < 8U; ++i) {
    crc = crc16_add(crc, static_cast<std::uint8_t>((signature >> (8U * i)) & 0xFFU));
  }
  return crc;
}

static_assert(crc16_add(kCrcInitial, std::span<const std::uint8_t>(std::array<std::uint8_t, 9>{
                                         '1', '2', '3', '4', '5', '6', '7', '8', '9'})) == 0x29B1U,
              "CRC-16-CCITT-FALSE check value");

}  // namespace lqdg::dronecan
