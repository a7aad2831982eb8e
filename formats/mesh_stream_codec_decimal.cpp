#include "formats/mesh_stream_codec_decimal.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

namespace mepack {

namespace {

// Written as literals (exact doubles up to 10^22), not computed, so no pow() rounding enters.
constexpr double kPow10[kMaxDecimalDigits + 1] = {1e0, 1e1, 1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                                  1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15};
// Varints of this grid stay below 2^53 (a JavaScript number holds them exactly).
constexpr uint64_t kMaxGridVarint = (uint64_t(1) << 53) - 1;

uint64_t zigzag64(int64_t v) { return v >= 0 ? uint64_t(v) * 2 : uint64_t(-(v + 1)) * 2 + 1; }
int64_t unzigzag64(uint64_t z) { return (z & 1) ? -int64_t(z >> 1) - 1 : int64_t(z >> 1); }

}  // namespace

double decimalValue(int64_t k, int d) { return double(k) / kPow10[d]; }

double DecimalAxis::lo() const { return centered ? -(decimalValue(extent_k, extent_d) * 0.5) : decimalValue(lo_k, lo_d); }

double DecimalAxis::step() const { return intervals ? decimalValue(extent_k, extent_d) / double(intervals) : 0.0; }

bool nearestShortDecimal(double v, double delta, int64_t& k, int& d) {
  if (!std::isfinite(v)) return false;
  for (d = 0; d <= kMaxDecimalDigits; ++d) {
    const double scaled = std::round(v * kPow10[d]);
    if (!(std::fabs(scaled) <= double(kMaxDecimalMantissa))) return false;  // more digits only grow k
    k = int64_t(scaled);
    if (std::fabs(decimalValue(k, d) - v) <= delta) return true;
  }
  return false;
}

DecimalAxis decimalAxis(double lo, double hi, uint32_t intervals, double delta) {
  DecimalAxis axis;
  axis.intervals = intervals;
  // Bounds near 0 are float noise of a rotation (1e-7 for 0): delta is at least 2^-36 of the
  // larger bound, so that an exact request still ends within a few digits.
  const double floor_delta = std::ldexp(std::max(std::fabs(lo), std::fabs(hi)), -36);
  const double wanted = std::max(delta, floor_delta);
  if (!nearestShortDecimal(lo, wanted, axis.lo_k, axis.lo_d)) axis.lo_d = -1;
  if (intervals && axis.lo_d >= 0 && !nearestShortDecimal(hi - axis.lo(), wanted, axis.extent_k, axis.extent_d)) {
    axis.lo_d = -1;
  }
  return axis;
}

bool centeredDecimal(const DecimalAxis& axis) {
  if (!axis.intervals || axis.lo_d < 0 || axis.lo_k >= 0) return false;
  // 2 lo_k 10^extent_d == -extent_k 10^lo_d, scaled to a common number of digits without overflow.
  uint64_t lhs = uint64_t(-axis.lo_k) * 2, rhs = uint64_t(axis.extent_k);
  const uint64_t limit = uint64_t(1) << 59;
  for (int d = axis.lo_d; d < axis.extent_d; ++d) {
    if (lhs > limit) return false;
    lhs *= 10;
  }
  for (int d = axis.extent_d; d < axis.lo_d; ++d) {
    if (rhs > limit) return false;
    rhs *= 10;
  }
  return lhs == rhs;
}

void writeBitsAndDecimalAxesV6(ByteWriter& w, const int bits[3], const DecimalAxis axes[3]) {
  for (int a = 0; a < 3; ++a) w.u8(uint8_t(bits[a] | (axes[a].centered ? kCenteredAxis : 0)));
  for (int a = 0; a < 3; ++a) {
    const DecimalAxis& x = axes[a];
    if (!x.centered) w.varint(zigzag64(x.lo_k) * 16 + uint64_t(x.lo_d));
    if (bits[a]) {
      w.varint(uint64_t(x.extent_k) * 16 + uint64_t(x.extent_d));
      w.varint(((uint64_t(1) << bits[a]) - 1) - x.intervals);
    }
  }
}

namespace {

// One axis's grid after its bits (versions 5 and 6; version 6 leaves the lower bound of a
// centred axis out).
Status readDecimalAxis(ByteReader& r, int bits, bool centered, double& lo, double& step) {
  DecimalAxis x;
  x.centered = centered;
  if (!centered) {
    const uint64_t lo_code = r.varint();
    if (r.failed()) return Status::error("mesh stream: truncated position grid");
    if (lo_code > kMaxGridVarint) return Status::error("mesh stream: position grid value above 2^53");
    x.lo_d = int(lo_code & 15);
    x.lo_k = unzigzag64(lo_code >> 4);
  }
  if (bits) {
    const uint64_t extent_code = r.varint(), gap = r.varint();
    if (r.failed()) return Status::error("mesh stream: truncated position grid");
    if (extent_code > kMaxGridVarint) return Status::error("mesh stream: position grid value above 2^53");
    const uint64_t top = (uint64_t(1) << bits) - 1;
    if (gap >= top) return Status::error("mesh stream: position grid with no interval");
    x.extent_d = int(extent_code & 15);
    x.extent_k = int64_t(extent_code >> 4);
    x.intervals = uint32_t(top - gap);
  }
  lo = x.lo();
  step = x.step();
  return {};
}

}  // namespace

Status readBitsAndDecimalAxesV6(ByteReader& r, int bits[3], double lo[3], double step[3]) {
  bool centered[3];
  for (int a = 0; a < 3; ++a) {
    const uint8_t b = r.u8();
    if (r.failed()) return Status::error("mesh stream: truncated header");
    bits[a] = b & 0x1f;
    centered[a] = b & kCenteredAxis;
    if (bits[a] > 24) return Status::error("mesh stream: position bits above 24");
    if (b & 0x60) return Status::error("mesh stream: reserved position bits set");
    if (centered[a] && !bits[a]) return Status::error("mesh stream: centred axis without bits");
  }
  for (int a = 0; a < 3; ++a) {
    if (Status st = readDecimalAxis(r, bits[a], centered[a], lo[a], step[a]); !st.ok()) return st;
  }
  return {};
}

void writeDecimalAxes(ByteWriter& w, const int bits[3], const DecimalAxis axes[3]) {
  for (int a = 0; a < 3; ++a) {
    const DecimalAxis& x = axes[a];
    w.varint(zigzag64(x.lo_k) * 16 + uint64_t(x.lo_d));
    if (bits[a]) {
      w.varint(uint64_t(x.extent_k) * 16 + uint64_t(x.extent_d));
      w.varint(((uint64_t(1) << bits[a]) - 1) - x.intervals);
    }
  }
}

Status readDecimalAxes(ByteReader& r, const int bits[3], double lo[3], double step[3]) {
  for (int a = 0; a < 3; ++a) {
    if (Status st = readDecimalAxis(r, bits[a], false, lo[a], step[a]); !st.ok()) return st;
  }
  return {};
}

}  // namespace mepack
