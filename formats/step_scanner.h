// A streaming scanner of STEP (ISO 10303-21) text: one pass over the DATA section that indexes
// every entity record (id, type name, byte range, the ids it references) without building any
// objects. It is what lets the IFC import cut a station-scale file into bounded chunks
// (formats/ifc_chunk.h) instead of handing 750 MB of text to IFC++ at once.
//
// The scanner knows only STEP's lexical rules: records `#id = TYPE(...);` or complex instances
// `#id = (A(...) B(...));`, strings in single quotes with doubled quotes inside, comments
// `/* ... */`, references `#123` outside strings. It never recurses and never allocates more
// than a few times the record count, so hostile text (truncated records, unterminated strings or
// comments, huge or duplicate ids, dangling references, cycles) ends in a one-line error or a
// clean index, never a crash or a hang.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "formats/result.h"

namespace mepack {

struct StepRecord {
  uint32_t id = 0;          // STEP instance id (#id); at most kMaxStepId
  uint32_t type = 0;        // index into StepIndex::type_names
  uint64_t begin = 0;       // byte offset of the '#' that starts the record
  uint64_t end = 0;         // one past the record's ';'
  uint64_t first_ref = 0;   // this record's references: StepIndex::refs[first_ref, first_ref + ref_count)
  uint32_t ref_count = 0;
};

struct StepIndex {
  uint64_t data_begin = 0;               // offset just past "DATA;": the header is [0, data_begin)
  std::vector<std::string> type_names;   // upper case ("IFCWALL"); "" for complex instances
  std::vector<StepRecord> records;       // sorted by id
  std::vector<uint32_t> refs;            // record indices; references to absent ids are dropped
  uint64_t dangling_refs = 0;            // how many references named an id with no record

  // Record index of an id, or -1.
  int64_t find(uint32_t id) const;
  std::string_view text(const std::string& bytes, size_t record) const {
    return std::string_view(bytes).substr(records[record].begin, records[record].end - records[record].begin);
  }
};

// IFC++ stores ids as int; larger ids would be truncated there.
constexpr uint64_t kMaxStepId = 0x7fffffff;

// Indexes the DATA section of `bytes`. Errors (one line, naming `name`): no DATA section, a record
// that does not start with #id=, an id above kMaxStepId, a duplicate id, a record, string or
// comment cut off by the end of the text, no ENDSEC.
Result<StepIndex> scanStep(const std::string& bytes, const std::string& name);

}  // namespace mepack
