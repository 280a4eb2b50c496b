#pragma once

#include <stdexcept>
#include <string>

namespace facetlab {

// Bad input from a user's file or argument. The message is one line naming the file, the
// place in it and the problem; the CLI prints it and exits with code 2.
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& message) : std::runtime_error(message) {}
};

// "FILE: PLACE: PROBLEM", or "FILE: PROBLEM" when there is no place to name.
inline std::string located(const std::string& file, const std::string& place,
                           const std::string& problem) {
  std::string out = file.empty() ? std::string("<input>") : file;
  if (!place.empty()) out += ": " + place;
  return out + ": " + problem;
}

}  // namespace facetlab
