// IFC4 STEP writer: streams a Model as IfcProject / site / building / storeys / products.
//
// Which attributes an entity has, and in which order, comes from IFC++'s schema classes
// (EntityFactory + getAttributes), so any IFC4 product class in Component::ifc_class gets a
// correct STEP line; classes IFC++ does not know, or abstract ones, become IfcBuildingElementProxy.
#include "formats/ifc_writer.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <set>
#include <vector>

#include <ifcpp/IFC4/EntityFactory.h>
#include <ifcpp/IFC4/include/IfcElement.h>
#include <ifcpp/IFC4/include/IfcFeatureElementSubtraction.h>
#include <ifcpp/IFC4/include/IfcSpace.h>
#include <ifcpp/IFC4/include/IfcTypeProduct.h>
#include <ifcpp/model/BuildingObject.h>

namespace mepack {
namespace {

// glTF Y up -> IFC Z up: (x, y, z) -> (x, -z, y), the inverse of readIfc's rotation.
constexpr Transform kYUpToZUp = {1, 0, 0, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 0, 0, 1};

// ---------------------------------------------------------------------------------------------
// STEP text

std::string stepReal(double v) {
  if (!std::isfinite(v)) v = 0;
  char buffer[48];
  for (int precision = 15; precision <= 17; ++precision) {
    std::snprintf(buffer, sizeof(buffer), "%.*G", precision, v);
    if (std::strtod(buffer, nullptr) == v) break;
  }
  std::string s = buffer;
  // STEP reals need a decimal point before any exponent: 100 -> 100., 1E-05 -> 1.E-05.
  if (s.find('.') == std::string::npos) {
    size_t e = s.find('E');
    if (e == std::string::npos) s += '.';
    else s.insert(e, ".");
  }
  return s;
}

std::string stepFloat(float v) {  // positions: float precision is what the model holds
  if (!std::isfinite(v)) v = 0;
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.9G", static_cast<double>(v));
  std::string s = buffer;
  if (s.find('.') == std::string::npos) {
    size_t e = s.find('E');
    if (e == std::string::npos) s += '.';
    else s.insert(e, ".");
  }
  return s;
}

// UTF-8 to a quoted STEP string: printable ASCII as is ('' and \\ escaped), the rest as \X2\.
std::string stepString(const std::string& utf8) {
  std::string out = "'";
  std::vector<uint16_t> wide;
  auto flushWide = [&]() {
    if (wide.empty()) return;
    out += "\\X2\\";
    char hex[8];
    for (uint16_t u : wide) {
      std::snprintf(hex, sizeof(hex), "%04X", u);
      out += hex;
    }
    out += "\\X0\\";
    wide.clear();
  };
  for (size_t i = 0; i < utf8.size();) {
    unsigned char c = static_cast<unsigned char>(utf8[i]);
    uint32_t cp = 0;
    size_t n = 1;
    if (c < 0x80) cp = c;
    else if ((c >> 5) == 6 && i + 1 < utf8.size()) { cp = ((c & 0x1F) << 6) | (utf8[i + 1] & 0x3F); n = 2; }
    else if ((c >> 4) == 14 && i + 2 < utf8.size()) { cp = ((c & 0x0F) << 12) | ((utf8[i + 1] & 0x3F) << 6) | (utf8[i + 2] & 0x3F); n = 3; }
    else if ((c >> 3) == 30 && i + 3 < utf8.size()) {
      cp = ((c & 0x07) << 18) | ((utf8[i + 1] & 0x3F) << 12) | ((utf8[i + 2] & 0x3F) << 6) | (utf8[i + 3] & 0x3F);
      n = 4;
    } else cp = 0xFFFD;
    i += n;
    if (cp >= 0x20 && cp < 0x7F) {
      flushWide();
      if (cp == '\'') out += "''";
      else if (cp == '\\') out += "\\\\";
      else out += static_cast<char>(cp);
    } else if (cp >= 0x10000) {
      cp -= 0x10000;
      wide.push_back(static_cast<uint16_t>(0xD800 + (cp >> 10)));
      wide.push_back(static_cast<uint16_t>(0xDC00 + (cp & 0x3FF)));
    } else {
      wide.push_back(static_cast<uint16_t>(cp));
    }
  }
  flushWide();
  out += "'";
  return out;
}

std::string optionalString(const std::string& s) { return s.empty() ? "$" : stepString(s); }

std::string ref(int id) { return "#" + std::to_string(id); }

std::string refList(const std::vector<int>& ids) {
  std::string out = "(";
  for (size_t i = 0; i < ids.size(); ++i) {
    if (i) out += ',';
    out += ref(ids[i]);
  }
  return out + ")";
}

// Enumeration literal, or "" when the text cannot be one.
std::string enumLiteral(const std::string& s) {
  if (s.empty()) return {};
  for (char c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_')) return {};
  std::string upper = s;
  for (char& c : upper) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return "." + upper + ".";
}

// ---------------------------------------------------------------------------------------------
// GlobalIds

const char kGuidChars[] = "0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz_$";

bool isGlobalId(const std::string& s) {
  if (s.size() != 22) return false;
  for (char c : s)
    if (!std::strchr(kGuidChars, c) || c == '\0') return false;
  return s[0] >= '0' && s[0] <= '3';
}

uint64_t fnv1a(const std::string& s, uint64_t seed) {
  uint64_t h = 1469598103934665603ull ^ seed;
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

std::string guidFromBits(uint64_t high, uint64_t low) {
  // 128 bits -> 22 characters: 2 bits, then 21 groups of 6 bits.
  std::string out(22, '0');
  out[0] = kGuidChars[(high >> 62) & 3];
  uint64_t h = high << 2 | low >> 62, l = low << 2;
  for (int i = 1; i < 22; ++i) {
    out[i] = kGuidChars[(h >> 58) & 63];
    h = h << 6 | l >> 58;
    l <<= 6;
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// Schema questions answered by IFC++'s generated classes

struct ClassInfo {
  std::string step_name;           // "IFCPIPESEGMENT"
  std::vector<std::string> attributes;  // in STEP order
  bool usable = false;
};

// Abstract IFC4 entities IFC++ would still instantiate.
const std::set<std::string> kAbstract = {
    "IFCELEMENT", "IFCBUILDINGELEMENT", "IFCFEATUREELEMENT", "IFCFEATUREELEMENTADDITION",
    "IFCFEATUREELEMENTSUBTRACTION", "IFCELEMENTCOMPONENT", "IFCPRODUCT", "IFCSPATIALELEMENT",
    "IFCSPATIALSTRUCTUREELEMENT", "IFCELEMENTTYPE", "IFCBUILDINGELEMENTTYPE", "IFCDISTRIBUTIONFLOWELEMENTTYPE",
    "IFCDISTRIBUTIONCONTROLELEMENTTYPE", "IFCFLOWSEGMENTTYPE", "IFCFLOWFITTINGTYPE", "IFCFLOWTERMINALTYPE",
    "IFCFLOWCONTROLLERTYPE", "IFCFLOWMOVINGDEVICETYPE", "IFCFLOWSTORAGEDEVICETYPE", "IFCFLOWTREATMENTDEVICETYPE",
    "IFCENERGYCONVERSIONDEVICETYPE", "IFCELEMENTCOMPONENTTYPE", "IFCSPATIALELEMENTTYPE",
    "IFCSPATIALSTRUCTUREELEMENTTYPE", "IFCTYPEOBJECT"};

class Schema {
 public:
  // Product (occurrence) classes: IfcElement subtypes and IfcSpace, not openings.
  const ClassInfo& product(const std::string& ifc_class) {
    auto it = products_.find(ifc_class);
    if (it != products_.end()) return it->second;
    ClassInfo info = lookup(ifc_class, [](BuildingEntity* e) {
      return (dynamic_cast<IfcElement*>(e) || dynamic_cast<IfcSpace*>(e)) && !dynamic_cast<IfcFeatureElementSubtraction*>(e);
    });
    return products_.emplace(ifc_class, info).first->second;
  }

  // Type classes: IfcTypeProduct subtypes, with the two list attributes IFC++ does not list.
  const ClassInfo& type(const std::string& ifc_class) {
    auto it = types_.find(ifc_class);
    if (it != types_.end()) return it->second;
    ClassInfo info = lookup(ifc_class, [](BuildingEntity* e) { return dynamic_cast<IfcTypeProduct*>(e) != nullptr; });
    if (info.usable) {
      auto at = std::find(info.attributes.begin(), info.attributes.end(), "ApplicableOccurrence");
      if (at == info.attributes.end()) {
        info.usable = false;
      } else {
        info.attributes.insert(at + 1, {"HasPropertySets", "RepresentationMaps"});
        if (info.attributes.size() != expected_count_) info.usable = false;
      }
    }
    return types_.emplace(ifc_class, info).first->second;
  }

 private:
  template <class Accept>
  ClassInfo lookup(const std::string& ifc_class, Accept accept) {
    ClassInfo info;
    std::string upper = ifc_class;
    for (char& c : upper) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    info.step_name = upper;
    if (upper.rfind("IFC", 0) != 0 || kAbstract.count(upper)) return info;
    std::unique_ptr<BuildingEntity> entity(EntityFactory::createEntityObject(upper));
    if (!entity || !accept(entity.get())) return info;
    std::vector<std::pair<std::string, shared_ptr<BuildingObject>>> attributes;
    entity->getAttributes(attributes);
    for (const auto& a : attributes) info.attributes.push_back(a.first);
    expected_count_ = entity->getNumAttributes();
    info.usable = dynamic_cast<IfcTypeProduct*>(entity.get()) ? true : info.attributes.size() == expected_count_;
    return info;
  }

  std::map<std::string, ClassInfo> products_, types_;
  size_t expected_count_ = 0;
};

// ---------------------------------------------------------------------------------------------
// Units of property values

struct UnitSpec {
  const char* prefix;  // "" or "MILLI"
  const char* name;    // SI unit name
  const char* type;    // IfcUnitEnum
  const char* measure; // value type for a real in this unit
};

const std::map<std::string, UnitSpec>& siUnits() {
  static const std::map<std::string, UnitSpec> kUnits = {
      {"m", {"", "METRE", "LENGTHUNIT", "IFCLENGTHMEASURE"}},
      {"mm", {"MILLI", "METRE", "LENGTHUNIT", "IFCLENGTHMEASURE"}},
      {"cm", {"CENTI", "METRE", "LENGTHUNIT", "IFCLENGTHMEASURE"}},
      {"km", {"KILO", "METRE", "LENGTHUNIT", "IFCLENGTHMEASURE"}},
      {"m2", {"", "SQUARE_METRE", "AREAUNIT", "IFCAREAMEASURE"}},
      {"m3", {"", "CUBIC_METRE", "VOLUMEUNIT", "IFCVOLUMEMEASURE"}},
      {"g", {"", "GRAM", "MASSUNIT", "IFCMASSMEASURE"}},
      {"kg", {"KILO", "GRAM", "MASSUNIT", "IFCMASSMEASURE"}},
      {"s", {"", "SECOND", "TIMEUNIT", "IFCTIMEMEASURE"}},
      {"K", {"", "KELVIN", "THERMODYNAMICTEMPERATUREUNIT", "IFCTHERMODYNAMICTEMPERATUREMEASURE"}},
      {"°C", {"", "DEGREE_CELSIUS", "THERMODYNAMICTEMPERATUREUNIT", "IFCTHERMODYNAMICTEMPERATUREMEASURE"}},
      {"W", {"", "WATT", "POWERUNIT", "IFCPOWERMEASURE"}},
      {"kW", {"KILO", "WATT", "POWERUNIT", "IFCPOWERMEASURE"}},
      {"Pa", {"", "PASCAL", "PRESSUREUNIT", "IFCPRESSUREMEASURE"}},
      {"kPa", {"KILO", "PASCAL", "PRESSUREUNIT", "IFCPRESSUREMEASURE"}},
      {"V", {"", "VOLT", "ELECTRICVOLTAGEUNIT", "IFCELECTRICVOLTAGEMEASURE"}},
      {"A", {"", "AMPERE", "ELECTRICCURRENTUNIT", "IFCELECTRICCURRENTMEASURE"}},
      {"Hz", {"", "HERTZ", "FREQUENCYUNIT", "IFCFREQUENCYMEASURE"}},
      {"rad", {"", "RADIAN", "PLANEANGLEUNIT", "IFCPLANEANGLEMEASURE"}},
      {"lm", {"", "LUMEN", "LUMINOUSFLUXUNIT", "IFCLUMINOUSFLUXMEASURE"}},
      {"lx", {"", "LUX", "ILLUMINANCEUNIT", "IFCILLUMINANCEMEASURE"}},
      {"cd", {"", "CANDELA", "LUMINOUSINTENSITYUNIT", "IFCLUMINOUSINTENSITYMEASURE"}},
      {"N", {"", "NEWTON", "FORCEUNIT", "IFCFORCEMEASURE"}},
      {"J", {"", "JOULE", "ENERGYUNIT", "IFCENERGYMEASURE"}},
  };
  return kUnits;
}

float linearToSrgb(float c) {
  c = std::min(1.f, std::max(0.f, c));
  return c <= 0.0031308f ? 12.92f * c : 1.055f * std::pow(c, 1.f / 2.4f) - 0.055f;
}

bool parseReal(const std::string& s, double& out) {
  if (s.empty()) return false;
  char* end = nullptr;
  out = std::strtod(s.c_str(), &end);
  return end && *end == '\0' && std::isfinite(out);
}

bool parseInteger(const std::string& s, long long& out) {
  if (s.empty()) return false;
  char* end = nullptr;
  out = std::strtoll(s.c_str(), &end, 10);
  return end && *end == '\0';
}

// Rigid (rotation + translation, no scale) within a tolerance.
bool isRigid(const Transform& t) {
  const double tol = 1e-6;
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) {
      double dot = 0;
      for (int k = 0; k < 3; ++k) dot += t[a * 4 + k] * t[b * 4 + k];
      if (std::fabs(dot - (a == b ? 1.0 : 0.0)) > tol) return false;
    }
  double det = t[0] * (t[5] * t[10] - t[9] * t[6]) - t[4] * (t[1] * t[10] - t[9] * t[2]) + t[8] * (t[1] * t[6] - t[5] * t[2]);
  return det > 0 && std::fabs(t[3]) < tol && std::fabs(t[7]) < tol && std::fabs(t[11]) < tol;
}

// ---------------------------------------------------------------------------------------------
// The streaming writer

class StepFile {
 public:
  explicit StepFile(std::FILE* f) : f_(f) { buffer_.reserve(1 << 16); }

  int add(const std::string& body) {
    int id = ++last_id_;
    buffer_ += '#';
    buffer_ += std::to_string(id);
    buffer_ += '=';
    buffer_ += body;
    buffer_ += ";\n";
    if (buffer_.size() > (1 << 16)) flush();
    return id;
  }
  void raw(const std::string& text) {
    buffer_ += text;
    if (buffer_.size() > (1 << 16)) flush();
  }
  bool flush() {
    if (!buffer_.empty()) {
      if (std::fwrite(buffer_.data(), 1, buffer_.size(), f_) != buffer_.size()) ok_ = false;
      bytes_ += buffer_.size();
      buffer_.clear();
    }
    return ok_;
  }
  int entities() const { return last_id_; }
  size_t bytes() const { return bytes_ + buffer_.size(); }
  bool ok() const { return ok_; }

 private:
  std::FILE* f_;
  std::string buffer_;
  int last_id_ = 0;
  size_t bytes_ = 0;
  bool ok_ = true;
};

class IfcModelWriter {
 public:
  IfcModelWriter(const Model& model, const IfcWriteOptions& options, StepFile& out)
      : model_(model), options_(options), out_(out) {}

  void write(const std::string& file_name, IfcWriteStats& stats) {
    header(file_name);
    project();
    std::vector<int> users(model_.meshes.size(), 0);
    for (const auto& c : model_.components)
      if (c.mesh >= 0 && c.mesh < static_cast<int32_t>(model_.meshes.size())) ++users[c.mesh];
    map_of_mesh_.assign(model_.meshes.size(), -1);
    for (size_t i = 0; i < model_.components.size(); ++i) product(i, users, stats);
    relationships();
    out_.raw("ENDSEC;\nEND-ISO-10303-21;\n");
    stats.entities = static_cast<size_t>(out_.entities());
  }

 private:
  std::string nextGuid() {
    ++guid_counter_;
    return guidFromBits(fnv1a("mepack-entity", guid_counter_), fnv1a("mepack-entity-low", guid_counter_ * 7919));
  }

  void header(const std::string& file_name) {
    std::string name = std::filesystem::path(file_name).filename().string();
    out_.raw("ISO-10303-21;\nHEADER;\n");
    out_.raw("FILE_DESCRIPTION(('ViewDefinition [ReferenceView]'),'2;1');\n");
    // A fixed time stamp keeps the output byte-identical from run to run.
    out_.raw("FILE_NAME(" + stepString(name) + ",'1970-01-01T00:00:00',(''),(''),'" + "mepack IFC4 writer" + "'," +
             stepString(options_.application) + ",'');\n");
    out_.raw("FILE_SCHEMA(('IFC4'));\nENDSEC;\nDATA;\n");
  }

  void project() {
    int dims = out_.add("IFCDIMENSIONALEXPONENTS(0,0,0,0,0,0,0)");
    dims_ = dims;
    int metre = out_.add("IFCSIUNIT(*,.LENGTHUNIT.,$,.METRE.)");
    int radian = out_.add("IFCSIUNIT(*,.PLANEANGLEUNIT.,$,.RADIAN.)");
    int units = out_.add("IFCUNITASSIGNMENT(" + refList({metre, radian}) + ")");
    origin_ = out_.add("IFCCARTESIANPOINT((0.,0.,0.))");
    identity_placement_ = out_.add("IFCAXIS2PLACEMENT3D(" + ref(origin_) + ",$,$)");
    int context = out_.add("IFCGEOMETRICREPRESENTATIONCONTEXT($,'Model',3,1.E-05," + ref(identity_placement_) + ",$)");
    body_context_ = out_.add("IFCGEOMETRICREPRESENTATIONSUBCONTEXT('Body','Model',*,*,*,*," + ref(context) +
                             ",$,.MODEL_VIEW.,$)");
    std::string project_name = "mepack model";
    for (const auto& p : model_.properties)
      if (p.name == "project" && !p.value.empty()) project_name = p.value;
    project_ = out_.add("IFCPROJECT('" + nextGuid() + "',$," + stepString(project_name) + ",$,$,$,$,(" +
                        ref(context) + ")," + ref(units) + ")");
    int site_placement = out_.add("IFCLOCALPLACEMENT($," + ref(identity_placement_) + ")");
    site_ = out_.add("IFCSITE('" + nextGuid() + "',$,'Site',$,$," + ref(site_placement) + ",$,$,.ELEMENT.,$,$,$,$,$)");
    building_placement_ = out_.add("IFCLOCALPLACEMENT(" + ref(site_placement) + "," + ref(identity_placement_) + ")");
    building_ = out_.add("IFCBUILDING('" + nextGuid() + "',$,'Building',$,$," + ref(building_placement_) +
                         ",$,$,.ELEMENT.,$,$,$)");
    mapping_operator_ = out_.add("IFCCARTESIANTRANSFORMATIONOPERATOR3D($,$," + ref(origin_) + ",$,$)");
  }

  int storey(const std::string& name) {
    std::string key = name.empty() ? std::string("Level 0") : name;
    auto it = storeys_.find(key);
    if (it != storeys_.end()) return it->second;
    int placement = out_.add("IFCLOCALPLACEMENT(" + ref(building_placement_) + "," + ref(identity_placement_) + ")");
    int id = out_.add("IFCBUILDINGSTOREY('" + nextGuid() + "',$," + stepString(key) + ",$,$," + ref(placement) +
                      ",$,$,.ELEMENT.,$)");
    storeys_.emplace(key, id);
    storey_order_.push_back(id);
    return id;
  }

  int style(int32_t material) {
    if (material < 0 || material >= static_cast<int32_t>(model_.materials.size())) return -1;
    auto it = styles_.find(material);
    if (it != styles_.end()) return it->second;
    const Material& m = model_.materials[material];
    int colour = out_.add("IFCCOLOURRGB($," + stepReal(linearToSrgb(m.base_color[0])) + "," +
                          stepReal(linearToSrgb(m.base_color[1])) + "," + stepReal(linearToSrgb(m.base_color[2])) + ")");
    double transparency = 1.0 - std::min(1.f, std::max(0.f, m.base_color[3]));
    int rendering = out_.add("IFCSURFACESTYLERENDERING(" + ref(colour) + "," + stepReal(transparency) +
                             ",$,$,$,$,$,$,.NOTDEFINED.)");
    int id = out_.add("IFCSURFACESTYLE(" + optionalString(m.name) + ",.BOTH.,(" + ref(rendering) + "))");
    styles_.emplace(material, id);
    return id;
  }

  // One IfcTriangulatedFaceSet per primitive, with its style; `linear` bakes a non-rigid part.
  std::vector<int> faceSets(const Mesh& mesh, const Transform* linear) {
    std::vector<int> items;
    std::string body;
    for (const auto& prim : mesh.primitives) {
      if (prim.indices.empty() || prim.positions.empty()) continue;
      body = "IFCCARTESIANPOINTLIST3D((";
      for (size_t v = 0; v < prim.vertexCount(); ++v) {
        std::array<double, 3> p = {prim.positions[3 * v], prim.positions[3 * v + 1], prim.positions[3 * v + 2]};
        if (linear) p = transformDirection(*linear, p);
        if (v) body += ',';
        body += '(';
        body += stepFloat(static_cast<float>(p[0]));
        body += ',';
        body += stepFloat(static_cast<float>(p[1]));
        body += ',';
        body += stepFloat(static_cast<float>(p[2]));
        body += ')';
      }
      body += "))";
      int points = out_.add(body);
      body = "IFCTRIANGULATEDFACESET(" + ref(points) + ",$,$,(";
      for (size_t t = 0; t < prim.triangleCount(); ++t) {
        if (t) body += ',';
        body += '(';
        body += std::to_string(prim.indices[3 * t] + 1);
        body += ',';
        body += std::to_string(prim.indices[3 * t + 1] + 1);
        body += ',';
        body += std::to_string(prim.indices[3 * t + 2] + 1);
        body += ')';
      }
      body += "),$)";
      int face_set = out_.add(body);
      int s = style(prim.material);
      if (s >= 0) out_.add("IFCSTYLEDITEM(" + ref(face_set) + ",(" + ref(s) + "),$)");
      items.push_back(face_set);
    }
    return items;
  }

  int unitEntity(const std::string& unit) {
    auto it = units_.find(unit);
    if (it != units_.end()) return it->second;
    int id;
    auto si = siUnits().find(unit);
    if (si != siUnits().end()) {
      std::string prefix = *si->second.prefix ? std::string(".") + si->second.prefix + "." : std::string("$");
      id = out_.add(std::string("IFCSIUNIT(*,.") + si->second.type + ".," + prefix + ",." + si->second.name + ".)");
    } else {
      id = out_.add("IFCCONTEXTDEPENDENTUNIT(" + ref(dims_) + ",.USERDEFINED.," + stepString(unit) + ")");
    }
    units_.emplace(unit, id);
    return id;
  }

  std::string propertyValue(const Property& p) {
    double real = 0;
    long long integer = 0;
    switch (p.type) {
      case PropertyType::Real:
        if (parseReal(p.value, real)) {
          auto si = siUnits().find(p.unit);
          std::string measure = si != siUnits().end() ? si->second.measure : "IFCREAL";
          return measure + "(" + stepReal(real) + ")";
        }
        break;
      case PropertyType::Integer:
        if (parseInteger(p.value, integer)) return "IFCINTEGER(" + std::to_string(integer) + ")";
        break;
      case PropertyType::Boolean:
        if (p.value == "TRUE") return "IFCBOOLEAN(.T.)";
        if (p.value == "FALSE") return "IFCBOOLEAN(.F.)";
        break;
      case PropertyType::String:
        break;
    }
    return (p.value.size() > 255 ? "IFCTEXT(" : "IFCLABEL(") + stepString(p.value) + ")";
  }

  void propertySets(const Component& c, int product) {
    size_t i = 0;
    while (i < c.properties.size()) {
      size_t j = i;
      std::vector<int> props;
      while (j < c.properties.size() && c.properties[j].set == c.properties[i].set) {
        const Property& p = c.properties[j];
        bool typed = p.type != PropertyType::String;
        std::string unit = p.unit.empty() || !typed ? std::string("$") : ref(unitEntity(p.unit));
        props.push_back(out_.add("IFCPROPERTYSINGLEVALUE(" + stepString(p.name) + ",$," + propertyValue(p) + "," + unit + ")"));
        ++j;
      }
      int pset = out_.add("IFCPROPERTYSET('" + nextGuid() + "',$," + optionalString(c.properties[i].set) + ",$," +
                          refList(props) + ")");
      out_.add("IFCRELDEFINESBYPROPERTIES('" + nextGuid() + "',$,$,$,(" + ref(product) + ")," + ref(pset) + ")");
      i = j;
    }
  }

  void product(size_t index, const std::vector<int>& users, IfcWriteStats& stats) {
    const Component& c = model_.components[index];
    const ClassInfo* info = &schema_.product(c.ifc_class);
    bool proxy = !info->usable;  // then the predefined type would not be one of the proxy's
    if (proxy) info = &schema_.product("IfcBuildingElementProxy");

    // Placement: the component transform in IFC's Z-up world.
    Transform p = multiply(kYUpToZUp, c.transform);
    bool rigid = isRigid(p);
    Transform linear = p;
    linear[12] = linear[13] = linear[14] = 0;
    int location = out_.add("IFCCARTESIANPOINT((" + stepReal(p[12]) + "," + stepReal(p[13]) + "," + stepReal(p[14]) + "))");
    int axis2 = -1;
    if (rigid) {
      int z = out_.add("IFCDIRECTION((" + stepReal(p[8]) + "," + stepReal(p[9]) + "," + stepReal(p[10]) + "))");
      int x = out_.add("IFCDIRECTION((" + stepReal(p[0]) + "," + stepReal(p[1]) + "," + stepReal(p[2]) + "))");
      axis2 = out_.add("IFCAXIS2PLACEMENT3D(" + ref(location) + "," + ref(z) + "," + ref(x) + ")");
    } else {
      axis2 = out_.add("IFCAXIS2PLACEMENT3D(" + ref(location) + ",$,$)");  // linear part baked below
    }
    int placement = out_.add("IFCLOCALPLACEMENT(" + ref(building_placement_) + "," + ref(axis2) + ")");

    // Body: shared meshes through one representation map, others inline.
    std::string representation = "$";
    if (c.mesh >= 0 && c.mesh < static_cast<int32_t>(model_.meshes.size())) {
      const Mesh& mesh = model_.meshes[c.mesh];
      int shape = -1;
      if (rigid && options_.share_meshes && users[c.mesh] > 1) {
        if (map_of_mesh_[c.mesh] < 0) {
          std::vector<int> items = faceSets(mesh, nullptr);
          if (!items.empty()) {
            int rep = out_.add("IFCSHAPEREPRESENTATION(" + ref(body_context_) + ",'Body','Tessellation'," + refList(items) + ")");
            map_of_mesh_[c.mesh] = out_.add("IFCREPRESENTATIONMAP(" + ref(identity_placement_) + "," + ref(rep) + ")");
            ++stats.representation_maps;
          }
        }
        if (map_of_mesh_[c.mesh] >= 0) {
          int item = out_.add("IFCMAPPEDITEM(" + ref(map_of_mesh_[c.mesh]) + "," + ref(mapping_operator_) + ")");
          shape = out_.add("IFCSHAPEREPRESENTATION(" + ref(body_context_) + ",'Body','MappedRepresentation',(" + ref(item) + "))");
          ++stats.mapped_items;
        }
      } else {
        std::vector<int> items = faceSets(mesh, rigid ? nullptr : &linear);
        if (!items.empty())
          shape = out_.add("IFCSHAPEREPRESENTATION(" + ref(body_context_) + ",'Body','Tessellation'," + refList(items) + ")");
      }
      if (shape >= 0) representation = ref(out_.add("IFCPRODUCTDEFINITIONSHAPE($,$,(" + ref(shape) + "))"));
    }

    std::string guid = ifcGlobalIdFor(c.id);
    std::string body = "IFC" + info->step_name.substr(3) + "(";
    for (size_t a = 0; a < info->attributes.size(); ++a) {
      const std::string& name = info->attributes[a];
      std::string value = "$";
      if (name == "GlobalId") value = "'" + guid + "'";
      else if (name == "Name") value = optionalString(c.name);
      else if (name == "ObjectType") value = optionalString(c.object_type);
      else if (name == "ObjectPlacement") value = ref(placement);
      else if (name == "Representation") value = representation;
      else if (name == "PredefinedType" && !proxy && !enumLiteral(c.predefined_type).empty())
        value = enumLiteral(c.predefined_type);
      if (a) body += ',';
      body += value;
    }
    body += ")";
    int product = out_.add(body);
    ++stats.products;

    propertySets(c, product);
    contained_[storey(c.storey)].push_back(product);
    for (const auto& s : c.systems) {
      auto [it, inserted] = systems_.emplace(s, std::vector<int>());
      if (inserted) system_order_.push_back(s);
      it->second.push_back(product);
    }
    if (!c.type_name.empty()) {
      auto key = std::make_pair(c.ifc_class, c.type_name);
      auto [it, inserted] = types_.emplace(key, TypeUse());
      if (inserted) {
        type_order_.push_back(key);
        it->second.predefined_type = c.predefined_type;
        it->second.mesh = c.mesh;
      }
      if (it->second.mesh != c.mesh) it->second.mesh = -2;  // not one geometry for the whole type
      it->second.products.push_back(product);
    }
    if ((index & 1023) == 1023) out_.flush();
  }

  void relationships() {
    std::vector<int> storeys;
    for (int s : storey_order_) storeys.push_back(s);
    out_.add("IFCRELAGGREGATES('" + nextGuid() + "',$,$,$," + ref(project_) + ",(" + ref(site_) + "))");
    out_.add("IFCRELAGGREGATES('" + nextGuid() + "',$,$,$," + ref(site_) + ",(" + ref(building_) + "))");
    if (!storeys.empty())
      out_.add("IFCRELAGGREGATES('" + nextGuid() + "',$,$,$," + ref(building_) + "," + refList(storeys) + ")");
    for (int s : storey_order_)
      out_.add("IFCRELCONTAINEDINSPATIALSTRUCTURE('" + nextGuid() + "',$,$,$," + refList(contained_[s]) + "," + ref(s) + ")");
    for (const auto& name : system_order_) {
      int system = out_.add("IFCDISTRIBUTIONSYSTEM('" + nextGuid() + "',$," + stepString(name) + ",$,$,$,$)");
      out_.add("IFCRELASSIGNSTOGROUP('" + nextGuid() + "',$,$,$," + refList(systems_[name]) + ",$," + ref(system) + ")");
    }
    for (const auto& key : type_order_) {
      const TypeUse& use = types_[key];
      const ClassInfo* info = &schema_.type(key.first + "Type");
      if (!info->usable) info = &schema_.type("IfcBuildingElementProxyType");
      std::string body = "IFC" + info->step_name.substr(3) + "(";
      for (size_t a = 0; a < info->attributes.size(); ++a) {
        const std::string& name = info->attributes[a];
        std::string value = "$";
        if (name == "GlobalId") value = "'" + nextGuid() + "'";
        else if (name == "Name") value = stepString(key.second);
        else if (name == "RepresentationMaps" && use.mesh >= 0 && map_of_mesh_[use.mesh] >= 0)
          value = "(" + ref(map_of_mesh_[use.mesh]) + ")";
        else if (name == "PredefinedType") {
          value = enumLiteral(use.predefined_type);
          if (value.empty()) value = ".NOTDEFINED.";
        }
        if (a) body += ',';
        body += value;
      }
      body += ")";
      int type = out_.add(body);
      out_.add("IFCRELDEFINESBYTYPE('" + nextGuid() + "',$,$,$," + refList(use.products) + "," + ref(type) + ")");
    }
  }

  struct TypeUse {
    std::string predefined_type;
    int32_t mesh = -1;
    std::vector<int> products;
  };

  const Model& model_;
  const IfcWriteOptions& options_;
  StepFile& out_;
  Schema schema_;
  uint64_t guid_counter_ = 0;
  int dims_ = 0, origin_ = 0, identity_placement_ = 0, body_context_ = 0, project_ = 0, site_ = 0;
  int building_ = 0, building_placement_ = 0, mapping_operator_ = 0;
  std::vector<int> map_of_mesh_;
  std::map<std::string, int> storeys_;
  std::vector<int> storey_order_;
  std::map<int, std::vector<int>> contained_;
  std::map<int32_t, int> styles_;
  std::map<std::string, int> units_;
  std::map<std::string, std::vector<int>> systems_;
  std::vector<std::string> system_order_;
  std::map<std::pair<std::string, std::string>, TypeUse> types_;
  std::vector<std::pair<std::string, std::string>> type_order_;
};

}  // namespace

std::string ifcGlobalIdFor(const std::string& text) {
  if (isGlobalId(text)) return text;
  return guidFromBits(fnv1a(text, 0x9E3779B97F4A7C15ull), fnv1a(text, 0xC2B2AE3D27D4EB4Full));
}

Status writeIfc(const Model& model, const std::string& path, const IfcWriteOptions& options, IfcWriteStats* stats) {
  namespace fs = std::filesystem;
  fs::path target(path);
  fs::path dir = target.parent_path().empty() ? fs::path(".") : target.parent_path();
  std::string temp = (dir / ("." + target.filename().string() + ".tmp-XXXXXX")).string();
  int fd = ::mkstemp(temp.data());
  if (fd < 0) return Status::error(path + ": cannot create output file (" + std::strerror(errno) + ")");
  ::fchmod(fd, 0644);
  std::FILE* f = ::fdopen(fd, "wb");
  if (!f) {
    ::close(fd);
    ::unlink(temp.c_str());
    return Status::error(path + ": cannot open output file");
  }
  IfcWriteStats local;
  bool ok = true;
  try {
    StepFile out(f);
    IfcModelWriter writer(model, options, out);
    writer.write(path, local);
    ok = out.flush();
    local.bytes = out.bytes();
  } catch (const std::exception& e) {
    std::fclose(f);
    ::unlink(temp.c_str());
    return Status::error(path + ": IFC write failed: " + e.what());
  }
  if (std::fclose(f) != 0) ok = false;
  if (!ok) {
    ::unlink(temp.c_str());
    return Status::error(path + ": cannot write output file (" + std::strerror(errno) + ")");
  }
  std::error_code ec;
  fs::rename(temp, target, ec);
  if (ec) {
    ::unlink(temp.c_str());
    return Status::error(path + ": cannot rename output file (" + ec.message() + ")");
  }
  if (stats) *stats = local;
  return {};
}

}  // namespace mepack
