#include "formats/property_dictionary_columns.h"

#include <algorithm>
#include <array>
#include <cstring>
#include <deque>
#include <map>
#include <string_view>
#include <unordered_map>

#include "formats/byte_io.h"

namespace mepack {

using nlohmann::json;

namespace {

constexpr const char* kFieldKeys[6] = {"id", "class", "predefinedType", "objectType", "typeName", "storey"};
constexpr int kFieldCount = 6;
constexpr uint8_t kSystemsBit = 1u << 6, kPropertiesBit = 1u << 7;

// Sections, in stream order; the value column of definition d is section kFixedSections + d.
enum Section : size_t {
  kStructure = 0,  // per record: target delta, kind, and for component records the counts and group codes
  kGeneric,        // records of other shapes, version 1's value grammar
  kDefinitions,    // property definitions: count, then a flags byte each (has unit, has type)
  kDefinitionSet,  // their set names, property names, units and types, one column each
  kDefinitionName,
  kDefinitionUnit,
  kDefinitionType,
  kLayouts,        // runs of definitions
  kFieldBase,      // the six string fields of the component, one column each
  kSystems = kFieldBase + kFieldCount,
  kFixedSectionsV2,  // version 2: the value columns follow
  kText = kFixedSectionsV2,  // version 3: the bytes of every literal string, in order
  kNumbers,                  // version 3: the varints of decimals (codes 4 and 8)
  kIds,                      // version 3: the bytes of GlobalIds and UUIDs (codes 3, 5, 6, 9-12)
  kFixedSectionsV3,
};

size_t fixedSections(uint8_t version) { return version >= 3 ? kFixedSectionsV3 : kFixedSectionsV2; }

enum RecordKind : uint8_t { kGenericRecord = 0, kComponentRecord = 1 };

// String codes inside a column.
enum StringCode : uint64_t {
  kLiteral = 0,         // varint byte length, UTF-8 bytes (joins the file's literal table)
  kDictionary = 1,      // varint dictionary index
  kEarlierLiteral = 2,  // varint index into the literal table
  kGlobalId = 3,        // 16 bytes
  kDecimal = 4,         // varint scale * 2 + negative, varint magnitude
  kUuidUpper = 5,       // 16 bytes: "XXXXXXXX-XXXX-XXXX-XXXX-XXXXXXXXXXXX" in upper-case hex
  kUuidLower = 6,       // the same in lower-case hex
  // Version 2: kBackReference2 + i is the column's i-th distinct string. Version 3 adds two codes
  // before the back-references, sends GlobalIds and UUIDs as the XOR with the column's previous
  // one (Revit numbers them consecutively: 15 zero bytes), and literal bytes in the text section.
  kBackReference2 = 7,
  kSameRecord = 7,      // version 3: varint d >= 1, the d-th latest string of this component record
  kNoisyDecimal = 8,    // version 3: varint scale * 2 + negative, varint k, varint q, varint zigzag r:
                        // magnitude q * 10^(scale - k) + r (a float's text such as "478.499999999994")
  kGlobalIdV4 = 9,      // version 3: kGlobalIdV4 + t (t < 4), 15 bytes: a version-4 UUID's 122 free bits
  kBackReference3 = 13,
  kSameAsType = 13,     // version 7: the value of the same slot in the type's previous record
  kBackReference7 = 14,
};

uint64_t backReferenceBase(uint8_t version) {
  return version >= 7 ? kBackReference7 : version >= 3 ? kBackReference3 : kBackReference2;
}

// Version 7: the fields in this order (typeName first: it names the record's type, whose previous
// record then predicts the other fields and the property values; Revit and most exporters repeat
// a type's class, predefined type, object type and property sets on every instance).
constexpr int kFieldOrderV7[kFieldCount] = {4, 0, 1, 2, 3, 5};
int fieldAt(uint8_t version, int i) { return version >= 7 ? kFieldOrderV7[i] : i; }

// Version 5: a back-reference first names one of the column's kRecentStrings most recently used
// strings (0 = the latest), then the seen table: Revit writes a value in two or more components
// in a row (element and its parts, pairs of fittings), which a first-seen index codes as a
// different number each time and a recency rank as 0 (measured in docs/codecs.md).
constexpr size_t kRecentStrings = 8;

// Moves seen-table entry j to the front of a column's recency list of at most kRecentStrings.
template <typename Recent>
void touchRecent(Recent& recent, size_t& count, uint32_t j) {
  size_t at = 0;
  while (at < count && recent[at] != j) ++at;
  if (at == count) {
    if (count < kRecentStrings) ++count;
    at = count - 1;
  }
  for (; at > 0; --at) recent[at] = recent[at - 1];
  recent[0] = j;
}

// Version 4: a layout with the same definitions as an earlier one (Revit writes the rows of a set
// such as "Other" in a different order in nearly every component) is sent as that layout and the
// order: k - 1 indices into the earlier layout's not yet used definitions (its Lehmer code).
// Only layouts of at most this many rows (the decoder's removal is quadratic in k; longer
// layouts rarely repeat as a permutation).
constexpr size_t kMaxPermutedLayout = 64;

constexpr uint32_t kMaxNoisyStepDigits = 18;  // 10^18 < 2^63

// Nearly every exporter's GlobalId is a random (version 4) UUID: 4 bits of version and 2 of
// variant are fixed, so 122 bits carry it. `free122` is those bits, most significant first: the
// top 2 go into the string code, the other 120 are 15 bytes.
using U128 = unsigned __int128;
U128 bigEndian128(const uint8_t b[16]) {
  U128 v = 0;
  for (int i = 0; i < 16; ++i) v = (v << 8) | b[i];
  return v;
}
bool isVersion4(const uint8_t id[16]) { return (id[6] >> 4) == 4 && (id[8] >> 6) == 2; }
U128 freeBitsOfVersion4(const uint8_t id[16]) {
  U128 v = bigEndian128(id);
  uint64_t hi = uint64_t(v >> 64), lo = uint64_t(v);
  uint64_t hi_free = ((hi >> 16) << 12) | (hi & 0xFFF);  // 60 bits: without the version nibble
  uint64_t lo_free = lo & ((uint64_t(1) << 62) - 1);      // 62 bits: without the variant
  return (U128(hi_free) << 62) | lo_free;
}
void version4FromFreeBits(U128 free122, uint8_t id[16]) {
  uint64_t hi_free = uint64_t(free122 >> 62), lo_free = uint64_t(free122) & ((uint64_t(1) << 62) - 1);
  uint64_t hi = ((hi_free >> 12) << 16) | (uint64_t(4) << 12) | (hi_free & 0xFFF);
  uint64_t lo = (uint64_t(2) << 62) | lo_free;
  for (int i = 0; i < 8; ++i) {
    id[i] = uint8_t(hi >> (56 - 8 * i));
    id[8 + i] = uint8_t(lo >> (56 - 8 * i));
  }
}
// Shorter strings are cheaper as what they are: measured on the shared models, references to
// short repeats ("0", "270", "Center") made the Revit exports 0.5-1 % larger (bench_properties).
constexpr size_t kMinSameRecordLength = 8;

uint64_t pow10(uint32_t n) {
  uint64_t p = 1;
  for (uint32_t i = 0; i < n; ++i) p *= 10;
  return p;
}

// A decimal of scale `scale` and magnitude m as q * 10^(scale - k) + r with the fewest digits k
// after the point whose residual r is at most a thousandth of the step: the text of a float that
// is a short decimal plus rounding noise ("2309.00000000001": k = 0, q = 2309, r = 1). False when
// no such k < scale - 3 exists or it would not be shorter.
bool splitNoisyDecimal(uint32_t scale, uint64_t m, uint32_t* k_out, uint64_t* q_out, int64_t* r_out) {
  if (scale < 6) return false;
  for (uint32_t k = 0; k + 3 < scale; ++k) {
    uint32_t step_digits = scale - k;
    if (step_digits > kMaxNoisyStepDigits) continue;
    uint64_t step = pow10(step_digits);
    uint64_t q = (m + step / 2) / step;
    int64_t r = int64_t(m) - int64_t(q * step);
    uint64_t abs_r = r < 0 ? uint64_t(-r) : uint64_t(r);
    if (abs_r * 1000 <= step) {
      *k_out = k;
      *q_out = q;
      *r_out = r;
      return true;
    }
  }
  return false;
}

// The 8-4-4-4-12 hex form of a UUID in one case (ArchiCAD and Revit write them as property
// values); 36 characters as 16 bytes.
bool packUuid(const std::string& s, bool upper, uint8_t out[16]) {
  if (s.size() != 36) return false;
  size_t n = 0;
  int high = -1;
  for (size_t i = 0; i < 36; ++i) {
    char c = s[i];
    if (i == 8 || i == 13 || i == 18 || i == 23) {
      if (c != '-') return false;
      continue;
    }
    int v = c >= '0' && c <= '9' ? c - '0'
            : upper && c >= 'A' && c <= 'F' ? c - 'A' + 10
            : !upper && c >= 'a' && c <= 'f' ? c - 'a' + 10
                                               : -1;
    if (v < 0) return false;
    if (high < 0) {
      high = v;
    } else {
      out[n++] = uint8_t(high * 16 + v);
      high = -1;
    }
  }
  return true;
}

std::string unpackUuid(const uint8_t bytes[16], bool upper) {
  const char* digits = upper ? "0123456789ABCDEF" : "0123456789abcdef";
  std::string s;
  s.reserve(36);
  for (int i = 0; i < 16; ++i) {
    if (i == 4 || i == 6 || i == 8 || i == 10) s += '-';
    s += digits[bytes[i] >> 4];
    s += digits[bytes[i] & 15];
  }
  return s;
}

// Generic values: version 1's tags, with tag 10 a string in the string code above.
enum Tag : uint64_t {
  kNull = 0, kFalse = 1, kTrue = 2, kInt = 3, kUnsigned = 4, kDouble = 5, kArray = 6, kObject = 7,
  kTable = 8, kAbsent = 9, kString = 10,
};

constexpr int kMaxDepth = 64;
constexpr uint32_t kMaxDecimalScale = 64;
constexpr uint64_t kMaxDecimalMagnitude = (uint64_t(1) << 53) - 1;  // exact in a JavaScript number
constexpr size_t kMaxDecodedStringBytes = size_t(256) << 20;
// Rows a stream may expand to: a repeated group costs two bytes and restores all its rows, so the
// bound is per stream byte (plus a floor for tiny streams); real models stay below 3 rows a byte.
constexpr size_t kMaxRowsPerByte = 32, kMinRowBudget = size_t(1) << 16;

constexpr char kGlobalIdAlphabet[] = "0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz_$";

int globalIdDigit(char c) {
  static const auto table = [] {
    std::array<int8_t, 256> t{};
    t.fill(-1);
    for (int i = 0; i < 64; ++i) t[uint8_t(kGlobalIdAlphabet[i])] = int8_t(i);
    return t;
  }();
  return table[uint8_t(c)];
}

bool isTable(const json& v) {
  if (!v.is_array() || v.size() < 2) return false;
  for (const auto& e : v) {
    if (!e.is_object() || e.empty()) return false;
  }
  return true;
}

int fieldIndex(const std::string& key) {
  for (int f = 0; f < kFieldCount; ++f) {
    if (key == kFieldKeys[f]) return f;
  }
  return -1;
}

bool isPropertyRow(const json& row) {
  if (!row.is_object() || !row.contains("set") || !row.contains("name") || !row.contains("value")) return false;
  for (auto it = row.begin(); it != row.end(); ++it) {
    const std::string& k = it.key();
    if (!it->is_string()) return false;
    if (k != "set" && k != "name" && k != "value" && k != "unit" && k != "type") return false;
  }
  return true;
}

// mepack's component layout (formats/gltf_metadata.h, componentExtras): {"mepack": {...}} with
// string fields, a string array "systems" and a "properties" list of string rows.
bool isComponentRecord(const json& v) {
  if (!v.is_object() || v.size() != 1) return false;
  auto m = v.find("mepack");
  if (m == v.end() || !m->is_object()) return false;
  for (auto it = m->begin(); it != m->end(); ++it) {
    const std::string& k = it.key();
    if (k == "systems") {
      if (!it->is_array()) return false;
      for (const json& s : *it) {
        if (!s.is_string()) return false;
      }
    } else if (k == "properties") {
      if (!it->is_array()) return false;
      for (const json& row : *it) {
        if (!isPropertyRow(row)) return false;
      }
    } else if (fieldIndex(k) < 0 || !it->is_string()) {
      return false;
    }
  }
  return true;
}

// A property definition: everything of a row but its value.
struct Definition {
  std::string set, name, unit, type;
  bool has_unit = false, has_type = false;
};

std::string definitionKey(const json& row) {
  std::string key;
  for (const char* k : {"set", "name", "unit", "type"}) {
    auto it = row.find(k);
    if (it == row.end()) {
      key += '\x01';
      continue;
    }
    const std::string& s = it->get_ref<const std::string&>();
    key += '\x02';
    key += std::to_string(s.size());
    key += ':';
    key += s;
  }
  return key;
}

// ---- encoder ----

struct EncodeColumn {
  ByteWriter w;
  std::unordered_map<std::string, uint32_t> seen;
  std::array<uint32_t, kRecentStrings> recent{};  // version 5: seen indices, latest first
  size_t recent_count = 0;
  uint32_t last_entry = 0;  // version 6: successor of the column's previous dictionary entry
  uint8_t last_id[16] = {};    // version 3: the column's previous GlobalId
  uint8_t last_uuid[16] = {};  // and UUID
};

size_t varintSize(uint64_t v) {
  size_t n = 1;
  while (v >= 0x80) {
    v >>= 7;
    ++n;
  }
  return n;
}

uint64_t zigzag(int64_t v) { return v >= 0 ? uint64_t(v) * 2 : (~uint64_t(v)) * 2 + 1; }

struct Encoder {
  const PropertyDictionary& dictionary;
  uint8_t version = kPropertyStreamVersion;
  std::unordered_map<std::string, uint32_t> literals;
  // Version 3: literal bytes, decimal varints and id bytes go to their own sections (kText,
  // kNumbers, kIds), so the code bytes of a column stay among their kind for deflate's Huffman
  // codes (measured 2-4 % smaller streams than inline, bench_properties).
  ByteWriter* text = nullptr;
  ByteWriter* numbers = nullptr;
  ByteWriter* ids = nullptr;
  // Version 3: the strings of the current component record (fields, systems, values) -> the
  // position of their latest occurrence, and how many there were.
  std::unordered_map<std::string, uint32_t> record_strings;
  uint32_t record_string_count = 0;

