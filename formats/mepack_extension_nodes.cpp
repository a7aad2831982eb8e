#include "formats/mepack_extension_nodes.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <string>

#include "formats/byte_io.h"
#include "formats/gltf_document.h"

namespace mepack {

using nlohmann::json;

namespace {

constexpr uint8_t kNodeStreamVersion = 2;  // written; 1 and 2 are read
constexpr uint64_t kFlagNames = 1, kFlagMeshNames = 2, kFlagMeshTable = 4;
// A mesh table row's bits: which of the optional fields follow its vertex count.
constexpr uint64_t kRowIndices = 1, kRowTexcoord = 2, kRowColor = 4, kRowStream = 8, kRowMaterial = 16;
// Every varint of the stream is below 2^53, so JavaScript numbers hold it exactly.
constexpr uint64_t kVarintLimit = uint64_t(1) << 53;
// Decimal mantissas are below 2^52 (their zigzag code below 2^53) and exponents within +-22:
// both 10^|e| and the mantissa are then exact doubles, so m * 10^e (e >= 0) and m / 10^-e (e < 0)
// are one correctly rounded operation, the double a correct decimal parser gives for the text
// "m e e" (the same in C++ and JavaScript).
constexpr int64_t kMantissaLimit = int64_t(1) << 52;
constexpr int kMaxExponent = 22;
constexpr double kPowersOfTen[kMaxExponent + 1] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                                   1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                                   1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
// Fewest bytes a node takes in the stream (mesh, basis index, three numbers of two bytes), a
// basis (nine numbers) and a string (its length): the counts are checked against the bytes left.
constexpr uint64_t kMinNodeBytes = 8, kMinBasisBytes = 18, kMinStringBytes = 1;

uint64_t zigzag(int64_t v) { return v < 0 ? (uint64_t(-(v + 1)) << 1) | 1 : uint64_t(v) << 1; }
int64_t unzigzag(uint64_t z) { return z & 1 ? -int64_t(z >> 1) - 1 : int64_t(z >> 1); }

// Version 2: a string of the table as its text and its trailing decimal number, when it has one
// that prints back the same (Revit names a component "Family:Type:ElementId" and numbers its
// elements in creation order, so the suffix is the previous string's plus a small step). The
// number has at most 15 digits, no leading zero (but "0"), and is then below 2^53.
constexpr size_t kMaxSuffixDigits = 15;
bool splitNumericSuffix(const std::string& s, size_t& text_length, uint64_t& suffix) {
  size_t i = s.size();
  while (i > 0 && s[i - 1] >= '0' && s[i - 1] <= '9') --i;
  const size_t digits = s.size() - i;
  if (digits == 0 || digits > kMaxSuffixDigits || (digits > 1 && s[i] == '0')) return false;
  suffix = 0;
  for (size_t k = i; k < s.size(); ++k) suffix = suffix * 10 + uint64_t(s[k] - '0');
  text_length = i;
  return true;
}

double decimalValue(int64_t mantissa, int exponent) {
  return exponent < 0 ? double(mantissa) / kPowersOfTen[-exponent] : double(mantissa) * kPowersOfTen[exponent];
}

bool sameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// The JSON number the table holds for x: integral values as integers (as the encoder's compact
// numbers are written), others as doubles; non-negative integers unsigned, as the JSON parser
// makes them (readers that test is_number_unsigned see the same table in both forms).
json tableNumber(double x) {
  if (x == std::floor(x) && std::fabs(x) < 9007199254740992.0) {
    return x >= 0 ? json(uint64_t(x)) : json(int64_t(x));
  }
  return json(x);
}

// Shortest decimal form m * 10^e of x whose decimalValue is x, if there is one within the limits.
bool decimalForm(double x, int64_t& mantissa, int& exponent) {
  if (!std::isfinite(x)) return false;
  char text[48];
  for (int precision = 1; precision <= 17; ++precision) {
    std::snprintf(text, sizeof text, "%.*e", precision - 1, x);
    if (std::strtod(text, nullptr) != x) continue;
    // text: [-]d[.ddd]e[+-]xx
    int64_t m = 0;
    const char* p = text;
    const bool negative = *p == '-';
    if (negative) ++p;
    for (; *p && *p != 'e'; ++p) {
      if (*p >= '0' && *p <= '9') m = m * 10 + (*p - '0');
    }
    if (*p != 'e') return false;
    int e = std::atoi(p + 1) - (precision - 1);
    if (negative) m = -m;
    while (m != 0 && m % 10 == 0) {
      m /= 10;
      ++e;
    }
    if (m == 0) e = 0;
    while (e > kMaxExponent && std::llabs(m) < kMantissaLimit / 10) {
      m *= 10;
      --e;
    }
    if (std::llabs(m) >= kMantissaLimit || e < -kMaxExponent || e > kMaxExponent) return false;
    if (!sameBits(decimalValue(m, e), x)) return false;
    mantissa = m;
    exponent = e;
    return true;
  }
  return false;
}

// A number: varint 1 + zigzag(e), varint zigzag(m) for the decimal form; varint 0 and the 8
// bytes of the double otherwise.
void writeNumber(ByteWriter& w, double x) {
  int64_t m = 0;
  int e = 0;
  if (decimalForm(x, m, e)) {
    w.varint(1 + zigzag(e));
    w.varint(zigzag(m));
  } else {
    w.varint(0);
    w.f64(x);
  }
}

// Well-formed UTF-8 (Unicode 15, table 3-7): no overlong forms, surrogates or code points above
// U+10FFFF, exactly what a fatal TextDecoder accepts.
bool validUtf8(const uint8_t* s, size_t n) {
  size_t i = 0;
  while (i < n) {
    const uint8_t c = s[i];
    if (c < 0x80) {
      ++i;
      continue;
    }
    size_t extra;
    uint8_t lo = 0x80, hi = 0xBF;
    if (c >= 0xC2 && c <= 0xDF) {
      extra = 1;
    } else if (c >= 0xE0 && c <= 0xEF) {
      extra = 2;
      if (c == 0xE0) lo = 0xA0;
      if (c == 0xED) hi = 0x9F;
    } else if (c >= 0xF0 && c <= 0xF4) {
      extra = 3;
      if (c == 0xF0) lo = 0x90;
      if (c == 0xF4) hi = 0x8F;
    } else {
      return false;
    }
    if (extra > n - i - 1) return false;
    if (s[i + 1] < lo || s[i + 1] > hi) return false;
    for (size_t k = 2; k <= extra; ++k) {
      if (s[i + k] < 0x80 || s[i + k] > 0xBF) return false;
    }
    i += extra + 1;
  }
  return true;
}

// The "meshes" column (formats/mepack_extension_meshes.h): M, then per mesh its primitive count
// and per primitive the row bits, the vertex count and the optional fields in bit order.
bool writeMeshTable(ByteWriter& w, const json& column) {
  if (!column.is_array()) return false;
  w.varint(column.size());
  for (const json& rows : column) {
    if (!rows.is_array()) return false;
    w.varint(rows.size());
    for (const json& row : rows) {
      if (!row.is_object() || !row.contains("vertices") || !isIndex(row["vertices"])) return false;
      uint64_t bits = 0;
      for (const auto& [key, bit] : {std::pair{"indices", kRowIndices}, std::pair{"stream", kRowStream}, std::pair{"material", kRowMaterial}}) {
        if (!row.contains(key)) continue;
        if (!isIndex(row[key]) || row[key].get<uint64_t>() >= kVarintLimit) return false;
        bits |= bit;
      }
      for (const auto& [key, bit] : {std::pair{"texcoord", kRowTexcoord}, std::pair{"color", kRowColor}}) {
        if (row.contains(key)) bits |= bit;  // the caller's check compares the decoded table
      }
      w.varint(bits);
      w.varint(row["vertices"].get<uint64_t>());
      for (const auto& [key, bit] : {std::pair{"indices", kRowIndices}, std::pair{"stream", kRowStream}, std::pair{"material", kRowMaterial}}) {
        if (bits & bit) w.varint(row[key].get<uint64_t>());
      }
    }
  }
  return true;
}

}  // namespace

std::vector<uint8_t> encodeNodeStream(const json& table, uint8_t version) {
  try {
    if (!table.is_object() || !table.contains("count") || !isIndex(table["count"])) return {};
    const size_t n = table["count"].get<size_t>();
    const json& mesh = table.at("mesh");
    const json& basis_index = table.at("basisIndex");
    const json& basis = table.at("basis");
    const json& translation = table.at("translation");
    const bool names = table.contains("name");
    if (!mesh.is_array() || mesh.size() != n || !basis_index.is_array() || basis_index.size() != n ||
        !basis.is_array() || !translation.is_array() || translation.size() != 3) {
      return {};
    }
    if (version != 1 && version != 2) return {};
    ByteWriter w;
    w.u8(version);
    w.varint(n);
    w.varint(basis.size());
    // The string table: each name once, in first-use order.
    std::map<std::string, size_t> string_index;
    std::vector<const std::string*> strings;
    auto nameCodes = [&](const json& column, std::vector<uint64_t>& codes) {
      if (!column.is_array()) return false;
      for (const json& s : column) {
        if (s.is_null()) {
          codes.push_back(0);
          continue;
        }
        if (!s.is_string()) return false;
        auto [it, added] = string_index.emplace(s.get<std::string>(), strings.size());
        if (added) strings.push_back(&it->first);
        codes.push_back(it->second + 1);
      }
      return true;
    };
    std::vector<uint64_t> name_codes, mesh_name_codes;
    if (names && (table["name"].size() != n || !nameCodes(table["name"], name_codes))) return {};
    const bool mesh_names = table.contains("meshName");
    if (mesh_names && !nameCodes(table["meshName"], mesh_name_codes)) return {};
    const bool mesh_table = table.contains("meshes");
    w.varint(strings.size());
    w.varint((names ? kFlagNames : 0) | (mesh_names ? kFlagMeshNames : 0) | (mesh_table ? kFlagMeshTable : 0));
    int64_t previous_suffix = 0;
    for (const std::string* s : strings) {
      size_t text_length = s->size();
      uint64_t suffix = 0;
      if (version >= 2 && splitNumericSuffix(*s, text_length, suffix)) {
        // Version 2: text length, text, 1 + zigzag(suffix - the previous string's suffix).
        w.varint(text_length);
        w.raw(s->data(), text_length);
        w.varint(1 + zigzag(int64_t(suffix) - previous_suffix));
        previous_suffix = int64_t(suffix);
        continue;
      }
      w.varint(s->size());
      w.raw(s->data(), s->size());
      if (version >= 2) w.varint(0);
    }
    // Version 2: 0 null, 1 the next string not used yet (the table is in first-use order), k + 2
    // string k; version 1: 0 null, k + 1 string k.
    uint64_t next_new = 0;
    auto writeCode = [&](uint64_t code) {
      if (version < 2 || code == 0) {
        w.varint(code);
      } else if (code - 1 == next_new) {
        w.varint(1);
        ++next_new;
      } else {
        w.varint(code + 1);
      }
    };
    for (uint64_t code : name_codes) writeCode(code);
    if (mesh_names) {
      w.varint(mesh_name_codes.size());
      for (uint64_t code : mesh_name_codes) writeCode(code);
    }
    if (mesh_table && !writeMeshTable(w, table["meshes"])) return {};
    for (const json& m : mesh) {
      if (!m.is_number_integer() || m.get<int64_t>() < -1 || m.get<int64_t>() >= int64_t(kVarintLimit) - 1) return {};
      w.varint(uint64_t(m.get<int64_t>() + 1));
    }
    for (const json& b : basis_index) {
      if (!isIndex(b) || b.get<uint64_t>() >= kVarintLimit) return {};
      w.varint(b.get<uint64_t>());
    }
    for (const json& b : basis) {
      if (!b.is_array() || b.size() != 9) return {};
      for (const json& x : b) {
        if (!x.is_number()) return {};
        writeNumber(w, x.get<double>());
      }
    }
    for (const json& axis : translation) {
      if (!axis.is_array() || axis.size() != n) return {};
      for (const json& x : axis) {
        if (!x.is_number()) return {};
        writeNumber(w, x.get<double>());
      }
    }
    // The stream must give back this very table (number types and all), or the JSON stays.
    Result<json> back = decodeNodeStream(w.bytes().data(), w.size(), n);
    if (!back.ok() || back.value().dump() != table.dump()) return {};
    return std::move(w.bytes());
  } catch (const json::exception&) {
    return {};
  }
}

Result<json> decodeNodeStream(const uint8_t* data, size_t size, size_t count) {
  auto fail = [](const std::string& message) { return Status::error("MEPACK_nodes: node stream " + message); };
  ByteReader r(data, size);
  bool too_large = false;
  auto next = [&]() -> uint64_t {
    const uint64_t v = r.varint();
    if (v >= kVarintLimit) too_large = true;
    return too_large ? 0 : v;
  };
  const uint8_t version = r.u8();
  if (r.failed()) return fail("is empty");
  if (version != 1 && version != kNodeStreamVersion) return fail("version " + std::to_string(version) + " is not 1 or 2");
  const uint64_t n = next(), bases = next(), string_count = next(), flags = next();
  if (r.failed() || too_large) return fail("header truncated or a count above 2^53");
  if (n != count) return fail("holds " + std::to_string(n) + " nodes, the table says " + std::to_string(count));
  if (flags & ~(kFlagNames | kFlagMeshNames | kFlagMeshTable)) return fail("has unknown flags");
  const bool names = flags & kFlagNames, mesh_names = flags & kFlagMeshNames;
  // All counts below 2^53: the sum cannot overflow.
  if (string_count * kMinStringBytes + n * (kMinNodeBytes + (names ? 1 : 0)) + bases * kMinBasisBytes > r.remaining()) {
    return fail("is shorter than its counts need");
  }
  std::vector<std::string> strings;
  strings.reserve(string_count);
  int64_t previous_suffix = 0;
  for (uint64_t s = 0; s < string_count; ++s) {
    const uint64_t length = next();
    const uint8_t* bytes = too_large ? nullptr : r.take(length);
    if (!bytes) return fail("string " + std::to_string(s) + " truncated");
    if (!validUtf8(bytes, length)) return fail("string " + std::to_string(s) + " is not UTF-8");
    strings.emplace_back(reinterpret_cast<const char*>(bytes), length);
    if (version >= 2) {
      // 0: no suffix; 1 + zigzag(d): the decimal of previous + d, which must be in [0, 2^53).
      const uint64_t z = next();
      if (too_large || r.failed()) return fail("string " + std::to_string(s) + " truncated");
      if (z == 0) continue;
      const int64_t d = unzigzag(z - 1);  // |d| < 2^52: no overflow below
      const int64_t suffix = previous_suffix + d;
      if (suffix < 0 || suffix >= int64_t(kVarintLimit)) return fail("string " + std::to_string(s) + ": suffix outside 0..2^53");
      strings.back() += std::to_string(suffix);
      previous_suffix = suffix;
    }
  }
  // Version 2's name codes (see the encoder): the next new string, or k + 2 for string k.
  uint64_t next_new = 0;
  auto stringOf = [&](uint64_t code, bool& ok) -> json {
    ok = true;
    if (code == 0) return json(nullptr);
    if (version < 2) {
      if (code > strings.size()) ok = false;
      return ok ? json(strings[code - 1]) : json();
    }
    const uint64_t k = code == 1 ? next_new++ : code - 2;
    if (k >= strings.size()) ok = false;
    return ok ? json(strings[k]) : json();
  };
  json table = json::object();
  table["count"] = n;
  if (names) {
    json column = json::array();
    for (uint64_t i = 0; i < n; ++i) {
      const uint64_t code = next();
      bool ok = false;
      json name = stringOf(code, ok);
      if (!ok) return fail("node " + std::to_string(i) + ": name " + std::to_string(code) + " not in the string table");
      column.push_back(std::move(name));
    }
    table["name"] = std::move(column);
  }
  if (mesh_names) {
    const uint64_t meshes = next();
    if (too_large || meshes > r.remaining()) return fail("mesh name column longer than the stream");
    json column = json::array();
    for (uint64_t k = 0; k < meshes; ++k) {
      const uint64_t code = next();
      bool ok = false;
      json name = stringOf(code, ok);
      if (!ok) return fail("mesh " + std::to_string(k) + ": name " + std::to_string(code) + " not in the string table");
      column.push_back(std::move(name));
    }
    table["meshName"] = std::move(column);
  }
  if (flags & kFlagMeshTable) {
    // Every mesh takes at least one byte and every row two: counts are checked against the bytes left.
    const uint64_t meshes = next();
    if (too_large || meshes > r.remaining()) return fail("mesh table longer than the stream");
    json column = json::array();
    for (uint64_t k = 0; k < meshes; ++k) {
      const uint64_t primitives = next();
      if (too_large || r.failed() || primitives > r.remaining() / 2) return fail("mesh " + std::to_string(k) + " has more primitives than the stream holds");
      json rows = json::array();
      for (uint64_t p = 0; p < primitives; ++p) {
        const uint64_t bits = next();
        if (bits >= 32) return fail("mesh " + std::to_string(k) + ": unknown primitive bits");
        json row = {{"vertices", next()}};
        for (const auto& [key, bit] : {std::pair{"indices", kRowIndices}, std::pair{"stream", kRowStream}, std::pair{"material", kRowMaterial}}) {
          if (bits & bit) row[key] = next();
        }
        if (bits & kRowTexcoord) row["texcoord"] = true;
        if (bits & kRowColor) row["color"] = true;
        rows.push_back(std::move(row));
      }
      column.push_back(std::move(rows));
    }
    if (too_large || r.failed()) return fail("mesh table truncated or a value above 2^53");
    table["meshes"] = std::move(column);
  }
  json mesh = json::array(), basis_index = json::array();
  for (uint64_t i = 0; i < n; ++i) {
    const uint64_t code = next();
    mesh.push_back(code ? json(code - 1) : json(-1));
  }
  for (uint64_t i = 0; i < n; ++i) basis_index.push_back(next());
  bool not_finite = false;
  auto number = [&]() -> json {
    const uint64_t code = next();
    double x;
    if (code == 0) {
      x = r.f64();
    } else {
      const int64_t e = unzigzag(code - 1);
      const uint64_t z = next();
      if (e < -kMaxExponent || e > kMaxExponent) {
        too_large = true;
        return json();
      }
      x = decimalValue(unzigzag(z), int(e));
    }
    if (!std::isfinite(x)) not_finite = true;
    return tableNumber(x);
  };
  json basis = json::array();
  for (uint64_t b = 0; b < bases && !r.failed(); ++b) {
    json v = json::array();
    for (int k = 0; k < 9; ++k) v.push_back(number());
    basis.push_back(std::move(v));
  }
  json translation = json::array();
  for (int a = 0; a < 3; ++a) {
    json axis = json::array();
    for (uint64_t i = 0; i < n && !r.failed(); ++i) axis.push_back(number());
    translation.push_back(std::move(axis));
  }
  if (too_large) return fail("has a value above 2^53 or an exponent beyond +-22");
  if (r.failed()) return fail("truncated");
  if (not_finite) return fail("has a number that is not finite");
  if (r.remaining() != 0) return fail("has " + std::to_string(r.remaining()) + " bytes after its end");
  table["mesh"] = std::move(mesh);
  table["basisIndex"] = std::move(basis_index);
  table["basis"] = std::move(basis);
  table["translation"] = std::move(translation);
  return table;
}

}  // namespace mepack
