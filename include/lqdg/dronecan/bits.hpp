// DSDL (UAVCAN v0 / DroneCAN) bit packing, integer casts and float16.
//
// DroneCAN serializes a message as one bit stream with no alignment between fields
// (DroneCAN specification, "Data structure description language", section "Data
// serialization" / "Bit and byte ordering"). Bits are numbered from the most significant
// bit of each byte. An N-bit field is written as its little-endian byte sequence: first its
// low 8 bits, then the next 8, ..., and the last N mod 8 bits (the field's top bits) go in as
// a short chunk at the stream's current position, most significant bit first. The payload is
// zero-padded to a whole byte. The specification's own example (also in
// docs/dronecan.md): 0xBEDA as truncated uint12, -1 as int3, -5 as int4, -1 as int2 and 0x88
// as truncated uint4 give DA EF 7C 00.
//
// Casts ("saturated" unless a field says "truncated", section "Cast mode"): saturated clamps
// to the field's range, truncated drops the high bits (integers) or turns out-of-range values
// into infinities (floats).
//
// float16 is IEEE 754 binary16, converted the way the reference implementations do it
// (libuavcan's and pydronecan's f16_from_f32, after F. Giesen's "float_to_half_fast3"): the low
// 12 bits of the float32 are dropped, the value is rescaled, and 0x1000 is added before the
// low 13 bits are dropped. That rounds exact ties away from zero, not to even:
// 1.91845703125 → 0x3FAD (round-to-even would give 0x3FAC). NaN becomes 0x7FFF (sign kept),
// +/-inf 0x7C00. The conversion here is done in integer arithmetic, so it does not depend on
// the FPU's rounding or flush-to-zero mode (a Cortex-M4F may run with FZ set), and it is
// bit-exact with the reference on every float32 (tests/dronecan/test_bits.cpp against
// tests/data/dronecan_vectors.json).
//
// No heap, no exceptions: the writer and reader work on a caller's buffer and never touch a
// byte outside it; a write or read that does not fit sets a sticky error flag instead.
#pragma once

#include <algorithm>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <span>

namespace lqdg::dronecan {

// ----------------------------------------------------------------------------------------------
// Integer casts

/// Largest value of an unsigned field of `bits` bits (1..64).
[[nodiscard]] constexpr std::uint64_t unsigned_max(unsigned bits) {
  return bits >= 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << bits) - 1U;
}
/// Range of a signed (two's complement) field of `bits` bits (2..64).
[[nodiscard]] constexpr std::int64_t signed_max(unsigned bits) {
  return static_cast<std::int64_t>(unsigned_max(bits - 1U));
}
[[nodiscard]] constexpr std::int64_t signed_min(unsigned bits) {
  return -signed_max(bits) - 1;
}

/// `saturated uintN`: values above the range become its maximum.
[[nodiscard]] constexpr std::uint64_t saturate_unsigned(std::uint64_t v, unsigned bits) {
  return std::min(v, unsigned_max(bits));
}
/// `saturated intN`.
[[nodiscard]] constexpr std::int64_t saturate_signed(std::int64_t v, unsigned bits) {
  return std::clamp(v, signed_min(bits), signed_max(bits));
}
/// `truncated uintN`: the low N bits.
[[nodiscard]] constexpr std::uint64_t truncate_unsigned(std::uint64_t v, unsigned bits) {
  return v & unsigned_max(bits);
}

// ----------------------------------------------------------------------------------------------
// float16

inline constexpr float kFloat16Max = 65504.0F;

/// float32 bits → binary16 bits, exactly as the reference (see the file comment). No cast
/// applied: values beyond the float16 range become infinities.
[[nodiscard]] constexpr std::uint16_t f16_bits_from_f32_bits(std::uint32_t in) {
  const std::uint32_t sign = in & 0x80000000U;
  std::uint32_t u = in ^ sign;
  std::uint32_t out = 0;
  if (u >= 0x7F800000U) {  // inf or NaN: all exponent bits set
    out = u > 0x7F800000U ? 0x7FFFU : 0x7C00U;
  } else {
    u &= ~0xFFFU;  // the reference's round_mask
    // The reference multiplies by magic = 2^-112 (15 << 23 as a float). Done here on the bits:
    // exact while the result stays normal; a result below 2^-126 is a float32 subnormal, which
    // the FPU rounds to nearest even.
    const std::uint32_t e = u >> 23;
    if (e > 112U) {
      u -= 112U << 23;
    } else if (e == 0U) {
      u = 0;  // zero or a float32 subnormal: < 2^-126 * 2^-112, far below the smallest subnormal
    } else {
      const std::uint32_t m = (u & 0x7FFFFFU) | 0x800000U;  // with the implicit bit
      const std::uint32_t shift = 113U - e;                 // 1..112
      if (shift >= 26U) {
        u = 0;  // m * 2^-shift < 0.5: rounds to zero
      } else {
        const std::uint32_t q = m >> shift;
        const std::uint32_t rem = m & ((1U << shift) - 1U);
        const std::uint32_t half = 1U << (shift - 1U);
        u = q + ((rem > half || (rem == half && (q & 1U) != 0U)) ? 1U : 0U);
      }
    }
    u += 0x1000U;  // the reference's "u -= round_mask": half an f16 ulp, ties away from zero
    u = std::min<std::uint32_t>(u, 0x0F800000U);  // f16 infinity (31 << 23) if it overflowed
    out = u >> 13;
  }
  return static_cast<std::uint16_t>(out | (sign >> 16));
}

