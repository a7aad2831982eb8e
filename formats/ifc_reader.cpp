// IFC import on IFC++ (ifcquery, Debian build 0~git20190402) and its Carve geometry kernel.
//
// How it works, step by step:
//   1. The whole file is read into memory and parsed with ReaderSTEP::loadModelFromString
//      (loadModelFromFile silently loads nothing in this IFC++ build). Files larger than
//      IfcReadOptions::chunk_above_bytes are cut by formats/ifc_chunk.h into chunks of whole
//      products, each a valid IFC file, which go through steps 1-4 one after the other (the next
//      one parsed on a second thread meanwhile); their models are merged in chunk order, with one
//      mesh per IfcRepresentationMap across chunks, into the model the single pass would give.
//   2. Lengths: IFC++ converts geometry to metres with the project's length unit; we compute that
//      factor ourselves (SI prefixes and conversion-based units such as inch and foot) and hand
//      it to IFC++, so that both agree.
//   3. For each IfcProduct (in STEP id order, for determinism) we pick its body representation,
//      convert it with IFC++'s RepresentationConverter in the product's own frame, subtract its
//      openings, and keep the product placement as the component transform. A body made only of
//      IfcMappedItems over one IfcRepresentationMap is converted once per map: every product
//      drawn from it shares the mesh, and the mapping (target x origin) goes into its transform.
//   4. Metadata comes straight from the IFC entities: property and quantity sets of the instance
//      and of its type, systems, storey and colours.
// All IFC++ and Carve exceptions are caught here; a product that fails becomes a warning.
#include "formats/ifc_reader.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <set>
#include <thread>
#include <sstream>
#include <unordered_map>

#include <ifcpp/geometry/Carve/GeometryConverter.h>
#include <ifcpp/geometry/Carve/RepresentationConverter.h>
#include <ifcpp/model/BuildingException.h>
#include <ifcpp/model/BuildingModel.h>
#include <ifcpp/model/UnitConverter.h>
#include <ifcpp/reader/ReaderSTEP.h>

#include <ifcpp/IFC4/include/IfcAreaMeasure.h>
#include <ifcpp/IFC4/include/IfcVolumeMeasure.h>
#include <ifcpp/IFC4/include/IfcCountMeasure.h>
#include <ifcpp/IFC4/include/IfcMassMeasure.h>
#include <ifcpp/IFC4/include/IfcTimeMeasure.h>
#include <ifcpp/IFC4/include/IfcLengthMeasure.h>
#include <ifcpp/IFC4/include/IfcDerivedUnitEnum.h>
#include <ifcpp/IFC4/include/IfcValue.h>
#include <ifcpp/IFC4/include/IfcUnit.h>
#include <ifcpp/IFC4/include/IfcPlacement.h>
#include <ifcpp/IFC4/include/IfcObjectPlacement.h>
#include <ifcpp/IFC4/include/IfcCartesianTransformationOperator.h>
#include <ifcpp/IFC4/include/IfcPropertySetDefinitionSet.h>
#include <ifcpp/IFC4/include/IfcPropertySetDefinition.h>
#include <ifcpp/IFC4/include/IfcProperty.h>
#include <ifcpp/IFC4/include/IfcAxis2Placement.h>
#include <ifcpp/IFC4/include/IfcBoolean.h>
#include <ifcpp/IFC4/include/IfcBuildingStorey.h>
#include <ifcpp/IFC4/include/IfcComplexProperty.h>
#include <ifcpp/IFC4/include/IfcContextDependentUnit.h>
#include <ifcpp/IFC4/include/IfcConversionBasedUnit.h>
#include <ifcpp/IFC4/include/IfcDerivedUnit.h>
#include <ifcpp/IFC4/include/IfcDerivedUnitElement.h>
#include <ifcpp/IFC4/include/IfcDescriptiveMeasure.h>
#include <ifcpp/IFC4/include/IfcElement.h>
#include <ifcpp/IFC4/include/IfcElementQuantity.h>
#include <ifcpp/IFC4/include/IfcFeatureElementSubtraction.h>
#include <ifcpp/IFC4/include/IfcGloballyUniqueId.h>
#include <ifcpp/IFC4/include/IfcGroup.h>
#include <ifcpp/IFC4/include/IfcIdentifier.h>
#include <ifcpp/IFC4/include/IfcLabel.h>
#include <ifcpp/IFC4/include/IfcLogical.h>
#include <ifcpp/IFC4/include/IfcMappedItem.h>
#include <ifcpp/IFC4/include/IfcMaterial.h>
#include <ifcpp/IFC4/include/IfcMaterialConstituent.h>
#include <ifcpp/IFC4/include/IfcMaterialConstituentSet.h>
#include <ifcpp/IFC4/include/IfcMaterialDefinitionRepresentation.h>
#include <ifcpp/IFC4/include/IfcMaterialLayer.h>
#include <ifcpp/IFC4/include/IfcMaterialLayerSet.h>
#include <ifcpp/IFC4/include/IfcMaterialLayerSetUsage.h>
#include <ifcpp/IFC4/include/IfcMaterialList.h>
#include <ifcpp/IFC4/include/IfcLocalPlacement.h>
#include <ifcpp/IFC4/include/IfcMeasureWithUnit.h>
#include <ifcpp/IFC4/include/IfcNamedUnit.h>
#include <ifcpp/IFC4/include/IfcObject.h>
#include <ifcpp/IFC4/include/IfcPhysicalQuantity.h>
#include <ifcpp/IFC4/include/IfcPresentationStyle.h>
#include <ifcpp/IFC4/include/IfcProduct.h>
#include <ifcpp/IFC4/include/IfcProductRepresentation.h>
#include <ifcpp/IFC4/include/IfcProject.h>
#include <ifcpp/IFC4/include/IfcPropertyBoundedValue.h>
#include <ifcpp/IFC4/include/IfcPropertyEnumeratedValue.h>
#include <ifcpp/IFC4/include/IfcPropertyListValue.h>
#include <ifcpp/IFC4/include/IfcPropertySet.h>
#include <ifcpp/IFC4/include/IfcPropertySingleValue.h>
#include <ifcpp/IFC4/include/IfcQuantityArea.h>
#include <ifcpp/IFC4/include/IfcQuantityCount.h>
#include <ifcpp/IFC4/include/IfcQuantityLength.h>
#include <ifcpp/IFC4/include/IfcQuantityTime.h>
#include <ifcpp/IFC4/include/IfcQuantityVolume.h>
#include <ifcpp/IFC4/include/IfcQuantityWeight.h>
#include <ifcpp/IFC4/include/IfcRelAggregates.h>
#include <ifcpp/IFC4/include/IfcRelAssigns.h>
#include <ifcpp/IFC4/include/IfcRelAssignsToGroup.h>
#include <ifcpp/IFC4/include/IfcRelAssociates.h>
#include <ifcpp/IFC4/include/IfcRelAssociatesMaterial.h>
#include <ifcpp/IFC4/include/IfcRelContainedInSpatialStructure.h>
#include <ifcpp/IFC4/include/IfcRelDefinesByProperties.h>
#include <ifcpp/IFC4/include/IfcRelDefinesByType.h>
#include <ifcpp/IFC4/include/IfcRelVoidsElement.h>
#include <ifcpp/IFC4/include/IfcRepresentation.h>
#include <ifcpp/IFC4/include/IfcRepresentationMap.h>
#include <ifcpp/IFC4/include/IfcSIPrefix.h>
#include <ifcpp/IFC4/include/IfcSIUnit.h>
#include <ifcpp/IFC4/include/IfcSIUnitName.h>
#include <ifcpp/IFC4/include/IfcSpace.h>
#include <ifcpp/IFC4/include/IfcSpatialElement.h>
#include <ifcpp/IFC4/include/IfcStyledItem.h>
#include <ifcpp/IFC4/include/IfcStyledRepresentation.h>
#include <ifcpp/IFC4/include/IfcSystem.h>
#include <ifcpp/IFC4/include/IfcText.h>
#include <ifcpp/IFC4/include/IfcTypeObject.h>
#include <ifcpp/IFC4/include/IfcUnitAssignment.h>
#include <ifcpp/IFC4/include/IfcUnitEnum.h>
#include <ifcpp/IFC4/include/IfcZone.h>

#define MEPACK_IFC_VALUE_INCLUDES
#include "formats/ifc_value_types.inc"
#undef MEPACK_IFC_VALUE_INCLUDES

#include <carve/triangulator.hpp>

#include "formats/ifc_chunk.h"

