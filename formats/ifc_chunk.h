// Cuts a large IFC (STEP) file into chunks that IFC++ can import one at a time in bounded memory.
//
// IFC++ keeps about 15 bytes of RSS per byte of IFC text, so the 750 MB station would need
// 11.5 GiB in one piece. The chunker works on the record index of formats/step_scanner.h only
// (no IFC++ objects): it splits the products, in STEP id order, into consecutive id ranges, and
// gives each range a valid IFC file made of
//   - the header and the "base": IfcProject, every spatial element (site, building, storey,
//     space, ...) and what they need (units, contexts, placements, their relationships);
//   - the range's products and the forward closure of everything they reference (placements,
//     representations, representation maps, type objects, property sets, materials, styles);
//   - the records that point back at what is already in: the relationships the reader follows
//     (IfcRelDefinesByProperties, IfcRelDefinesByType, IfcRelContainedInSpatialStructure,
//     IfcRelAssignsToGroup, IfcRelAssociatesMaterial, IfcRelAggregates, IfcRelNests,
//     IfcRelVoidsElement) and the presentation records IFC++ follows (IfcStyledItem,
//     IfcMaterialDefinitionRepresentation, IfcPresentationLayerAssignment), with their lists of
//     related objects cut down to what is in the chunk (a relationship left with an empty list is
//     dropped). References IFC++ cannot resolve stay in those lists, so that IFC++ treats the
//     list as it does in the single-pass import (it drops a list with an unresolved reference).
// A chunk grows until its text reaches IfcChunkOptions::chunk_bytes (at least one product).
// Every record keeps its STEP id, so the chunk's IFC++ model has the same ids as the whole file's
// and the importer can take, from chunk i, exactly the products of range i: a product that a
// chunk pulls in from another range (an assembly, a spatial element) is imported only by its own.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "formats/result.h"
#include "formats/step_scanner.h"

namespace mepack {

struct IfcChunkOptions {
  uint64_t chunk_bytes = 48ull << 20;  // target STEP text per chunk (IFC++ needs ~15x this in RSS)
};

struct IfcChunkStats {
  size_t records = 0;          // in the file
  size_t products = 0;         // IfcProduct records
  size_t base_records = 0;     // records every chunk repeats
  uint64_t base_bytes = 0;
  uint64_t chunk_bytes_total = 0;  // all chunks' record text, base included
  uint64_t dangling_refs = 0;
  // The chunks would repeat more than twice the file's text (hostile nesting): the plan is one
  // chunk, and the reader imports the file in one piece instead.
  bool too_interlinked = false;
};

class IfcChunker {
 public:
  // Scans `bytes` (which must outlive the chunker) and plans the chunks.
  static Result<IfcChunker> plan(const std::string& bytes, const std::string& name, const IfcChunkOptions& options);

  size_t chunkCount() const { return chunks_.size(); }
  // The STEP ids of the products chunk i imports: [first, last].
  uint32_t firstProductId(size_t i) const { return chunks_[i].first_product_id; }
  uint32_t lastProductId(size_t i) const { return chunks_[i].last_product_id; }
  // Chunk i as a complete IFC file (header, base, chunk records in id order, end). Safe to call
  // from several threads at once.
  std::string chunkText(size_t i) const;
  const IfcChunkStats& stats() const { return stats_; }

 private:
  struct Chunk {
    uint32_t first_product_id = 0;
    uint32_t last_product_id = 0;
    std::vector<uint32_t> records;  // record indices outside the base, sorted
  };
  // How a record type takes part: its list of related objects that chunks cut down (attribute
  // index, -1 for none), and whether records of it are pulled in by what they reference.
  struct TypeRole {
    bool known = false;       // IFC++ has a class of this name
    bool product = false;
    bool base_root = false;
    int trigger = -1;         // attribute whose references pull a record of this type in (-1: none)
    int filtered_list = -1;   // attribute whose list is cut to the chunk (and not followed)
  };

  IfcChunker() = default;
  // Appends record r, its filtered list cut to `keep`; false (nothing appended) when that leaves
  // the list empty.
  bool appendRecordText(std::string& out, size_t r, const std::vector<uint8_t>& keep) const;
  // Adds `start` and its closure to the set marked by `mark[r] == stamp` (records in the base are
  // never entered); returns the bytes of the records added, which are appended to `added`.
  uint64_t expand(uint32_t start, uint32_t stamp, std::vector<uint32_t>& mark, std::vector<uint32_t>& added) const;

  const std::string* bytes_ = nullptr;
  StepIndex index_;
  std::vector<TypeRole> roles_;               // per type of index_.type_names
  std::vector<uint64_t> inverse_first_;       // CSR: records of inverse types referencing record r
  std::vector<uint32_t> inverse_;
  std::vector<uint8_t> in_base_;
  std::vector<uint32_t> base_;                // sorted record indices
  std::vector<Chunk> chunks_;
  IfcChunkStats stats_;
};

}  // namespace mepack