/// binary16 bits → float32 bits (every float16 is exact in float32; NaN payloads are kept).
[[nodiscard]] constexpr std::uint32_t f32_bits_from_f16_bits(std::uint16_t h) {
  const std::uint32_t sign = static_cast<std::uint32_t>(h & 0x8000U) << 16;
  const std::uint32_t exp = (h >> 10) & 0x1FU;
  const std::uint32_t man = h & 0x3FFU;
  std::uint32_t u = 0;
  if (exp == 0x1FU) {
    u = 0x7F800000U | (man << 13);  // inf / NaN
  } else if (exp != 0U) {
    u = ((exp + 112U) << 23) | (man << 13);  // normal: rebias 15 → 127
  } else if (man != 0U) {
    // subnormal: man * 2^-24, normalized; p is the position of its leading one (0..9)
    const auto p = static_cast<std::uint32_t>(std::bit_width(man)) - 1U;
    u = ((p + 103U) << 23) | ((man << (23U - p)) & 0x7FFFFFU);  // exponent p - 24 + 127
  }
  return sign | u;
}

[[nodiscard]] constexpr std::uint16_t f16_from_float(float f) {
  return f16_bits_from_f32_bits(std::bit_cast<std::uint32_t>(f));
}
[[nodiscard]] constexpr float float_from_f16(std::uint16_t h) {
  return std::bit_cast<float>(f32_bits_from_f16_bits(h));
}
/// `saturated float16` (the default cast): clamped to ±65504 first, so ±inf and values
/// beyond the range give ±65504; NaN stays NaN (0x7FFF with its sign).
[[nodiscard]] constexpr std::uint16_t f16_saturated(float f) {
  if (f > kFloat16Max) f = kFloat16Max;
  if (f < -kFloat16Max) f = -kFloat16Max;
  return f16_from_float(f);
}
/// `truncated float16`: anything beyond ±65504 becomes ±inf (even 65505, which would round to
/// 65504), as the reference's cast does.
[[nodiscard]] constexpr std::uint16_t f16_truncated(float f) {
  if (f > kFloat16Max) return 0x7C00U;
  if (f < -kFloat16Max) return 0xFC00U;
  return f16_from_float(f);
}

// ----------------------------------------------------------------------------------------------
// Bit stream

/// Writes fields into a caller's buffer, which it zero-fills first (DSDL pads with zeros).
/// A field that does not fit is not written and sets `overflow()`, after which nothing more is
/// written; nothing outside the buffer is ever touched.
class BitWriter {
 public:
  explicit constexpr BitWriter(std::span<std::uint8_t> buf) : buf_(buf) {
    std::fill(buf_.begin(), buf_.end(), std::uint8_t{0});
  }

  /// The low `bits` (0..64) bits of v.
  constexpr void write_unsigned(std::uint64_t v, unsigned bits) {
    if (overflow_ || bits > 64U || bits > capacity_bits() - bit_) {
      overflow_ = true;  // sticky: nothing after a field that did not fit is written either
      return;
    }
    // Little-endian byte chunks; the last one is short (the field's top bits). At a byte
    // boundary the whole bytes are plain stores (the buffer is zeroed).
    unsigned left = bits;
    if ((bit_ & 7U) == 0U) {
      std::size_t byte = bit_ / 8U;
      for (; left >= 8U; left -= 8U, v >>= 8) buf_[byte++] = static_cast<std::uint8_t>(v & 0xFFU);
      bit_ = byte * 8U;
    } else {
      for (; left >= 8U; left -= 8U, v >>= 8) write_chunk(static_cast<std::uint32_t>(v & 0xFFU), 8U);
    }
    if (left > 0U) write_chunk(static_cast<std::uint32_t>(v) & ((1U << left) - 1U), left);
  }
  constexpr void write_signed(std::int64_t v, unsigned bits) {
    write_unsigned(static_cast<std::uint64_t>(v), bits);  // two's complement, low bits
  }
  constexpr void write_bool(bool b) { write_unsigned(b ? 1U : 0U, 1); }
  /// A float16 field. At a byte boundary with room (where every float16 of esc.Status and
  /// ahrs.Solution starts) it is two plain stores; anywhere else the general path.
  constexpr void write_f16(std::uint16_t h) {
    if (!overflow_ && (bit_ & 7U) == 0U && capacity_bits() - bit_ >= 16U) {
      const std::size_t byte = bit_ / 8U;
      buf_[byte] = static_cast<std::uint8_t>(h & 0xFFU);
      buf_[byte + 1U] = static_cast<std::uint8_t>(h >> 8);
      bit_ += 16U;
      return;
    }
    write_unsigned(h, 16);
  }
  constexpr void skip(unsigned bits) { write_unsigned(0, bits); }  // void fields

