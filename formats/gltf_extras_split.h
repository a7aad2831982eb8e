// Cutting node extras out of a glTF JSON text before tinygltf parses it.
//
// Why: a BIM export carries its metadata in node.extras (at station scale, 93 MB of the 120 MB
// JSON). tinygltf converts every extras value into its own tinygltf::Value tree, and the reader
// then converts that back into nlohmann::json: two copies of the largest part of the file, made
// on one thread. With the extras cut out, tinygltf parses the small remainder, and the reader
// parses each node's extras text directly, in parallel over nodes.
//
// The scanner is conservative: it only splits a text whose structure it fully follows (a JSON
// object at the top, one "nodes" array of objects, at most one literal "extras" key per node,
// no escaped keys at those levels). Anything else gives ok = false and the caller uses the text
// unchanged, so the result never depends on the scanner's guesses about invalid JSON: invalid
// JSON left in the remainder fails in tinygltf, and invalid extras fail when parsed.
#pragma once

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

namespace mepack {

struct SplitNodeExtras {
  bool ok = false;    // false: the text was not split; use the original
  std::string json;   // the text without the "extras" members of nodes[i]
  // Per node (in array order): [begin, end) of its extras value in the original text;
  // begin == end when the node has no (literal) extras member.
  std::vector<std::pair<size_t, size_t>> node_extras;
};

// Splits `text` (a glTF JSON document); `max_depth` bounds the nesting the scanner follows.
SplitNodeExtras splitNodeExtras(const char* text, size_t size, int max_depth = 64);

}  // namespace mepack
