// Unit-normal compression: the paper's spherical mapping and octahedral mappings.
//
// Spherical (the paper's section 4.3.1, Figure 6): lon = atan2(z, x), lat = arccos(y), each
// normalised to 0..1 and mapped to 0..PackSize with PackSize = 255: two bytes a normal.
// Octahedral (Cigolle et al., "A Survey of Efficient Representations for Independent Unit
// Vectors", JCGT 2014): the normal is projected onto the octahedron |x|+|y|+|z| = 1, the lower
// half folded over the upper, and the two remaining coordinates stored as signed fixed point
// (round(x * (2^(bits-1) - 1)), so 0 and +-1 are exact). The encoder tries the four nearest
// grid points and keeps the one that decodes closest ("precise" variant of the survey).
#pragma once

#include <cstddef>
#include <cstdint>

namespace mepack {

enum class NormalCodec : uint8_t {
  Spherical8 = 0,  // the paper's mapping, 8 + 8 bits
  Oct8 = 1,        // octahedral, 8 + 8 bits
  Oct12 = 2,       // octahedral, 12 + 12 bits
};

// Bits of each of the two stored codes (8 or 12).
int normalCodecBits(NormalCodec codec);
const char* normalCodecName(NormalCodec codec);  // "spherical", "oct8", "oct12"
// Parses a name as printed by normalCodecName; false when unknown.
bool parseNormalCodec(const char* name, NormalCodec& out);

// Encodes one normal (need not be exactly unit length; a zero vector encodes as +Y) into two
// codes, each < 2^normalCodecBits(codec).
void encodeNormal(NormalCodec codec, const float normal[3], uint32_t& u, uint32_t& v);
// Decodes two codes into a unit normal. Codes out of range are masked, never read past anything.
void decodeNormal(NormalCodec codec, uint32_t u, uint32_t v, float normal[3]);

struct NormalErrorStats {
  size_t count = 0;           // normals measured (zero vectors skipped)
  double mean_degrees = 0;    // mean angle between input and decoded normal
  double max_degrees = 0;     // largest such angle
};

// Angular error of encode+decode over `count` normals stored as x, y, z floats.
NormalErrorStats measureNormalError(NormalCodec codec, const float* normals, size_t count);

}  // namespace mepack
