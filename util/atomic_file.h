#pragma once

#include <string>

namespace facetlab {

// Writes `content` to `path` so that the file is either complete or untouched: the bytes go
// to a temporary file beside it, which is renamed over `path` only once fully written.
// Throws InputError (naming the path) when the folder cannot be written.
void write_file_atomically(const std::string& path, const std::string& content);

// Reads a whole regular file. Throws InputError for a missing file, a directory, or an
// unreadable one.
std::string read_text_file(const std::string& path);

}  // namespace facetlab
