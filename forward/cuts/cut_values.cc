#include "forward/cuts/cut_values.h"

#include <stdexcept>

namespace facetlab::forward {

double parameter_value(const std::map<std::string, double>& parameters, const std::string& name) {
  const auto found = parameters.find(name);
  if (found == parameters.end()) {
    throw std::logic_error("cut: parameter '" + name + "' missing after defaults were filled");
  }
  return found->second;
}

std::vector<double> catalogue_order_values(const CutInfo& info,
                                           const std::map<std::string, double>& parameters) {
  std::vector<double> values;
  values.reserve(info.parameters.size());
  for (const CutParameterInfo& parameter : info.parameters)
    values.push_back(parameter_value(parameters, parameter.name));
  return values;
}

}  // namespace facetlab::forward
