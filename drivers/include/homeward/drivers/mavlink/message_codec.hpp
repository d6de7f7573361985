#pragma once
// The machinery shared by every MAVLink message definition in messages.hpp.
//
// A message is a struct with its fields named as in common.xml, plus:
//   kId, kName, kCrcExtra   from common.xml (kCrcExtra is also derived below and compared)
//   kFields                 the field list in wire order: non-extension fields stably sorted by
//                           element size (8, 4, 2, 1 bytes), then the extensions in XML order
//   tie(s)                  the same fields as a std::tie, in the same order
// CRC_EXTRA is computed at compile time from kFields as the MAVLink developer guide specifies
// (X.25 over the message name and each non-extension field's type, name and array length), and
// the struct's member types are checked against kFields, so a field out of order or of the
// wrong type fails to compile.

#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string_view>
#include <tuple>
#include <type_traits>
#include <utility>

#include "homeward/drivers/mavlink/crc_x25.hpp"

namespace homeward::drivers::mavlink {

static_assert(std::endian::native == std::endian::little,
              "the MAVLink codec copies fields as little-endian");

struct FieldSpec {
  std::string_view type;  // C type of one element, as in common.xml ("uint8_t", "float", "char")
  std::string_view name;
  uint8_t array_length = 0;  // 0 for a scalar
  bool extension = false;
};

constexpr std::size_t type_size(std::string_view t) {
  if (t == "uint64_t" || t == "int64_t" || t == "double") return 8;
  if (t == "uint32_t" || t == "int32_t" || t == "float") return 4;
  if (t == "uint16_t" || t == "int16_t") return 2;
  return 1;  // uint8_t, int8_t, char
}

template <std::size_t N>
constexpr uint8_t compute_crc_extra(std::string_view name, const FieldSpec (&fields)[N]) {
  uint16_t crc = 0xFFFF;
  auto add = [&crc](std::string_view s) {
    for (char c : s) {
      crc = crc_x25_accumulate(static_cast<uint8_t>(c), crc);
    }
    crc = crc_x25_accumulate(static_cast<uint8_t>(' '), crc);
  };
  add(name);
  for (const auto& f : fields) {
    if (f.extension) {
      continue;
    }
    add(f.type);
    add(f.name);
    if (f.array_length > 0) {
      crc = crc_x25_accumulate(f.array_length, crc);
    }
  }
  return static_cast<uint8_t>((crc & 0xFF) ^ (crc >> 8));
}

template <std::size_t N>
constexpr std::size_t payload_length(const FieldSpec (&fields)[N], bool with_extensions) {
  std::size_t n = 0;
  for (const auto& f : fields) {
    if (!f.extension || with_extensions) {
      n += type_size(f.type) * (f.array_length > 0 ? f.array_length : 1);
    }
  }
  return n;
}

template <class M>
using TieOf = decltype(M::tie(std::declval<M&>()));

template <class M, std::size_t... I>
constexpr bool layout_matches(std::index_sequence<I...>) {
  using Tuple = TieOf<M>;
  return ((sizeof(std::remove_reference_t<std::tuple_element_t<I, Tuple>>) ==
               type_size(M::kFields[I].type) *
                   (M::kFields[I].array_length > 0 ? M::kFields[I].array_length : 1) &&
           std::is_array_v<std::remove_reference_t<std::tuple_element_t<I, Tuple>>> ==
               (M::kFields[I].array_length > 0)) &&
          ...);
}

/// Compile-time checks of one message definition.
template <class M>
constexpr bool message_definition_ok() {
  constexpr std::size_t n = std::size(M::kFields);
  static_assert(std::tuple_size_v<TieOf<M>> == n, "tie() and kFields list different fields");
  static_assert(layout_matches<M>(std::make_index_sequence<n>{}),
                "a member's type does not match its kFields entry (wrong order or type)");
  static_assert(compute_crc_extra(M::kName, M::kFields) == M::kCrcExtra,
                "CRC_EXTRA derived from kFields differs from common.xml's");
  return true;
}

template <class M>
constexpr std::size_t max_length() {
  return payload_length(M::kFields, true);
}
template <class M>
constexpr std::size_t min_length() {
  return payload_length(M::kFields, false);
}

namespace detail {
template <class T>
void put(uint8_t*& p, const T& v) {
  std::memcpy(p, &v, sizeof(T));
  p += sizeof(T);
}
template <class T>
void get(const uint8_t*& p, T& v) {
  std::memcpy(&v, p, sizeof(T));
  p += sizeof(T);
}
}  // namespace detail

/// Serialises all fields, extensions included, into out (at least max_length<M>() bytes).
/// Returns max_length<M>(); the framer truncates trailing zeros.
template <class M>
std::size_t pack(const M& m, uint8_t* out) {
  uint8_t* p = out;
  std::apply([&p](const auto&... f) { (detail::put(p, f), ...); }, M::tie(const_cast<M&>(m)));
  return max_length<M>();
}

/// Deserialises from a payload of len bytes; missing bytes (truncated zeros, or extensions the
/// sender does not know) read as zero, extra bytes (extensions we do not know) are ignored.
template <class M>
void unpack(const uint8_t* payload, std::size_t len, M& m) {
  uint8_t buffer[max_length<M>()] = {};
  std::memcpy(buffer, payload, len < sizeof(buffer) ? len : sizeof(buffer));
  const uint8_t* p = buffer;
  std::apply([&p](auto&... f) { (detail::get(p, f), ...); }, M::tie(m));
}

}  // namespace homeward::drivers::mavlink
