#include "forward/stone_json.h"

#include <set>

#include "util/error.h"
#include "util/json_access.h"

namespace facetlab::forward {
namespace {

using nlohmann::json;

RefractiveIndexModel index_from_json(const JsonPlace& place) {
  RefractiveIndexModel model;
  if (place.value().is_number()) {
    model.constant = place.number();
    if (model.constant < 1.0) place.fail("refractive index must be >= 1 (relative to air)");
    return model;
  }
  const std::string kind = place["model"].string();
  if (kind == "constant") {
    model.constant = place["n"].number();
  } else if (kind == "cauchy") {
    model.kind = RefractiveIndexModel::Kind::kCauchy;
    model.cauchy = place["coefficients"].numbers();
  } else if (kind == "sellmeier") {
    model.kind = RefractiveIndexModel::Kind::kSellmeier;
    model.sellmeier_b = place["B"].numbers();
    model.sellmeier_c = place["C_um2"].numbers();
  } else {
    place["model"].fail("unknown model '" + kind + "' (constant, cauchy or sellmeier)");
  }
  return model;
}

json index_to_json(const RefractiveIndexModel& model) {
  switch (model.kind) {
    case RefractiveIndexModel::Kind::kConstant:
      return model.constant;
    case RefractiveIndexModel::Kind::kCauchy:
      return {{"model", "cauchy"}, {"coefficients", model.cauchy}};
    case RefractiveIndexModel::Kind::kSellmeier:
      return {{"model", "sellmeier"}, {"B", model.sellmeier_b}, {"C_um2", model.sellmeier_c}};
  }
  return model.constant;
}

AbsorptionModel absorption_from_json(const JsonPlace& place) {
  AbsorptionModel model;
  if (place.value().is_number()) {
    model.constant_per_mm = place.number();
    return model;
  }
  model.table_wavelength_nm = place["wavelength_nm"].numbers();
  model.table_per_mm = place["per_mm"].numbers();
  if (model.table_wavelength_nm.empty()) place.fail("absorption table is empty");
  return model;
}

json absorption_to_json(const AbsorptionModel& model) {
  if (model.table_wavelength_nm.empty()) return model.constant_per_mm;
  return {{"wavelength_nm", model.table_wavelength_nm}, {"per_mm", model.table_per_mm}};
}

Material material_from_json(const JsonPlace& place) {
  place.require_object();
  Material material;
  if (place.has("name")) {
    material.name = place["name"].string();
    if (auto known = named_material(material.name)) material = *known;
  }
  if (place.has("refractive_index")) {
    material.refractive_index = index_from_json(place["refractive_index"]);
  } else if (!named_material(material.name)) {
    place.fail("needs refractive_index, or a name from the material table");
  }
  if (place.has("absorption_per_mm"))
    material.absorption = absorption_from_json(place["absorption_per_mm"]);
  validate_material(material, place.file() + ": " + place.where() + ": ");
  return material;
}

EdgeProfile profile_from_json(const JsonPlace& place) {
  EdgeProfile profile;
  if (place.has("curvature_per_mm")) {
    profile.curvature_per_mm = place["curvature_per_mm"].numbers();
    if (profile.curvature_per_mm.size() < 2)
      place["curvature_per_mm"].fail("needs at least 2 samples");
    for (double c : profile.curvature_per_mm) {
      if (!(c > 0.0)) place["curvature_per_mm"].fail("curvatures must be positive");
    }
  } else {
    profile.radius_mm = place["radius_mm"].number();
    if (profile.radius_mm < 0.0) place["radius_mm"].fail("must be >= 0");
  }
  return profile;
}

json profile_to_json(const EdgeProfile& profile) {
  if (!profile.curvature_per_mm.empty()) return {{"curvature_per_mm", profile.curvature_per_mm}};
  return {{"radius_mm", profile.radius_mm}};
}

EdgeRounding edges_from_json(const JsonPlace& place, const Stone& stone) {
  EdgeRounding edges;
  edges.rounding_radius_mm =
      place.has("rounding_radius_mm") ? place["rounding_radius_mm"].number() : 0.0;
  if (edges.rounding_radius_mm < 0.0) place["rounding_radius_mm"].fail("must be >= 0");
  if (!place.has("overrides")) return edges;
  const JsonPlace list = place["overrides"];
  for (size_t i = 0; i < list.size(); ++i) {
    const JsonPlace item = list[i];
    EdgeOverride override_edge;
    const JsonPlace pair = item["facets"];
    if (pair.size() != 2) pair.fail("expected two facet names");
    override_edge.facet_a = pair[0].string();
    override_edge.facet_b = pair[1].string();
    for (const auto& name : {override_edge.facet_a, override_edge.facet_b}) {
      if (stone.facet_index(name) < 0) pair.fail("no facet named '" + name + "'");
    }
    override_edge.profile = profile_from_json(item);
    edges.overrides.push_back(override_edge);
  }
  return edges;
}

}  // namespace

Stone stone_from_json(const json& document, const std::string& file) {
  const JsonPlace root(file, document);
  root.require_object();
  const std::string format = root["format"].string();
  if (format != kStoneFormat) {
    root["format"].fail("expected \"" + std::string(kStoneFormat) + "\", found \"" + format + "\"");
  }
  Stone stone;
  if (root.has("name")) stone.name = root["name"].string();
  stone.material = material_from_json(root["material"]);

  const JsonPlace facets = root["facets"];
  if (facets.size() == 0) facets.fail("no facets");
  std::set<std::string> names;
  for (size_t i = 0; i < facets.size(); ++i) {
    const JsonPlace item = facets[i];
    Facet facet;
    facet.name = item["name"].string();
    if (facet.name.empty()) item["name"].fail("facet name is empty");
    if (!names.insert(facet.name).second)
      item["name"].fail("facet name '" + facet.name + "' used twice");
    facet.group = item.has("group") ? item["group"].string() : "";
    facet.normal_in_stone = item["normal"].unit_vector3();
    facet.distance_mm = item["distance"].number();
    stone.facets.push_back(facet);
  }
  if (root.has("edges")) stone.edges = edges_from_json(root["edges"], stone);
  if (root.has("cut")) {
    const JsonPlace cut = root["cut"];
    CutSource source;
    source.type = cut["type"].string();
    if (cut.has("parameters")) {
      const JsonPlace parameters = cut["parameters"];
      parameters.require_object();
      for (const auto& item : parameters.value().items()) {
        source.parameters[item.key()] = parameters[item.key()].number();
      }
    }
    stone.cut = source;
  }
  return stone;
}

Stone parse_stone_json(const std::string& text, const std::string& file) {
  return stone_from_json(parse_json_text(text, file), file);
}

json stone_to_json(const Stone& stone) {
  json document;
  document["format"] = kStoneFormat;
  if (!stone.name.empty()) document["name"] = stone.name;
  json material;
  if (!stone.material.name.empty()) material["name"] = stone.material.name;
  material["refractive_index"] = index_to_json(stone.material.refractive_index);
  material["absorption_per_mm"] = absorption_to_json(stone.material.absorption);
  document["material"] = material;
  json facets = json::array();
  for (const Facet& f : stone.facets) {
    facets.push_back({{"name", f.name},
                      {"group", f.group},
                      {"normal", to_json(f.normal_in_stone)},
                      {"distance", f.distance_mm}});
  }
  document["facets"] = facets;
  if (stone.edges) {
    json edges = {{"rounding_radius_mm", stone.edges->rounding_radius_mm}};
    if (!stone.edges->overrides.empty()) {
      json overrides = json::array();
      for (const auto& o : stone.edges->overrides) {
        json item = profile_to_json(o.profile);
        item["facets"] = {o.facet_a, o.facet_b};
        overrides.push_back(item);
      }
      edges["overrides"] = overrides;
    }
    document["edges"] = edges;
  }
  if (stone.cut) {
    json parameters = json::object();
    for (const auto& [key, value] : stone.cut->parameters) parameters[key] = value;
    document["cut"] = {{"type", stone.cut->type}, {"parameters", parameters}};
  }
  return document;
}

std::string format_stone_json(const Stone& stone) {
  return dump_json(stone_to_json(stone));
}

}  // namespace facetlab::forward
