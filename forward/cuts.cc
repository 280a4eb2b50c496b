#include "forward/cuts.h"

#include "util/error.h"

namespace facetlab::forward {
namespace {

using ParameterMap = std::map<std::string, double>;

// A cut's catalogue entry and how its double values (catalogue order) become facets.
struct CutDefinition {
  CutInfo info;
  void (*check_relations)(const CutValues<double>&);  // may be null
  std::vector<Facet> (*build)(const CutValues<double>&);
};

const std::vector<CutDefinition>& cut_definitions() {
  static const std::vector<CutDefinition> definitions = {
      {chaton_cut_info(), nullptr,
       [](const CutValues<double>& v) {
         return step_cut_facets(step_cut_parameters(kChatonOutline, v));
       }},
      {round_brilliant_cut_info(), check_round_brilliant_parameters,
       [](const CutValues<double>& v) {
         return round_brilliant_facets(round_brilliant_parameters(v));
       }},
      {square_cut_info(), nullptr,
       [](const CutValues<double>& v) {
         return step_cut_facets(step_cut_parameters(kSquareOutline, v));
       }},
      {flat_square_cut_info(), nullptr,
       [](const CutValues<double>& v) { return flat_plate_facets(flat_square_parameters(v)); }},
      {flat_circle_cut_info(), nullptr,
       [](const CutValues<double>& v) { return flat_plate_facets(flat_circle_parameters(v)); }},
      {prism_cut_info(), nullptr,
       [](const CutValues<double>& v) { return prism_facets(prism_parameters(v)); }},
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
  const std::vector<double> values = catalogue_order_values(definition->info, complete);
  const CutValues<double> cut_values{values.data(), values.data()};
  if (definition->check_relations) definition->check_relations(cut_values);
  validate_material(material, "cut " + type + ": material: ");

  Stone stone;
  stone.name = type;
  stone.material = material;
  stone.facets = definition->build(cut_values);
  stone.cut = CutSource{type, complete};
  return stone;
}

}  // namespace facetlab::forward