  void beginRecord() {
    record_strings.clear();
    record_string_count = 0;
  }

  void noteRecordString(const std::string& s) {
    if (version < 3) return;
    record_strings[s] = record_string_count++;
  }

  void packed(EncodeColumn& c, uint64_t code, const uint8_t id[16], uint8_t last[16]) {
    uint8_t x[16];
    int leading_zeros = 0;
    for (int i = 0; i < 16; ++i) {
      x[i] = uint8_t(id[i] ^ last[i]);
      if (x[i] == 0 && leading_zeros == i) ++leading_zeros;
    }
    // Version 3: a GlobalId close to the column's previous one (Revit) as the XOR, else a random
    // version-4 one in 122 bits.
    if (version >= 3 && code == kGlobalId && leading_zeros < 8 && isVersion4(id)) {
      U128 bits = freeBitsOfVersion4(id);
      c.w.varint(kGlobalIdV4 + uint64_t(bits >> 120));
      for (int i = 14; i >= 0; --i) (ids ? *ids : c.w).u8(uint8_t(bits >> (8 * i)));
    } else {
      c.w.varint(code);
      (ids ? *ids : c.w).raw(x, 16);
    }
    if (version >= 3) std::memcpy(last, id, 16);
  }

  // `in_record`: a string of the component record being coded (kSameRecord may name it).
  // `predicted` (version 7): the same slot's value in the previous record of this record's type.
  void string(EncodeColumn& c, const std::string& s, bool in_record = false, const std::string* predicted = nullptr) {
    auto it = c.seen.find(s);
    // Version 7: the type's previous value, unless the column's latest string is the same (rank
    // 0 then: measured a few bytes smaller, as runs of one type keep the recency codes constant).
    if (version >= 7 && predicted && *predicted == s && it != c.seen.end() && !(c.recent_count && c.recent[0] == it->second)) {
      c.w.varint(kSameAsType);  // neither joins the seen table nor moves the recency list
      finishRecordString(s, in_record);
      return;
    }
    if (it != c.seen.end()) {
      const uint32_t j = it->second;
      if (version >= 5) {
        size_t rank = 0;
        while (rank < c.recent_count && c.recent[rank] != j) ++rank;
        c.w.varint(backReferenceBase(version) + (rank < c.recent_count ? rank : kRecentStrings + j));
        touchRecent(c.recent, c.recent_count, j);
      } else {
        c.w.varint(backReferenceBase(version) + j);
      }
      finishRecordString(s, in_record);
      return;
    }
    if (in_record && version >= 3 && s.size() >= kMinSameRecordLength) {
      auto r = record_strings.find(s);
      if (r != record_strings.end()) {
        c.w.varint(kSameRecord);
        c.w.varint(record_string_count - r->second);
        join(c, s);
        finishRecordString(s, in_record);
        return;
      }
    }
    uint32_t scale = 0;
    bool negative = false;
    uint64_t magnitude = 0;
    uint8_t id[16];
    uint32_t k = 0;
    uint64_t q = 0;
    int64_t residual = 0;
    if (parseDecimal(s, &scale, &negative, &magnitude)) {
      uint64_t head = uint64_t(scale) * 2 + (negative ? 1 : 0);
      if (version >= 3 && splitNoisyDecimal(scale, magnitude, &k, &q, &residual) &&
          varintSize(k) + varintSize(q) + varintSize(zigzag(residual)) < varintSize(magnitude)) {
        c.w.varint(kNoisyDecimal);
        ByteWriter& n = numbers ? *numbers : c.w;
        (version >= 5 ? c.w : n).varint(head);
        (version >= 5 ? c.w : n).varint(k);
        n.varint(q);
        n.varint(zigzag(residual));
      } else {
        c.w.varint(kDecimal);
        ByteWriter& n = numbers ? *numbers : c.w;
        (version >= 5 ? c.w : n).varint(head);
        n.varint(magnitude);
      }
    } else if (packGlobalId(s, id)) {
      packed(c, kGlobalId, id, c.last_id);
    } else if (packUuid(s, true, id) || packUuid(s, false, id)) {
      packed(c, packUuid(s, true, id) ? kUuidUpper : kUuidLower, id, c.last_uuid);
    } else if (auto d = dictionary.index.find(s); d != dictionary.index.end()) {
      c.w.varint(kDictionary);
      if (version >= 6) {
        // Version 6: the distance from the successor of the column's previous dictionary entry
        // (the names of a property set are neighbours in the dictionary).
        c.w.varint(zigzag(int64_t(d->second) - int64_t(c.last_entry)));
        c.last_entry = d->second + 1;
      } else {
        c.w.varint(d->second);
      }
    } else if (auto l = literals.find(s); l != literals.end()) {
      c.w.varint(kEarlierLiteral);
      c.w.varint(l->second);
    } else {
      c.w.varint(kLiteral);
      c.w.varint(s.size());
      (text ? *text : c.w).raw(s.data(), s.size());
      literals.emplace(s, uint32_t(literals.size()));
    }
    join(c, s);
    finishRecordString(s, in_record);
  }

