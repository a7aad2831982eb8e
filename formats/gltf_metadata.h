// Component metadata <-> glTF extras (node.extras.mepack; layout documented in gltf_writer.h).
// Shared by the glTF reader and writer, and by anyone writing the same metadata elsewhere.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pipeline/model.h"

namespace mepack {

// "string", "real", "integer", "boolean".
const char* propertyTypeName(PropertyType type);
bool parsePropertyType(const std::string& name, PropertyType* type);

// The metadata object of a component (without the outer "mepack" key); empty object when the
// component has no metadata at all.
nlohmann::json componentExtras(const Component& component);
nlohmann::json propertiesToJson(const std::vector<Property>& properties);

// Reads the object written by componentExtras back into component (fields present in json
// overwrite; name, transform and mesh are untouched). Returns "" or a one-line error.
std::string componentFromExtras(const nlohmann::json& extras, Component& component);
std::string propertiesFromJson(const nlohmann::json& list, std::vector<Property>& properties);

// A foreign extras value (anything but our "mepack" key) as a loose property with set "":
// strings as they are, numbers as real/integer text, booleans as TRUE/FALSE, objects and
// arrays as compact JSON text.
Property foreignProperty(const std::string& name, const nlohmann::json& value);

// Shortest text that reads back as the same double ("0.05", "1e-07", "3").
std::string formatReal(double value);

}  // namespace mepack
