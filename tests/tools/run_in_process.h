#pragma once

// Runs facetlab::cli::run in this process, as main does, with stdout and stderr captured
// apart: quick enough for tables of hundreds of command lines.

#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "tools/cli.h"

namespace facetlab::test {

struct InProcessRun {
  int exit_code = -1;
  std::string out;  // stdout
  std::string err;  // stderr
};

inline InProcessRun run_in_process(const std::vector<std::string>& arguments) {
  std::vector<std::string> words = {"facetlab"};
  words.insert(words.end(), arguments.begin(), arguments.end());
  std::vector<char*> argv;
  for (std::string& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);
  std::ostringstream out, err;
  std::streambuf* const old_out = std::cout.rdbuf(out.rdbuf());
  std::streambuf* const old_err = std::cerr.rdbuf(err.rdbuf());
  InProcessRun run;
  run.exit_code = facetlab::cli::run(static_cast<int>(words.size()), argv.data());
  std::cout.rdbuf(old_out);
  std::cerr.rdbuf(old_err);
  run.out = out.str();
  run.err = err.str();
  return run;
}

// Splits a command line at spaces (the tables' arguments hold none of their own).
inline std::vector<std::string> words_of(const std::string& line) {
  std::vector<std::string> words;
  std::istringstream in(line);
  for (std::string w; in >> w;) words.push_back(w);
  return words;
}

}  // namespace facetlab::test
