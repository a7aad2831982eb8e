#include "formats/property_dictionary.h"

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>

#include <zlib.h>
extern "C" {
#include <zopfli/deflate.h>
}

#include "formats/byte_io.h"
#include "formats/lzma_stream.h"
#include "formats/property_dictionary_columns.h"
#include "formats/zlib_stream.h"

namespace mepack {

// Defined in the generated property_dictionary_data.cpp (CMake embeds the dictionary file).
extern const char* const kBuiltinPropertyDictionaryText;

namespace {

constexpr char kMagic[4] = {'M', 'P', 'K', 'P'};
constexpr int kMaxDepth = 64;
// Decoded strings may repeat a local string many times; cap the total text a stream may expand
// to, so a hostile stream of references cannot exhaust memory.
constexpr size_t kMaxDecodedStringBytes = size_t(256) << 20;

// Value tags; tags >= kStringBase are strings: kStringBase + 0 a new literal, + t a reference.
// kTable is an array of objects stored column by column (keys once, then each key's values for
// every row, kAbsent where a row lacks the key): property lists repeat the same keys in every
// entry, and a column of set names or units is a run that deflate codes in a few bits.
enum Tag : uint64_t {
  kNull = 0, kFalse = 1, kTrue = 2, kInt = 3, kUnsigned = 4, kDouble = 5, kArray = 6, kObject = 7,
  kTable = 8, kAbsent = 9, kStringBase = 10,
};

bool isTable(const nlohmann::json& v) {
  if (!v.is_array() || v.size() < 2) return false;
  for (const auto& e : v) {
    if (!e.is_object() || e.empty()) return false;
  }
  return true;
}

struct StringTable {
  const PropertyDictionary& dictionary;
  std::unordered_map<std::string, uint32_t> local_index;
  std::vector<std::string> local;
};

// String token: 0 = literal follows (then it joins the local table), 1..D dictionary entry,
// D+1.. local table entry.
void writeString(ByteWriter& w, StringTable& table, const std::string& s, uint64_t base) {
  auto d = table.dictionary.index.find(s);
  if (d != table.dictionary.index.end()) {
    w.varint(base + 1 + d->second);
    return;
  }
  auto l = table.local_index.find(s);
  if (l != table.local_index.end()) {
    w.varint(base + 1 + table.dictionary.entries.size() + l->second);
    return;
  }
  w.varint(base);
  w.varint(s.size());
  w.raw(s.data(), s.size());
  table.local_index.emplace(s, uint32_t(table.local.size()));
  table.local.push_back(s);
}

void writeValue(ByteWriter& w, StringTable& table, const nlohmann::json& v) {
  switch (v.type()) {
    case nlohmann::json::value_t::null: w.varint(kNull); break;
    case nlohmann::json::value_t::boolean: w.varint(v.get<bool>() ? kTrue : kFalse); break;
    case nlohmann::json::value_t::number_integer: {
      int64_t i = v.get<int64_t>();
      w.varint(kInt);
      w.varint(i >= 0 ? uint64_t(i) * 2 : (~uint64_t(i)) * 2 + 1);
      break;
    }
    case nlohmann::json::value_t::number_unsigned: w.varint(kUnsigned); w.varint(v.get<uint64_t>()); break;
    case nlohmann::json::value_t::number_float: w.varint(kDouble); w.f64(v.get<double>()); break;
    case nlohmann::json::value_t::string: writeString(w, table, v.get_ref<const std::string&>(), kStringBase); break;
    case nlohmann::json::value_t::array:
      if (isTable(v)) {
        // Keys in first-seen order over the rows.
        std::vector<std::string> keys;
        std::unordered_map<std::string, size_t> seen;
        for (const auto& row : v)
          for (auto it = row.begin(); it != row.end(); ++it)
            if (seen.emplace(it.key(), keys.size()).second) keys.push_back(it.key());
        w.varint(kTable);
        w.varint(v.size());
        w.varint(keys.size());
        for (const std::string& k : keys) writeString(w, table, k, 0);
        for (const std::string& k : keys) {
          for (const auto& row : v) {
            auto it = row.find(k);
            if (it == row.end()) w.varint(kAbsent);
            else writeValue(w, table, *it);
          }
        }
        break;
      }
      w.varint(kArray);
      w.varint(v.size());
      for (const auto& e : v) writeValue(w, table, e);
      break;
    case nlohmann::json::value_t::object:
      w.varint(kObject);
      w.varint(v.size());
      for (auto it = v.begin(); it != v.end(); ++it) {
        writeString(w, table, it.key(), 0);
        writeValue(w, table, it.value());
      }
      break;
    default: w.varint(kNull); break;  // binary/discarded values do not occur in glTF JSON
  }
}

struct Decoder {
  ByteReader& r;
  const PropertyDictionary& dictionary;
  std::vector<std::string> local;
  std::string error;
  size_t decoded_bytes = 0;

