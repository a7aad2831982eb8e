// Position grids with decimal bounds (geometry stream version 5,
// docs/extensions/MEPACK_mesh_compression.md "Bit-stream layout (version 5)").
//
// Versions 2-4 send each axis's grid as two float32s, the lower bound and the step: about 20
// bytes of nearly random bits a stream, a quarter of the mesh block on models of many small
// parts (docs/codecs.md, session 6). CAD parts are mostly drawn in round millimetres or inches,
// so the lower bound and the extent of an axis are usually short decimals up to float noise.
// Version 5 sends them as decimals k / 10^d in a varint each (one or two bytes for 0.04 or
// 0.775) and the step as a number of intervals over the extent; the encoder moves each bound
// by at most a small share of the step to reach the shortest decimal near it (the grid's error
// is measured afterwards) and keeps the exact bounds where that share would break the tolerance.
#pragma once

#include <cstdint>

#include "formats/byte_io.h"
#include "formats/result.h"

namespace mepack {

// Largest |k| of a decimal (the varints stay below 2^53, exact in a JavaScript number).
constexpr int64_t kMaxDecimalMantissa = (int64_t(1) << 48) - 1;
constexpr int kMaxDecimalDigits = 15;

// One axis of a version-5 grid: code q decodes to float(lo() + q * step()), in double precision.
struct DecimalAxis {
  int64_t lo_k = 0;       // lower bound lo_k / 10^lo_d
  int lo_d = 0;
  int64_t extent_k = 0;   // extent extent_k / 10^extent_d (>= 0), only when the axis has bits
  int extent_d = 0;
  uint32_t intervals = 0; // the extent in steps, 1 .. 2^bits - 1 (0 with 0 bits)
  // Version 6: the lower bound is minus half the extent (a part centred on its origin, as most
  // fittings and boxes are drawn), which the stream then leaves out; lo() is -extent / 2.
  bool centered = false;
  double lo() const;
  double step() const;  // extent / intervals, 0 with 0 intervals
};

// k / 10^d in double precision (the division is correctly rounded, so both decoders agree).
double decimalValue(int64_t k, int d);

// The decimal with the fewest digits (then the smallest |k|) within `delta` of v: d = 0, 1, ...
// up to kMaxDecimalDigits; false when none has |k| <= kMaxDecimalMantissa.
bool nearestShortDecimal(double v, double delta, int64_t& k, int& d);

// The grid of an axis whose referenced coordinates span [lo, hi], spread over `intervals`
// steps (0: the axis has no bits, only lo counts): lo and the extent each moved by at most
// `delta` to a short decimal (delta 0: as close as the decimals allow, about 2^-36 relative).
DecimalAxis decimalAxis(double lo, double hi, uint32_t intervals, double delta);

// Whether lo_k / 10^lo_d equals minus half of extent_k / 10^extent_d exactly (as rationals, so
// that -extent / 2 in double precision is the same double as the decimal lower bound).
bool centeredDecimal(const DecimalAxis& axis);

// Version 6 (docs/extensions/MEPACK_mesh_compression.md, "Bit-stream layout (version 6)"): the
// three position-bits bytes carry kCenteredAxis on an axis with bits whose lower bound is minus
// half its extent; such an axis sends no lower bound. Otherwise as version 5.
constexpr uint8_t kCenteredAxis = 0x80;
void writeBitsAndDecimalAxesV6(ByteWriter& w, const int bits[3], const DecimalAxis axes[3]);
// Reads the bits bytes and the grid that writeBitsAndDecimalAxesV6 wrote; checks the ranges.
Status readBitsAndDecimalAxesV6(ByteReader& r, int bits[3], double lo[3], double step[3]);

// Per axis: varint zigzag(lo_k) * 16 + lo_d; with bits: varint extent_k * 16 + extent_d, then
// varint (2^bits - 1) - intervals.
void writeDecimalAxes(ByteWriter& w, const int bits[3], const DecimalAxis axes[3]);
// Reads what writeDecimalAxes wrote for the given bits; checks the ranges.
Status readDecimalAxes(ByteReader& r, const int bits[3], double lo[3], double step[3]);

}  // namespace mepack
