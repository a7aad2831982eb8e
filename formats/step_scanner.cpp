// One linear pass, no recursion: a position, a parenthesis depth and a handful of states.
#include "formats/step_scanner.h"

#include <algorithm>
#include <limits>
#include <unordered_map>

namespace mepack {
namespace {

constexpr uint32_t kNoRecord = std::numeric_limits<uint32_t>::max();

bool isSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v'; }
bool isDigit(char c) { return c >= '0' && c <= '9'; }
bool isNameChar(char c) {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || isDigit(c) || c == '_' || c == '-';
}

class Lexer {
 public:
  Lexer(const std::string& bytes, const std::string& name) : s_(bytes), n_(bytes.size()), name_(name) {}

  // Skips white space and comments; false (with error_) on an unterminated comment.
  bool skipSpace() {
    while (pos_ < n_) {
      if (isSpace(s_[pos_])) {
        ++pos_;
      } else if (s_[pos_] == '/' && pos_ + 1 < n_ && s_[pos_ + 1] == '*') {
        size_t close = s_.find("*/", pos_ + 2);
        if (close == std::string::npos) return fail("comment not closed before the end of the file");
        pos_ = close + 2;
      } else {
        break;
      }
    }
    return true;
  }

  // Skips a string starting at the quote; STEP doubles a quote inside a string.
  bool skipString() {
    ++pos_;
    while (true) {
      size_t quote = s_.find('\'', pos_);
      if (quote == std::string::npos) return fail("string not closed before the end of the file");
      if (quote + 1 < n_ && s_[quote + 1] == '\'') {
        pos_ = quote + 2;
        continue;
      }
      pos_ = quote + 1;
      return true;
    }
  }

  std::string readName() {
    size_t start = pos_;
    while (pos_ < n_ && isNameChar(s_[pos_])) ++pos_;
    std::string out = s_.substr(start, pos_ - start);
    for (char& c : out)
      if (c >= 'a' && c <= 'z') c = static_cast<char>(c - 'a' + 'A');
    return out;
  }

  // Digits after '#'; ids above kMaxStepId come back as kMaxStepId + 1.
  uint64_t readId() {
    uint64_t value = 0;
    while (pos_ < n_ && isDigit(s_[pos_])) {
      if (value <= kMaxStepId) value = value * 10 + static_cast<uint64_t>(s_[pos_] - '0');
      ++pos_;
    }
    return std::min<uint64_t>(value, kMaxStepId + 1);
  }

  // Finds the start of the DATA section: the keyword DATA outside strings and comments, then
  // ';' (or STEP edition 3's DATA(...);).
  bool findData(uint64_t& data_begin) {
    while (pos_ < n_) {
      char c = s_[pos_];
      if (c == '\'') {
        if (!skipString()) return false;
      } else if (c == '/' && pos_ + 1 < n_ && s_[pos_ + 1] == '*') {
        if (!skipSpace()) return false;
      } else if (isNameChar(c)) {
        bool at_word_start = pos_ == 0 || !isNameChar(s_[pos_ - 1]);
        std::string word = readName();
        if (!at_word_start || word != "DATA") continue;
        if (!skipSpace()) return false;
        if (pos_ < n_ && s_[pos_] == ';') {
          data_begin = ++pos_;
          return true;
        }
        if (pos_ < n_ && s_[pos_] == '(') {
          size_t semi = s_.find(';', pos_);
          if (semi == std::string::npos) return fail("DATA section header not closed");
          data_begin = pos_ = semi + 1;
          return true;
        }
      } else {
        ++pos_;
      }
    }
    return fail("no DATA section");
  }

  bool fail(const std::string& message) {
    if (error_.empty()) error_ = name_ + ": " + message;
    return false;
  }

