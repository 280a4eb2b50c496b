#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace facetlab {

// A place in a JSON document, for error messages: "stone.json: /facets/3/normal: ...".
// Every accessor throws InputError naming the file, the JSON pointer and the problem.
class JsonPlace {
 public:
  JsonPlace(std::string file, const nlohmann::json& value, std::string pointer = "")
      : file_(std::move(file)), value_(&value), pointer_(std::move(pointer)) {}

  const nlohmann::json& value() const { return *value_; }
  const std::string& file() const { return file_; }
  std::string where() const { return pointer_.empty() ? "/" : pointer_; }

  bool has(const std::string& key) const;
  JsonPlace operator[](const std::string& key) const;  // the key must exist
  JsonPlace operator[](size_t index) const;            // the index must exist
  size_t size() const;                                 // of an array

  double number() const;  // a finite number
  double positive_number() const;
  int integer() const;
  bool boolean() const;
  std::string string() const;
  Eigen::Vector3d vector3() const;
  Eigen::Vector3d unit_vector3() const;  // normalised; zero or non-finite length rejected
  std::vector<double> numbers() const;   // array of finite numbers
  void require_object() const;
  void require_array() const;

  [[noreturn]] void fail(const std::string& problem) const;

 private:
  std::string file_;
  const nlohmann::json* value_;
  std::string pointer_;
};

// Parses JSON text; a syntax error names the line and column.
nlohmann::json parse_json_text(const std::string& text, const std::string& file);

// Pretty-printed JSON with a final newline; numbers printed so they read back bit-exactly.
std::string dump_json(const nlohmann::json& document);

nlohmann::json to_json(const Eigen::Vector3d& v);

// `value`, or null when it is NaN or infinite: JSON has neither, and saying so here keeps
// an in-memory document equal to what a reader will see.
nlohmann::json number_or_null(double value);

}  // namespace facetlab