  bool fail(const std::string& message) {
    if (error.empty()) error = message;
    return false;
  }

  bool readString(uint64_t token, std::string& out) {
    if (!readStringToken(token, out)) return false;
    decoded_bytes += out.size();
    if (decoded_bytes > kMaxDecodedStringBytes) return fail("decoded text exceeds 256 MiB");
    return true;
  }

  bool readStringToken(uint64_t token, std::string& out) {
    if (token == 0) {
      uint64_t length = r.varint();
      const uint8_t* bytes = r.failed() || length > r.remaining() ? nullptr : r.take(size_t(length));
      if (!bytes) return fail("string literal past the end");
      out.assign(reinterpret_cast<const char*>(bytes), size_t(length));
      local.push_back(out);
      return true;
    }
    uint64_t t = token - 1;
    if (t < dictionary.entries.size()) {
      out = dictionary.entries[size_t(t)];
      return true;
    }
    t -= dictionary.entries.size();
    if (t < local.size()) {
      out = local[size_t(t)];
      return true;
    }
    return fail("string reference " + std::to_string(token) + " past the dictionary and the local table");
  }

  // `absent` non-null: a table cell, where kAbsent is allowed.
  bool readValue(nlohmann::json& out, int depth, bool* absent = nullptr) {
    if (depth > kMaxDepth) return fail("values nested deeper than 64 levels");
    uint64_t tag = r.varint();
    if (r.failed()) return fail("truncated value");
    if (tag == kAbsent) {
      if (!absent) return fail("absent marker outside a table");
      *absent = true;
      return true;
    }
    switch (tag) {
      case kNull: out = nullptr; return true;
      case kFalse: out = false; return true;
      case kTrue: out = true; return true;
      case kInt: {
        uint64_t z = r.varint();
        out = int64_t((z & 1) ? ~(z >> 1) : (z >> 1));
        return !r.failed() || fail("truncated integer");
      }
      case kUnsigned: out = r.varint(); return !r.failed() || fail("truncated integer");
      case kDouble: out = r.f64(); return !r.failed() || fail("truncated number");
      case kArray: {
        uint64_t n = r.varint();
        if (r.failed() || n > r.remaining()) return fail("array count past the end");
        out = nlohmann::json::array();
        for (uint64_t i = 0; i < n; ++i) {
          nlohmann::json e;
          if (!readValue(e, depth + 1)) return false;
          out.push_back(std::move(e));
        }
        return true;
      }
      case kTable: {
        uint64_t rows = r.varint();
        uint64_t key_count = r.varint();
        if (r.failed() || rows > r.remaining() || key_count > r.remaining() ||
            (key_count && rows > r.remaining() / key_count)) {
          return fail("table size past the end");
        }
        std::vector<std::string> keys(static_cast<size_t>(key_count));
        for (std::string& k : keys) {
          uint64_t token = r.varint();
          if (r.failed()) return fail("truncated key");
          if (!readString(token, k)) return false;
        }
        out = nlohmann::json::array();
        for (uint64_t i = 0; i < rows; ++i) out.push_back(nlohmann::json::object());
        for (const std::string& k : keys) {
          for (uint64_t i = 0; i < rows; ++i) {
            nlohmann::json e;
            bool absent = false;
            if (!readValue(e, depth + 1, &absent)) return false;
            if (!absent) out[size_t(i)][k] = std::move(e);
          }
        }
        return true;
      }
      case kObject: {
        uint64_t n = r.varint();
        if (r.failed() || n > r.remaining() / 2) return fail("object count past the end");
        out = nlohmann::json::object();
        for (uint64_t i = 0; i < n; ++i) {
          uint64_t key_token = r.varint();
          if (r.failed()) return fail("truncated key");
          std::string key;
          if (!readString(key_token, key)) return false;
          nlohmann::json e;
          if (!readValue(e, depth + 1)) return false;
          out[key] = std::move(e);
        }
        return true;
      }
      default: {
        std::string s;
        if (!readString(tag - kStringBase, s)) return false;
        out = std::move(s);
        return true;
      }
    }
  }
};

// zlib-format data of `data` (RFC 1950) whose deflate part is Zopfli's optimal parse (a few per
// cent smaller than zlib -9, and any inflater reads it); with a preset dictionary the dictionary
// is the window Zopfli may refer into (ZopfliDeflatePart over dictionary + data), and the header
// carries FDICT and the dictionary's Adler-32, as zlib's deflateSetDictionary writes it.
std::vector<uint8_t> zopfliZlib(const std::vector<uint8_t>& data, const std::string& dictionary, int iterations) {
  std::vector<unsigned char> in(dictionary.begin(), dictionary.end());
  in.insert(in.end(), data.begin(), data.end());
  ZopfliOptions options;
  ZopfliInitOptions(&options);
  options.numiterations = iterations;
  unsigned char* deflated = nullptr;
  size_t deflated_size = 0;
  unsigned char bit = 0;
  ZopfliDeflatePart(&options, 2, 1, in.data(), dictionary.size(), in.size(), &bit, &deflated, &deflated_size);
  std::vector<uint8_t> out;
  const uint8_t cmf = 0x78;  // deflate, 32 KiB window
  uint8_t flg = uint8_t(3u << 6 | (dictionary.empty() ? 0 : 0x20));  // level "maximum", FDICT
  flg = uint8_t(flg + (31 - (cmf * 256u + flg) % 31) % 31);           // FCHECK
  out.push_back(cmf);
  out.push_back(flg);
  auto be32 = [&](uLong v) {
    for (int s = 24; s >= 0; s -= 8) out.push_back(uint8_t(v >> s));
  };
  if (!dictionary.empty()) {
    be32(adler32(adler32(0L, Z_NULL, 0), reinterpret_cast<const Bytef*>(dictionary.data()), uInt(dictionary.size())));
  }
  out.insert(out.end(), deflated, deflated + deflated_size);
  free(deflated);
  be32(adler32(adler32(0L, Z_NULL, 0), data.data(), uInt(data.size())));
  return out;
}

std::string crc32Hex(const std::string& text) {
  uLong crc = crc32(0L, reinterpret_cast<const Bytef*>(text.data()), uInt(text.size()));
  char buf[16];
  std::snprintf(buf, sizeof buf, "%08lx", static_cast<unsigned long>(crc));
  return std::string("crc32:") + buf;
}

}  // namespace

Result<PropertyDictionary> parsePropertyDictionary(const std::string& text) {
  PropertyDictionary dict;
  std::istringstream in(text);
  std::string line, joined;
  size_t line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (!line.empty() && line[0] == '#') {
      const std::string key = "# id:";
      if (line.compare(0, key.size(), key) == 0) {
        dict.id = line.substr(key.size());
        while (!dict.id.empty() && dict.id.front() == ' ') dict.id.erase(dict.id.begin());
      }
      continue;
    }
    if (line.empty()) return Status::error("dictionary line " + std::to_string(line_number) + " is empty");
    if (!dict.index.emplace(line, uint32_t(dict.entries.size())).second) {
      return Status::error("dictionary line " + std::to_string(line_number) + " repeats '" + line + "'");
    }
    if (!dict.entries.empty()) joined += '\n';
    joined += line;
    dict.entries.push_back(line);
  }
  if (dict.id.empty()) return Status::error("dictionary has no '# id: <id>' line");
  dict.hash = crc32Hex(joined);
  return dict;
}