  const std::string& s_;
  size_t n_;
  size_t pos_ = 0;
  const std::string& name_;
  std::string error_;
};

}  // namespace

int64_t StepIndex::find(uint32_t id) const {
  auto it = std::lower_bound(records.begin(), records.end(), id,
                             [](const StepRecord& r, uint32_t value) { return r.id < value; });
  if (it == records.end() || it->id != id) return -1;
  return it - records.begin();
}

Result<StepIndex> scanStep(const std::string& bytes, const std::string& name) {
  StepIndex index;
  Lexer lex(bytes, name);
  if (!lex.findData(index.data_begin)) return Status::error(lex.error_);

  std::unordered_map<std::string, uint32_t> type_of_name;
  std::vector<uint32_t> raw_refs;  // referenced ids (kNoRecord when out of range), resolved below
  bool sorted = true;
  const size_t n = bytes.size();
  while (true) {
    if (!lex.skipSpace()) return Status::error(lex.error_);
    if (lex.pos_ >= n) return Status::error(name + ": no ENDSEC at the end of the DATA section (truncated file?)");
    char c = bytes[lex.pos_];
    if (isNameChar(c)) {
      size_t at = lex.pos_;
      std::string word = lex.readName();
      if (word == "ENDSEC") break;
      return Status::error(name + ": unexpected '" + word.substr(0, 40) + "' at byte " + std::to_string(at) +
                           " of the DATA section");
    }
    if (c != '#')
      return Status::error(name + ": unexpected character at byte " + std::to_string(lex.pos_) +
                           " of the DATA section (a record must start with #id=)");
    StepRecord record;
    record.begin = lex.pos_;
    ++lex.pos_;
    if (lex.pos_ >= n || !isDigit(bytes[lex.pos_]))
      return Status::error(name + ": record without an id at byte " + std::to_string(record.begin));
    uint64_t id = lex.readId();
    if (id > kMaxStepId)
      return Status::error(name + ": entity id at byte " + std::to_string(record.begin) + " is larger than " +
                           std::to_string(kMaxStepId));
    record.id = static_cast<uint32_t>(id);
    const std::string label = name + ": record #" + std::to_string(id);
    if (!lex.skipSpace()) return Status::error(lex.error_);
    if (lex.pos_ >= n || bytes[lex.pos_] != '=') return Status::error(label + " has no '='");
    ++lex.pos_;
    if (!lex.skipSpace()) return Status::error(lex.error_);
    std::string type;
    if (lex.pos_ < n && isNameChar(bytes[lex.pos_])) {
      type = lex.readName();
      if (!lex.skipSpace()) return Status::error(lex.error_);
    }
    if (lex.pos_ >= n || bytes[lex.pos_] != '(') return Status::error(label + " has no parameter list");
    auto found = type_of_name.find(type);
    if (found == type_of_name.end()) {
      found = type_of_name.emplace(type, static_cast<uint32_t>(index.type_names.size())).first;
      index.type_names.push_back(type);
    }
    record.type = found->second;
    record.first_ref = raw_refs.size();

    // The parameters: parentheses, strings, comments and references until the closing ')'.
    uint64_t depth = 0;
    bool closed = false;
    while (lex.pos_ < n) {
      char d = bytes[lex.pos_];
      if (d == '\'') {
        if (!lex.skipString()) return Status::error(lex.error_ + " (in record #" + std::to_string(id) + ")");
      } else if (d == '/' && lex.pos_ + 1 < n && bytes[lex.pos_ + 1] == '*') {
        if (!lex.skipSpace()) return Status::error(lex.error_);
      } else if (d == '#') {
        ++lex.pos_;
        if (lex.pos_ < n && isDigit(bytes[lex.pos_])) {
          uint64_t ref = lex.readId();
          raw_refs.push_back(ref > kMaxStepId ? kNoRecord : static_cast<uint32_t>(ref));
        }
      } else if (d == '(') {
        ++depth;
        ++lex.pos_;
      } else if (d == ')') {
        ++lex.pos_;
        if (--depth == 0) {
          closed = true;
          break;
        }
      } else if (d == ';') {
        return Status::error(label + " is cut off (';' inside its parameters)");
      } else {
        ++lex.pos_;
      }
    }
    if (!closed) return Status::error(label + " is cut off by the end of the file");
    if (!lex.skipSpace()) return Status::error(lex.error_);
    if (lex.pos_ >= n || bytes[lex.pos_] != ';') return Status::error(label + " does not end with ';'");
    record.end = ++lex.pos_;
    uint64_t ref_count = raw_refs.size() - record.first_ref;
    if (ref_count > std::numeric_limits<uint32_t>::max()) return Status::error(label + " has too many references");
    record.ref_count = static_cast<uint32_t>(ref_count);
    if (!index.records.empty() && index.records.back().id >= record.id) sorted = false;
    index.records.push_back(record);
  }

  if (!sorted)
    std::sort(index.records.begin(), index.records.end(),
              [](const StepRecord& a, const StepRecord& b) { return a.id < b.id; });
  for (size_t i = 1; i < index.records.size(); ++i)
    if (index.records[i].id == index.records[i - 1].id)
      return Status::error(name + ": duplicate entity id #" + std::to_string(index.records[i].id));

  // Ids to record indices: a direct table when ids are dense (the usual case), else binary search.
  std::vector<uint32_t> dense;
  uint64_t max_id = index.records.empty() ? 0 : index.records.back().id;
  if (max_id <= 4 * static_cast<uint64_t>(index.records.size()) + 1024) {
    dense.assign(max_id + 1, kNoRecord);
    for (size_t i = 0; i < index.records.size(); ++i) dense[index.records[i].id] = static_cast<uint32_t>(i);
  }
  index.refs.reserve(raw_refs.size());
  for (StepRecord& record : index.records) {
    uint64_t first = index.refs.size();
    for (uint64_t k = record.first_ref; k < record.first_ref + record.ref_count; ++k) {
      uint32_t ref = raw_refs[k];
      uint32_t target = kNoRecord;
      if (ref != kNoRecord) {
        if (!dense.empty()) {
          if (ref < dense.size()) target = dense[ref];
        } else {
          int64_t found = index.find(ref);
          if (found >= 0) target = static_cast<uint32_t>(found);
        }
      }
      if (target == kNoRecord) {
        ++index.dangling_refs;
        continue;
      }
      index.refs.push_back(target);
    }
    record.first_ref = first;
    record.ref_count = static_cast<uint32_t>(index.refs.size() - first);
  }
  return index;
}

}  // namespace mepack
