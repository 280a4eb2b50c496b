#include "util/markup_text.h"

#include <algorithm>
#include <cstddef>

namespace facetlab {
namespace {

// Writes one code point as UTF-8.
void append_utf8(std::string& out, unsigned code_point) {
  if (code_point < 0x80) {
    out += static_cast<char>(code_point);
  } else if (code_point < 0x800) {
    out += static_cast<char>(0xC0 | (code_point >> 6));
    out += static_cast<char>(0x80 | (code_point & 0x3F));
  } else if (code_point < 0x10000) {
    out += static_cast<char>(0xE0 | (code_point >> 12));
    out += static_cast<char>(0x80 | ((code_point >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (code_point & 0x3F));
  } else {
    out += static_cast<char>(0xF0 | (code_point >> 18));
    out += static_cast<char>(0x80 | ((code_point >> 12) & 0x3F));
    out += static_cast<char>(0x80 | ((code_point >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (code_point & 0x3F));
  }
}

// Decodes the UTF-8 sequence at text[at]; returns its length, or 0 if it is not valid
// (bad continuation, overlong form, surrogate, beyond U+10FFFF).
size_t decode_utf8(const std::string& text, size_t at, unsigned& code_point) {
  // Per lead byte: sequence length, the payload bits it carries, the smallest code point
  // that needs this length (anything below is an overlong form).
  struct Lead {
    unsigned char low, high;
    size_t length;
    unsigned payload_mask, minimum;
  };
  static const Lead leads[] = {{0x00, 0x7F, 1, 0x7F, 0x0},
                               {0xC2, 0xDF, 2, 0x1F, 0x80},
                               {0xE0, 0xEF, 3, 0x0F, 0x800},
                               {0xF0, 0xF4, 4, 0x07, 0x10000}};
  const unsigned char first = static_cast<unsigned char>(text[at]);
  const Lead* lead = nullptr;
  for (const Lead& candidate : leads) {
    if (first >= candidate.low && first <= candidate.high) lead = &candidate;
  }
  if (lead == nullptr) return 0;
  const size_t length = lead->length;
  code_point = first & lead->payload_mask;
  if (at + length > text.size()) return 0;
  for (size_t k = 1; k < length; ++k) {
    const unsigned char next = static_cast<unsigned char>(text[at + k]);
    if ((next & 0xC0) != 0x80) return 0;
    code_point = (code_point << 6) | (next & 0x3F);
  }
  const bool surrogate = code_point >= 0xD800 && code_point <= 0xDFFF;
  if (code_point < lead->minimum || surrogate || code_point > 0x10FFFF) return 0;
  return length;
}

// XML 1.0 Char production: anything else makes the document ill-formed. HTML text also
// refuses control characters other than tab and newline, and the C1 controls.
bool markup_allows(unsigned code_point, Markup markup) {
  if (markup == Markup::kHtml) {
    if (code_point < 0x20) return code_point == '\t' || code_point == '\n';
    if (code_point >= 0x7F && code_point <= 0x9F) return false;
  }
  if (code_point < 0x20) return code_point == 0x9 || code_point == 0xA || code_point == 0xD;
  return code_point != 0xFFFE && code_point != 0xFFFF;
}

}  // namespace

std::string markup_escaped(const std::string& text, Markup markup) {
  std::string out;
  for (size_t at = 0; at < text.size();) {
    unsigned code_point = 0;
    const size_t length = decode_utf8(text, at, code_point);
    if (length == 0 || !markup_allows(code_point, markup)) {
      append_utf8(out, 0xFFFD);
      at += std::max<size_t>(length, 1);
      continue;
    }
    switch (code_point) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += markup == Markup::kHtml ? "&#39;" : "&apos;";
        break;
      default:
        out.append(text, at, length);
    }
    at += length;
  }
  return out;
}

}  // namespace facetlab
