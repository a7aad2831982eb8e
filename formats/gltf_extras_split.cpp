#include "formats/gltf_extras_split.h"

#include <cstring>

namespace mepack {
namespace {

// Follows JSON structure without building anything. Every read is bounds-checked; any
// surprise returns false and the caller gives up on splitting.
struct Scanner {
  const char* s;
  size_t n;
  int max_depth;
  size_t i = 0;

  bool at(char c) const { return i < n && s[i] == c; }

  void whitespace() {
    while (i < n && (s[i] == ' ' || s[i] == '\t' || s[i] == '\n' || s[i] == '\r')) ++i;
  }

  // A string at s[i]; i ends after the closing quote. *escaped is set when it has a backslash.
  bool string(bool* escaped = nullptr) {
    if (!at('"')) return false;
    for (++i; i < n; ++i) {
      if (s[i] == '\\') {
        if (escaped) *escaped = true;
        ++i;  // the escaped character (the loop's ++i then steps past it)
      } else if (s[i] == '"') {
        ++i;
        return true;
      }
    }
    return false;
  }

  static bool delimiter(char c) {
    return c == ',' || c == '}' || c == ']' || c == ':' || c == '"' || c == '{' || c == '[' || c == ' ' ||
           c == '\t' || c == '\n' || c == '\r';
  }

  // Any value; `depth` = containers around it. Scalars are taken up to the next delimiter
  // (the real parser validates them later).
  bool value(int depth) {
    whitespace();
    if (i >= n) return false;
    const char open = s[i];
    if (open == '"') return string();
    if (open != '{' && open != '[') {
      size_t start = i;
      while (i < n && !delimiter(s[i])) ++i;
      return i > start;
    }
    if (depth + 1 > max_depth) return false;
    const char close = open == '{' ? '}' : ']';
    ++i;
    whitespace();
    if (at(close)) {
      ++i;
      return true;
    }
    for (;;) {
      if (open == '{') {
        whitespace();
        if (!string()) return false;
        whitespace();
        if (!at(':')) return false;
        ++i;
      }
      if (!value(depth + 1)) return false;
      whitespace();
      if (at(',')) {
        ++i;
        continue;
      }
      if (at(close)) {
        ++i;
        return true;
      }
      return false;
    }
  }

  // The key at s[i] (a string without escapes) compared with `name`; i ends after it.
  bool key(const char* name, bool* matches) {
    const size_t begin = i;
    bool escaped = false;
    if (!string(&escaped) || escaped) return false;
    const size_t length = i - begin - 2;
    *matches = length == std::strlen(name) && std::memcmp(s + begin + 1, name, length) == 0;
    return true;
  }
};

using Range = std::pair<size_t, size_t>;

// One node object at s[i]: records its extras value and the text to cut (the member and one
// comma beside it).
bool scanNode(Scanner& sc, Range& extras, std::vector<Range>& cuts) {
  extras = {0, 0};
  if (!sc.at('{')) return sc.value(2);  // not an object: tinygltf will say so
  ++sc.i;
  sc.whitespace();
  if (sc.at('}')) {
    ++sc.i;
    return true;
  }
  bool first = true, found = false;
  size_t comma_before = 0;
  for (;;) {
    sc.whitespace();
    const size_t member_begin = sc.i;
    bool is_extras = false;
    if (!sc.key("extras", &is_extras)) return false;
    sc.whitespace();
    if (!sc.at(':')) return false;
    ++sc.i;
    sc.whitespace();
    const size_t value_begin = sc.i;
    if (!sc.value(3)) return false;
    const size_t value_end = sc.i;
    sc.whitespace();
    if (is_extras) {
      if (found) return false;  // duplicate key: leave the semantics to the real parser
      found = true;
      extras = {value_begin, value_end};
      if (!first) cuts.push_back({comma_before, value_end});
      else if (sc.at(',')) cuts.push_back({member_begin, sc.i + 1});
      else cuts.push_back({member_begin, value_end});
    }
    if (sc.at(',')) {
      comma_before = sc.i;
      ++sc.i;
      first = false;
      continue;
    }
    if (sc.at('}')) {
      ++sc.i;
      return true;
    }
    return false;
  }
}

}  // namespace

SplitNodeExtras splitNodeExtras(const char* text, size_t size, int max_depth) {
  SplitNodeExtras out;
  Scanner sc{text, size, max_depth};
  std::vector<Range> cuts, extras;
  bool seen_nodes = false;
  sc.whitespace();
  if (!sc.at('{')) return out;
  ++sc.i;
  sc.whitespace();
  if (sc.at('}')) {
    ++sc.i;
  } else {
    for (;;) {
      sc.whitespace();
      bool is_nodes = false;
      if (!sc.key("nodes", &is_nodes)) return out;
      sc.whitespace();
      if (!sc.at(':')) return out;
      ++sc.i;
      sc.whitespace();
      if (is_nodes) {
        if (seen_nodes) return out;
        seen_nodes = true;
      }
      if (is_nodes && sc.at('[')) {
        ++sc.i;
        sc.whitespace();
        if (sc.at(']')) {
          ++sc.i;
        } else {
          for (;;) {
            sc.whitespace();
            Range node_extras;
            if (!scanNode(sc, node_extras, cuts)) return out;
            extras.push_back(node_extras);
            sc.whitespace();
            if (sc.at(',')) {
              ++sc.i;
              continue;
            }
            if (sc.at(']')) {
              ++sc.i;
              break;
            }
            return out;
          }
        }
      } else if (!sc.value(1)) {
        return out;
      }
      sc.whitespace();
      if (sc.at(',')) {
        ++sc.i;
        continue;
      }
      if (sc.at('}')) {
        ++sc.i;
        break;
      }
      return out;
    }
  }
  sc.whitespace();
  if (sc.i != size) return out;  // trailing bytes: the real parser decides

  size_t cut_bytes = 0;
  for (const Range& c : cuts) cut_bytes += c.second - c.first;
  out.json.reserve(size - cut_bytes);
  size_t from = 0;
  for (const Range& c : cuts) {
    out.json.append(text + from, c.first - from);
    from = c.second;
  }
  out.json.append(text + from, size - from);
  out.node_extras = std::move(extras);
  out.ok = true;
  return out;
}

}  // namespace mepack
