// The closure walk is iterative (explicit stack) and marks every record it enters, so cycles and
// deep chains cost one visit per record and no stack.
#include "formats/ifc_chunk.h"

#include <algorithm>
#include <memory>

#include <ifcpp/IFC4/EntityFactory.h>
#include <ifcpp/IFC4/include/IfcContext.h>
#include <ifcpp/IFC4/include/IfcProduct.h>
#include <ifcpp/IFC4/include/IfcSpatialElement.h>
#include <ifcpp/model/BuildingObject.h>

namespace mepack {
namespace {

// The records that point back at what a chunk holds and that the reader (or IFC++'s geometry and
// style converters) follow as inverse attributes. trigger: the attribute whose references pull
// the record in; list: the attribute holding the related objects, cut to the chunk on output and
// not followed (following it would pull in every product of a storey or a system).
struct InverseType {
  const char* name;
  int trigger;
  int list;
};
constexpr InverseType kInverseTypes[] = {
    {"IFCRELDEFINESBYPROPERTIES", 4, 4},        // (GlobalId, OwnerHistory, Name, Description, RelatedObjects, RelatingPropertyDefinition)
    {"IFCRELDEFINESBYTYPE", 4, 4},              // (..., RelatedObjects, RelatingType)
    {"IFCRELCONTAINEDINSPATIALSTRUCTURE", 4, 4},  // (..., RelatedElements, RelatingStructure)
    {"IFCRELASSIGNSTOGROUP", 4, 4},             // (..., RelatedObjects, RelatedObjectsType, RelatingGroup)
    {"IFCRELASSIGNSTOGROUPBYFACTOR", 4, 4},
    {"IFCRELASSOCIATESMATERIAL", 4, 4},         // (..., RelatedObjects, RelatingMaterial)
    {"IFCRELAGGREGATES", 5, 5},                 // (..., RelatingObject, RelatedObjects)
    {"IFCRELNESTS", 5, 5},
    {"IFCRELVOIDSELEMENT", 4, -1},              // (..., RelatingBuildingElement, RelatedOpeningElement)
    {"IFCSTYLEDITEM", 0, -1},                   // (Item, Styles, Name)
    {"IFCMATERIALDEFINITIONREPRESENTATION", 3, -1},  // (Name, Description, Representations, RepresentedMaterial)
    {"IFCPRESENTATIONLAYERASSIGNMENT", 2, 2},   // (Name, Description, AssignedItems, Identifier)
    {"IFCPRESENTATIONLAYERWITHSTYLE", 2, 2},
};

// Walks a record's text "#12=TYPE(a,b,(c,d),...);" tracking the top-level attribute. Strings
// and comments were validated by the scanner.
class RecordLexer {
 public:
  explicit RecordLexer(std::string_view text) : t_(text) {
    size_t open = t_.find('(');
    pos_ = open == std::string_view::npos ? t_.size() : open + 1;
  }

  // The byte span [begin, end) of top-level attribute k (without the comma), or false.
  bool attributeSpan(int k, size_t& begin, size_t& end) {
    int attribute = 0;
    int depth = 1;
    begin = attribute == k ? pos_ : std::string_view::npos;
    for (size_t i = pos_; i < t_.size(); ++i) {
      char c = t_[i];
      if (c == '\'') {
        i = skipString(i);
      } else if (c == '/' && i + 1 < t_.size() && t_[i + 1] == '*') {
        size_t close = t_.find("*/", i + 2);
        i = close == std::string_view::npos ? t_.size() : close + 1;
      } else if (c == '(') {
        ++depth;
      } else if (c == ')' || (c == ',' && depth == 1)) {
        if (c == ')' && --depth > 0) continue;
        if (attribute == k) {
          end = i;
          return begin != std::string_view::npos;
        }
        if (c == ')') return false;
        ++attribute;
        if (attribute == k) begin = i + 1;
      }
    }
    return false;
  }

  // Index of the quote closing the string that starts at i.
  size_t skipString(size_t i) const {
    for (++i; i < t_.size(); ++i) {
      if (t_[i] != '\'') continue;
      if (i + 1 < t_.size() && t_[i + 1] == '\'') {
        ++i;
        continue;
      }
      return i;
    }
    return t_.size();
  }

