// IFC4 output (STEP text) of a Model: what `mepack generate ... -o model.ifc` and
// `mepack convert model.glb -o model.ifc` write.
//
// The file holds IfcProject (units: metres), one IfcSite / IfcBuilding, one IfcBuildingStorey per
// distinct Component::storey, and one product per component, of the component's IFC class
// (IfcBuildingElementProxy when the class is empty, unknown or abstract). Geometry is
// IfcTriangulatedFaceSet in the component's own frame; a mesh that several components share is
// written once as an IfcRepresentationMap and drawn through IfcMappedItem, so that readIfc gives
// the sharing back. Placements are the component transforms with glTF's Y up turned back to
// IFC's Z up (the inverse of readIfc's rotation). Property sets, type objects
// (IfcRelDefinesByType, from Component::type_name), systems (IfcDistributionSystem through
// IfcRelAssignsToGroup) and colours (IfcStyledItem) are written too.
//
// The file is streamed entity by entity (memory stays proportional to the model, not to the
// text) into a temporary file that is renamed at the end, so a failure leaves no partial output.
#pragma once

#include <string>

#include "formats/result.h"
#include "pipeline/model.h"

namespace mepack {

struct IfcWriteOptions {
  bool share_meshes = true;  // meshes used by several components -> IfcRepresentationMap + IfcMappedItem
  std::string application = "mepack";  // FILE_NAME originating system
};

struct IfcWriteStats {
  size_t products = 0;
  size_t representation_maps = 0;
  size_t mapped_items = 0;
  size_t entities = 0;
  size_t bytes = 0;
};

Status writeIfc(const Model& model, const std::string& path, const IfcWriteOptions& options = {},
                IfcWriteStats* stats = nullptr);

// An IFC GlobalId (22 characters of IFC's base-64 alphabet) for any text: the text itself when it
// already is one, else a deterministic one derived from it.
std::string ifcGlobalIdFor(const std::string& text);

}  // namespace mepack