  // A new string joins the column's seen table (and, version 5, becomes its latest).
  void join(EncodeColumn& c, const std::string& s) {
    const uint32_t j = uint32_t(c.seen.size());
    c.seen.emplace(s, j);
    if (version >= 5) touchRecent(c.recent, c.recent_count, j);
  }

  void finishRecordString(const std::string& s, bool in_record) {
    if (in_record) noteRecordString(s);
  }

  void generic(EncodeColumn& c, const json& v) {
    ByteWriter& w = c.w;
    switch (v.type()) {
      case json::value_t::null: w.varint(kNull); break;
      case json::value_t::boolean: w.varint(v.get<bool>() ? kTrue : kFalse); break;
      case json::value_t::number_integer: {
        int64_t i = v.get<int64_t>();
        w.varint(kInt);
        w.varint(i >= 0 ? uint64_t(i) * 2 : (~uint64_t(i)) * 2 + 1);
        break;
      }
      case json::value_t::number_unsigned: w.varint(kUnsigned); w.varint(v.get<uint64_t>()); break;
      case json::value_t::number_float: w.varint(kDouble); w.f64(v.get<double>()); break;
      case json::value_t::string: w.varint(kString); string(c, v.get_ref<const std::string&>()); break;
      case json::value_t::array:
        if (isTable(v)) {
          std::vector<std::string> keys;
          std::unordered_map<std::string, size_t> seen_keys;
          for (const auto& row : v)
            for (auto it = row.begin(); it != row.end(); ++it)
              if (seen_keys.emplace(it.key(), keys.size()).second) keys.push_back(it.key());
          w.varint(kTable);
          w.varint(v.size());
          w.varint(keys.size());
          for (const std::string& k : keys) string(c, k);
          for (const std::string& k : keys) {
            for (const auto& row : v) {
              auto it = row.find(k);
              if (it == row.end()) w.varint(kAbsent);
              else generic(c, *it);
            }
          }
          break;
        }
        w.varint(kArray);
        w.varint(v.size());
        for (const auto& e : v) generic(c, e);
        break;
      case json::value_t::object:
        w.varint(kObject);
        w.varint(v.size());
        for (auto it = v.begin(); it != v.end(); ++it) {
          string(c, it.key());
          generic(c, it.value());
        }
        break;
      default: w.varint(kNull); break;  // binary/discarded values do not occur in glTF JSON
    }
  }
};

// Version 7: what a component record leaves for the next record of its type (the same typeName,
// or both without one): its fields, systems, resolved groups and per definition its values in
// row order (Revit repeats some sets twice in a record: the k-th row of a definition is
// predicted by the k-th row of that definition in the type's previous record).
template <typename Text>
struct TypeRecord {
  std::array<bool, kFieldCount> has{};
  std::array<Text, kFieldCount> fields{};
  std::vector<Text> systems;
  std::vector<std::pair<uint32_t, uint32_t>> groups;  // (layout, group number within the layout)
  std::unordered_map<uint32_t, std::vector<Text>> values;
};

// The key under which a record's type is kept: its typeName, or one key for records without one.
std::string typeKey(bool has_type_name, std::string_view type_name) {
  return has_type_name ? "T" + std::string(type_name) : std::string("N");
}

// Rows split into runs of the same set: a property set of a component. Runs are what repeats
// with identical values across components of the same type. With kWholeList one run of all rows.
template <typename F>
void forEachRun(const json& rows, PropertyGrouping grouping, F&& f) {
  if (grouping == PropertyGrouping::kWholeList) {
    if (!rows.empty()) f(size_t(0), rows.size());
    return;
  }
  size_t begin = 0;
  while (begin < rows.size()) {
    size_t end = begin + 1;
    const json& set = rows[begin]["set"];
    while (end < rows.size() && rows[end]["set"] == set) ++end;
    f(begin, end);
    begin = end;
  }
}

// ---- decoder ----

struct DecodeColumn {
  ByteReader r{nullptr, 0};
  std::vector<std::string_view> seen;
  std::array<uint32_t, kRecentStrings> recent{};  // version 5, as in EncodeColumn
  size_t recent_count = 0;
  uint64_t last_entry = 0;  // version 6, as in EncodeColumn
  uint8_t last_id[16] = {};    // version 3: XOR bases, as in EncodeColumn
  uint8_t last_uuid[16] = {};
};

struct Group {
  uint32_t layout = 0;
  std::vector<std::string_view> values;
};

struct Decoder {
  const PropertyDictionary& dictionary;
  uint8_t version = kPropertyStreamVersion;
  std::vector<DecodeColumn> columns;
  std::vector<std::string_view> record_strings;  // version 3: the current component record's strings
  std::vector<std::string_view> literals;
  std::deque<std::string> made;  // GlobalId and decimal texts (stable addresses)
  std::vector<json> templates;   // per definition: the row without its value
  std::vector<std::vector<uint32_t>> layouts;
  std::vector<std::vector<Group>> groups;  // per layout, in first-seen order
  size_t decoded_bytes = 0;
  size_t rows_left = 0;
  std::string error;
  std::unordered_map<std::string, TypeRecord<std::string_view>> types;  // version 7, as in the encoder