  // Calls f(id) for each reference in [begin, end).
  template <class F>
  void forEachRef(size_t begin, size_t end, F&& f) const {
    for (size_t i = begin; i < end && i < t_.size(); ++i) {
      char c = t_[i];
      if (c == '\'') {
        i = skipString(i);
      } else if (c == '#' && i + 1 < t_.size() && t_[i + 1] >= '0' && t_[i + 1] <= '9') {
        uint64_t id = 0;
        size_t j = i + 1;
        for (; j < t_.size() && t_[j] >= '0' && t_[j] <= '9'; ++j)
          if (id <= kMaxStepId) id = id * 10 + static_cast<uint64_t>(t_[j] - '0');
        if (id <= kMaxStepId) f(static_cast<uint32_t>(id));
        i = j - 1;
      }
    }
  }

  std::string_view t_;
  size_t pos_ = 0;
};

// A list element that is exactly one reference: its id, else -1.
int64_t pureRef(std::string_view element) {
  size_t a = 0, b = element.size();
  while (a < b && (element[a] == ' ' || element[a] == '\n' || element[a] == '\r' || element[a] == '\t')) ++a;
  while (b > a && (element[b - 1] == ' ' || element[b - 1] == '\n' || element[b - 1] == '\r' || element[b - 1] == '\t')) --b;
  if (b - a < 2 || element[a] != '#') return -1;
  uint64_t id = 0;
  for (size_t i = a + 1; i < b; ++i) {
    if (element[i] < '0' || element[i] > '9') return -1;
    if (id <= kMaxStepId) id = id * 10 + static_cast<uint64_t>(element[i] - '0');
  }
  return id <= kMaxStepId ? static_cast<int64_t>(id) : -1;
}

}  // namespace

Result<IfcChunker> IfcChunker::plan(const std::string& bytes, const std::string& name, const IfcChunkOptions& options) {
  Result<StepIndex> scanned = scanStep(bytes, name);
  if (!scanned.ok()) return scanned.status();
  IfcChunker chunker;
  chunker.bytes_ = &bytes;
  chunker.index_ = scanned.take();
  const StepIndex& index = chunker.index_;
  const size_t n = index.records.size();
  chunker.stats_.records = n;
  chunker.stats_.dangling_refs = index.dangling_refs;

  // Roles by type name: IFC++'s own class hierarchy says what is a product, a spatial element or
  // a context (IfcProject); IFC2X3 names unknown to its IFC4 classes are plain records.
  chunker.roles_.resize(index.type_names.size());
  for (size_t t = 0; t < index.type_names.size(); ++t) {
    TypeRole& role = chunker.roles_[t];
    const std::string& type = index.type_names[t];
    for (const InverseType& inverse : kInverseTypes) {
      if (type == inverse.name) {
        role.trigger = inverse.trigger;
        role.filtered_list = inverse.list;
      }
    }
    if (type.empty()) {
      role.known = true;  // a complex instance: IFC++ reads those of the types it knows
      continue;
    }
    std::unique_ptr<BuildingEntity> entity;
    try {
      entity.reset(EntityFactory::createEntityObject(type));
    } catch (...) {
      entity.reset();
    }
    if (!entity) continue;
    role.known = true;
    role.product = dynamic_cast<IfcProduct*>(entity.get()) != nullptr;
    role.base_root = dynamic_cast<IfcSpatialElement*>(entity.get()) != nullptr ||
                     dynamic_cast<IfcContext*>(entity.get()) != nullptr;
  }

  // Inverse index: for each record, the records of inverse types whose trigger attribute names it.
  std::vector<std::pair<uint32_t, uint32_t>> pairs;  // (referenced record, inverse record)
  for (size_t r = 0; r < n; ++r) {
    const TypeRole& role = chunker.roles_[index.records[r].type];
    if (role.trigger < 0) continue;
    RecordLexer lexer(index.text(bytes, r));
    size_t begin = 0, end = 0;
    if (!lexer.attributeSpan(role.trigger, begin, end)) continue;
    lexer.forEachRef(begin, end, [&](uint32_t id) {
      int64_t target = index.find(id);
      if (target >= 0) pairs.emplace_back(static_cast<uint32_t>(target), static_cast<uint32_t>(r));
    });
  }
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  chunker.inverse_first_.assign(n + 1, 0);
  for (const auto& p : pairs) ++chunker.inverse_first_[p.first + 1];
  for (size_t r = 0; r < n; ++r) chunker.inverse_first_[r + 1] += chunker.inverse_first_[r];
  chunker.inverse_.reserve(pairs.size());
  for (const auto& p : pairs) chunker.inverse_.push_back(p.second);
  pairs.clear();
  pairs.shrink_to_fit();

  // The base: contexts and spatial elements with their closure, in every chunk.
  std::vector<uint32_t> mark(n, 0);
  chunker.in_base_.assign(n, 0);
  constexpr uint32_t kBaseStamp = 1;
  std::vector<uint32_t> added;
  for (size_t r = 0; r < n; ++r)
    if (chunker.roles_[index.records[r].type].base_root)
      chunker.stats_.base_bytes += chunker.expand(static_cast<uint32_t>(r), kBaseStamp, mark, added);
  std::sort(added.begin(), added.end());
  for (uint32_t r : added) chunker.in_base_[r] = 1;
  chunker.base_ = std::move(added);
  chunker.stats_.base_records = chunker.base_.size();

  // Chunks: consecutive products (id order) until the chunk's own text reaches chunk_bytes.
  uint32_t stamp = kBaseStamp + 1;
  Chunk chunk;
  uint64_t chunk_bytes = 0;
  size_t chunk_products = 0;
  std::vector<uint32_t> chunk_records;
  auto close = [&](uint32_t last_id) {
    chunk.last_product_id = last_id;
    std::sort(chunk_records.begin(), chunk_records.end());
    chunk.records = std::move(chunk_records);
    chunk_records.clear();
    chunker.stats_.chunk_bytes_total += chunk_bytes + chunker.stats_.base_bytes;
    uint32_t next_first = last_id + 1;
    chunker.chunks_.push_back(std::move(chunk));
    chunk = Chunk();
    chunk.first_product_id = next_first;
    chunk_bytes = 0;
    chunk_products = 0;
    ++stamp;
  };
  // Chunks repeat what several of them need (a shared type, an assembly and its parents). Real
  // files repeat little; a hostile one (a decomposition chain 100,000 levels deep, every level
  // a product) would make each chunk repeat the whole chain. Past twice the file's text, the plan
  // gives up and says so: the caller then imports the file in one piece.
  const uint64_t repeat_limit = 2 * static_cast<uint64_t>(bytes.size()) + (64ull << 20);
  uint64_t planned_bytes = 0;
  for (size_t r = 0; r < n; ++r) {
    if (!chunker.roles_[index.records[r].type].product) continue;
    ++chunker.stats_.products;
    if (!chunker.in_base_[r]) {
      uint64_t added_bytes = chunker.expand(static_cast<uint32_t>(r), stamp, mark, chunk_records);
      chunk_bytes += added_bytes;
      planned_bytes += added_bytes;
    }
    ++chunk_products;
    if (planned_bytes > repeat_limit) {
      chunker.chunks_.clear();
      chunker.chunks_.push_back(Chunk{0, static_cast<uint32_t>(kMaxStepId), {}});
      chunker.stats_.too_interlinked = true;
      return chunker;
    }
    if (chunk_bytes >= options.chunk_bytes) close(index.records[r].id);
  }
  if (chunk_products > 0 || chunker.chunks_.empty()) close(static_cast<uint32_t>(kMaxStepId));
  // The last range reaches every id, so a product IFC++ knows and the classification missed is
  // still imported (once) by the chunk whose range holds its id.
  chunker.chunks_.back().last_product_id = static_cast<uint32_t>(kMaxStepId);
  return chunker;
}

uint64_t IfcChunker::expand(uint32_t start, uint32_t stamp, std::vector<uint32_t>& mark,
                            std::vector<uint32_t>& added) const {
  if (in_base_[start] || mark[start] == stamp) return 0;
  uint64_t bytes = 0;
  std::vector<uint32_t> stack{start};
  mark[start] = stamp;
  auto visit = [&](uint32_t r) {
    if (in_base_[r] || mark[r] == stamp) return;
    mark[r] = stamp;
    stack.push_back(r);
  };
  while (!stack.empty()) {
    uint32_t r = stack.back();
    stack.pop_back();
    added.push_back(r);
    const StepRecord& record = index_.records[r];
    bytes += record.end - record.begin + 1;
    const TypeRole& role = roles_[record.type];
    if (role.filtered_list < 0) {
      for (uint64_t k = record.first_ref; k < record.first_ref + record.ref_count; ++k) visit(index_.refs[k]);
    } else {
      // Everything but the list of related objects.
      RecordLexer lexer(index_.text(*bytes_, r));
      size_t begin = 0, end = 0;
      auto follow = [&](uint32_t id) {
        int64_t target = index_.find(id);
        if (target >= 0) visit(static_cast<uint32_t>(target));
      };
      if (lexer.attributeSpan(role.filtered_list, begin, end)) {
        lexer.forEachRef(lexer.pos_, begin, follow);
        lexer.forEachRef(end, lexer.t_.size(), follow);
      } else {
        lexer.forEachRef(lexer.pos_, lexer.t_.size(), follow);
      }
    }
    for (uint64_t k = inverse_first_[r]; k < inverse_first_[r + 1]; ++k) visit(inverse_[k]);
  }
  return bytes;
}

bool IfcChunker::appendRecordText(std::string& out, size_t r, const std::vector<uint8_t>& keep) const {
  std::string_view text = index_.text(*bytes_, r);
  const TypeRole& role = roles_[index_.records[r].type];
  size_t begin = 0, end = 0;
  RecordLexer lexer(text);
  if (role.filtered_list < 0 || !lexer.attributeSpan(role.filtered_list, begin, end)) {
    out.append(text);
    out += '\n';
    return true;
  }
  size_t open = text.find_first_not_of(" \t\r\n", begin);
  if (open == std::string_view::npos || open >= end || text[open] != '(') {
    out.append(text);  // not a list ($, or a single reference): as it is
    out += '\n';
    return true;
  }
  // Split the list's elements at its own commas; drop references to records not kept.
  std::string list = "(";
  size_t kept = 0, total = 0;
  int depth = 0;
  size_t element_begin = open + 1;
  for (size_t i = open + 1; i < end; ++i) {
    char c = text[i];
    if (c == '\'') {
      i = lexer.skipString(i);
      continue;
    }
    if (c == '(') {
      ++depth;
      continue;
    }
    if (c == ')' && depth > 0) {
      --depth;
      continue;
    }
    if (c != ',' && c != ')') continue;
    if (c == ',' && depth > 0) continue;
    std::string_view element = text.substr(element_begin, i - element_begin);
    element_begin = i + 1;
    if (element.find_first_not_of(" \t\r\n") != std::string_view::npos) {
      ++total;
      int64_t id = pureRef(element);
      bool keep_element = true;
      if (id >= 0) {
        // References IFC++ cannot resolve (no such record, or a type its IFC4 classes lack, such
        // as IFC2X3's IfcElectricDistributionPoint) stay: IFC++ then drops the whole list, as it
        // does in the single-pass import, so both give the same model.
        int64_t target = index_.find(static_cast<uint32_t>(id));
        keep_element = target < 0 || !roles_[index_.records[static_cast<size_t>(target)].type].known ||
                       keep[static_cast<size_t>(target)];
      }
      if (keep_element) {
        if (kept++ > 0) list += ',';
        list.append(element);
      }
    }
    if (c == ')') {
      end = i + 1;  // the rest of the record follows the list's ')'
      break;
    }
  }
  if (total > 0 && kept == 0) return false;
  list += ')';
  out.append(text.substr(0, open));
  out += list;
  out.append(text.substr(end));
  out += '\n';
  return true;
}

std::string IfcChunker::chunkText(size_t i) const {
  const Chunk& chunk = chunks_[i];
  std::vector<uint8_t> keep(in_base_);
  uint64_t size = index_.data_begin + 64;
  for (uint32_t r : base_) size += index_.records[r].end - index_.records[r].begin + 1;
  for (uint32_t r : chunk.records) {
    keep[r] = 1;
    size += index_.records[r].end - index_.records[r].begin + 1;
  }
  std::string out;
  out.reserve(size);
  out.append(*bytes_, 0, index_.data_begin);
  out += '\n';
  // Base and chunk records merged in id order (both lists are sorted record indices).
  size_t a = 0, b = 0;
  while (a < base_.size() || b < chunk.records.size()) {
    uint32_t r;
    if (b >= chunk.records.size() || (a < base_.size() && base_[a] < chunk.records[b])) {
      r = base_[a++];
    } else {
      r = chunk.records[b++];
    }
    appendRecordText(out, r, keep);
  }
  out += "ENDSEC;\nEND-ISO-10303-21;\n";
  return out;
}

}  // namespace mepack
