#include "formats/gltf_metadata.h"

#include <charconv>
#include <cmath>

namespace mepack {

using nlohmann::json;

const char* propertyTypeName(PropertyType type) {
  switch (type) {
    case PropertyType::Real: return "real";
    case PropertyType::Integer: return "integer";
    case PropertyType::Boolean: return "boolean";
    case PropertyType::String: break;
  }
  return "string";
}

bool parsePropertyType(const std::string& name, PropertyType* type) {
  static const PropertyType kTypes[] = {PropertyType::String, PropertyType::Real, PropertyType::Integer,
                                        PropertyType::Boolean};
  for (PropertyType t : kTypes)
    if (name == propertyTypeName(t)) {
      *type = t;
      return true;
    }
  return false;
}

json propertiesToJson(const std::vector<Property>& properties) {
  json list = json::array();
  for (const Property& p : properties) {
    json item = {{"set", p.set}, {"name", p.name}, {"value", p.value}};
    if (!p.unit.empty()) item["unit"] = p.unit;
    if (p.type != PropertyType::String) item["type"] = propertyTypeName(p.type);
    list.push_back(std::move(item));
  }
  return list;
}

json componentExtras(const Component& c) {
  json out = json::object();
  auto put = [&](const char* key, const std::string& value) {
    if (!value.empty()) out[key] = value;
  };
  put("id", c.id);
  put("class", c.ifc_class);
  put("predefinedType", c.predefined_type);
  put("objectType", c.object_type);
  put("typeName", c.type_name);
  put("storey", c.storey);
  if (!c.systems.empty()) out["systems"] = c.systems;
  if (!c.properties.empty()) out["properties"] = propertiesToJson(c.properties);
  return out;
}

std::string propertiesFromJson(const json& list, std::vector<Property>& properties) {
  if (!list.is_array()) return "properties is not an array";
  for (const json& item : list) {
    if (!item.is_object()) return "property is not an object";
    Property p;
    auto text = [&](const char* key, std::string& target) -> bool {
      auto it = item.find(key);
      if (it == item.end()) return true;
      if (!it->is_string()) return false;
      target = it->get<std::string>();
      return true;
    };
    std::string type = "string";
    if (!text("set", p.set) || !text("name", p.name) || !text("value", p.value) || !text("unit", p.unit) ||
        !text("type", type))
      return "property field is not a string";
    if (!parsePropertyType(type, &p.type)) return "unknown property type '" + type + "'";
    properties.push_back(std::move(p));
  }
  return "";
}

std::string componentFromExtras(const json& extras, Component& c) {
  if (!extras.is_object()) return "extras.mepack is not an object";
  struct Field {
    const char* key;
    std::string* target;
  };
  const Field fields[] = {{"id", &c.id},           {"class", &c.ifc_class}, {"predefinedType", &c.predefined_type},
                          {"objectType", &c.object_type}, {"typeName", &c.type_name}, {"storey", &c.storey}};
  for (const Field& f : fields) {
    auto it = extras.find(f.key);
    if (it == extras.end()) continue;
    if (!it->is_string()) return std::string("extras.mepack.") + f.key + " is not a string";
    *f.target = it->get<std::string>();
  }
  if (auto it = extras.find("systems"); it != extras.end()) {
    if (!it->is_array()) return "extras.mepack.systems is not an array";
    for (const json& s : *it) {
      if (!s.is_string()) return "extras.mepack.systems holds a non-string";
      c.systems.push_back(s.get<std::string>());
    }
  }
  if (auto it = extras.find("properties"); it != extras.end()) {
    std::string error = propertiesFromJson(*it, c.properties);
    if (!error.empty()) return "extras.mepack: " + error;
  }
  return "";
}

std::string formatReal(double value) {
  if (!std::isfinite(value)) return std::isnan(value) ? "NaN" : (value > 0 ? "INF" : "-INF");
  char buffer[64];
  auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  return std::string(buffer, result.ptr);
}

Property foreignProperty(const std::string& name, const json& value) {
  Property p;
  p.name = name;
  if (value.is_string()) {
    p.value = value.get<std::string>();
  } else if (value.is_boolean()) {
    p.value = value.get<bool>() ? "TRUE" : "FALSE";
    p.type = PropertyType::Boolean;
  } else if (value.is_number_integer()) {
    p.value = value.dump();
    p.type = PropertyType::Integer;
  } else if (value.is_number()) {
    p.value = formatReal(value.get<double>());
    p.type = PropertyType::Real;
  } else {
    p.value = value.dump();
  }
  return p;
}

}  // namespace mepack