  bool fail(const std::string& message) {
    if (error.empty()) error = message;
    return false;
  }

  bool count(size_t bytes) {
    decoded_bytes += bytes;
    return decoded_bytes <= kMaxDecodedStringBytes || fail("decoded text exceeds 256 MiB");
  }

  // `predicted` (version 7): the slot's value in the type's previous record, or null.
  bool string(DecodeColumn& c, std::string_view& out, bool in_record = false, const std::string_view* predicted = nullptr) {
    if (!stringCode(c, out, in_record, predicted)) return false;
    if (in_record && version >= 3) record_strings.push_back(out);
    return true;
  }

  bool stringCode(DecodeColumn& c, std::string_view& out, bool in_record, const std::string_view* predicted) {
    ByteReader& r = c.r;
    uint64_t code = r.varint();
    if (r.failed()) return fail("truncated string");
    if (version >= 7 && code == kSameAsType) {
      if (!predicted) return fail("same-as-type reference without a value of the type's previous record");
      out = *predicted;
      return count(out.size());
    }
    if (version >= 3 && code == kSameRecord) {
      uint64_t d = r.varint();
      if (r.failed() || !in_record || d == 0 || d > record_strings.size()) {
        return fail("same-record reference past the record");
      }
      out = record_strings[record_strings.size() - size_t(d)];
      join(c, out);
      return count(out.size());
    }
    ByteReader& numbers = version >= 3 ? columns[kNumbers].r : r;
    ByteReader& ids = version >= 3 ? columns[kIds].r : r;
    if (version >= 3 && code >= kGlobalIdV4 && code < kGlobalIdV4 + 4) {
      const uint8_t* b = ids.take(15);
      if (!b) return fail("truncated GlobalId");
      U128 bits = U128(code - kGlobalIdV4);
      for (int i = 0; i < 15; ++i) bits = (bits << 8) | b[i];
      version4FromFreeBits(bits, c.last_id);
      made.push_back(unpackGlobalId(c.last_id));
      out = made.back();
      join(c, out);
      return count(out.size());
    }
    if (version >= 3 && code == kNoisyDecimal) {
      // Version 5: the scale and step digits in the column (they repeat per property), the
      // digits in the numbers section.
      ByteReader& heads = version >= 5 ? r : numbers;
      uint64_t head = heads.varint(), k = heads.varint();
      uint64_t q = numbers.varint(), z = numbers.varint();
      if (heads.failed()) return fail("truncated decimal");
      if (numbers.failed()) return fail("truncated decimal");
      uint64_t scale = head / 2;
      if (scale > kMaxDecimalScale || k >= scale || scale - k > kMaxNoisyStepDigits || q > kMaxDecimalMagnitude) {
        return fail("bad decimal");
      }
      // magnitude = q * 10^(scale - k) + r, which must stay in [0, 2^53) (1 for a negative).
      U128 base = (U128)q * pow10(uint32_t(scale - k));
      uint64_t abs_r = z >> 1;
      bool negative_r = z & 1;  // zigzag: odd is negative, -(abs_r + 1)
      U128 m = base;
      if (negative_r) {
        U128 sub = (U128)abs_r + 1;
        if (sub > m) return fail("bad decimal");
        m -= sub;
      } else {
        m += abs_r;
      }
      if (m > kMaxDecimalMagnitude || (head % 2 && m == 0)) return fail("bad decimal");
      made.push_back(formatDecimal(uint32_t(scale), head % 2 != 0, uint64_t(m)));
      out = made.back();
      join(c, out);
      return count(out.size());
    }
    switch (code) {
      case kLiteral: {
        uint64_t length = r.varint();
        ByteReader& t = version >= 3 ? columns[kText].r : r;
        const uint8_t* bytes = r.failed() || length > t.remaining() ? nullptr : t.take(size_t(length));
        if (!bytes) return fail("string literal past the end");
        out = std::string_view(reinterpret_cast<const char*>(bytes), size_t(length));
        literals.push_back(out);
        break;
      }
      case kDictionary: {
        uint64_t i = r.varint();
        if (!r.failed() && version >= 6) {
          // zigzag distance from last_entry; both directions checked before adding.
          const uint64_t d = i / 2 + (i % 2);
          if (i % 2 ? d > c.last_entry : d >= dictionary.entries.size() - std::min<uint64_t>(c.last_entry, dictionary.entries.size())) {
            return fail("dictionary id past the dictionary");
          }
          i = i % 2 ? c.last_entry - d : c.last_entry + d;
          c.last_entry = i + 1;
        }
        if (r.failed() || i >= dictionary.entries.size()) return fail("dictionary id past the dictionary");
        out = dictionary.entries[size_t(i)];
        break;
      }
      case kEarlierLiteral: {
        uint64_t i = r.varint();
        if (r.failed() || i >= literals.size()) return fail("literal reference past the literal table");
        out = literals[size_t(i)];
        break;
      }
      case kGlobalId:
      case kUuidUpper:
      case kUuidLower: {
        const uint8_t* x = ids.take(16);
        if (!x) return fail("truncated GlobalId or UUID");
        uint8_t* last = code == kGlobalId ? c.last_id : c.last_uuid;
        uint8_t bytes[16];
        for (int i = 0; i < 16; ++i) bytes[i] = uint8_t(x[i] ^ last[i]);
        if (version >= 3) std::memcpy(last, bytes, 16);
        made.push_back(code == kGlobalId ? unpackGlobalId(bytes) : unpackUuid(bytes, code == kUuidUpper));
        out = made.back();
        break;
      }
      case kDecimal: {
        uint64_t scale = (version >= 5 ? r : numbers).varint();
        if (r.failed()) return fail("truncated decimal");
        uint64_t magnitude = numbers.varint();
        if (numbers.failed()) return fail("truncated decimal");
        if (scale / 2 > kMaxDecimalScale || magnitude > kMaxDecimalMagnitude || (scale % 2 && magnitude == 0)) {
          return fail("bad decimal");
        }
        made.push_back(formatDecimal(uint32_t(scale / 2), scale % 2 != 0, magnitude));
        out = made.back();
        break;
      }
      default: {
        uint64_t i = code - backReferenceBase(version);
        if (version >= 5) {
          // Ranks 0..kRecentStrings-1 name the recency list, then the seen table.
          if (i < kRecentStrings) {
            if (i >= c.recent_count) return fail("back-reference past the column");
            i = c.recent[size_t(i)];
          } else {
            i -= kRecentStrings;
          }
        }
        if (i >= c.seen.size()) return fail("back-reference past the column");
        out = c.seen[size_t(i)];
        if (version >= 5) touchRecent(c.recent, c.recent_count, uint32_t(i));
        return count(out.size());
      }
    }
    join(c, out);
    return count(out.size());
  }

