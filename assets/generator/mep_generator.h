// Deterministic synthetic building-services (MEP) models, laid out as real building systems.
//
// A model is a set of zones (a ceiling void over a floor area) on storeys. Each zone carries
// chilled-water supply and return mains (hangers, isolating valves between flanges, reducers,
// reducing tees to branches with ball valves and fan-coil units, a riser at the end), a
// sprinkler main with branch lines, drops and heads, a rectangular supply-air duct with
// take-offs, bends and diffusers, cable trays on trapeze hangers, and a grid of light
// fixtures; plant zones add end-suction pumps with their valves, flanges and headers.
//
// Every component gets its own mesh in its local frame (as a naive exporter writes it, so
// that similarity mapping has to find the sharing); `share_exact_repeats` instead shares
// byte-identical geometry the way IFC mapped items do. Repeats are placed by translation,
// 90-degree rotations (branches, risers, bends) and arbitrary rotations (zones turned in
// plan); some are nearly identical: re-tessellated (other segment counts) or perturbed by
// 0.1-0.5 mm per vertex. A fraction of rotated components have their rotation baked into the
// vertices with a translation-only transform, as exporters that triangulate in world
// orientation do, so a mapper must find rotations too.
//
// Ground truth (GeneratorTruth, also in the model's "MepackGenerator" properties): the number
// of distinct part designs (kind + dimensions, whatever the tessellation, perturbation or
// rotation), and the number of distinct exact geometries.
//
// Determinism: the same options give the same model on any machine and thread count. All
// randomness comes from splitmix64/xoshiro256** streams (never std:: distributions, whose
// output differs between standard libraries); each zone draws from its own stream, so zones
// are laid out in parallel and concatenated in order.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "assets/generator/shapes.h"
#include "pipeline/model.h"

namespace mepack {

enum class GeneratorPreset : uint8_t {
  Tiny,     // one small zone with a pump: a few dozen components, for tests
  Checkin,  // ~1,400 components, ~210,000 triangles: the paper's airport check-in island (Fig. 10c)
  Station,  // ~100,000+ components, ~10 million triangles: the paper's Hedong metro station
};

struct GeneratorOptions {
  GeneratorPreset preset = GeneratorPreset::Tiny;
  uint64_t seed = 1;
  double scale = 1.0;  // multiplies the number of zones (station: 0.1x, 0.3x, 1x, 3x growth curves)
  bool share_exact_repeats = false;  // share byte-identical meshes as IFC mapped items do
  bool ground_truth_properties = false;  // add "MepackGroundTruth.DesignId" to every component
  double retessellated_fraction = -1;    // of components; < 0: the preset's default
  double perturbed_fraction = -1;        // of components; < 0: the preset's default
  double baked_rotation_fraction = -1;   // of rotated components; < 0: the preset's default
  VertexSharing sharing = VertexSharing::SplitAtHardEdges;
  ShapeNormals normals = ShapeNormals::None;
  int threads = 0;  // 0: all hardware threads; output is identical for any count
};

struct GeneratorTruth {
  size_t components = 0;
  size_t part_designs = 0;       // distinct designs: what an ideal similarity mapper keeps
  size_t design_materials = 0;   // distinct (design, material) pairs: the same, keeping materials apart
  size_t exact_geometries = 0;   // distinct byte-identical vertex/index arrays
  size_t retessellated = 0;      // components drawn with another segment count
  size_t perturbed = 0;          // components with 0.1-0.5 mm vertex noise
  size_t baked_rotations = 0;    // components whose rotation is in their vertices
  size_t arbitrary_rotations = 0;  // components rotated by a non-multiple of 90 degrees
};

// Parses "tiny", "checkin", "station"; false for anything else.
bool parseGeneratorPreset(const std::string& name, GeneratorPreset& preset);
const char* generatorPresetName(GeneratorPreset preset);

// Builds the model. The result passes checkModel(). `truth`, when given, receives the counts.
Model generateMepModel(const GeneratorOptions& options, GeneratorTruth* truth = nullptr);

// A 22-character IFC GlobalId (IFC base64 alphabet 0-9A-Za-z_$) derived from two 64-bit words.
std::string ifcGlobalId(uint64_t high, uint64_t low);

}  // namespace mepack
