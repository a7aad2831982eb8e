#include "pipeline/normals_component_type.h"

#include <algorithm>
#include <cctype>

namespace mepack {
namespace {

std::string lower(const std::string& s) {
  std::string out = s;
  std::transform(out.begin(), out.end(), out.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return out;
}

// Lower-case alphanumeric words of a text ("Rohrbogen 90°" -> "rohrbogen", "90").
std::vector<std::string> words(const std::string& text) {
  std::vector<std::string> out;
  std::string word;
  for (char ch : text + " ") {
    unsigned char c = static_cast<unsigned char>(ch);
    if (std::isalnum(c) || c >= 0x80) {
      word.push_back(char(std::tolower(c)));
    } else if (!word.empty()) {
      out.push_back(word);
      word.clear();
    }
  }
  return out;
}

// English keys match the start of a word ("pipes", "elbow90"); German keys anywhere in a word,
// because German compounds them ("Heizungsrohr", "Rohrbogen").
bool matches(const std::vector<std::string>& ws, std::initializer_list<const char*> word_starts,
             std::initializer_list<const char*> word_parts) {
  for (const std::string& w : ws) {
    for (const char* k : word_starts)
      if (w.rfind(k, 0) == 0) return true;
    for (const char* k : word_parts)
      if (w.find(k) != std::string::npos) return true;
  }
  return false;
}

// IFC classes (lower case, with and without the IFC4 "StandardCase"/"Type" suffixes handled by
// prefix match) whose products are round in cross-section or mostly plane faces.
ShapeHint hintForClass(const std::string& ifc_class) {
  const std::string c = lower(ifc_class);
  if (c.empty()) return ShapeHint::Unknown;
  for (const char* curved : {"ifcpipesegment", "ifcpipefitting", "ifcvalve", "ifcpump", "ifctank", "ifcflowmeter"})
    if (c.rfind(curved, 0) == 0) return ShapeHint::Curved;
  for (const char* planar : {"ifcwall", "ifcslab", "ifcplate", "ifcroof", "ifccovering", "ifcdoor", "ifcwindow",
                             "ifcstair", "ifcfooting", "ifccurtainwall", "ifccabletrayfitting", "ifccablecarriersegment",
                             "ifccablecarrierfitting", "ifcspace", "ifcbuildingelementpart"})
    if (c.rfind(planar, 0) == 0) return ShapeHint::Planar;
  return ShapeHint::Unknown;
}

}  // namespace

const char* shapeHintName(ShapeHint hint) {
  switch (hint) {
    case ShapeHint::Planar: return "planar";
    case ShapeHint::Curved: return "curved";
    case ShapeHint::Unknown: break;
  }
  return "unknown";
}

ShapeHint shapeHintForComponent(const Component& component) {
  ShapeHint by_class = hintForClass(component.ifc_class);
  if (by_class != ShapeHint::Unknown) return by_class;
  // Proxies, generic flow fittings/segments and models without classes: the words people use.
  const std::vector<std::string> ws =
      words(component.predefined_type + " " + component.object_type + " " + component.type_name + " " + component.name);
  if (matches(ws, {"pipe", "elbow", "bend", "valve", "flange", "round", "circular", "cylind", "reducer", "pump", "tank", "rund"},
              {"rohr", "bogen", "ventil", "flansch", "pumpe", "speicher"}))
    return ShapeHint::Curved;
  if (matches(ws, {"wall", "slab", "plate", "floor", "ceiling", "roof", "door", "window", "rectangular"},
              {"wand", "decke", "platte", "fenster", "rechteck"}))
    return ShapeHint::Planar;
  return ShapeHint::Unknown;
}

std::vector<ShapeHint> meshShapeHints(const Model& model) {
  std::vector<ShapeHint> hints(model.meshes.size(), ShapeHint::Unknown);
  std::vector<bool> curved(model.meshes.size(), false), planar(model.meshes.size(), false), unknown(model.meshes.size(), false);
  for (const Component& c : model.components) {
    ShapeHint h = shapeHintForComponent(c);
    std::vector<int32_t> meshes = c.lod_meshes;
    meshes.push_back(c.mesh);
    for (int32_t m : meshes) {
      if (m < 0 || size_t(m) >= model.meshes.size()) continue;
      (h == ShapeHint::Curved ? curved : h == ShapeHint::Planar ? planar : unknown)[size_t(m)] = true;
    }
  }
  for (size_t m = 0; m < hints.size(); ++m) {
    if (curved[m]) hints[m] = ShapeHint::Curved;
    else if (planar[m] && !unknown[m]) hints[m] = ShapeHint::Planar;
  }
  return hints;
}

}  // namespace mepack