const PropertyDictionary& builtinPropertyDictionary() {
  static const PropertyDictionary dict = [] {
    Result<PropertyDictionary> parsed = parsePropertyDictionary(kBuiltinPropertyDictionaryText);
    return parsed.ok() ? parsed.take() : PropertyDictionary{};
  }();
  return dict;
}

std::string presetDictionaryText(const PropertyDictionary& dictionary) {
  // zlib matches are cheaper at short distances: most frequent entries (first) go last.
  std::string text;
  for (auto it = dictionary.entries.rbegin(); it != dictionary.entries.rend(); ++it) {
    text += *it;
    text += '\n';
  }
  if (text.size() > 32768) text.erase(0, text.size() - 32768);
  return text;
}

std::vector<uint8_t> encodePropertyRecords(const std::vector<PropertyRecord>& records,
                                           const PropertyDictionary& dictionary, uint8_t version,
                                           PropertyGrouping grouping) {
  ByteWriter w;
  w.raw(kMagic, 4);
  if (version >= 2 && version <= 8) {
    w.u8(version);
    std::vector<uint8_t> body = encodePropertyColumns(records, dictionary, grouping, version);
    w.raw(body.data(), body.size());
    return std::move(w.bytes());
  }
  w.u8(1);
  w.varint(dictionary.entries.size());
  w.varint(records.size());
  StringTable table{dictionary, {}, {}};
  uint32_t previous = 0;
  for (const PropertyRecord& record : records) {
    w.varint(record.target - previous);  // targets ascend: mostly 1
    previous = record.target;
    writeValue(w, table, record.value);
  }
  return std::move(w.bytes());
}

