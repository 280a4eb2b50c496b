#pragma once

// CLI11's App declared without CLI11 itself: the command headers name it, and only the .cc
// files that build the options include <CLI/CLI.hpp> (its parse alone takes seconds).

namespace CLI {
class App;
}  // namespace CLI
