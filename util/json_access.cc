#include "util/json_access.h"

#include <cmath>

#include "util/error.h"

namespace facetlab {

namespace {
const char* type_name(const nlohmann::json& v) {
  return v.type_name();
}
}  // namespace

void JsonPlace::fail(const std::string& problem) const {
  throw InputError(located(file_, where(), problem));
}

bool JsonPlace::has(const std::string& key) const {
  return value_->is_object() && value_->contains(key);
}

JsonPlace JsonPlace::operator[](const std::string& key) const {
  require_object();
  const auto found = value_->find(key);
  if (found == value_->end()) fail("missing key '" + key + "'");
  return JsonPlace(file_, *found, pointer_ + "/" + key);
}

JsonPlace JsonPlace::operator[](size_t index) const {
  require_array();
  if (index >= value_->size()) fail("needs at least " + std::to_string(index + 1) + " entries");
  return JsonPlace(file_, (*value_)[index], pointer_ + "/" + std::to_string(index));
}

size_t JsonPlace::size() const {
  require_array();
  return value_->size();
}

void JsonPlace::require_object() const {
  if (!value_->is_object()) fail(std::string("expected an object, found ") + type_name(*value_));
}

void JsonPlace::require_array() const {
  if (!value_->is_array()) fail(std::string("expected an array, found ") + type_name(*value_));
}

double JsonPlace::number() const {
  if (!value_->is_number()) fail(std::string("expected a number, found ") + type_name(*value_));
  const double x = value_->get<double>();
  if (!std::isfinite(x)) fail("number is not finite");
  return x;
}

double JsonPlace::positive_number() const {
  const double x = number();
  if (!(x > 0.0)) fail("must be positive");
  return x;
}

int JsonPlace::integer() const {
  const double x = number();
  if (x != std::floor(x) || std::abs(x) > 1e9) fail("expected a whole number");
  return static_cast<int>(x);
}

bool JsonPlace::boolean() const {
  if (!value_->is_boolean())
    fail(std::string("expected true or false, found ") + type_name(*value_));
  return value_->get<bool>();
}

std::string JsonPlace::string() const {
  if (!value_->is_string()) fail(std::string("expected a string, found ") + type_name(*value_));
  return value_->get<std::string>();
}

Eigen::Vector3d JsonPlace::vector3() const {
  require_array();
  if (value_->size() != 3) fail("expected 3 numbers [x, y, z]");
  return {(*this)[0].number(), (*this)[1].number(), (*this)[2].number()};
}

Eigen::Vector3d JsonPlace::unit_vector3() const {
  const Eigen::Vector3d v = vector3();
  const double length = v.norm();
  if (!(length > 1e-12) || !std::isfinite(length)) fail("direction has zero length");
  // Leave a vector that is already unit as it is, so that files round-trip bit-exactly.
  if (std::abs(length - 1.0) <= 4e-16) return v;
  return v / length;
}

std::vector<double> JsonPlace::numbers() const {
  std::vector<double> out;
  for (size_t i = 0; i < size(); ++i) out.push_back((*this)[i].number());
  return out;
}

nlohmann::json parse_json_text(const std::string& text, const std::string& file) {
  if (text.find_first_not_of(" \t\r\n") == std::string::npos) {
    throw InputError(located(file, "", "file is empty"));
  }
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    size_t line = 1;
    size_t column = 1;
    const size_t end = std::min(e.byte > 0 ? e.byte - 1 : 0, text.size());
    for (size_t i = 0; i < end; ++i) {
      if (text[i] == '\n') {
        ++line;
        column = 1;
      } else {
        ++column;
      }
    }
    std::string what = e.what();
    const auto colon = what.find("syntax error");
    if (colon != std::string::npos) what = what.substr(colon);
    throw InputError(located(file,
                             "line " + std::to_string(line) + ", column " + std::to_string(column),
                             "invalid JSON: " + what));
  } catch (const nlohmann::json::exception& e) {
    // e.g. out_of_range for a number too large for a double; it carries no position.
    std::string what = e.what();
    const auto bracket = what.find("] ");
    throw InputError(located(
        file, "", "invalid JSON: " + what.substr(bracket == std::string::npos ? 0 : bracket + 2)));
  }
}

std::string dump_json(const nlohmann::json& document) {
  return document.dump(2) + "\n";
}

nlohmann::json to_json(const Eigen::Vector3d& v) {
  return nlohmann::json::array({v.x(), v.y(), v.z()});
}

nlohmann::json number_or_null(double value) {
  return std::isfinite(value) ? nlohmann::json(value) : nlohmann::json(nullptr);
}

}  // namespace facetlab
