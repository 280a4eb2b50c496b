#include "vision/png_structure.h"

#include <algorithm>
#include <array>
#include <cstdint>

#include "util/error.h"

namespace facetlab::vision {
namespace {

constexpr char kSignature[] = "\x89PNG\r\n\x1a\n";
constexpr std::size_t kSignatureSize = 8;

// CRC-32 of ISO 3309 / ITU-T V.42 over the chunk type and data (PNG spec, Annex D).
std::uint32_t crc32(const unsigned char* data, std::size_t size) {
  static const std::array<std::uint32_t, 256> table = [] {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t n = 0; n < 256; ++n) {
      std::uint32_t c = n;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xedb88320u ^ (c >> 1) : c >> 1;
      t[n] = c;
    }
    return t;
  }();
  std::uint32_t c = 0xffffffffu;
  for (std::size_t i = 0; i < size; ++i) c = table[(c ^ data[i]) & 0xff] ^ (c >> 8);
  return c ^ 0xffffffffu;
}

std::uint32_t big_endian(const unsigned char* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) |
         std::uint32_t{p[3]};
}

bool is_ascii_letter(char c) {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z');
}

}  // namespace

bool is_png(const std::string& bytes) {
  return bytes.size() >= kSignatureSize && bytes.compare(0, kSignatureSize, kSignature) == 0;
}

void check_png_structure(const std::string& bytes, const std::string& name) {
  if (!is_png(bytes)) throw InputError(located(name, "byte 0", "not a PNG: no PNG signature"));
  const auto* data = reinterpret_cast<const unsigned char*>(bytes.data());
  std::size_t at = kSignatureSize;
  while (true) {
    const std::string place = "byte " + std::to_string(at);
    if (bytes.size() - at < 12)
      throw InputError(located(name, place, "truncated PNG: the file ends before its IEND chunk"));
    const std::uint32_t length = big_endian(data + at);
    const std::string type = bytes.substr(at + 4, 4);
    // Chunk types are 4 ASCII letters (PNG spec, 5.4); anything else is not quoted back.
    if (!std::all_of(type.begin(), type.end(), is_ascii_letter))
      throw InputError(located(name, place, "damaged PNG: no chunk type (4 ASCII letters) here"));
    if (length > bytes.size() - at - 12)
      throw InputError(
          located(name, place, "truncated PNG: chunk " + type + " runs past the end of the file"));
    if (crc32(data + at + 4, 4 + length) != big_endian(data + at + 8 + length))
      throw InputError(located(name, place, "damaged PNG: chunk " + type + " fails its CRC"));
    at += 12 + length;
    if (type == "IEND") return;
  }
}

}  // namespace facetlab::vision