Result<std::vector<PropertyRecord>> decodePropertyRecords(const uint8_t* data, size_t size,
                                                          const PropertyDictionary& dictionary) {
  ByteReader r(data, size);
  const uint8_t* magic = r.take(4);
  if (!magic || std::memcmp(magic, kMagic, 4) != 0) return Status::error("property stream: bad magic (not MPKP)");
  uint8_t version = r.u8();
  if (!r.failed() && version >= 2 && version <= 8) return decodePropertyColumns(data + 5, size - 5, dictionary, version);
  if (version != 1) {
    return Status::error("property stream: unsupported version " + std::to_string(version));
  }
  uint64_t entries = r.varint();
  if (r.failed()) return Status::error("property stream: truncated header");
  if (entries != dictionary.entries.size()) {
    return Status::error("property stream: made with a dictionary of " + std::to_string(entries) +
                         " entries, but '" + dictionary.id + "' has " + std::to_string(dictionary.entries.size()));
  }
  uint64_t count = r.varint();
  if (r.failed() || count > r.remaining() / 2) return Status::error("property stream: record count past the end");
  std::vector<PropertyRecord> records;
  records.reserve(size_t(count));
  Decoder decoder{r, dictionary, {}, {}};
  uint64_t target = 0;
  for (uint64_t i = 0; i < count; ++i) {
    uint64_t delta = r.varint();
    target += delta;
    if (r.failed() || target > 0xFFFFFFFFu) return Status::error("property stream: bad record target");
    PropertyRecord record;
    record.target = uint32_t(target);
    if (!decoder.readValue(record.value, 0)) return Status::error("property stream: " + decoder.error);
    records.push_back(std::move(record));
  }
  if (r.remaining() != 0) return Status::error("property stream: trailing bytes");
  return records;
}

