#include "forward/cuts.h"

#include <functional>

#include "util/error.h"

namespace facetlab::forward {
namespace {

using ParameterMap = std::map<std::string, double>;

struct CutDefinition {
  CutInfo info;
  std::function<void(const ParameterMap&)> check_relations;  // may be empty
  std::function<std::vector<Facet>(const ParameterMap&)> build;
};

const std::vector<CutDefinition>& cut_definitions() {
  static const std::vector<CutDefinition> definitions = {
      {chaton_cut_info(), nullptr,
       [](const ParameterMap& m) { return chaton_facets(chaton_parameters(m)); }},
      {round_brilliant_cut_info(), check_round_brilliant_parameters,
       [](const ParameterMap& m) { return round_brilliant_facets(round_brilliant_parameters(m)); }},
      {square_cut_info(), nullptr,
       [](const ParameterMap& m) { return square_facets(square_parameters(m)); }},
      {flat_square_cut_info(), nullptr,
       [](const ParameterMap& m) { return flat_square_facets(flat_square_parameters(m)); }},
      {flat_circle_cut_info(), nullptr,
       [](const ParameterMap& m) { return flat_circle_facets(flat_circle_parameters(m)); }},
      {prism_cut_info(), nullptr,
       [](const ParameterMap& m) { return prism_facets(prism_parameters(m)); }},
  };
  return definitions;
}

std::string joined_names(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& name : names) out += (out.empty() ? "" : ", ") + name;
  return out;
}

// Defaults overlaid with the given values, after checking every name and value.
ParameterMap complete_parameters(const CutInfo& info, const ParameterMap& given) {
  const std::string cut = "cut " + info.type;
  ParameterMap complete;
  std::vector<std::string> known;
  for (const CutParameterInfo& parameter : info.parameters) {
    complete[parameter.name] = parameter.default_value;
    known.push_back(parameter.name);
  }
  for (const auto& [name, value] : given) {
    if (complete.count(name) == 0) {
      throw InputError(located(cut, "parameter '" + name + "'",
                               "unknown; " + info.type + " has " + joined_names(known)));
    }
    complete[name] = value;
  }
  for (const CutParameterInfo& parameter : info.parameters) {
    const double value = complete[parameter.name];
    if (!parameter.range.contains(value)) {
      throw InputError(
          located(cut, "parameter '" + parameter.name + "' = " + format_parameter_value(value),
                  "must be " + std::string(parameter.range.whole_number ? "" : "in ") +
                      parameter.range.describe()));
    }
  }
  return complete;
}

}  // namespace

const std::vector<CutInfo>& cut_catalogue() {
  static const std::vector<CutInfo> catalogue = [] {
    std::vector<CutInfo> infos;
    for (const CutDefinition& definition : cut_definitions()) infos.push_back(definition.info);
    return infos;
  }();
  return catalogue;
}

const CutInfo* find_cut(const std::string& type) {
  for (const CutInfo& info : cut_catalogue()) {
    if (info.type == type) return &info;
  }
  return nullptr;
}

Stone make_cut(const std::string& type, const std::map<std::string, double>& parameters,
               const Material& material) {
  const CutDefinition* definition = nullptr;
  std::vector<std::string> types;
  for (const CutDefinition& candidate : cut_definitions()) {
    types.push_back(candidate.info.type);
    if (candidate.info.type == type) definition = &candidate;
  }
  if (definition == nullptr) {
    throw InputError(
        located("cut", "type '" + type + "'", "unknown; known types: " + joined_names(types)));
  }
  const ParameterMap complete = complete_parameters(definition->info, parameters);
  if (definition->check_relations) definition->check_relations(complete);
  validate_material(material, "cut " + type + ": material: ");

  Stone stone;
  stone.name = type;
  stone.material = material;
  stone.facets = definition->build(complete);
  stone.cut = CutSource{type, complete};
  return stone;
}

}  // namespace facetlab::forward
