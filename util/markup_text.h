#pragma once

// Text that is safe inside XML (SVG) or HTML element content and quoted attributes. Names
// come from users' files (facet names, titles), so nothing in them may open a tag or end an
// attribute: the five special characters are escaped, and bytes that are not valid UTF-8 or
// characters the markup does not allow become U+FFFD.

#include <string>

namespace facetlab {

enum class Markup { kXml, kHtml };

std::string markup_escaped(const std::string& text, Markup markup);

}  // namespace facetlab