CompressedProperties compressPropertyRecords(const std::vector<PropertyRecord>& records,
                                             const PropertyDictionary& dictionary, int level, bool always_preset,
                                             int zopfli_iterations, bool lzma, const std::vector<uint8_t>& tail) {
  constexpr size_t kTryBothGroupingsBelow = size_t(8) << 20;
  // Zopfli at 15 iterations costs roughly 1.5 s per MiB on this machine (estimated from bench runs,
  // docs/codecs.md): only for the streams of real buildings' components (tens of kB), not at station scale.
  constexpr size_t kZopfliBelow = size_t(1) << 20;
  const std::string preset = presetDictionaryText(dictionary);
  CompressedProperties best;
  std::vector<uint8_t> best_stream;
  CompressedProperties best_lzma;
  for (PropertyGrouping grouping : {PropertyGrouping::kSetRuns, PropertyGrouping::kWholeList}) {
    std::vector<uint8_t> stream = encodePropertyRecords(records, dictionary, kPropertyStreamVersion, grouping);
    const size_t raw_size = stream.size();
    stream.insert(stream.end(), tail.begin(), tail.end());
    bool large = stream.size() >= kTryBothGroupingsBelow;
    // LZMA 9e costs about as much as Zopfli: the same size limit. Literal context 0-3 bits (the
    // properties byte names it): 1 is best on most real models, 0 or 2-3 on a few.
    if (lzma && stream.size() < kZopfliBelow) {
      for (uint32_t lc = 0; lc <= 3; ++lc) {
        std::vector<uint8_t> z = lzmaBytesWithPreset(stream.data(), stream.size(), preset, lc);
        if (!z.empty() && (best_lzma.deflated.empty() || z.size() < best_lzma.deflated.size())) {
          best_lzma.deflated = std::move(z);
          best_lzma.raw_size = raw_size;
          best_lzma.preset = true;
          best_lzma.lzma = true;
          best_lzma.grouping = grouping;
        }
      }
    }
    for (bool use_preset : {true, false}) {
      if (!use_preset && always_preset) continue;
      std::vector<uint8_t> z = deflateBytes(stream.data(), stream.size(), level, use_preset ? preset : std::string());
      if (best.deflated.empty() || z.size() < best.deflated.size()) {
        best.deflated = std::move(z);
        best.raw_size = raw_size;
        best.preset = use_preset;
        best.grouping = grouping;
        best_stream = stream;
      }
    }
    if (large) break;
  }
  // The candidate zlib chose, once more with Zopfli's parse (kept only when smaller).
  if (zopfli_iterations > 0 && best_stream.size() < kZopfliBelow) {
    std::vector<uint8_t> z = zopfliZlib(best_stream, best.preset ? preset : std::string(), zopfli_iterations);
    if (z.size() < best.deflated.size()) {
      best.deflated = std::move(z);
      best.zopfli = true;
    }
  }
  best.tail_size = best_lzma.tail_size = tail.size();
  if (!best_lzma.deflated.empty() && best_lzma.deflated.size() < best.deflated.size()) return best_lzma;
  return best;
}

Result<std::vector<uint8_t>> unpackPropertyBytes(const uint8_t* data, size_t size, size_t length,
                                                 const std::string& compression, bool preset,
                                                 const PropertyDictionary& dictionary, size_t tail_length) {
  const std::string preset_text = preset ? presetDictionaryText(dictionary) : std::string();
  if (length > kMaxInflatedBytes || tail_length > kMaxInflatedBytes - length) {
    return Status::error("stream and tail above 1 GiB");
  }
  length += tail_length;
  if (compression == "deflate") return inflateBytes(data, size, length, preset_text);
  if (compression == "lzma") return unlzmaBytesWithPreset(data, size, length, preset_text);
  return Status::error("unknown compression '" + compression + "'");
}

}  // namespace mepack
