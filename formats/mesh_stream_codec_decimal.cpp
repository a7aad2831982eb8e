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

double DecimalAxis::lo() const { return decimalValue(lo_k, lo_d); }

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
    DecimalAxis x;
    const uint64_t lo_code = r.varint();
    if (r.failed()) return Status::error("mesh stream: truncated position grid");
    if (lo_code > kMaxGridVarint) return Status::error("mesh stream: position grid value above 2^53");
    x.lo_d = int(lo_code & 15);
    x.lo_k = unzigzag64(lo_code >> 4);
    if (bits[a]) {
      const uint64_t extent_code = r.varint(), gap = r.varint();
      if (r.failed()) return Status::error("mesh stream: truncated position grid");
      if (extent_code > kMaxGridVarint) return Status::error("mesh stream: position grid value above 2^53");
      const uint64_t top = (uint64_t(1) << bits[a]) - 1;
      if (gap >= top) return Status::error("mesh stream: position grid with no interval");
      x.extent_d = int(extent_code & 15);
      x.extent_k = int64_t(extent_code >> 4);
      x.intervals = uint32_t(top - gap);
    }
    lo[a] = x.lo();
    step[a] = x.step();
  }
  return {};
}

}  // namespace mepack