  [[nodiscard]] constexpr std::size_t bit_offset() const { return bit_; }
  /// Bytes used, the last partial byte included.
  [[nodiscard]] constexpr std::size_t size_bytes() const { return (bit_ + 7U) / 8U; }
  [[nodiscard]] constexpr bool overflow() const { return overflow_; }

 private:
  [[nodiscard]] constexpr std::size_t capacity_bits() const { return buf_.size() * 8U; }
  /// k (1..8) bits of c at the current offset, most significant first. The buffer is zeroed,
  /// so OR is enough; the second byte is touched only if the chunk reaches into it.
  constexpr void write_chunk(std::uint32_t c, unsigned k) {
    const std::size_t byte = bit_ / 8U;
    const unsigned in = static_cast<unsigned>(bit_ % 8U);
    const std::uint32_t window = c << (16U - in - k);  // a 16-bit window over two bytes
    buf_[byte] = static_cast<std::uint8_t>(buf_[byte] | (window >> 8));
    if (in + k > 8U)
      buf_[byte + 1U] = static_cast<std::uint8_t>(buf_[byte + 1U] | (window & 0xFFU));
    bit_ += k;
  }

  std::span<std::uint8_t> buf_;
  std::size_t bit_ = 0;
  bool overflow_ = false;
};

/// Reads fields from a payload. Reading past the end returns 0 and sets `truncated()`; no
/// byte beyond the payload is ever read.
class BitReader {
 public:
  explicit constexpr BitReader(std::span<const std::uint8_t> buf) : buf_(buf) {}

  [[nodiscard]] constexpr std::uint64_t read_unsigned(unsigned bits) {
    if (bits > 64U || bits > remaining_bits()) {
      truncated_ = true;
      bit_ = buf_.size() * 8U;
      return 0;
    }
    std::uint64_t v = 0;
    unsigned shift = 0;
    unsigned left = bits;
    if ((bit_ & 7U) == 0U) {  // at a byte boundary whole bytes are plain loads
      std::size_t byte = bit_ / 8U;
      for (; left >= 8U; left -= 8U, shift += 8U) {
        v |= static_cast<std::uint64_t>(buf_[byte++]) << shift;
      }
      bit_ = byte * 8U;
    } else {
      for (; left >= 8U; left -= 8U, shift += 8U) {
        v |= static_cast<std::uint64_t>(read_chunk(8U)) << shift;
      }
    }
    if (left > 0U) v |= static_cast<std::uint64_t>(read_chunk(left)) << shift;
    return v;
  }
  [[nodiscard]] constexpr std::int64_t read_signed(unsigned bits) {
    const std::uint64_t u = read_unsigned(bits);
    if (bits == 0U || bits >= 64U) return static_cast<std::int64_t>(u);
    const std::uint64_t sign = std::uint64_t{1} << (bits - 1U);
    // sign extension without implementation-defined conversions
    return (u & sign) != 0U ? -static_cast<std::int64_t>((~u & (sign - 1U))) - 1
                            : static_cast<std::int64_t>(u);
  }
  [[nodiscard]] constexpr bool read_bool() { return read_unsigned(1) != 0U; }
  /// A float16 field: two plain loads at a byte boundary with 16 bits left, else the general
  /// path (which also handles a truncated payload).
  [[nodiscard]] constexpr std::uint16_t read_f16() {
    if ((bit_ & 7U) == 0U && remaining_bits() >= 16U) {
      const std::size_t byte = bit_ / 8U;
      bit_ += 16U;
      return static_cast<std::uint16_t>(buf_[byte] | (buf_[byte + 1U] << 8));
    }
    return static_cast<std::uint16_t>(read_unsigned(16));
  }
  constexpr void skip(unsigned bits) { (void)read_unsigned(bits); }

  [[nodiscard]] constexpr std::size_t remaining_bits() const { return buf_.size() * 8U - bit_; }
  [[nodiscard]] constexpr std::size_t bit_offset() const { return bit_; }
  [[nodiscard]] constexpr bool truncated() const { return truncated_; }

 private:
  constexpr std::uint32_t read_chunk(unsigned k) {
    const std::size_t byte = bit_ / 8U;
    const unsigned in = static_cast<unsigned>(bit_ % 8U);
    std::uint32_t window = static_cast<std::uint32_t>(buf_[byte]) << 8;
    if (in + k > 8U) window |= buf_[byte + 1U];  // only when the chunk reaches into it
    bit_ += k;
    return (window >> (16U - in - k)) & ((1U << k) - 1U);  // k is 1..8
  }

  std::span<const std::uint8_t> buf_;
  std::size_t bit_ = 0;
  bool truncated_ = false;
};

}  // namespace lqdg::dronecan
