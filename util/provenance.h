#pragma once

// Where an output came from: the `provenance` object every JSON facetlab writes carries at
// its top level (docs/formats.md, "Provenance").

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace facetlab {

struct Provenance {
  std::string command;                                // the command line, as typed
  std::vector<std::string> input_paths;               // every file read, in the order read
  nlohmann::json options = nlohmann::json::object();  // the options in force, by flag
};

// facetlab's version and the git commit it was configured from ("unknown" outside a
// checkout).
std::string facetlab_version();
std::string facetlab_git_commit();

// {facetlab_version, git, command, inputs: [{path, sha256}], options, created}; `created` is
// the current UTC time as ISO 8601. Each input is read and hashed here: throws InputError
// naming a file that cannot be read.
nlohmann::json provenance_json(const Provenance& provenance);

// `document` with `provenance` set at its top level (replacing any it had).
nlohmann::json with_provenance(nlohmann::json document, const nlohmann::json& provenance);

}  // namespace facetlab