namespace mepack {
namespace {

// Z up (IFC) to Y up (glTF): (x, y, z) -> (x, z, -y). Column-major like Transform.
constexpr Transform kZUpToYUp = {1, 0, 0, 0, 0, 0, -1, 0, 0, 1, 0, 0, 0, 0, 0, 1};

// ---------------------------------------------------------------------------------------------
// Text helpers

std::string utf8(const std::wstring& w) {
  std::string out;
  out.reserve(w.size());
  for (wchar_t wc : w) {
    uint32_t c = static_cast<uint32_t>(wc);
    if (c < 0x80) {
      out += static_cast<char>(c);
    } else if (c < 0x800) {
      out += static_cast<char>(0xC0 | (c >> 6));
      out += static_cast<char>(0x80 | (c & 0x3F));
    } else if (c < 0x10000) {
      if (c >= 0xD800 && c < 0xE000) c = 0xFFFD;  // lone surrogate
      out += static_cast<char>(0xE0 | (c >> 12));
      out += static_cast<char>(0x80 | ((c >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (c & 0x3F));
    } else if (c < 0x110000) {
      out += static_cast<char>(0xF0 | (c >> 18));
      out += static_cast<char>(0x80 | ((c >> 12) & 0x3F));
      out += static_cast<char>(0x80 | ((c >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (c & 0x3F));
    } else {
      out += "\xEF\xBF\xBD";
    }
  }
  return out;
}

// IFC++ decodes \X2\ escapes but leaves STEP's doubled quote ('') and backslash (\\) as they
// are in the file; undo those too.
std::string undoubleEscapes(std::string s) {
  size_t w = 0;
  for (size_t r = 0; r < s.size(); ++r, ++w) {
    s[w] = s[r];
    if ((s[r] == '\'' || s[r] == '\\') && r + 1 < s.size() && s[r + 1] == s[r]) ++r;
  }
  s.resize(w);
  return s;
}

template <class T>
std::string text(const shared_ptr<T>& label) {
  return label ? undoubleEscapes(utf8(label->m_value)) : std::string();
}

// The STEP text IFC++ writes for a value ("0.05", "'Steel'", ".T.", ".RIGIDSEGMENT.").
std::string stepText(const BuildingObject& object) {
  std::stringstream ss;
  object.getStepParameter(ss, false);
  return ss.str();
}

// Enumeration text without the STEP dots: ".RIGIDSEGMENT." -> "RIGIDSEGMENT".
std::string enumText(const shared_ptr<BuildingObject>& value) {
  if (!value) return {};
  std::string s = stepText(*value);
  if (s.size() >= 2 && s.front() == '.' && s.back() == '.') s = s.substr(1, s.size() - 2);
  if (s == "$" || s == "*") return {};
  return s;
}

// Shortest decimal text that reads back to the same double.
std::string formatReal(double v) {
  char buffer[40];
  for (int precision = 15; precision <= 17; ++precision) {
    std::snprintf(buffer, sizeof(buffer), "%.*g", precision, v);
    if (std::strtod(buffer, nullptr) == v) break;
  }
  return buffer;
}

// Undoes STEP string quoting for values IFC++ only gives back as STEP text.
std::string unquoteStep(const std::string& s) {
  if (s.size() < 2 || s.front() != '\'' || s.back() != '\'') return s;
  std::string out;
  for (size_t i = 1; i + 1 < s.size(); ++i) {
    out += s[i];
    if (s[i] == '\'' && i + 2 < s.size() && s[i + 1] == '\'') ++i;
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// Units

struct ValueText {
  std::string text;
  PropertyType type = PropertyType::String;
  std::string measure_class;  // e.g. "IfcLengthMeasure"
};
ValueText valueText(const shared_ptr<BuildingObject>& value);

std::string siPrefixSymbol(const std::string& prefix) {
  static const std::map<std::string, std::string> kPrefixes = {
      {"EXA", "E"},  {"PETA", "P"},  {"TERA", "T"},  {"GIGA", "G"},  {"MEGA", "M"}, {"KILO", "k"},
      {"HECTO", "h"}, {"DECA", "da"}, {"DECI", "d"},  {"CENTI", "c"}, {"MILLI", "m"}, {"MICRO", "u"},
      {"NANO", "n"}, {"PICO", "p"},  {"FEMTO", "f"}, {"ATTO", "a"}};
  auto it = kPrefixes.find(prefix);
  return it == kPrefixes.end() ? std::string() : it->second;
}

double siPrefixFactor(const std::string& prefix) {
  static const std::map<std::string, double> kFactors = {
      {"EXA", 1e18},  {"PETA", 1e15}, {"TERA", 1e12}, {"GIGA", 1e9},    {"MEGA", 1e6},
      {"KILO", 1e3},  {"HECTO", 1e2}, {"DECA", 1e1},  {"DECI", 1e-1},   {"CENTI", 1e-2},
      {"MILLI", 1e-3}, {"MICRO", 1e-6}, {"NANO", 1e-9}, {"PICO", 1e-12}, {"FEMTO", 1e-15},
      {"ATTO", 1e-18}};
  auto it = kFactors.find(prefix);
  return it == kFactors.end() ? 1.0 : it->second;
}

std::string siUnitSymbol(const std::string& name) {
  static const std::map<std::string, std::string> kNames = {
      {"METRE", "m"},        {"SQUARE_METRE", "m2"}, {"CUBIC_METRE", "m3"},  {"GRAM", "g"},
      {"SECOND", "s"},       {"KELVIN", "K"},        {"DEGREE_CELSIUS", "°C"}, {"WATT", "W"},
      {"PASCAL", "Pa"},      {"VOLT", "V"},          {"AMPERE", "A"},        {"HERTZ", "Hz"},
      {"RADIAN", "rad"},     {"STERADIAN", "sr"},    {"LUMEN", "lm"},        {"LUX", "lx"},
      {"CANDELA", "cd"},     {"NEWTON", "N"},        {"JOULE", "J"},         {"OHM", "Ohm"},
      {"COULOMB", "C"},      {"FARAD", "F"},         {"SIEMENS", "S"},       {"WEBER", "Wb"},
      {"TESLA", "T"},        {"HENRY", "H"},         {"MOLE", "mol"},        {"BECQUEREL", "Bq"},
      {"GRAY", "Gy"},        {"SIEVERT", "Sv"}};
  auto it = kNames.find(name);
  return it == kNames.end() ? name : it->second;
}

std::string unitSymbol(const shared_ptr<BuildingObject>& unit, int depth = 0);

std::string namedUnitSymbol(const shared_ptr<IfcNamedUnit>& unit) {
  if (auto si = dynamic_pointer_cast<IfcSIUnit>(unit)) {
    std::string prefix = si->m_Prefix ? enumText(si->m_Prefix) : std::string();
    return siPrefixSymbol(prefix) + siUnitSymbol(enumText(si->m_Name));
  }
  if (auto conv = dynamic_pointer_cast<IfcConversionBasedUnit>(unit)) {
    std::string name = text(conv->m_Name);
    std::string upper = name;
    for (char& c : upper) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    static const std::map<std::string, std::string> kKnown = {
        {"INCH", "in"}, {"FOOT", "ft"}, {"YARD", "yd"}, {"MILE", "mi"}, {"DEGREE", "deg"},
        {"SQUARE INCH", "in2"}, {"SQUARE FOOT", "ft2"}, {"CUBIC INCH", "in3"}, {"CUBIC FOOT", "ft3"},
        {"POUND", "lb"}, {"GALLON US", "gal"}, {"LITRE", "l"}, {"FAHRENHEIT", "°F"}};
    auto it = kKnown.find(upper);
    return it == kKnown.end() ? name : it->second;
  }
  if (auto context = dynamic_pointer_cast<IfcContextDependentUnit>(unit)) return text(context->m_Name);
  return {};
}

std::string unitSymbol(const shared_ptr<BuildingObject>& unit, int depth) {
  if (!unit || depth > 4) return {};
  if (auto named = dynamic_pointer_cast<IfcNamedUnit>(unit)) return namedUnitSymbol(named);
  if (auto derived = dynamic_pointer_cast<IfcDerivedUnit>(unit)) {
    std::string up, down;
    for (const auto& element : derived->m_Elements) {
      if (!element || !element->m_Unit || element->m_Exponent == 0) continue;
      std::string s = namedUnitSymbol(element->m_Unit);
      int e = std::abs(element->m_Exponent);
      if (e != 1) s += std::to_string(e);
      std::string& side = element->m_Exponent > 0 ? up : down;
      if (!side.empty()) side += "·";
      side += s;
    }
    if (up.empty() && down.empty()) return text(derived->m_UserDefinedType);
    return (up.empty() ? std::string("1") : up) + (down.empty() ? std::string() : "/" + down);
  }
  return {};
}

// Length of one file length unit in metres, for a named unit (SI or conversion based).
double lengthFactor(const shared_ptr<IfcNamedUnit>& unit, int depth = 0) {
  if (!unit || depth > 4) return 1.0;
  if (auto si = dynamic_pointer_cast<IfcSIUnit>(unit)) {
    return si->m_Prefix ? siPrefixFactor(enumText(si->m_Prefix)) : 1.0;
  }
  if (auto conv = dynamic_pointer_cast<IfcConversionBasedUnit>(unit)) {
    double factor = 0.0;
    if (conv->m_ConversionFactor && conv->m_ConversionFactor->m_ValueComponent) {
      ValueText v = valueText(conv->m_ConversionFactor->m_ValueComponent);
      factor = v.type == PropertyType::String ? 0.0 : std::strtod(v.text.c_str(), nullptr);
      factor *= lengthFactor(dynamic_pointer_cast<IfcNamedUnit>(conv->m_ConversionFactor->m_UnitComponent),
                             depth + 1);
    }
    if (factor > 0 && std::isfinite(factor)) return factor;
    std::string name = text(conv->m_Name);
    for (char& c : name) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    if (name == "INCH") return 0.0254;
    if (name == "FOOT") return 0.3048;
    if (name == "YARD") return 0.9144;
    if (name == "MILE") return 1609.344;
    return 1.0;
  }
  return 1.0;
}

// The project's units by IfcUnitEnum text ("LENGTHUNIT") and derived unit enum text.
struct ProjectUnits {
  std::map<std::string, std::string> symbol_by_type;
  double length_in_metres = 1.0;
  bool length_found = false;
};

ProjectUnits readProjectUnits(const shared_ptr<IfcProject>& project) {
  ProjectUnits units;
  if (!project || !project->m_UnitsInContext) return units;
  for (const auto& unit : project->m_UnitsInContext->m_Units) {
    if (auto named = dynamic_pointer_cast<IfcNamedUnit>(unit)) {
      std::string type = enumText(named->m_UnitType);
      units.symbol_by_type[type] = namedUnitSymbol(named);
      if (type == "LENGTHUNIT") {
        units.length_in_metres = lengthFactor(named);
        units.length_found = true;
      }
    } else if (auto derived = dynamic_pointer_cast<IfcDerivedUnit>(unit)) {
      units.symbol_by_type[enumText(derived->m_UnitType)] = unitSymbol(derived);
    }
  }
  return units;
}

// Which project unit applies to a measure class when the property gives none.
std::string unitTypeOfMeasure(const std::string& measure_class) {
  static const std::map<std::string, std::string> kTypes = {
      {"IfcLengthMeasure", "LENGTHUNIT"},
      {"IfcPositiveLengthMeasure", "LENGTHUNIT"},
      {"IfcNonNegativeLengthMeasure", "LENGTHUNIT"},
      {"IfcAreaMeasure", "AREAUNIT"},
      {"IfcVolumeMeasure", "VOLUMEUNIT"},
      {"IfcMassMeasure", "MASSUNIT"},
      {"IfcTimeMeasure", "TIMEUNIT"},
      {"IfcThermodynamicTemperatureMeasure", "THERMODYNAMICTEMPERATUREUNIT"},
      {"IfcPlaneAngleMeasure", "PLANEANGLEUNIT"},
      {"IfcPositivePlaneAngleMeasure", "PLANEANGLEUNIT"},
      {"IfcPowerMeasure", "POWERUNIT"},
      {"IfcPressureMeasure", "PRESSUREUNIT"},
      {"IfcElectricCurrentMeasure", "ELECTRICCURRENTUNIT"},
      {"IfcElectricVoltageMeasure", "ELECTRICVOLTAGEUNIT"},
      {"IfcFrequencyMeasure", "FREQUENCYUNIT"},
      {"IfcEnergyMeasure", "ENERGYUNIT"},
      {"IfcForceMeasure", "FORCEUNIT"},
      {"IfcLuminousFluxMeasure", "LUMINOUSFLUXUNIT"},
      {"IfcLuminousIntensityMeasure", "LUMINOUSINTENSITYUNIT"},
      {"IfcIlluminanceMeasure", "ILLUMINANCEUNIT"},
      {"IfcElectricResistanceMeasure", "ELECTRICRESISTANCEUNIT"},
      {"IfcVolumetricFlowRateMeasure", "VOLUMETRICFLOWRATEUNIT"},
      {"IfcMassFlowRateMeasure", "MASSFLOWRATEUNIT"},
      {"IfcLinearVelocityMeasure", "LINEARVELOCITYUNIT"},
      {"IfcMassDensityMeasure", "MASSDENSITYUNIT"},
      {"IfcThermalTransmittanceMeasure", "THERMALTRANSMITTANCEUNIT"},
      {"IfcThermalConductivityMeasure", "THERMALCONDUCTANCEUNIT"},
      {"IfcHeatFluxDensityMeasure", "HEATFLUXDENSITYUNIT"},
      {"IfcSpecificHeatCapacityMeasure", "SPECIFICHEATCAPACITYUNIT"},
  };
  auto it = kTypes.find(measure_class);
  return it == kTypes.end() ? std::string() : it->second;
}

// SI defaults (IFC: a measure without an assigned unit is in SI units).
std::string defaultSiSymbol(const std::string& unit_type) {
  static const std::map<std::string, std::string> kDefaults = {
      {"LENGTHUNIT", "m"},   {"AREAUNIT", "m2"},    {"VOLUMEUNIT", "m3"},
      {"MASSUNIT", "kg"},    {"TIMEUNIT", "s"},     {"THERMODYNAMICTEMPERATUREUNIT", "K"},
      {"PLANEANGLEUNIT", "rad"}, {"POWERUNIT", "W"}, {"PRESSUREUNIT", "Pa"},
      {"ELECTRICCURRENTUNIT", "A"}, {"ELECTRICVOLTAGEUNIT", "V"}, {"FREQUENCYUNIT", "Hz"},
      {"ENERGYUNIT", "J"},   {"FORCEUNIT", "N"},    {"LUMINOUSFLUXUNIT", "lm"},
      {"LUMINOUSINTENSITYUNIT", "cd"}, {"ILLUMINANCEUNIT", "lx"}, {"ELECTRICRESISTANCEUNIT", "Ohm"},
      {"VOLUMETRICFLOWRATEUNIT", "m3/s"}, {"MASSFLOWRATEUNIT", "kg/s"}, {"LINEARVELOCITYUNIT", "m/s"},
      {"MASSDENSITYUNIT", "kg/m3"}};
  auto it = kDefaults.find(unit_type);
  return it == kDefaults.end() ? std::string() : it->second;
}

// ---------------------------------------------------------------------------------------------
// Property values

ValueText valueText(const shared_ptr<BuildingObject>& value) {
  ValueText out;
  if (!value) return out;
  out.measure_class = value->className();
  // String-valued types keep their decoded text.
  if (auto v = dynamic_pointer_cast<IfcLabel>(value)) { out.text = undoubleEscapes(utf8(v->m_value)); return out; }
  if (auto v = dynamic_pointer_cast<IfcText>(value)) { out.text = undoubleEscapes(utf8(v->m_value)); return out; }
  if (auto v = dynamic_pointer_cast<IfcIdentifier>(value)) { out.text = undoubleEscapes(utf8(v->m_value)); return out; }
  if (auto v = dynamic_pointer_cast<IfcDescriptiveMeasure>(value)) { out.text = undoubleEscapes(utf8(v->m_value)); return out; }
  if (auto v = dynamic_pointer_cast<IfcBoolean>(value)) {
    out.text = v->m_value ? "TRUE" : "FALSE";
    out.type = PropertyType::Boolean;
    return out;
  }
  if (auto v = dynamic_pointer_cast<IfcLogical>(value)) {
    out.text = v->m_value == LOGICAL_TRUE ? "TRUE" : v->m_value == LOGICAL_FALSE ? "FALSE" : "UNKNOWN";
    out.type = v->m_value == LOGICAL_UNKNOWN ? PropertyType::String : PropertyType::Boolean;
    return out;
  }
  // Numbers at full precision, from the typed value.
#define MEPACK_IFC_REAL(T)                                          \
  if (auto v = dynamic_cast<const T*>(value.get())) {               \
    out.text = std::isfinite(v->m_value) ? formatReal(v->m_value) : "NaN"; \
    out.type = PropertyType::Real;                                  \
    return out;                                                     \
  }
#define MEPACK_IFC_INT(T)                             \
  if (auto v = dynamic_cast<const T*>(value.get())) { \
    out.text = std::to_string(v->m_value);            \
    out.type = PropertyType::Integer;                 \
    return out;                                       \
  }
#include "formats/ifc_value_types.inc"
#undef MEPACK_IFC_REAL
#undef MEPACK_IFC_INT
  std::string s = stepText(*value);
  if (!s.empty() && s.front() == '\'') { out.text = unquoteStep(s); return out; }
  if (s.size() >= 2 && s.front() == '.' && s.back() == '.') { out.text = s.substr(1, s.size() - 2); return out; }
  // Numbers: integers stay integers, reals get a canonical shortest form.
  // IFC++ writes reals without a trailing dot ("270" for 270.), so the class decides.
  static const std::set<std::string> kIntegerClasses = {"IfcInteger", "IfcPositiveInteger", "IfcTimeStamp",
                                                        "IfcDayInMonthNumber", "IfcMonthInYearNumber"};
  char* end = nullptr;
  if (kIntegerClasses.count(out.measure_class) && s.find_first_of(".eE") == std::string::npos) {
    long long i = std::strtoll(s.c_str(), &end, 10);
    if (end && *end == '\0' && !s.empty()) {
      out.text = std::to_string(i);
      out.type = PropertyType::Integer;
      return out;
    }
  }
  double d = std::strtod(s.c_str(), &end);
  if (end && *end == '\0' && !s.empty() && std::isfinite(d)) {
    out.text = formatReal(d);
    out.type = PropertyType::Real;
    return out;
  }
  out.text = s;
  return out;
}

// ---------------------------------------------------------------------------------------------
// Silencing IFC++/Carve console output: they print diagnostics to stdout/stderr, which would mix
// with our CLI's output. Redirects both file descriptors to /dev/null for the lifetime of the
// object. Process-wide, so it is only used around the (single-threaded) reader.
class ConsoleSilencer {
 public:
  explicit ConsoleSilencer(bool enabled) {
    if (!enabled) return;
    std::cout.flush();
    std::wcout.flush();
    std::cerr.flush();
    std::fflush(stdout);
    std::fflush(stderr);
    int null_fd = ::open("/dev/null", O_WRONLY);
    if (null_fd < 0) return;
    saved_out_ = ::dup(1);
    saved_err_ = ::dup(2);
    if (saved_out_ >= 0) ::dup2(null_fd, 1);
    if (saved_err_ >= 0) ::dup2(null_fd, 2);
    ::close(null_fd);
  }
  ~ConsoleSilencer() {
    if (saved_out_ < 0 && saved_err_ < 0) return;
    std::cout.flush();
    std::wcout.flush();
    std::cerr.flush();
    std::fflush(stdout);
    std::fflush(stderr);
    if (saved_out_ >= 0) { ::dup2(saved_out_, 1); ::close(saved_out_); }
    if (saved_err_ >= 0) { ::dup2(saved_err_, 2); ::close(saved_err_); }
  }
  ConsoleSilencer(const ConsoleSilencer&) = delete;
  ConsoleSilencer& operator=(const ConsoleSilencer&) = delete;

 private:
  int saved_out_ = -1;
  int saved_err_ = -1;
};

// Collects IFC++ messages (errors and warnings) per entity instead of printing them.
// IFC++ messages can span lines; warnings are one line each.
std::string oneLine(const std::string& s, size_t max_length = 240) {
  std::string out;
  for (char c : s) {
    if (c == '\n' || c == '\r') {
      if (!out.empty() && out.back() != ' ') out += "; ";
    } else {
      out += c;
    }
  }
  while (!out.empty() && (out.back() == ' ' || out.back() == ';')) out.pop_back();
  if (out.size() > max_length) out = out.substr(0, max_length) + "...";
  return out;
}

struct MessageLog {
  std::map<int, std::string> first_error_by_entity;  // STEP id -> first error text
  size_t errors = 0;
  size_t warnings = 0;
  std::string first_error;

  static void callback(void* self, shared_ptr<StatusCallback::Message> m) {
    auto* log = static_cast<MessageLog*>(self);
    if (!log || !m) return;
    if (m->m_message_type != StatusCallback::MESSAGE_TYPE_ERROR &&
        m->m_message_type != StatusCallback::MESSAGE_TYPE_WARNING)
      return;
    std::string msg = oneLine(utf8(m->m_message_text));
    if (m->m_message_type == StatusCallback::MESSAGE_TYPE_ERROR) {
      ++log->errors;
      if (log->first_error.empty()) log->first_error = msg;
      if (m->m_entity) log->first_error_by_entity.emplace(m->m_entity->m_entity_id, msg);
    } else {
      ++log->warnings;
    }
  }
};

// ---------------------------------------------------------------------------------------------
// Parsing

bool hasStepHeader(const std::string& bytes) {
  size_t i = 0;
  if (bytes.size() >= 3 && static_cast<unsigned char>(bytes[0]) == 0xEF &&
      static_cast<unsigned char>(bytes[1]) == 0xBB && static_cast<unsigned char>(bytes[2]) == 0xBF)
    i = 3;  // UTF-8 byte order mark
  while (i < bytes.size() && std::isspace(static_cast<unsigned char>(bytes[i]))) ++i;
  return bytes.compare(i, 12, "ISO-10303-21") == 0;
}

std::string lowerName(const std::string& s) {
  std::string out = s;
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

// IFC++ keeps going on errors and can leave half-built models; this loads the bytes and checks
// that an IfcProject came out of them.
Result<shared_ptr<BuildingModel>> parseIfc(std::string bytes, const std::string& name, MessageLog& log) {
  if (!hasStepHeader(bytes)) return Status::error(name + ": not an IFC file (no ISO-10303-21 header)");
  if (bytes.find("FILE_SCHEMA") == std::string::npos)
    return Status::error(name + ": not an IFC file (no FILE_SCHEMA in the STEP header)");
  if (bytes.find("DATA;") == std::string::npos)
    return Status::error(name + ": truncated IFC file (no DATA section)");
  // A STEP file ends with END-ISO-10303-21; without it the file was cut off somewhere.
  size_t end_marker = bytes.rfind("END-ISO-10303-21");
  if (end_marker == std::string::npos || bytes.find_first_not_of(" \t\r\n;\x1a", end_marker + 16) != std::string::npos)
    return Status::error(name + ": truncated IFC file (no END-ISO-10303-21 at the end)");
  shared_ptr<BuildingModel> model(new BuildingModel());
  model->setMessageCallBack(&log, &MessageLog::callback);
  shared_ptr<ReaderSTEP> reader(new ReaderSTEP());
  reader->setMessageCallBack(&log, &MessageLog::callback);
  try {
    reader->loadModelFromString(bytes, model);  // edits the buffer in place (comments, line splitting)
  } catch (const std::exception& e) {
    return Status::error(name + ": IFC parse error: " + e.what());
  } catch (...) {
    return Status::error(name + ": IFC parse error");
  }
  if (model->getMapIfcEntities().empty())
    return Status::error(name + ": no IFC entities could be read" +
                         (log.first_error.empty() ? std::string() : " (" + log.first_error + ")"));
  if (!model->getIfcProject())
    return Status::error(name + ": not a usable IFC model (no IfcProject)");
  return model;
}

// ---------------------------------------------------------------------------------------------
// Representation selection

bool isSolidRepresentationType(const std::string& type) {
  static const std::set<std::string> kTypes = {
      "solidmodel", "sweptsolid", "advancedsweptsolid", "brep", "advancedbrep", "csg", "clipping",
      "surfacemodel", "tessellation", "mappedrepresentation", "surface3d", "surface"};
  return kTypes.count(lowerName(type)) > 0;
}

// The representations that make up the product's body: "Body" ones; else "Body-FallBack" or
// "Facetation"; else ones of a 3D type that are not labelled as something else (Revit labels
// terrain "Mesh", for instance).
const std::set<std::string> kNotBody = {"axis", "footprint", "box", "annotation", "profile", "clearance",
                                        "lighting", "cog", "reference", "surface", "plan", "survey"};

std::vector<shared_ptr<IfcRepresentation>> bodyRepresentations(const shared_ptr<IfcProduct>& product) {
  std::vector<shared_ptr<IfcRepresentation>> body, fallback, unlabelled;
  if (!product->m_Representation) return body;
  for (const auto& rep : product->m_Representation->m_Representations) {
    if (!rep) continue;
    std::string id = lowerName(text(rep->m_RepresentationIdentifier));
    std::string type = text(rep->m_RepresentationType);
    if (id == "body") body.push_back(rep);
    else if (id == "body-fallback" || id == "facetation") fallback.push_back(rep);
    else if (!kNotBody.count(id) && isSolidRepresentationType(type)) unlabelled.push_back(rep);
  }
  if (!body.empty()) return body;
  if (!fallback.empty()) return fallback;
  return unlabelled;
}

// Guards IFC++'s unbounded recursion through IfcMappedItem -> IfcRepresentationMap -> ... on
// hostile files: true when mapped representations nest deeper than max_depth or loop.
bool mappingNestsTooDeep(const shared_ptr<IfcRepresentation>& rep, int depth,
                         std::set<const IfcRepresentation*>& on_path) {
  if (!rep) return false;
  if (depth > 16 || on_path.count(rep.get())) return true;
  on_path.insert(rep.get());
  for (const auto& item : rep->m_Items) {
    auto mapped = dynamic_pointer_cast<IfcMappedItem>(item);
    if (mapped && mapped->m_MappingSource &&
        mappingNestsTooDeep(mapped->m_MappingSource->m_MappedRepresentation, depth + 1, on_path))
      return true;
  }
  on_path.erase(rep.get());
  return false;
}

// When the whole body is one IfcMappedItem (the usual export of a type's geometry), returns it.
shared_ptr<IfcMappedItem> singleMappedItem(const std::vector<shared_ptr<IfcRepresentation>>& reps) {
  shared_ptr<IfcMappedItem> found;
  for (const auto& rep : reps) {
    for (const auto& item : rep->m_Items) {
      if (!item) continue;
      if (dynamic_pointer_cast<IfcStyledItem>(item)) continue;
      auto mapped = dynamic_pointer_cast<IfcMappedItem>(item);
      if (!mapped || found) return nullptr;
      found = mapped;
    }
  }
  if (found && (!found->m_MappingSource || !found->m_MappingSource->m_MappedRepresentation ||
                !found->m_MappingTarget || !found->m_MappingSource->m_MappingOrigin))
    return nullptr;
  return found;
}

// ---------------------------------------------------------------------------------------------
// Geometry: IFC++ meshsets -> our primitives

Transform toTransform(const carve::math::Matrix& m) {
  Transform t;
  for (int i = 0; i < 16; ++i) t[i] = m.v[i];  // both column-major
  return t;
}

struct MaterialTable {
  std::vector<Material>* materials = nullptr;
  std::map<std::string, int32_t> index_by_key;

  int32_t indexOf(const Material& material) {
    char key[160];
    std::snprintf(key, sizeof(key), "%.4f %.4f %.4f %.4f|", material.base_color[0], material.base_color[1],
                  material.base_color[2], material.base_color[3]);
    std::string k = key + material.name;
    auto it = index_by_key.find(k);
    if (it != index_by_key.end()) return it->second;
    int32_t index = static_cast<int32_t>(materials->size());
    materials->push_back(material);
    index_by_key.emplace(k, index);
    return index;
  }
};

float srgbToLinear(double c) {
  c = std::min(1.0, std::max(0.0, c));
  return static_cast<float>(c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4));
}

// The surface appearance among IFC++'s appearances, or null.
shared_ptr<AppearanceData> surfaceAppearance(const std::vector<shared_ptr<AppearanceData>>& list) {
  for (const auto& a : list) {
    if (!a) continue;
    if (a->m_apply_to_geometry_type == AppearanceData::GEOM_TYPE_SURFACE ||
        a->m_apply_to_geometry_type == AppearanceData::GEOM_TYPE_ANY ||
        a->m_apply_to_geometry_type == AppearanceData::GEOM_TYPE_VOLUME)
      return a;
  }
  return nullptr;
}

class GeometryBuilder {
 public:
  GeometryBuilder(BuildingModel& model, MaterialTable& materials) : model_(model), materials_(materials) {}

  // Material index for an IFC++ appearance (IFC colours are display, i.e. sRGB, values; glTF's
  // baseColorFactor is linear, so they are converted). -1 for none.
  int32_t materialFor(const shared_ptr<AppearanceData>& appearance) {
    if (!appearance) return -1;
    Material m;
    const vec4& c = appearance->m_color_diffuse;
    m.base_color = {srgbToLinear(c.r()), srgbToLinear(c.g()), srgbToLinear(c.b()),
                    static_cast<float>(std::min(1.0, std::max(0.0, c.a())))};
    m.double_sided = false;
    m.name = styleName(appearance->m_step_style_id);
    if (m.name.empty()) {
      char buffer[32];
      std::snprintf(buffer, sizeof(buffer), "rgba %.3f %.3f %.3f %.3f", c.r(), c.g(), c.b(), c.a());
      m.name = buffer;
    }
    return materials_.indexOf(m);
  }

  // Appends the triangles of one representation's items to `mesh`, one primitive per material.
  // `fallback_material` applies to items without a style of their own.
  void appendRepresentation(const RepresentationData& rep, int32_t fallback_material,
                            int32_t override_material, Mesh& mesh) {
    int32_t rep_material = materialFor(surfaceAppearance(rep.m_vec_representation_appearances));
    for (const auto& item : rep.m_vec_item_data) {
      if (!item) continue;
      int32_t material = override_material;
      if (material < 0) material = materialFor(surfaceAppearance(item->m_vec_item_appearances));
      if (material < 0) material = rep_material;
      if (material < 0) material = fallback_material;
      for (const auto& meshset : item->m_meshsets) appendMeshSet(meshset.get(), material, mesh);
      for (const auto& meshset : item->m_meshsets_open) appendMeshSet(meshset.get(), material, mesh, true);
    }
  }

 private:
  std::string styleName(int style_id) {
    if (style_id < 0) return {};
    const auto& entities = model_.getMapIfcEntities();
    auto it = entities.find(style_id);
    if (it == entities.end()) return {};
    if (auto style = dynamic_pointer_cast<IfcPresentationStyle>(it->second)) return text(style->m_Name);
    return {};
  }

  Primitive& primitiveFor(Mesh& mesh, int32_t material) {
    for (auto& p : mesh.primitives)
      if (p.material == material) return p;
    mesh.primitives.emplace_back();
    mesh.primitives.back().material = material;
    return mesh.primitives.back();
  }

  void appendMeshSet(const carve::mesh::MeshSet<3>* meshset, int32_t material, Mesh& mesh, bool open = false) {
    if (!meshset) return;
    if (open && material >= 0) (*materials_.materials)[material].double_sided = true;
    Primitive& prim = primitiveFor(mesh, material);
    std::unordered_map<const void*, uint32_t> index_of_vertex;
    auto vertexIndex = [&](const carve::mesh::Vertex<3>* v) -> uint32_t {
      auto it = index_of_vertex.find(v);
      if (it != index_of_vertex.end()) return it->second;
      uint32_t index = static_cast<uint32_t>(prim.positions.size() / 3);
      prim.positions.push_back(static_cast<float>(v->v.x));
      prim.positions.push_back(static_cast<float>(v->v.y));
      prim.positions.push_back(static_cast<float>(v->v.z));
      index_of_vertex.emplace(v, index);
      return index;
    };
    std::vector<const carve::mesh::Vertex<3>*> verts;
    std::vector<carve::geom2d::P2> projected;
    std::vector<carve::triangulate::tri_idx> triangles;
    for (const auto* cmesh : meshset->meshes) {
      if (!cmesh) continue;
      for (const auto* face : cmesh->faces) {
        if (!face || face->n_edges < 3 || !face->edge) continue;
        verts.clear();
        const carve::mesh::Edge<3>* e = face->edge;
        for (size_t i = 0; i < face->n_edges && e; ++i, e = e->next) verts.push_back(e->vert);
        if (verts.size() != face->n_edges) continue;
        if (verts.size() == 3) {
          addTriangle(prim, vertexIndex(verts[0]), vertexIndex(verts[1]), vertexIndex(verts[2]));
          continue;
        }
        // Polygon: triangulate in the face's plane, then keep the face's winding.
        projected.clear();
        triangles.clear();
        face->getProjectedVertices(projected);
        try {
          carve::triangulate::triangulate(projected, triangles);
        } catch (...) {
          triangles.clear();
        }
        if (triangles.empty()) {  // degenerate polygon: fan, as a last resort
          for (size_t i = 1; i + 1 < verts.size(); ++i)
            addTriangle(prim, vertexIndex(verts[0]), vertexIndex(verts[i]), vertexIndex(verts[i + 1]));
          continue;
        }
        const carve::geom::vector<3>& n = face->plane.N;
        for (const auto& t : triangles) {
          if (t.a >= verts.size() || t.b >= verts.size() || t.c >= verts.size()) continue;
          const auto& a = verts[t.a]->v;
          const auto& b = verts[t.b]->v;
          const auto& c = verts[t.c]->v;
          carve::geom::vector<3> tn = carve::geom::cross(b - a, c - a);
          if (carve::geom::dot(tn, n) >= 0)
            addTriangle(prim, vertexIndex(verts[t.a]), vertexIndex(verts[t.b]), vertexIndex(verts[t.c]));
          else
            addTriangle(prim, vertexIndex(verts[t.a]), vertexIndex(verts[t.c]), vertexIndex(verts[t.b]));
        }
      }
    }
  }

  static void addTriangle(Primitive& prim, uint32_t a, uint32_t b, uint32_t c) {
    if (a == b || b == c || a == c) return;
    prim.indices.push_back(a);
    prim.indices.push_back(b);
    prim.indices.push_back(c);
  }

  BuildingModel& model_;
  MaterialTable& materials_;
};

// Drops primitives without triangles, and those with non-finite coordinates: IFC++ turns points
// beyond float range and hostile placements into infinities and NaNs, which no stage can use
// (the product then fails with a warning instead of the whole file later).
void dropEmptyPrimitives(Mesh& mesh) {
  auto unusable = [](const Primitive& p) {
    if (p.indices.empty()) return true;
    for (float x : p.positions)
      if (!std::isfinite(x)) return true;
    return false;
  };
  mesh.primitives.erase(std::remove_if(mesh.primitives.begin(), mesh.primitives.end(), unusable), mesh.primitives.end());
}


// ---------------------------------------------------------------------------------------------
// Metadata

std::string attributeEnum(const BuildingEntity& entity, const char* attribute) {
  std::vector<std::pair<std::string, shared_ptr<BuildingObject>>> attributes;
  entity.getAttributes(attributes);
  for (const auto& [name, value] : attributes)
    if (name == attribute) return enumText(value);
  return {};
}

std::string unitFor(const shared_ptr<BuildingObject>& explicit_unit, const std::string& measure_class,
                    const ProjectUnits& units) {
  if (explicit_unit) return unitSymbol(explicit_unit);
  std::string type = unitTypeOfMeasure(measure_class);
  if (type.empty()) return {};
  auto it = units.symbol_by_type.find(type);
  return it != units.symbol_by_type.end() ? it->second : defaultSiSymbol(type);
}

std::string joinValues(const std::vector<shared_ptr<IfcValue>>& values, PropertyType& type,
                       std::string& measure_class) {
  std::string out;
  for (const auto& v : values) {
    ValueText t = valueText(v);
    if (!out.empty()) out += ", ";
    out += t.text;
    if (measure_class.empty()) measure_class = t.measure_class;
  }
  type = values.size() == 1 ? valueText(values[0]).type : PropertyType::String;
  return out;
}

void appendProperty(const std::string& set, const std::string& prefix, const shared_ptr<IfcProperty>& property,
                    const ProjectUnits& units, std::vector<Property>& out, int depth = 0) {
  if (!property || depth > 8) return;
  Property p;
  p.set = set;
  p.name = prefix + text(property->m_Name);
  if (auto single = dynamic_pointer_cast<IfcPropertySingleValue>(property)) {
    ValueText v = valueText(single->m_NominalValue);
    p.value = v.text;
    p.type = v.type;
    p.unit = single->m_NominalValue ? unitFor(single->m_Unit, v.measure_class, units) : std::string();
  } else if (auto enumerated = dynamic_pointer_cast<IfcPropertyEnumeratedValue>(property)) {
    std::string measure;
    p.value = joinValues(enumerated->m_EnumerationValues, p.type, measure);
    if (p.type != PropertyType::String && enumerated->m_EnumerationValues.size() == 1) {
      p.unit = unitFor(nullptr, measure, units);
    }
  } else if (auto list = dynamic_pointer_cast<IfcPropertyListValue>(property)) {
    std::string measure;
    p.value = joinValues(list->m_ListValues, p.type, measure);
    p.unit = unitFor(list->m_Unit, measure, units);
  } else if (auto bounded = dynamic_pointer_cast<IfcPropertyBoundedValue>(property)) {
    ValueText lo = valueText(bounded->m_LowerBoundValue);
    ValueText hi = valueText(bounded->m_UpperBoundValue);
    p.value = "[" + lo.text + ", " + hi.text + "]";
    p.unit = unitFor(bounded->m_Unit, lo.measure_class.empty() ? hi.measure_class : lo.measure_class, units);
  } else if (auto complex = dynamic_pointer_cast<IfcComplexProperty>(property)) {
    for (const auto& sub : complex->m_HasProperties)
      appendProperty(set, p.name + ".", sub, units, out, depth + 1);
    return;
  } else {
    p.value = "";  // reference and table values: the name alone is kept
  }
  out.push_back(std::move(p));
}

void appendQuantity(const std::string& set, const shared_ptr<IfcPhysicalQuantity>& quantity,
                    const ProjectUnits& units, std::vector<Property>& out) {
  if (!quantity) return;
  shared_ptr<BuildingObject> value;
  shared_ptr<IfcNamedUnit> unit;
  if (auto q = dynamic_pointer_cast<IfcQuantityLength>(quantity)) { value = q->m_LengthValue; unit = q->m_Unit; }
  else if (auto q = dynamic_pointer_cast<IfcQuantityArea>(quantity)) { value = q->m_AreaValue; unit = q->m_Unit; }
  else if (auto q = dynamic_pointer_cast<IfcQuantityVolume>(quantity)) { value = q->m_VolumeValue; unit = q->m_Unit; }
  else if (auto q = dynamic_pointer_cast<IfcQuantityCount>(quantity)) { value = q->m_CountValue; unit = q->m_Unit; }
  else if (auto q = dynamic_pointer_cast<IfcQuantityWeight>(quantity)) { value = q->m_WeightValue; unit = q->m_Unit; }
  else if (auto q = dynamic_pointer_cast<IfcQuantityTime>(quantity)) { value = q->m_TimeValue; unit = q->m_Unit; }
  else return;  // complex quantities: not used by MEP exports
  Property p;
  p.set = set;
  p.name = text(quantity->m_Name);
  ValueText v = valueText(value);
  p.value = v.text;
  p.type = v.type;
  p.unit = value ? unitFor(unit, v.measure_class, units) : std::string();
  out.push_back(std::move(p));
}

void appendPropertySetDefinition(const shared_ptr<BuildingObject>& definition, const ProjectUnits& units,
                                 std::vector<Property>& out) {
  if (auto pset = dynamic_pointer_cast<IfcPropertySet>(definition)) {
    std::string set = text(pset->m_Name);
    for (const auto& property : pset->m_HasProperties) appendProperty(set, "", property, units, out);
  } else if (auto qset = dynamic_pointer_cast<IfcElementQuantity>(definition)) {
    std::string set = text(qset->m_Name);
    for (const auto& quantity : qset->m_Quantities) appendQuantity(set, quantity, units, out);
  } else if (auto many = dynamic_pointer_cast<IfcPropertySetDefinitionSet>(definition)) {
    for (const auto& d : many->m_vec) appendPropertySetDefinition(d, units, out);
  }
}

shared_ptr<IfcTypeObject> typeOf(const shared_ptr<IfcObject>& object) {
  for (const auto& weak : object->m_IsTypedBy_inverse) {
    auto rel = weak.lock();
    if (rel && rel->m_RelatingType) return rel->m_RelatingType;
  }
  return nullptr;
}

std::string storeyOf(const shared_ptr<IfcProduct>& product) {
  shared_ptr<IfcObjectDefinition> current = product;
  std::string first_container;
  for (int step = 0; step < 32 && current; ++step) {
    if (auto storey = dynamic_pointer_cast<IfcBuildingStorey>(current))
      return text(storey->m_Name);
    shared_ptr<IfcObjectDefinition> next;
    if (auto element = dynamic_pointer_cast<IfcElement>(current)) {
      for (const auto& weak : element->m_ContainedInStructure_inverse) {
        auto rel = weak.lock();
        if (rel && rel->m_RelatingStructure) { next = rel->m_RelatingStructure; break; }
      }
    }
    if (!next) {
      for (const auto& weak : current->m_Decomposes_inverse) {
        auto rel = weak.lock();
        if (rel && rel->m_RelatingObject) { next = rel->m_RelatingObject; break; }
      }
    }
    if (next && first_container.empty() && dynamic_pointer_cast<IfcSpatialElement>(next))
      first_container = text(next->m_Name);
    current = next;
  }
  return first_container;
}

std::vector<std::string> systemsOf(const shared_ptr<IfcObjectDefinition>& object) {
  std::vector<std::string> systems;
  for (const auto& weak : object->m_HasAssignments_inverse) {
    auto rel = dynamic_pointer_cast<IfcRelAssignsToGroup>(weak.lock());
    if (!rel) continue;
    auto system = dynamic_pointer_cast<IfcSystem>(rel->m_RelatingGroup);
    if (!system || dynamic_pointer_cast<IfcZone>(system)) continue;
    std::string name = text(system->m_Name);
    if (name.empty()) name = "IfcSystem #" + std::to_string(system->m_entity_id);
    if (std::find(systems.begin(), systems.end(), name) == systems.end()) systems.push_back(name);
  }
  return systems;
}

// IfcMaterial(s) associated with an object (IfcRelAssociatesMaterial), first layer/constituent first.
std::vector<shared_ptr<IfcMaterial>> materialsOf(const shared_ptr<IfcObjectDefinition>& object) {
  std::vector<shared_ptr<IfcMaterial>> out;
  if (!object) return out;
  for (const auto& weak : object->m_HasAssociations_inverse) {
    auto rel = dynamic_pointer_cast<IfcRelAssociatesMaterial>(weak.lock());
    if (!rel) continue;
    auto select = rel->m_RelatingMaterial;
    if (auto m = dynamic_pointer_cast<IfcMaterial>(select)) out.push_back(m);
    else if (auto list = dynamic_pointer_cast<IfcMaterialList>(select)) {
      for (const auto& m : list->m_Materials) if (m) out.push_back(m);
    } else if (auto usage = dynamic_pointer_cast<IfcMaterialLayerSetUsage>(select)) {
      if (usage->m_ForLayerSet)
        for (const auto& layer : usage->m_ForLayerSet->m_MaterialLayers)
          if (layer && layer->m_Material) out.push_back(layer->m_Material);
    } else if (auto set = dynamic_pointer_cast<IfcMaterialLayerSet>(select)) {
      for (const auto& layer : set->m_MaterialLayers)
        if (layer && layer->m_Material) out.push_back(layer->m_Material);
    } else if (auto constituents = dynamic_pointer_cast<IfcMaterialConstituentSet>(select)) {
      for (const auto& c : constituents->m_MaterialConstituents)
        if (c && c->m_Material) out.push_back(c->m_Material);
    }
  }
  return out;
}

// Colour of a product through its material's styled representation (Revit and ArchiCAD export
// colours this way when the geometry items carry no IfcStyledItem).
shared_ptr<AppearanceData> materialAppearance(const shared_ptr<IfcProduct>& product,
                                              const shared_ptr<IfcTypeObject>& type,
                                              StylesConverter& styles) {
  std::vector<shared_ptr<IfcMaterial>> materials = materialsOf(product);
  if (materials.empty()) materials = materialsOf(type);
  for (const auto& material : materials) {
    for (const auto& weak : material->m_HasRepresentation_inverse) {
      auto definition = weak.lock();
      if (!definition) continue;
      for (const auto& rep : definition->m_Representations) {
        if (!rep) continue;
        for (const auto& item : rep->m_Items) {
          auto styled = dynamic_pointer_cast<IfcStyledItem>(item);
          if (!styled) continue;
          std::vector<shared_ptr<AppearanceData>> appearances;
          styles.convertIfcStyledItem(styled, appearances);
          if (auto a = surfaceAppearance(appearances)) return a;
        }
      }
    }
  }
  return nullptr;
}

void fillMetadata(const shared_ptr<IfcProduct>& product, const ProjectUnits& units, Component& c) {
  c.ifc_class = product->className();
  c.id = text(product->m_GlobalId);
  if (c.id.empty()) c.id = "#" + std::to_string(product->m_entity_id);
  c.name = text(product->m_Name);
  c.object_type = text(product->m_ObjectType);
  c.predefined_type = attributeEnum(*product, "PredefinedType");
  shared_ptr<IfcTypeObject> type = typeOf(product);
  if (type) {
    c.type_name = text(type->m_Name);
    if (c.predefined_type.empty() || c.predefined_type == "NOTDEFINED")
      if (std::string t = attributeEnum(*type, "PredefinedType"); !t.empty()) c.predefined_type = t;
  }
  c.storey = storeyOf(product);
  c.systems = systemsOf(product);
  // Property sets: the instance's in the order the file relates them, then the type's.
  for (const auto& weak : product->m_IsDefinedBy_inverse) {
    auto rel = weak.lock();
    if (rel) appendPropertySetDefinition(rel->m_RelatingPropertyDefinition, units, c.properties);
  }
  if (type)
    for (const auto& definition : type->m_HasPropertySets)
      appendPropertySetDefinition(definition, units, c.properties);
}

// IFC++'s PlacementConverter follows IfcLocalPlacement.PlacementRelTo recursively, one stack
// frame per level: a hostile chain of 100,000 placements overflows the stack. Real files nest a
// dozen levels (site, building, storey, element, ...).
constexpr int kMaxPlacementDepth = 256;

// True when the chain of relative placements from `placement` is deeper than kMaxPlacementDepth
// (or loops, which a bounded walk cannot tell apart). Iterative.
bool placementChainTooDeep(const shared_ptr<IfcObjectPlacement>& placement) {
  const IfcObjectPlacement* current = placement.get();
  for (int depth = 0; current; ++depth) {
    if (depth > kMaxPlacementDepth) return true;
    auto local = dynamic_cast<const IfcLocalPlacement*>(current);
    if (!local) return false;
    current = local->m_PlacementRelTo.get();
  }
  return false;
}

bool openingsHavePlacements(const shared_ptr<IfcElement>& element, bool* deep_placements) {
  for (const auto& weak : element->m_HasOpenings_inverse) {
    auto rel = weak.lock();
    if (!rel || !rel->m_RelatedOpeningElement) continue;
    if (rel->m_RelatedOpeningElement->m_Representation && !rel->m_RelatedOpeningElement->m_ObjectPlacement)
      return false;  // IFC++ would dereference the missing placement
    if (placementChainTooDeep(rel->m_RelatedOpeningElement->m_ObjectPlacement)) {
      *deep_placements = true;
      return false;
    }
  }
  return true;
}

std::string productLabel(const Component& c) { return c.id + " (" + c.ifc_class + ")"; }

// ---------------------------------------------------------------------------------------------
// The reader

struct ImportContext {
  shared_ptr<BuildingModel> ifc;
  ProjectUnits units;
  MessageLog log;
  bool deep_placements = false;  // some placement chain is deeper than kMaxPlacementDepth

  // A deep placement chain would also be freed recursively (each placement holds the shared_ptr
  // of its parent): cut the links while the entity map still holds every placement, so that each
  // release frees at most one object.
  ~ImportContext() {
    if (!deep_placements || !ifc) return;
    for (const auto& entry : ifc->getMapIfcEntities())
      if (auto local = dynamic_pointer_cast<IfcLocalPlacement>(entry.second)) local->m_PlacementRelTo.reset();
  }
};

// Sets up IFC++'s geometry converter the way its own convertGeometry does.
void setUpConverter(GeometryConverter& converter, ImportContext& ctx, const IfcReadOptions& options) {
  converter.setMessageCallBack(&ctx.log, &MessageLog::callback);
  converter.getGeomSettings()->setNumVerticesPerCircle(std::max(6, std::min(options.circle_segments, 256)));
  if (ctx.units.length_found) ctx.ifc->getUnitConverter()->setLengthInMeterFactor(ctx.units.length_in_metres);
  carve::setEpsilon(1.5e-05 * ctx.ifc->getUnitConverter()->getLengthInMeterFactor());
}

bool wantedProduct(const shared_ptr<IfcProduct>& product, const IfcReadOptions& options) {
  if (!product) return false;
  if (dynamic_pointer_cast<IfcFeatureElementSubtraction>(product)) return false;  // openings
  if (!options.include_spaces && dynamic_pointer_cast<IfcSpace>(product)) return false;
  return true;
}

// What a chunked import (formats/ifc_chunk.h) asks of one chunk's import, and what it gets back.
struct ChunkScope {
  uint32_t first_product_id = 0;  // import only the products with ids in [first, last]
  uint32_t last_product_id = 0;
  bool first_chunk = false;       // the model-level properties and warnings come from it alone
  // Out: per mesh of the result, its (IfcRepresentationMap id, style material) when it is the
  // shared mesh of a map, else (-1, -1); and IFC++'s message counts.
  std::vector<std::pair<int, int32_t>> mesh_keys;
  size_t errors = 0;
  size_t warnings = 0;
  std::string first_error;
};

// Step 1 of an import: IFC++'s STEP parser. It touches no Carve state, so one chunk can be parsed
// while the previous one is converted (the chunked import's second thread).
Status parseInto(ImportContext& ctx, std::string bytes, const std::string& name) {
  Result<shared_ptr<BuildingModel>> parsed = parseIfc(std::move(bytes), name, ctx.log);
  if (!parsed.ok()) return parsed.status();
  ctx.ifc = parsed.take();
  ctx.units = readProjectUnits(ctx.ifc->getIfcProject());
  return Status();
}

// Step 2: metadata and geometry of the products. Carve keeps global state (its epsilon, the
// counter of its `tagable` marks), so this step never runs on two threads at once.
Result<Model> convertParsed(ImportContext& ctx, const std::string& name, const IfcReadOptions& options,
                            ChunkScope* scope) {
  Model model;
  MaterialTable materials;
  materials.materials = &model.materials;
  if (!scope || scope->first_chunk) {
    model.properties.push_back({"ifc", "schema", utf8(ctx.ifc->getIfcSchemaVersion().m_IFC_FILE_SCHEMA), "",
                                PropertyType::String});
    model.properties.push_back({"ifc", "project", text(ctx.ifc->getIfcProject()->m_Name), "", PropertyType::String});
    model.properties.push_back({"ifc", "length_unit_in_metres", formatReal(ctx.units.length_in_metres), "m",
                                PropertyType::Real});
    if (!ctx.units.length_found) model.warnings.push_back(name + ": no length unit in the project; metres assumed");
  }

  GeometryConverter converter(ctx.ifc);
  setUpConverter(converter, ctx, options);
  RepresentationConverter& reps = *converter.getRepresentationConverter();
  GeometryBuilder builder(*ctx.ifc, materials);

  std::map<std::pair<int, int32_t>, int32_t> mesh_of_map;  // (IfcRepresentationMap id, style) -> mesh
  size_t failed = 0;
  for (const auto& [entity_id, entity] : ctx.ifc->getMapIfcEntities()) {
    if (scope && (entity_id < 0 || static_cast<uint32_t>(entity_id) < scope->first_product_id ||
                  static_cast<uint32_t>(entity_id) > scope->last_product_id))
      continue;
    auto product = dynamic_pointer_cast<IfcProduct>(entity);
    if (!wantedProduct(product, options)) continue;
    std::vector<shared_ptr<IfcRepresentation>> bodies = bodyRepresentations(product);
    if (bodies.empty()) continue;

    Component component;
    std::string error;
    try {
      fillMetadata(product, ctx.units, component);
    } catch (const std::exception& e) {
      error = e.what();
    } catch (...) {
      error = "metadata could not be read";
    }
    if (component.id.empty()) component.id = "#" + std::to_string(entity_id);
    if (component.ifc_class.empty()) component.ifc_class = product->className();
    if (component.name.empty()) component.name = component.ifc_class + " " + component.id;

    try {
      for (const auto& rep : bodies) {
        std::set<const IfcRepresentation*> on_path;
        if (mappingNestsTooDeep(rep, 0, on_path)) throw std::runtime_error("mapped representations nest too deep or loop");
      }
      int32_t fallback_material =
          builder.materialFor(materialAppearance(product, typeOf(product), *reps.getStylesConverter()));

      // Placement (local to world, metres, Z up).
      shared_ptr<ProductShapeData> shape(new ProductShapeData(entity_id));
      shape->m_ifc_object_definition = product;
      if (placementChainTooDeep(product->m_ObjectPlacement)) {
        ctx.deep_placements = true;
        throw std::runtime_error("placement chain deeper than " + std::to_string(kMaxPlacementDepth) +
                                 " levels or cyclic");
      }
      if (product->m_ObjectPlacement) {
        std::unordered_set<IfcObjectPlacement*> applied;
        reps.getPlacementConverter()->convertIfcObjectPlacement(product->m_ObjectPlacement, shape, applied, false);
      }
      Transform placement = toTransform(shape->getTransform());

      auto element = dynamic_pointer_cast<IfcElement>(product);
      bool has_openings = element && !element->m_HasOpenings_inverse.empty();
      shared_ptr<IfcMappedItem> mapped = options.share_mapped_items && !has_openings ? singleMappedItem(bodies) : nullptr;
      if (mapped) {
        // Shared geometry: converted once per representation map (and style), in the map's frame.
        std::vector<shared_ptr<AppearanceData>> item_styles;
        reps.convertRepresentationStyle(mapped, item_styles);
        int32_t override_material = builder.materialFor(surfaceAppearance(item_styles));
        auto key = std::make_pair(mapped->m_MappingSource->m_entity_id, override_material);
        auto it = mesh_of_map.find(key);
        if (it == mesh_of_map.end()) {
          shared_ptr<RepresentationData> data(new RepresentationData());
          reps.convertIfcRepresentation(mapped->m_MappingSource->m_MappedRepresentation, data);
          Mesh mesh;
          mesh.name = component.type_name.empty() ? "IfcRepresentationMap #" + std::to_string(key.first)
                                                  : component.type_name;
          builder.appendRepresentation(*data, fallback_material, override_material, mesh);
          dropEmptyPrimitives(mesh);
          int32_t index = -1;
          if (!mesh.primitives.empty()) {
            index = static_cast<int32_t>(model.meshes.size());
            model.meshes.push_back(std::move(mesh));
            if (scope) scope->mesh_keys.push_back(key);
          }
          it = mesh_of_map.emplace(key, index).first;
        }
        component.mesh = it->second;
        shared_ptr<TransformData> target, origin;
        reps.getPlacementConverter()->convertTransformationOperator(mapped->m_MappingTarget, target);
        auto origin_placement = dynamic_pointer_cast<IfcPlacement>(mapped->m_MappingSource->m_MappingOrigin);
        if (origin_placement) reps.getPlacementConverter()->convertIfcPlacement(origin_placement, origin);
        Transform mapping = kIdentityTransform;
        if (target && origin) mapping = toTransform(target->m_matrix * origin->m_matrix);
        component.transform = multiply(kZUpToYUp, multiply(placement, mapping));
      } else {
        // Own geometry, in the product's frame; openings cut as IFC++ does it.
        for (const auto& rep : bodies) {
          shared_ptr<RepresentationData> data(new RepresentationData());
          reps.convertIfcRepresentation(rep, data);
          shape->m_vec_representations.push_back(data);
        }
        if (has_openings && openingsHavePlacements(element, &ctx.deep_placements)) reps.subtractOpenings(element, shape);
        Mesh mesh;
        mesh.name = component.name;
        for (const auto& data : shape->m_vec_representations)
          if (data) builder.appendRepresentation(*data, fallback_material, -1, mesh);
        dropEmptyPrimitives(mesh);
        if (!mesh.primitives.empty()) {
          component.mesh = static_cast<int32_t>(model.meshes.size());
          model.meshes.push_back(std::move(mesh));
          if (scope) scope->mesh_keys.emplace_back(-1, -1);
        }
        component.transform = multiply(kZUpToYUp, placement);
      }
    } catch (const OutOfMemoryException&) {
      return Status::error(name + ": out of memory while converting geometry");
    } catch (const carve::exception& e) {
      error = e.str();
    } catch (const std::exception& e) {
      error = e.what();
    } catch (...) {
      error = "unknown error";
    }
    if (component.mesh < 0) {
      ++failed;
      if (error.empty()) {
        auto it = ctx.log.first_error_by_entity.find(entity_id);
        error = it != ctx.log.first_error_by_entity.end() ? it->second : "no triangles";
      }
      model.warnings.push_back("geometry of " + productLabel(component) + " failed: " + oneLine(error));
    }
    model.components.push_back(std::move(component));
  }
  if (scope) {
    scope->errors = ctx.log.errors;
    scope->warnings = ctx.log.warnings;
    scope->first_error = ctx.log.first_error;
  } else if (ctx.log.errors > 0) {
    model.warnings.push_back(name + ": IFC++ reported " + std::to_string(ctx.log.errors) + " errors and " +
                             std::to_string(ctx.log.warnings) + " warnings; first: " + ctx.log.first_error);
  }
  return model;
}

Result<Model> importIfc(std::string bytes, const std::string& name, const IfcReadOptions& options,
                        ChunkScope* scope = nullptr) {
  ImportContext ctx;
  MEPACK_RETURN_IF_ERROR(parseInto(ctx, std::move(bytes), name));
  return convertParsed(ctx, name, options, scope);
}

// Appends one chunk's model to the merged one. Chunks come in product id order, and each
// chunk's materials and meshes are in the order its products first used them, so mapping them
// through one material table and keeping a map's first mesh gives the single-pass import's model.
void mergeChunk(Model& merged, MaterialTable& materials, std::map<std::pair<int, int32_t>, int32_t>& mesh_of_map,
                Model&& part, const ChunkScope& scope) {
  std::vector<int32_t> material_index(part.materials.size());
  for (size_t m = 0; m < part.materials.size(); ++m) material_index[m] = materials.indexOf(part.materials[m]);
  std::vector<int32_t> mesh_index(part.meshes.size(), -1);
  for (size_t m = 0; m < part.meshes.size(); ++m) {
    std::pair<int, int32_t> key = m < scope.mesh_keys.size() ? scope.mesh_keys[m] : std::make_pair(-1, -1);
    if (key.first >= 0) {
      if (key.second >= 0) key.second = material_index[static_cast<size_t>(key.second)];
      auto it = mesh_of_map.find(key);
      if (it != mesh_of_map.end()) {
        mesh_index[m] = it->second;  // the map was converted by an earlier chunk
        continue;
      }
    }
    Mesh& mesh = part.meshes[m];
    for (auto& prim : mesh.primitives)
      if (prim.material >= 0) prim.material = material_index[static_cast<size_t>(prim.material)];
    mesh_index[m] = static_cast<int32_t>(merged.meshes.size());
    if (key.first >= 0) mesh_of_map.emplace(key, mesh_index[m]);
    merged.meshes.push_back(std::move(mesh));
  }
  for (auto& c : part.components) {
    if (c.mesh >= 0) c.mesh = mesh_index[static_cast<size_t>(c.mesh)];
    merged.components.push_back(std::move(c));
  }
  for (auto& p : part.properties) merged.properties.push_back(std::move(p));
  for (auto& w : part.warnings) merged.warnings.push_back(std::move(w));
}

// Large files: the chunks of formats/ifc_chunk.h, imported one after the other (or two at a
// time) and merged in chunk order, so the model is the same for any thread count.
Result<Model> importIfcChunked(const std::string& bytes, const std::string& name, const IfcReadOptions& options) {
  IfcChunkOptions chunk_options;
  chunk_options.chunk_bytes = std::max<uint64_t>(1, options.chunk_bytes);
  Result<IfcChunker> planned = IfcChunker::plan(bytes, name, chunk_options);
  if (!planned.ok()) return planned.status();
  const IfcChunker& chunker = planned.value();
  const size_t count = chunker.chunkCount();
  if (count < 2) return importIfc(bytes, name, options);

  Model merged;
  MaterialTable materials;
  materials.materials = &merged.materials;
  std::map<std::pair<int, int32_t>, int32_t> mesh_of_map;
  size_t errors = 0, warnings = 0;
  std::string first_error;
  // With two threads, chunk i + 1 is cut out and parsed while chunk i is converted; conversion
  // and merging stay in chunk order on this thread, so the model is the same for 1 and 2 threads.
  const bool overlap = options.threads >= 2;
  struct Parsed {
    std::unique_ptr<ImportContext> ctx;
    Status status;
  };
  auto parseChunk = [&](size_t i) {
    Parsed p;
    p.ctx = std::make_unique<ImportContext>();
    try {
      p.status = parseInto(*p.ctx, chunker.chunkText(i), name);
    } catch (const std::exception& e) {
      p.status = Status::error(name + ": IFC import failed: " + e.what());
    } catch (...) {
      p.status = Status::error(name + ": IFC import failed");
    }
    return p;
  };
  Parsed next = parseChunk(0);
  for (size_t i = 0; i < count; ++i) {
    Parsed current = std::move(next);
    struct Joiner {  // the parser thread is joined on every way out of this iteration
      std::thread thread;
      ~Joiner() {
        if (thread.joinable()) thread.join();
      }
    } parser;
    if (i + 1 < count && overlap) parser.thread = std::thread([&next, &parseChunk, i]() { next = parseChunk(i + 1); });
    const std::string where = " (in chunk " + std::to_string(i + 1) + " of " + std::to_string(count) + ")";
    if (!current.status.ok()) return Status::error(current.status.message() + where);
    ChunkScope scope;
    scope.first_product_id = chunker.firstProductId(i);
    scope.last_product_id = chunker.lastProductId(i);
    scope.first_chunk = i == 0;
    Result<Model> part = convertParsed(*current.ctx, name, options, &scope);
    current.ctx.reset();  // this chunk's IFC++ objects go before the next chunk is converted
    if (!part.ok()) return Status::error(part.error() + where);
    errors += scope.errors;
    warnings += scope.warnings;
    if (first_error.empty()) first_error = scope.first_error;
    mergeChunk(merged, materials, mesh_of_map, part.take(), scope);
    if (i + 1 < count && !overlap) next = parseChunk(i + 1);
  }
  if (errors > 0)
    merged.warnings.push_back(name + ": IFC++ reported " + std::to_string(errors) + " errors and " +
                              std::to_string(warnings) + " warnings over " + std::to_string(count) +
                              " chunks; first: " + first_error);
  return merged;
}

}  // namespace

bool looksLikeIfc(const std::string& first_bytes) { return hasStepHeader(first_bytes); }

Result<Model> readIfcFromMemory(const std::string& bytes, const std::string& name, const IfcReadOptions& options) {
  ConsoleSilencer silence(options.silence_library_output);
  try {
    if (options.chunk_above_bytes > 0 && bytes.size() > options.chunk_above_bytes && hasStepHeader(bytes))
      return importIfcChunked(bytes, name, options);
    return importIfc(bytes, name, options);
  } catch (const std::exception& e) {
    return Status::error(name + ": IFC import failed: " + e.what());
  } catch (...) {
    return Status::error(name + ": IFC import failed");
  }
}

Result<Model> readIfc(const std::string& path, const IfcReadOptions& options) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::error(path + ": cannot open file");
  // Straight into one string of the file's size (a stringstream would hold a second copy).
  std::string bytes;
  in.seekg(0, std::ios::end);
  std::streamoff size = in.tellg();
  in.seekg(0, std::ios::beg);
  if (size > 0) {
    bytes.resize(static_cast<size_t>(size));
    in.read(&bytes[0], size);
    if (in.gcount() != size) return Status::error(path + ": read error");
  } else {
    std::ostringstream buffer;  // not seekable (a pipe): read as a stream
    buffer << in.rdbuf();
    bytes = buffer.str();
  }
  return readIfcFromMemory(bytes, path, options);
}

Result<std::vector<IfcBakedProduct>> bakeIfcWorldGeometry(const std::string& path, const IfcReadOptions& options) {
  ConsoleSilencer silence(options.silence_library_output);
  try {
    std::ifstream in(path, std::ios::binary);
    if (!in) return Status::error(path + ": cannot open file");
    std::ostringstream buffer;
    buffer << in.rdbuf();
    ImportContext ctx;
    Result<shared_ptr<BuildingModel>> parsed = parseIfc(buffer.str(), path, ctx.log);
    if (!parsed.ok()) return parsed.status();
    ctx.ifc = parsed.take();
    ctx.units = readProjectUnits(ctx.ifc->getIfcProject());
    GeometryConverter converter(ctx.ifc);
    setUpConverter(converter, ctx, options);
    converter.convertGeometry();  // IFC++'s own path: mapped items and openings baked by IFC++
    std::vector<Material> scratch_materials;
    MaterialTable materials;
    materials.materials = &scratch_materials;
    GeometryBuilder builder(*ctx.ifc, materials);
    std::vector<IfcBakedProduct> out;
    for (auto& [entity_id, shape] : converter.getShapeInputData()) {
      if (!shape) continue;
      auto product = dynamic_pointer_cast<IfcProduct>(shape->m_ifc_object_definition.lock());
      if (!wantedProduct(product, options)) continue;
      std::vector<shared_ptr<IfcRepresentation>> bodies = bodyRepresentations(product);
      if (bodies.empty()) continue;
      Mesh mesh;
      for (const auto& data : shape->m_vec_representations) {
        if (!data) continue;
        auto rep = data->m_ifc_representation.lock();
        if (std::find(bodies.begin(), bodies.end(), rep) == bodies.end()) continue;
        builder.appendRepresentation(*data, -1, -1, mesh);
      }
      IfcBakedProduct baked;
      baked.id = text(product->m_GlobalId);
      baked.ifc_class = product->className();
      Transform world = multiply(kZUpToYUp, toTransform(shape->getTransform()));
      for (const auto& prim : mesh.primitives) {
        for (uint32_t index : prim.indices) {
          auto p = transformPoint(world, {prim.positions[3 * index], prim.positions[3 * index + 1],
                                          prim.positions[3 * index + 2]});
          for (double x : p) baked.positions.push_back(static_cast<float>(x));
        }
      }
      out.push_back(std::move(baked));
    }
    return out;
  } catch (const std::exception& e) {
    return Status::error(path + ": IFC import failed: " + e.what());
  } catch (...) {
    return Status::error(path + ": IFC import failed");
  }
}

}  // namespace mepack