  // A new string joins the column's seen table (and, version 5, becomes its latest).
  void join(DecodeColumn& c, std::string_view s) {
    c.seen.push_back(s);
    if (version >= 5) touchRecent(c.recent, c.recent_count, uint32_t(c.seen.size() - 1));
  }

  bool stringValue(DecodeColumn& c, json& out) {
    std::string_view s;
    if (!string(c, s)) return false;
    out = std::string(s);
    return true;
  }

  // `absent` non-null: a table cell, where kAbsent is allowed.
  bool generic(json& out, int depth, bool* absent = nullptr) {
    if (depth > kMaxDepth) return fail("values nested deeper than 64 levels");
    DecodeColumn& c = columns[kGeneric];
    ByteReader& r = c.r;
    uint64_t tag = r.varint();
    if (r.failed()) return fail("truncated value");
    switch (tag) {
      case kAbsent:
        if (!absent) return fail("absent marker outside a table");
        *absent = true;
        return true;
      case kNull: out = nullptr; return count(1);
      case kFalse: out = false; return count(1);
      case kTrue: out = true; return count(1);
      case kInt: {
        uint64_t z = r.varint();
        out = int64_t((z & 1) ? ~(z >> 1) : (z >> 1));
        return (!r.failed() || fail("truncated integer")) && count(1);
      }
      case kUnsigned: out = r.varint(); return (!r.failed() || fail("truncated integer")) && count(1);
      case kDouble: out = r.f64(); return (!r.failed() || fail("truncated number")) && count(1);
      case kString: return stringValue(c, out);
      case kArray: {
        uint64_t n = r.varint();
        if (r.failed() || n > r.remaining()) return fail("array count past the end");
        out = json::array();
        json::array_t& a = out.get_ref<json::array_t&>();
        a.reserve(size_t(n));
        for (uint64_t i = 0; i < n; ++i) {
          a.emplace_back();
          if (!generic(a.back(), depth + 1)) return false;
        }
        return true;
      }
      case kTable: {
        uint64_t rows = r.varint(), key_count = r.varint();
        if (r.failed() || rows > r.remaining() || key_count > r.remaining() ||
            (key_count && rows > r.remaining() / key_count)) {
          return fail("table size past the end");
        }
        std::vector<std::string> keys(static_cast<size_t>(key_count));
        for (std::string& k : keys) {
          std::string_view s;
          if (!string(c, s)) return false;
          k = std::string(s);
        }
        out = json::array();
        json::array_t& a = out.get_ref<json::array_t&>();
        a.assign(size_t(rows), json::object());
        for (const std::string& k : keys) {
          for (uint64_t i = 0; i < rows; ++i) {
            json e;
            bool is_absent = false;
            if (!generic(e, depth + 1, &is_absent)) return false;
            if (!is_absent) a[size_t(i)][k] = std::move(e);
          }
        }
        return true;
      }
      case kObject: {
        uint64_t n = r.varint();
        if (r.failed() || n > r.remaining() / 2) return fail("object count past the end");
        out = json::object();
        for (uint64_t i = 0; i < n; ++i) {
          std::string_view key;
          if (!string(c, key)) return false;
          json& slot = out[std::string(key)];
          if (!generic(slot, depth + 1)) return false;
        }
        return true;
      }
      default: return fail("unknown value tag " + std::to_string(tag));
    }
  }

  bool definitions() {
    DecodeColumn& c = columns[kDefinitions];
    uint64_t n = c.r.varint();
    if (c.r.failed() || n != columns.size() - fixedSections(version)) {
      return fail("definition count does not match the value columns");
    }
    templates.reserve(size_t(n));
    for (uint64_t d = 0; d < n; ++d) {
      uint8_t flags = c.r.u8();
      if (c.r.failed() || flags > 3) return fail("bad definition flags");
      json row = json::object();
      if (!stringValue(columns[kDefinitionSet], row["set"]) || !stringValue(columns[kDefinitionName], row["name"])) {
        return false;
      }
      if ((flags & 1) && !stringValue(columns[kDefinitionUnit], row["unit"])) return false;
      if ((flags & 2) && !stringValue(columns[kDefinitionType], row["type"])) return false;
      templates.push_back(std::move(row));
    }
    return true;
  }

  bool readLayouts() {
    ByteReader& r = columns[kLayouts].r;
    uint64_t n = r.varint();
    if (r.failed() || n > r.remaining()) return fail("layout count past the end");
    layouts.resize(size_t(n));
    groups.resize(size_t(n));
    for (size_t l = 0; l < layouts.size(); ++l) {
      std::vector<uint32_t>& layout = layouts[l];
      uint64_t k = r.varint();
      if (version >= 4) {
        // Header h: 2k (a layout of k definitions as below) or 2 dist + 1 (a permutation of the
        // layout dist places back).
        if (r.failed()) return fail("layout size past the end");
        if (k % 2) {
          const uint64_t dist = k / 2;
          if (dist == 0 || dist > l) return fail("layout permutes a layout past the table");
          const std::vector<uint32_t>& ref = layouts[l - size_t(dist)];
          if (ref.size() > kMaxPermutedLayout) return fail("layout permutes a layout longer than 64");
          std::vector<uint32_t> left = ref;
          layout.clear();
          while (left.size() > 1) {
            uint64_t i = r.varint();
            if (r.failed() || i >= left.size()) return fail("layout permutation index past the end");
            layout.push_back(left[size_t(i)]);
            left.erase(left.begin() + long(i));
          }
          layout.push_back(left[0]);
          continue;
        }
        k /= 2;
      }
      if (r.failed() || k == 0 || k > r.remaining()) return fail("layout size past the end");
      layout.resize(size_t(k));
      // Definitions as zigzag deltas from the successor of the previous one (new layouts mostly
      // introduce new definitions in order: deltas of 0).
      uint64_t next = 0;
      for (uint32_t& d : layout) {
        uint64_t z = r.varint();
        if (r.failed() || z / 2 > templates.size()) return fail("layout names a definition past the table");
        uint64_t i = z % 2 ? next - 1 - z / 2 : next + z / 2;  // wraps below 0 to a huge value
        if (i >= templates.size()) return fail("layout names a definition past the table");
        d = uint32_t(i);
        next = i + 1;
      }
    }
    return true;
  }

  bool appendRows(const std::vector<uint32_t>& layout, const std::vector<std::string_view>& values, json::array_t& out) {
    if (layout.size() > rows_left) return fail("rows exceed the stream's bound");
    rows_left -= layout.size();
    for (size_t i = 0; i < layout.size(); ++i) {
      out.push_back(templates[layout[i]]);
      json::object_t& row = out.back().get_ref<json::object_t&>();
      row.emplace_hint(row.end(), "value", std::string(values[i]));  // "value" sorts after every other key
    }
    return true;
  }

  bool component(json& out) {
    ByteReader& s = columns[kStructure].r;
    uint8_t mask = s.u8();
    if (s.failed()) return fail("truncated record");
    json m = json::object();
    record_strings.clear();
    const bool by_type = version >= 7;
    TypeRecord<std::string_view> current;
    const TypeRecord<std::string_view>* ref = nullptr;  // version 7: the type's previous record
    if (by_type && !(mask & (1u << 4))) {
      auto t = types.find(typeKey(false, {}));
      if (t != types.end()) ref = &t->second;
    }
    for (int i = 0; i < kFieldCount; ++i) {
      const int f = fieldAt(version, i);
      if (!(mask & (1u << f))) continue;
      std::string_view v;
      const std::string_view* predicted = ref && i > 0 && ref->has[size_t(f)] ? &ref->fields[size_t(f)] : nullptr;
      if (!string(columns[kFieldBase + size_t(f)], v, true, predicted)) return false;
      m[kFieldKeys[f]] = std::string(v);
      current.has[size_t(f)] = true;
      current.fields[size_t(f)] = v;
      if (by_type && i == 0) {
        // typeName (first in version 7) names the type; records without one share a type.
        auto t = types.find(typeKey(true, v));
        if (t != types.end()) ref = &t->second;
      }
    }
    if (mask & kSystemsBit) {
      uint64_t n = s.varint();
      DecodeColumn& c = columns[kSystems];
      if (s.failed() || n > c.r.remaining()) return fail("systems count past the end");
      json& systems = m["systems"];
      systems = json::array();
      json::array_t& a = systems.get_ref<json::array_t&>();
      a.reserve(size_t(n));
      for (uint64_t i = 0; i < n; ++i) {
        std::string_view v;
        const size_t k = current.systems.size();
        if (!string(c, v, true, ref && k < ref->systems.size() ? &ref->systems[k] : nullptr)) return false;
        a.emplace_back(std::string(v));
        current.systems.push_back(v);
      }
    }
    if (mask & kPropertiesBit) {
      uint64_t group_count = s.varint();
      if (s.failed()) return fail("group count past the end");
      // Version 7: 0 is "the groups of the type's previous record", n + 1 is n groups.
      const bool as_type = by_type && group_count == 0;
      if (as_type && !ref) return fail("groups of a type without a previous record");
      if (by_type && !as_type) --group_count;
      if (!as_type && group_count > s.remaining() / 2) return fail("group count past the end");
      // The group codes first (they are all in the structure section), so the row list is
      // allocated once: growing it row by row was a visible share of the decode time.
      std::vector<std::pair<uint32_t, uint64_t>> codes;
      size_t row_count = 0;
      if (as_type) {
        for (const auto& [l, g] : ref->groups) codes.emplace_back(l, uint64_t(g) + 1);
        for (const auto& [l, g] : codes) row_count += layouts[l].size();
        if (row_count > rows_left) return fail("rows exceed the stream's bound");
      } else {
        codes.resize(static_cast<size_t>(group_count));
        for (auto& [l, repeat] : codes) {
          uint64_t layout = s.varint();
          repeat = s.varint();
          if (s.failed() || layout >= layouts.size()) return fail("group names a layout past the table");
          l = uint32_t(layout);
          row_count += layouts[l].size();
          if (row_count > rows_left) return fail("rows exceed the stream's bound");
        }
      }
      json& properties = m["properties"];
      properties = json::array();
      json::array_t& rows = properties.get_ref<json::array_t&>();
      rows.reserve(row_count);
      std::unordered_map<uint32_t, uint32_t> occurrence;  // version 7: definition -> its rows so far
      auto noteRow = [&](uint32_t d, std::string_view v) -> const std::string_view* {
        if (!by_type) return nullptr;
        const uint32_t o = occurrence[d]++;
        current.values[d].push_back(v);
        if (!ref) return nullptr;
        auto p = ref->values.find(d);
        return p != ref->values.end() && o < p->second.size() ? &p->second[o] : nullptr;
      };
      for (const auto& [l, repeat] : codes) {
        const std::vector<uint32_t>& layout = layouts[l];
        std::vector<Group>& known = groups[l];
        if (repeat > 0) {
          if (repeat - 1 >= known.size()) return fail("group repeat past the groups of its layout");
          const Group& group = known[size_t(repeat - 1)];
          size_t bytes = 0;
          for (std::string_view v : group.values) bytes += v.size();
          if (!count(bytes) || !appendRows(layout, group.values, rows)) return false;
          if (version >= 3) record_strings.insert(record_strings.end(), group.values.begin(), group.values.end());
          if (by_type) {
            current.groups.emplace_back(l, uint32_t(repeat - 1));
            for (size_t i = 0; i < layout.size(); ++i) noteRow(layout[i], group.values[i]);
          }
          continue;
        }
        Group group;
        group.layout = l;
        group.values.resize(layout.size());
        if (by_type) current.groups.emplace_back(l, uint32_t(known.size()));
        for (size_t i = 0; i < layout.size(); ++i) {
          std::string_view& v = group.values[i];
          // The prediction is looked up before the value is read (noteRow records the value after).
          const std::string_view* predicted = nullptr;
          if (by_type && ref) {
            auto p = ref->values.find(layout[i]);
            const uint32_t o = occurrence.count(layout[i]) ? occurrence[layout[i]] : 0;
            if (p != ref->values.end() && o < p->second.size()) predicted = &p->second[o];
          }
          if (!string(columns[fixedSections(version) + layout[i]], v, true, predicted)) return false;
          noteRow(layout[i], v);
        }
        if (!appendRows(layout, group.values, rows)) return false;
        known.push_back(std::move(group));
      }
    }
    if (by_type) types[typeKey(current.has[4], current.fields[4])] = std::move(current);
    out = json::object();
    out["mepack"] = std::move(m);
    return true;
  }
};

}  // namespace

bool packGlobalId(const std::string& s, uint8_t out[16]) {
  if (s.size() != 22) return false;
  uint64_t hi = 0, lo = 0;  // 2 + 21 * 6 = 128 bits, most significant first
  for (size_t i = 0; i < 22; ++i) {
    int v = globalIdDigit(s[i]);
    if (v < 0 || (i == 0 && v > 3)) return false;
    int bits = i == 0 ? 2 : 6;
    hi = (hi << bits) | (lo >> (64 - bits));
    lo = (lo << bits) | uint64_t(v);
  }
  for (int i = 0; i < 8; ++i) {
    out[i] = uint8_t(hi >> (56 - 8 * i));
    out[8 + i] = uint8_t(lo >> (56 - 8 * i));
  }
  return true;
}

std::string unpackGlobalId(const uint8_t bytes[16]) {
  uint64_t hi = 0, lo = 0;
  for (int i = 0; i < 8; ++i) {
    hi = (hi << 8) | bytes[i];
    lo = (lo << 8) | bytes[8 + i];
  }
  std::string s(22, '0');
  for (int i = 21; i >= 1; --i) {
    s[size_t(i)] = kGlobalIdAlphabet[lo & 63];
    lo = (lo >> 6) | (hi << 58);
    hi >>= 6;
  }
  s[0] = kGlobalIdAlphabet[lo & 3];
  return s;
}

bool parseDecimal(const std::string& s, uint32_t* scale, bool* negative, uint64_t* magnitude) {
  size_t i = 0, n = s.size();
  bool neg = i < n && s[i] == '-';
  if (neg) ++i;
  size_t int_begin = i;
  while (i < n && s[i] >= '0' && s[i] <= '9') ++i;
  size_t int_length = i - int_begin;
  if (int_length == 0 || (int_length > 1 && s[int_begin] == '0')) return false;
  uint32_t frac = 0;
  if (i < n) {
    if (s[i] != '.') return false;
    size_t frac_begin = ++i;
    while (i < n && s[i] >= '0' && s[i] <= '9') ++i;
    if (i != n || i == frac_begin || i - frac_begin > kMaxDecimalScale) return false;
    frac = uint32_t(i - frac_begin);
  }
  uint64_t m = 0;
  for (size_t k = int_begin; k < n; ++k) {
    if (s[k] == '.') continue;
    uint64_t d = uint64_t(s[k] - '0');
    if (m > (kMaxDecimalMagnitude - d) / 10) return false;
    m = m * 10 + d;
  }
  if (neg && m == 0) return false;
  *scale = frac;
  *negative = neg;
  *magnitude = m;
  return true;
}

std::string formatDecimal(uint32_t scale, bool negative, uint64_t magnitude) {
  std::string digits = std::to_string(magnitude);
  if (scale > 0) {
    if (digits.size() < size_t(scale) + 1) digits.insert(0, size_t(scale) + 1 - digits.size(), '0');
    digits.insert(digits.size() - scale, 1, '.');
  }
  return negative ? "-" + digits : digits;
}

std::vector<uint8_t> encodePropertyColumns(const std::vector<PropertyRecord>& records,
                                           const PropertyDictionary& dictionary, PropertyGrouping grouping,
                                           uint8_t version) {
  // Pass 1: definitions and layouts in first-seen order (the decoder reads their tables before
  // the records, so their strings come first in the literal table too).
  std::vector<bool> component(records.size());
  std::unordered_map<std::string, uint32_t> definition_index;
  std::vector<const json*> definition_rows;
  std::map<std::vector<uint32_t>, uint32_t> layout_index;
  std::vector<const std::vector<uint32_t>*> layouts;
  for (size_t i = 0; i < records.size(); ++i) {
    component[i] = isComponentRecord(records[i].value);
    if (!component[i]) continue;
    const json& m = records[i].value["mepack"];
    if (!m.contains("properties")) continue;
    const json& rows = m["properties"];
    forEachRun(rows, grouping, [&](size_t begin, size_t end) {
      std::vector<uint32_t> layout;
      for (size_t k = begin; k < end; ++k) {
        auto d = definition_index.emplace(definitionKey(rows[k]), uint32_t(definition_rows.size()));
        if (d.second) definition_rows.push_back(&rows[k]);
        layout.push_back(d.first->second);
      }
      auto l = layout_index.emplace(std::move(layout), uint32_t(layouts.size()));
      if (l.second) layouts.push_back(&l.first->first);
    });
  }

  const size_t fixed = fixedSections(version);
  std::vector<EncodeColumn> columns(fixed + definition_rows.size());
  Encoder enc{dictionary, version, {}, nullptr, nullptr, nullptr, {}, 0};
  if (version >= 3) {
    enc.text = &columns[kText].w;
    enc.numbers = &columns[kNumbers].w;
    enc.ids = &columns[kIds].w;
  }
  {
    EncodeColumn& c = columns[kDefinitions];
    c.w.varint(definition_rows.size());
    for (const json* row : definition_rows) {
      bool unit = row->contains("unit"), type = row->contains("type");
      c.w.u8(uint8_t((unit ? 1 : 0) | (type ? 2 : 0)));
      enc.string(columns[kDefinitionSet], (*row)["set"].get_ref<const std::string&>());
      enc.string(columns[kDefinitionName], (*row)["name"].get_ref<const std::string&>());
      if (unit) enc.string(columns[kDefinitionUnit], (*row)["unit"].get_ref<const std::string&>());
      if (type) enc.string(columns[kDefinitionType], (*row)["type"].get_ref<const std::string&>());
    }
    ByteWriter& w = columns[kLayouts].w;
    w.varint(layouts.size());
    std::map<std::vector<uint32_t>, size_t> last_with_definitions;  // sorted definitions -> layout
    for (size_t l = 0; l < layouts.size(); ++l) {
      const std::vector<uint32_t>* layout = layouts[l];
      if (version >= 4) {
        std::vector<uint32_t> sorted = *layout;
        std::sort(sorted.begin(), sorted.end());
        auto seen = last_with_definitions.find(sorted);
        const bool permute = seen != last_with_definitions.end() && layout->size() > 1 &&
                             layout->size() <= kMaxPermutedLayout;
        const size_t ref = permute ? seen->second : 0;
        last_with_definitions[sorted] = l;
        if (permute) {
          w.varint(2 * uint64_t(l - ref) + 1);
          std::vector<uint32_t> left = *layouts[ref];
          for (size_t t = 0; t + 1 < layout->size(); ++t) {
            const size_t i = size_t(std::find(left.begin(), left.end(), (*layout)[t]) - left.begin());
            w.varint(i);
            left.erase(left.begin() + long(i));
          }
          continue;
        }
        w.varint(2 * uint64_t(layout->size()));
      } else {
        w.varint(layout->size());
      }
      int64_t next = 0;
      for (uint32_t d : *layout) {
        int64_t delta = int64_t(d) - next;
        w.varint(delta >= 0 ? uint64_t(delta) * 2 : uint64_t(-delta) * 2 - 1);
        next = int64_t(d) + 1;
      }
    }
  }

  // Pass 2: the records.
  std::vector<std::unordered_map<std::string, uint32_t>> groups(layouts.size());
  std::unordered_map<std::string, TypeRecord<std::string>> types;  // version 7
  ByteWriter& s = columns[kStructure].w;
  uint32_t previous = 0;
  for (size_t i = 0; i < records.size(); ++i) {
    s.varint(records[i].target - previous);  // targets ascend: mostly 1
    previous = records[i].target;
    if (!component[i]) {
      s.u8(kGenericRecord);
      enc.generic(columns[kGeneric], records[i].value);
      continue;
    }
    s.u8(kComponentRecord);
    const json& m = records[i].value["mepack"];
    uint8_t mask = 0;
    for (int f = 0; f < kFieldCount; ++f) {
      if (m.contains(kFieldKeys[f])) mask |= uint8_t(1u << f);
    }
    if (m.contains("systems")) mask |= kSystemsBit;
    if (m.contains("properties")) mask |= kPropertiesBit;
    s.u8(mask);
    enc.beginRecord();
    const bool by_type = version >= 7;
    TypeRecord<std::string> current;
    const TypeRecord<std::string>* ref = nullptr;  // version 7: the type's previous record
    if (by_type) {
      auto t = types.find(typeKey(mask & (1u << 4), (mask & (1u << 4)) ? m["typeName"].get_ref<const std::string&>() : ""));
      if (t != types.end()) ref = &t->second;
    }
    for (int i = 0; i < kFieldCount; ++i) {
      const int f = fieldAt(version, i);
      if (!(mask & (1u << f))) continue;
      const std::string& v = m[kFieldKeys[f]].get_ref<const std::string&>();
      enc.string(columns[kFieldBase + size_t(f)], v, true, ref && i > 0 && ref->has[size_t(f)] ? &ref->fields[size_t(f)] : nullptr);
      current.has[size_t(f)] = true;
      current.fields[size_t(f)] = v;
    }
    if (mask & kSystemsBit) {
      s.varint(m["systems"].size());
      for (const json& name : m["systems"]) {
        const std::string& v = name.get_ref<const std::string&>();
        const size_t k = current.systems.size();
        enc.string(columns[kSystems], v, true, ref && k < ref->systems.size() ? &ref->systems[k] : nullptr);
        current.systems.push_back(v);
      }
    }
    auto finish = [&]() {
      if (by_type) types[typeKey(current.has[4], current.fields[4])] = std::move(current);
    };
    if (!(mask & kPropertiesBit)) {
      finish();
      continue;
    }
    const json& rows = m["properties"];
    std::vector<std::pair<size_t, size_t>> runs;
    forEachRun(rows, grouping, [&](size_t begin, size_t end) { runs.emplace_back(begin, end); });
    // Each run's layout and value key; version 7 sends "the groups of the type's previous record"
    // as one code when every run repeats them in order.
    std::vector<uint32_t> run_layouts;
    std::vector<std::string> contents;
    for (const auto& [begin, end] : runs) {
      std::vector<uint32_t> layout;
      std::string content;
      for (size_t k = begin; k < end; ++k) {
        layout.push_back(definition_index.at(definitionKey(rows[k])));
        const std::string& v = rows[k]["value"].get_ref<const std::string&>();
        content += std::to_string(v.size());
        content += ':';
        content += v;
      }
      run_layouts.push_back(layout_index.at(layout));
      contents.push_back(std::move(content));
    }
    std::unordered_map<uint32_t, uint32_t> occurrence;  // definition -> rows of it so far in this record
    auto noteRow = [&](uint32_t d, const std::string& v) -> const std::string* {
      if (!by_type) return nullptr;
      const uint32_t o = occurrence[d]++;
      current.values[d].push_back(v);
      if (!ref) return nullptr;
      auto p = ref->values.find(d);
      return p != ref->values.end() && o < p->second.size() ? &p->second[o] : nullptr;
    };
    if (by_type && ref && ref->groups.size() == runs.size()) {
      bool same = true;
      for (size_t g = 0; g < runs.size() && same; ++g) {
        auto known = groups[run_layouts[g]].find(contents[g]);
        same = run_layouts[g] == ref->groups[g].first && known != groups[run_layouts[g]].end() &&
               known->second == ref->groups[g].second;
      }
      if (same) {
        s.varint(0);
        for (size_t g = 0; g < runs.size(); ++g) {
          for (size_t k = runs[g].first; k < runs[g].second; ++k) {
            const std::string& v = rows[k]["value"].get_ref<const std::string&>();
            enc.noteRecordString(v);
            noteRow(layouts[run_layouts[g]]->at(k - runs[g].first), v);
          }
        }
        current.groups = ref->groups;
        finish();
        continue;
      }
    }
    s.varint(runs.size() + (by_type ? 1 : 0));
    for (size_t g = 0; g < runs.size(); ++g) {
      const auto [begin, end] = runs[g];
      const uint32_t l = run_layouts[g];
      const std::vector<uint32_t>& layout = *layouts[l];
      s.varint(l);
      auto known = groups[l].find(contents[g]);
      if (known != groups[l].end()) {
        s.varint(1 + uint64_t(known->second));
        current.groups.emplace_back(l, known->second);
        for (size_t k = begin; k < end; ++k) {
          const std::string& v = rows[k]["value"].get_ref<const std::string&>();
          enc.noteRecordString(v);
          noteRow(layout[k - begin], v);
        }
        continue;
      }
      s.varint(0);
      current.groups.emplace_back(l, uint32_t(groups[l].size()));
      groups[l].emplace(contents[g], uint32_t(groups[l].size()));
      for (size_t k = begin; k < end; ++k) {
        const std::string& v = rows[k]["value"].get_ref<const std::string&>();
        const std::string* predicted = noteRow(layout[k - begin], v);
        enc.string(columns[fixed + layout[k - begin]], v, true, predicted);
      }
    }
    finish();
  }

  ByteWriter w;
  w.varint(dictionary.entries.size());
  w.varint(records.size());
  w.varint(columns.size());
  for (const EncodeColumn& c : columns) w.varint(c.w.size());
  for (EncodeColumn& c : columns) w.raw(c.w.bytes().data(), c.w.size());
  return std::move(w.bytes());
}

Result<std::vector<PropertyRecord>> decodePropertyColumns(const uint8_t* data, size_t size,
                                                          const PropertyDictionary& dictionary, uint8_t version) {
  ByteReader r(data, size);
  uint64_t entries = r.varint();
  if (r.failed()) return Status::error("property stream: truncated header");
  if (entries != dictionary.entries.size()) {
    return Status::error("property stream: made with a dictionary of " + std::to_string(entries) +
                         " entries, but '" + dictionary.id + "' has " + std::to_string(dictionary.entries.size()));
  }
  uint64_t record_count = r.varint(), section_count = r.varint();
  if (r.failed() || section_count < fixedSections(version) || section_count > r.remaining()) {
    return Status::error("property stream: bad section count");
  }
  Decoder dec{dictionary, version, {}, {}, {}, {}, {}, {}, {}, 0, 0, {}, {}};
  std::vector<uint64_t> lengths(static_cast<size_t>(section_count));
  for (uint64_t& length : lengths) {
    length = r.varint();
    if (r.failed()) return Status::error("property stream: truncated section table");
  }
  uint64_t total = 0;
  for (uint64_t length : lengths) {
    if (length > r.remaining() - total) return Status::error("property stream: section past the end");
    total += length;
  }
  if (total != r.remaining()) return Status::error("property stream: trailing bytes after the sections");
  const uint8_t* at = r.take(size_t(total));
  dec.columns.resize(size_t(section_count));
  for (size_t i = 0; i < lengths.size(); ++i) {
    dec.columns[i].r = ByteReader(at, size_t(lengths[i]));
    at += lengths[i];
  }
  if (record_count > dec.columns[kStructure].r.remaining() / 2) {
    return Status::error("property stream: record count past the end");
  }
  dec.rows_left = std::max(kMinRowBudget, size * kMaxRowsPerByte);
  if (!dec.definitions() || !dec.readLayouts()) return Status::error("property stream: " + dec.error);
  std::vector<PropertyRecord> records;
  records.reserve(size_t(record_count));
  ByteReader& s = dec.columns[kStructure].r;
  uint64_t target = 0;
  for (uint64_t i = 0; i < record_count; ++i) {
    target += s.varint();
    uint8_t kind = s.u8();
    if (s.failed() || target > 0xFFFFFFFFu) return Status::error("property stream: bad record target");
    records.emplace_back();
    PropertyRecord& record = records.back();
    record.target = uint32_t(target);
    bool ok = kind == kGenericRecord ? dec.generic(record.value, 0)
              : kind == kComponentRecord ? dec.component(record.value)
                                         : dec.fail("unknown record kind " + std::to_string(kind));
    if (!ok) return Status::error("property stream: " + dec.error);
  }
  for (size_t i = 0; i < dec.columns.size(); ++i) {
    if (dec.columns[i].r.remaining() != 0) {
      return Status::error("property stream: trailing bytes in section " + std::to_string(i));
    }
  }
  return records;
}

}  // namespace mepack
