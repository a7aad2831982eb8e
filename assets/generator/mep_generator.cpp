#include "assets/generator/mep_generator.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <utility>
#include <vector>

#include "pipeline/mesh_geometry.h"
#include "pipeline/parallel.h"

namespace mepack {
namespace {

constexpr double kPi = 3.14159265358979323846;

// ---- randomness: splitmix64 to seed, xoshiro256** to draw (Blackman & Vigna) ---------------
uint64_t splitmix64(uint64_t& state) {
  uint64_t z = (state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

uint64_t hash64(uint64_t a, uint64_t b) {
  uint64_t s = a * 0x9E3779B97F4A7C15ull ^ b;
  splitmix64(s);
  return splitmix64(s);
}

class Rng {
 public:
  explicit Rng(uint64_t seed) {
    for (uint64_t& w : s_) w = splitmix64(seed);
  }
  uint64_t next() {
    uint64_t result = rotl(s_[1] * 5, 7) * 9;
    uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }
  double uniform() { return double(next() >> 11) * (1.0 / 9007199254740992.0); }  // [0, 1)
  double range(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  int below(int n) { return int((next() >> 33) % uint64_t(n)); }
  bool chance(double p) { return uniform() < p; }

 private:
  static uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  uint64_t s_[4];
};

// ---- catalogue: what a part is ----------------------------------------------------------------
enum class Kind : uint8_t {
  Pipe, Elbow, Tee, Reducer, Flange, Valve, Pump, Duct, DuctBend, CableTray, LightFixture,
  PipeHanger, TrapezeHanger, AirTerminal, SprinklerHead, FanCoil
};

// A part design: kind and dimensions (metres). Components of one design differ only in
// placement, tessellation and noise: an ideal similarity mapper stores each design once.
struct Design {
  Kind kind = Kind::Pipe;
  int option = 0;               // DN, valve kind, light type, ...
  std::array<double, 6> p{};    // kind-specific dimensions
};

std::array<int64_t, 8> designKey(const Design& d) {
  std::array<int64_t, 8> key{int64_t(d.kind), d.option};
  for (int k = 0; k < 6; ++k) key[2 + k] = std::llround(d.p[k] * 1e4);  // 0.1 mm
  return key;
}

// Steel pipe outside diameters (EN 10255 / ISO 65 series), metres, by DN.
double pipeOuterDiameter(int dn) {
  switch (dn) {
    case 15: return 0.0213;
    case 20: return 0.0269;
    case 25: return 0.0337;
    case 32: return 0.0424;
    case 40: return 0.0483;
    case 50: return 0.0603;
    case 65: return 0.0761;
    case 80: return 0.0889;
    case 100: return 0.1143;
    case 125: return 0.1397;
    case 150: return 0.1683;
    default: return 0.2191;
  }
}
double pipeWall(int dn) { return dn <= 50 ? 0.0029 : dn <= 100 ? 0.0036 : 0.0045; }

// Facets as an exporter with a chord tolerance produces: more for larger sections.
int roundSegments(double radius) { return radius < 0.025 ? 12 : radius < 0.05 ? 16 : radius < 0.1 ? 24 : 32; }

// `coarse_supports`: hangers with half the facets, as a station model's supports library has.
ShapeOptions shapeOptionsFor(const Design& d, bool alternative, bool coarse_supports, VertexSharing sharing,
                             ShapeNormals normals) {
  ShapeOptions o;
  o.sharing = sharing;
  o.normals = normals;
  double radius = 0.05;
  double angle = 90;
  switch (d.kind) {
    case Kind::Pipe: case Kind::PipeHanger: radius = d.p[0]; break;
    case Kind::Elbow: radius = d.p[0]; angle = d.p[2]; break;
    case Kind::Tee: case Kind::Reducer: radius = d.p[0]; break;
    case Kind::Flange: radius = d.p[0] * 0.5; break;
    case Kind::Valve: radius = d.p[0]; break;
    case Kind::Pump: radius = d.p[0]; break;
    case Kind::DuctBend: angle = d.p[3]; break;
    default: break;
  }
  o.segments_around = roundSegments(radius);
  if (coarse_supports && d.kind == Kind::PipeHanger) o.segments_around = std::max(8, o.segments_around / 2);
  o.segments_bend = std::max(2, int(std::lround(angle / 90.0 * o.segments_around * 0.75)));
  o.segments_along = 1;
  if (alternative) {
    // Another exporter setting: four more facets around, two more along bends, straight parts
    // split once along their length.
    o.segments_around += 4;
    o.segments_bend += 2;
    o.segments_along = 2;
  }
  return o;
}

Primitive buildDesign(const Design& d, const ShapeOptions& o) {
  const auto& p = d.p;
  switch (d.kind) {
    case Kind::Pipe: return makePipe({p[0], p[1], p[2]}, o);
    case Kind::Elbow: return makeElbow({p[0], p[1], p[2], p[3]}, o);
    case Kind::Tee: return makeTee({p[0], p[1], p[2], p[3]}, o);
    case Kind::Reducer: return makeReducer({p[0], p[1], p[2], p[3]}, o);
    case Kind::Flange: return makeFlange({p[0], p[1], p[2], int(p[3]), p[4], p[5]}, o);
    case Kind::Valve: return makeValve({d.option == 1 ? ValveKind::Ball : ValveKind::Gate, p[0], p[1], p[2], p[3]}, o);
    case Kind::Pump: return makePump({p[0], p[1], p[2], p[3], p[4], 0.04}, o);
    case Kind::Duct: return makeDuct({p[0], p[1], p[2], p[3]}, o);
    case Kind::DuctBend: return makeDuctBend({p[0], p[1], p[2], p[3], p[4]}, o);
    case Kind::CableTray: return makeCableTray({p[0], p[1], p[2], 0.0015}, o);
    case Kind::LightFixture: return makeLightFixture({p[0], p[1], p[2], 0.012, 0.02}, o);
    case Kind::PipeHanger: return makeHanger({p[0], 0.008, p[2], p[1]}, o);
    case Kind::TrapezeHanger: {
      // Strut channel under the carried item and two threaded rods up to the slab.
      double width = p[0], rod = p[1];
      Primitive t = makeBox({width, 0.041, 0.041}, o);
      ShapeOptions thin = o;
      thin.segments_around = 6;
      Primitive r = makePipe({0.005, rod, 0}, thin);
      const Transform up = {1, 0, 0, 0, 0, 0, -1, 0, 0, 1, 0, 0, 0, 0, 0, 1};
      for (double x : {-width / 2 + 0.03, width / 2 - 0.03}) {
        Transform tr = up;
        tr[12] = x;
        appendPrimitive(t, r, tr);
      }
      return t;
    }
    case Kind::AirTerminal: {
      // Square diffuser face at the ceiling (y in [-0.03, 0]) and a neck box above it.
      double face = p[0];
      Primitive t = makeBox({face, 0.03, face}, o);
      for (size_t v = 0; v < t.vertexCount(); ++v) t.positions[v * 3 + 1] -= 0.015f;
      Primitive neck = makeBox({p[1], p[2], p[1]}, o);
      appendPrimitive(t, neck, translation(0, p[2] / 2 - 0.005, 0));
      return t;
    }
    case Kind::SprinklerHead: {
      // Pendant head along +Z: threaded body, frame and deflector (a flat cone).
      ShapeOptions small = o;
      small.segments_around = std::max(6, o.segments_around / 2);
      Primitive h = makePipe({0.0125, 0.03, 0}, small);
      appendPrimitive(h, makePipe({0.006, 0.028, 0}, small), translation(0, 0, 0.029));
      appendPrimitive(h, makeCone({0.0165, 0.006}, small), translation(0, 0, 0.055));
      return h;
    }
    case Kind::FanCoil: {
      Primitive f = makeBox({p[0], p[1], p[2]}, o);
      appendPrimitive(f, makeBox({p[0] * 0.8, p[1] * 0.6, 0.12}, o), translation(0, 0, p[2] / 2 + 0.055));
      return f;
    }
  }
  return {};
}

// ---- systems and materials --------------------------------------------------------------------
enum System : uint8_t { kChwSupply, kChwReturn, kSprinkler, kSupplyAir, kPower, kLighting, kSupports, kCondenser, kSystemCount };

struct SystemInfo {
  const char* name;
  const char* material;
  std::array<float, 4> color;
  float metallic, roughness;
};
const SystemInfo kSystems[kSystemCount] = {
    {"Chilled Water Supply", "CHW Supply - Blue", {0.10f, 0.30f, 0.80f, 1}, 0.3f, 0.5f},
    {"Chilled Water Return", "CHW Return - Light Blue", {0.35f, 0.65f, 0.95f, 1}, 0.3f, 0.5f},
    {"Sprinkler", "Fire Protection - Red", {0.80f, 0.08f, 0.08f, 1}, 0.3f, 0.5f},
    {"Supply Air", "Galvanised Steel Duct", {0.62f, 0.68f, 0.74f, 1}, 0.7f, 0.4f},
    {"Power Distribution", "Galvanised Cable Tray", {0.55f, 0.56f, 0.57f, 1}, 0.8f, 0.35f},
    {"Lighting", "Luminaire White", {0.95f, 0.95f, 0.92f, 1}, 0.0f, 0.6f},
    {"Supports", "Steel - Dark Grey", {0.28f, 0.29f, 0.31f, 1}, 0.6f, 0.5f},
    {"Condenser Water", "Condenser Water - Green", {0.15f, 0.55f, 0.30f, 1}, 0.3f, 0.5f},
};
// Extra materials beyond the system colours.
enum ExtraMaterial : uint8_t { kValveMaterial = kSystemCount, kPumpMaterial, kUnitMaterial, kMaterialCount };

std::vector<Material> makeMaterials() {
  std::vector<Material> m;
  for (const SystemInfo& s : kSystems) m.push_back({s.material, s.color, s.metallic, s.roughness, false});
  m.push_back({"Valve - Cast Iron Red", {0.60f, 0.10f, 0.08f, 1}, 0.4f, 0.5f, false});
  m.push_back({"Pump - Enamel Blue", {0.10f, 0.25f, 0.55f, 1}, 0.3f, 0.4f, false});
  m.push_back({"Equipment - Off White", {0.85f, 0.84f, 0.78f, 1}, 0.1f, 0.6f, false});
  return m;
}

// ---- layout -----------------------------------------------------------------------------------
// One component as the layout places it: design, zone-composed transform, system, material.
struct Placement {
  Design design;
  Transform transform;
  uint8_t system;
  uint8_t material;
  uint16_t storey;
};

Transform frame(const Vec3& x, const Vec3& y, const Vec3& z, const Vec3& origin) {
  return {x[0], x[1], x[2], 0, y[0], y[1], y[2], 0, z[0], z[1], z[2], 0, origin[0], origin[1], origin[2], 1};
}

// Local +Z along d, local +Y as close to world up as possible (stems and tray openings up).
Transform along(const Vec3& d, const Vec3& origin) {
  Vec3 up = std::fabs(d[1]) > 0.9 ? Vec3{0, 0, d[1] > 0 ? -1.0 : 1.0} : Vec3{0, 1, 0};
  Vec3 x = normalized(cross(up, d));
  Vec3 y = cross(d, x);
  return frame(x, y, d, origin);
}

// Elbow / bend frame: the part starts at `start` heading d1 and turns towards d2.
Transform turning(const Vec3& d1, const Vec3& d2, const Vec3& start) { return frame(d2, cross(d1, d2), d1, start); }

// Local +Z along the run d, branch (local +X) along b.
Transform branching(const Vec3& d, const Vec3& b, const Vec3& origin) { return frame(b, cross(d, b), d, origin); }

Vec3 at(const Vec3& p, const Vec3& d, double s) { return add(p, scale(d, s)); }

struct PresetParams {
  double ceiling = 3.0, slab = 4.2;
  int pumps = 2;
  int trays = 2;
  double light_step = 3.0;       // luminaire grid, metres
  bool coarse_supports = false;  // hangers with half the facets
  double retessellated = 0.08, perturbed = 0.10, baked = 0.25;
};

struct ZoneSpec {
  int index = 0;
  uint16_t storey = 0;
  Vec3 origin{0, 0, 0};
  double angle_degrees = 0;
  double length = 24, width = 12;
  double ceiling = 3.0;  // suspended ceiling height above the floor
  double slab = 4.2;     // soffit of the slab above at x = 0, where hangers are fixed
  double slab_slope = 0; // rise of the soffit per metre along x (a sloping hall roof)
  bool plant = false;
  bool services = true;
  int light_type = 0;
  int trays = 2;
  uint64_t seed = 0;
};

class ZoneBuilder {
 public:
  ZoneBuilder(const ZoneSpec& zone, const PresetParams& preset, std::vector<Placement>& out)
      : zone_(zone), preset_(preset), out_(out), rng_(zone.seed) {
    preset_.ceiling = zone.ceiling;
    preset_.slab = zone.slab;
    slope_ = zone.slab_slope;
    double a = zone.angle_degrees * kPi / 180.0;
    double c = std::cos(a), s = std::sin(a);
    if (zone.angle_degrees == 0) c = 1, s = 0;
    to_world_ = {c, 0, -s, 0, 0, 1, 0, 0, s, 0, c, 0, zone.origin[0], zone.origin[1], zone.origin[2], 1};
  }

  void build() {
    if (zone_.services) {
      lights();
      for (int k = 0; k < zone_.trays; ++k) cableTray(k);
      supplyDuct();
      chilledWater();
      sprinklers();
    }
    if (zone_.plant) plant();
  }

 private:
  void place(const Design& d, const Transform& local, System system, int material = -1) {
    out_.push_back({d, multiply(to_world_, local), uint8_t(system), uint8_t(material < 0 ? int(system) : material),
                    zone_.storey});
  }

  // Soffit height over zone-local x: hangers are cut to it, so a sloping roof makes every rod differ.
  double slabAt(double x) const { return preset_.slab + slope_ * x; }

  // ---- piping -------------------------------------------------------------------------------
  static double radius(int dn) { return pipeOuterDiameter(dn) / 2; }
  static double elbowRadius(int dn) { return 1.5 * pipeOuterDiameter(dn); }

  void pipe(System sys, const Vec3& a, const Vec3& d, double length, int dn) {
    if (length < 0.02) return;
    double len = std::round(length * 1000.0) / 1000.0;  // cut to the millimetre, as fabricated
    // Mains from DN65 up are exported hollow (IfcCircleHollowProfileDef), small bore solid.
    Design g{Kind::Pipe, dn, {radius(dn), len, dn >= 65 ? radius(dn) - pipeWall(dn) : 0}};
    place(g, along(d, a), sys);
  }
  void elbow(System sys, const Vec3& start, const Vec3& d1, const Vec3& d2, int dn) {
    Design g{Kind::Elbow, dn, {radius(dn), elbowRadius(dn), 90, 0}};
    place(g, turning(d1, d2, start), sys);
  }
  // Tee centred on `centre` of the run along d; branch towards b. Returns the half run length.
  double tee(System sys, const Vec3& centre, const Vec3& d, const Vec3& b, int dn, int branch_dn) {
    double half = 1.1 * radius(dn) + 0.6 * radius(branch_dn) + 0.02;
    Design g{Kind::Tee, dn * 1000 + branch_dn, {radius(dn), 2 * half, radius(branch_dn), teeBranchLength(dn)}};
    place(g, branching(d, b, at(centre, d, -half)), sys);
    return half;
  }
  static double teeBranchLength(int dn) { return 1.1 * radius(dn) + 0.03; }
  double reducer(System sys, const Vec3& a, const Vec3& d, int dn, int dn2) {
    double len = std::round(1.5 * pipeOuterDiameter(dn) * 1000) / 1000;
    Design g{Kind::Reducer, dn * 1000 + dn2, {radius(dn), radius(dn2), len, 0.2 * len}};
    place(g, along(d, a), sys);
    return len;
  }
  static double flangeThickness(int dn) { return dn <= 50 ? 0.016 : dn <= 100 ? 0.02 : 0.024; }
  double flange(System sys, const Vec3& a, const Vec3& d, int dn) {
    double od = pipeOuterDiameter(dn);
    double outer = 0.5 * od + 0.045 + 0.1 * od;
    int bolts = dn <= 50 ? 4 : dn <= 150 ? 8 : 12;
    Design g{Kind::Flange, dn, {outer, 0.5 * od - pipeWall(dn), flangeThickness(dn), double(bolts), dn <= 50 ? 0.007 : 0.009,
                                outer - 0.022}};
    place(g, along(d, a), sys);
    return flangeThickness(dn);
  }
  static double valveLength(int dn, bool ball) {
    return ball ? 0.07 + 1.2 * pipeOuterDiameter(dn) : 0.12 + 1.6 * pipeOuterDiameter(dn);
  }
  double valve(System sys, const Vec3& a, const Vec3& d, int dn, bool ball) {
    double r = radius(dn), len = valveLength(dn, ball);
    double hw = ball ? 0.08 + 1.5 * r : 0.06 + 1.2 * r;
    Design g{Kind::Valve, ball ? 1 : 0, {r, len, hw, 2.2 * r + 0.1 + (ball ? 0 : 0.6 * r)}};
    place(g, along(d, a), sys, kValveMaterial);
    return len;
  }
  // Flange, valve, flange; returns the total length.
  double flangedValve(System sys, const Vec3& a, const Vec3& d, int dn) {
    double s = flange(sys, a, d, dn);
    s += valve(sys, at(a, d, s), d, dn, false);
    s += flange(sys, at(a, d, s), d, dn);
    return s;
  }
  void pipeHanger(const Vec3& p, const Vec3& d, int dn) {
    double rod = std::round((slabAt(p[0]) - p[1] - radius(dn) - 0.008) * 100) / 100;  // rods cut to the cm
    Design g{Kind::PipeHanger, dn, {radius(dn), rod, dn >= 65 ? 0.006 : 0.005}};
    place(g, along(d, p), kSupports);
  }
  // Strut channel across the run (local X of `along` is horizontal and across d) on two rods.
  void trapeze(const Vec3& p, const Vec3& d, double width, double bottom_y) {
    double rod = std::round((slabAt(p[0]) - bottom_y) * 100) / 100;
    Design g{Kind::TrapezeHanger, 0, {std::round(width * 100) / 100, rod}};
    place(g, along(d, {p[0], bottom_y - 0.0205, p[2]}), kSupports);
  }

  // Chilled-water supply and return mains with branches to fan-coil units and a riser.
  void chilledWater() {
    const Vec3 dx{1, 0, 0}, down{0, -1, 0}, toward{0, 0, -1};
    double L = zone_.length, W = zone_.width;
    int main_dn = rng_.chance(0.5) ? 100 : 80;
    int reduced_dn = main_dn == 100 ? 80 : 65;
    // Branches where the counters need them: irregular spacing, set out to 50 mm.
    std::vector<double> branches;
    std::vector<double> fcu_offsets;  // where each fan-coil unit sits, set out to 10 mm
    for (double xb = 2.0 + 0.05 * rng_.below(20); xb < L - 2.0; xb += 0.05 * (72 + rng_.below(60))) {
      branches.push_back(xb);
      fcu_offsets.push_back(W * 0.3 - 1.2 - 0.01 * rng_.below(80));
    }
    for (int circuit = 0; circuit < 2; ++circuit) {
      System sys = circuit == 0 ? kChwSupply : kChwReturn;
      // The return main runs 0.35 m further out and 0.25 m lower, so its branches pass under
      // the supply main.
      double y = preset_.ceiling + 0.7 - 0.25 * circuit, z = W * 0.3 + 0.35 * circuit;
      Vec3 p{0.4, y, z};
      double s = flangedValve(sys, p, dx, main_dn);
      double x = p[0] + s;
      int dn = main_dn;
      bool reduced = false;
      double next_hanger = x + 1.0;
      for (size_t k = 0; k < branches.size(); ++k) {
        double xb = branches[k] + 0.5 * circuit;
        double half = 1.1 * radius(dn) + 0.6 * radius(25) + 0.02;
        if (!reduced && xb > L * 0.55) {
          // Smaller main after the first branches: a concentric reducer before the next tee.
          double rl = 1.5 * pipeOuterDiameter(dn);
          pipe(sys, {x, y, z}, dx, xb - half - rl - 0.5 - x, dn);
          reducer(sys, {xb - half - rl - 0.5, y, z}, dx, dn, reduced_dn);
          x = xb - half - 0.5;
          dn = reduced_dn;
          reduced = true;
          half = 1.1 * radius(dn) + 0.6 * radius(25) + 0.02;
        }
        pipe(sys, {x, y, z}, dx, xb - half - x, dn);
        for (; next_hanger < xb - half - 0.2; next_hanger += 3.0) pipeHanger({next_hanger, y, z}, dx, dn);
        tee(sys, {xb, y, z}, dx, toward, dn, 25);
        x = xb + half;
        if (next_hanger < x + 0.2) next_hanger = x + 0.3;
        // Branch: pipe, ball valve, pipe, elbow down, drop to the fan-coil unit.
        Vec3 b{xb, y, z - teeBranchLength(dn)};
        double fcu_z = fcu_offsets[k];
        double valve_at = 0.35;
        pipe(sys, b, toward, valve_at, 25);
        double vl = valve(sys, at(b, toward, valve_at), toward, 25, true);
        double run = b[2] - vl - valve_at - fcu_z - elbowRadius(25);
        pipe(sys, at(b, toward, valve_at + vl), toward, run, 25);
        Vec3 e = at(b, toward, valve_at + vl + run);
        elbow(sys, e, toward, down, 25);
        Vec3 drop{e[0], e[1] - elbowRadius(25), e[2] - elbowRadius(25)};
        double unit_top = preset_.ceiling + 0.45;
        pipe(sys, drop, down, drop[1] - unit_top, 25);
        if (circuit == 0) {
          Design unit{Kind::FanCoil, 0, {1.0, 0.3, 0.6}};
          place(unit, translation(xb + 0.25, unit_top - 0.15, fcu_z - 0.1), kChwSupply, kUnitMaterial);
        }
      }
      // End of the main: elbow down into a riser to the floor below.
      double end = L - 0.5 - elbowRadius(dn);
      pipe(sys, {x, y, z}, dx, end - x, dn);
      for (; next_hanger < end - 0.2; next_hanger += 3.0) pipeHanger({next_hanger, y, z}, dx, dn);
      elbow(sys, {end, y, z}, dx, down, dn);
      pipe(sys, {end + elbowRadius(dn), y - elbowRadius(dn), z}, down, y - elbowRadius(dn), dn);
    }
  }

  // Sprinkler main along X with branch lines every 3 m, drops and pendant heads.
  void sprinklers() {
    const Vec3 dx{1, 0, 0}, down{0, -1, 0}, toward{0, 0, -1};
    double L = zone_.length, W = zone_.width;
    double y = preset_.slab - 0.15, z = W - 0.6;
    int main_dn = 65, line_dn = 32, drop_dn = 25;
    double x = 0.3;
    x += flangedValve(kSprinkler, {x, y, z}, dx, main_dn);
    double head_y = preset_.ceiling;
    // Lines at 2.7-3.3 m, heads moved off the luminaire grid in 10 mm steps: coordinated, so
    // irregular.
    for (double xb = 0.9 + 0.3 * rng_.below(4); xb < L - 0.5; xb += 0.1 * (27 + rng_.below(7))) {
      double half = 1.1 * radius(main_dn) + 0.6 * radius(line_dn) + 0.02;
      if (xb - half <= x) continue;
      pipe(kSprinkler, {x, y, z}, dx, xb - half - x, main_dn);
      if (xb - 0.75 - half > x) pipeHanger({xb - 0.75, y, z}, dx, main_dn);
      tee(kSprinkler, {xb, y, z}, dx, toward, main_dn, line_dn);
      x = xb + half;
      // Branch line: pieces between head tees; the last head hangs from an elbow.
      double zl = z - teeBranchLength(main_dn);
      int heads = std::max(1, int((W - 1.2) / 3.0));
      double line_half = 1.1 * radius(line_dn) + 0.6 * radius(drop_dn) + 0.02;
      double zcur = zl;
      for (int h = 0; h < heads; ++h) {
        double zh = z - 1.5 - 3.0 * h - 0.01 * rng_.below(31);
        bool last = h == heads - 1;
        double stop = last ? zh + elbowRadius(line_dn) : zh + line_half;
        pipe(kSprinkler, {xb, y, zcur}, toward, zcur - stop, line_dn);
        pipeHanger({xb, y, (zcur + stop) / 2}, toward, line_dn);
        Vec3 drop_top;
        if (last) {
          elbow(kSprinkler, {xb, y, stop}, toward, down, line_dn);
          drop_top = {xb, y - elbowRadius(line_dn), zh};
        } else {
          tee(kSprinkler, {xb, y, zh}, toward, down, line_dn, drop_dn);
          drop_top = {xb, y - teeBranchLength(line_dn), zh};
          zcur = zh - line_half;
        }
        double drop = drop_top[1] - head_y - 0.02;
        pipe(kSprinkler, drop_top, down, drop, drop_dn);
        place(Design{Kind::SprinklerHead, 68, {}}, along(down, {xb, head_y + 0.02, zh}), kSprinkler, kValveMaterial);
      }
    }
  }

  // Rectangular supply duct: main with take-offs to diffusers, an easy bend at the end.
  void supplyDuct() {
    const Vec3 dx{1, 0, 0}, down{0, -1, 0}, toward{0, 0, -1}, away{0, 0, 1};
    double L = zone_.length, W = zone_.width;
    double w = rng_.chance(0.5) ? 0.8 : 0.6, h = 0.4, wall = 0.0012;
    double y = preset_.ceiling + 0.25 + h / 2, z = W * 0.58;
    double bw = 0.4, bh = 0.25, bend_r = 0.3;
    double x = 0.3;
    for (double xt = 1.8 + 0.3 * rng_.below(4); xt < L - 3.0; xt += 0.6 * (6 + rng_.below(4))) {
      // Main segment up to the take-off, hung at its middle.
      Design seg{Kind::Duct, 0, {w, h, std::round((xt - x) * 1000) / 1000, wall}};
      place(seg, along(dx, {x, y, z}), kSupplyAir);
      trapeze({(x + xt) / 2, y, z}, dx, w + 0.2, y - h / 2);
      x = xt;
      // Take-off: branch duct towards -Z, hard bend down, drop, diffuser at the ceiling.
      double branch_len = 0.9;
      Vec3 b{xt + 0.3, y + (h - bh) / 2 - 0.02, z - w / 2};
      place(Design{Kind::Duct, 0, {bw, bh, branch_len, wall}}, along(toward, b), kSupplyAir);
      Vec3 e = at(b, toward, branch_len);
      place(Design{Kind::DuctBend, 0, {bh, bw, bend_r, 90, wall}}, turning(toward, down, e), kSupplyAir);
      Vec3 d0{e[0], e[1] - bend_r, e[2] - bend_r};
      double drop = std::round((d0[1] - preset_.ceiling - 0.1) * 1000) / 1000;
      place(Design{Kind::Duct, 0, {bw, bh, drop, wall}}, along(down, d0), kSupplyAir);
      place(Design{Kind::AirTerminal, 0, {0.6, 0.45, 0.12}}, translation(d0[0], preset_.ceiling, d0[2]), kSupplyAir);
    }
    // Last piece and an easy bend towards +Z, then a short stub.
    double end = L - 0.4 - 0.6;
    Design last{Kind::Duct, 0, {w, h, std::round((end - x) * 1000) / 1000, wall}};
    place(last, along(dx, {x, y, z}), kSupplyAir);
    place(Design{Kind::DuctBend, 1, {w, h, 0.6, 90, wall}}, turning(dx, away, {end, y, z}), kSupplyAir);
    place(Design{Kind::Duct, 0, {w, h, 1.2, wall}}, along(away, {end + 0.6, y, z + 0.6}), kSupplyAir);
  }

  // Cable trays in standard 3 m lengths on trapeze hangers every 1.5 m.
  void cableTray(int k) {
    const Vec3 dx{1, 0, 0};
    double w = k == 0 ? 0.3 : 0.45, h = 0.06;
    double y = preset_.slab - 0.25 - 0.15 * k, z = 0.6 + 0.6 * k;
    double x = 0.3, end = zone_.length - 0.3;
    while (x < end - 0.01) {
      double len = std::min(3.0, end - x);
      place(Design{Kind::CableTray, 0, {w, h, std::round(len * 1000) / 1000}}, along(dx, {x, y, z}), kPower);
      x += len;
    }
    for (double xh = 0.75; xh < end; xh += 1.5) trapeze({xh, y, z}, dx, w + 0.15, y);
  }

  // Luminaires on a square ceiling grid.
  void lights() {
    double step = preset_.light_step;
    Design panel = zone_.light_type == 0 ? Design{Kind::LightFixture, 0, {0.6, 0.6, 0.08}}
                                         : Design{Kind::LightFixture, 1, {0.3, 1.2, 0.07}};
    for (double x = step / 2; x < zone_.length; x += step)
      for (double z = step / 2; z < zone_.width; z += step) place(panel, translation(x, preset_.ceiling, z), kLighting);
  }

  // Plant: end-suction pumps with flanged valves, a discharge header above and suction lines.
  void plant() {
    const Vec3 dx{1, 0, 0}, up{0, 1, 0}, away{0, 0, 1};
    int pumps = preset_.pumps;
    bool large = rng_.chance(0.5);
    Design pump{Kind::Pump, large ? 1 : 0,
                large ? std::array<double, 6>{0.18, 0.55, 0.24, 0.14, radius(80) + 0.002}
                      : std::array<double, 6>{0.14, 0.42, 0.19, 0.11, radius(65) + 0.002}};
    int dn = large ? 80 : 65, header_dn = 150;
    double motor_r = pump.p[0], motor_len = pump.p[1], volute_r = pump.p[2], volute_w = pump.p[3], nozzle_r = pump.p[4];
    double axis_y = 0.04 + std::max(motor_r, volute_r) * 1.1;
    double spacing = 2.5, z = zone_.width * 0.5;
    double header_y = 2.7;
    double x_header = 0.6;
    for (int i = 0; i < pumps; ++i) {
      double px = 1.5 + spacing * i;
      place(pump, translation(px, 0, z), kCondenser, kPumpMaterial);
      // Discharge nozzle top, from the pump's own geometry (makePump).
      double x_volute0 = -(motor_len + volute_w) / 2 + motor_len - 0.005;
      double xd = px + x_volute0 + volute_w / 2;
      double top = axis_y + volute_r + 1.5 * nozzle_r;
      Vec3 a{xd, top, z};
      double s = flangedValve(kCondenser, a, up, dn);
      double tee_half = 1.1 * radius(header_dn) + 0.6 * radius(dn) + 0.02;
      double riser = header_y - teeBranchLength(header_dn) - (top + s);
      pipe(kCondenser, at(a, up, s), up, riser, dn);
      // Header tee above the pump, header pipe from the previous tee.
      pipe(kCondenser, {x_header, header_y, z}, dx, xd - tee_half - x_header, header_dn);
      tee(kCondenser, {xd, header_y, z}, dx, {0, -1, 0}, header_dn, dn);
      x_header = xd + tee_half;
      pipeHanger({xd + 1.0, header_y, z}, dx, header_dn);
      // Suction: nozzle end along +X, flanged valve, elbow towards +Z, pipe to the suction header.
      double x_suction = px + x_volute0 + volute_w - 0.005 + 1.5 * nozzle_r;
      Vec3 sa{x_suction, axis_y, z};
      double ss = flangedValve(kCondenser, sa, dx, dn);
      pipe(kCondenser, at(sa, dx, ss), dx, 0.2, dn);
      Vec3 se = at(sa, dx, ss + 0.2);
      elbow(kCondenser, se, dx, away, dn);
      pipe(kCondenser, {se[0] + elbowRadius(dn), axis_y, z + elbowRadius(dn)}, away, 0.8, dn);
    }
    pipe(kCondenser, {x_header, header_y, z}, dx, 0.8, header_dn);
  }

  ZoneSpec zone_;
  PresetParams preset_;
  std::vector<Placement>& out_;
  Rng rng_;
  Transform to_world_;
  double slope_ = 0;
};

// ---- metadata ---------------------------------------------------------------------------------
std::string formatReal(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.6g", v);
  return buffer;
}

void addReal(Component& c, const char* set, const char* name, double value, const char* unit) {
  c.properties.push_back({set, name, formatReal(value), unit, PropertyType::Real});
}
void addText(Component& c, const char* set, const char* name, std::string value) {
  c.properties.push_back({set, name, std::move(value), "", PropertyType::String});
}
void addInt(Component& c, const char* set, const char* name, long long value) {
  c.properties.push_back({set, name, std::to_string(value), "", PropertyType::Integer});
}
void addBool(Component& c, const char* set, const char* name, bool value) {
  c.properties.push_back({set, name, value ? "TRUE" : "FALSE", "", PropertyType::Boolean});
}

std::string dnLabel(int dn) { return "DN" + std::to_string(dn); }
std::string mm(double metres) { return std::to_string(int(std::lround(metres * 1000))); }

void manufacturer(Component& c, const char* maker, const std::string& model) {
  addText(c, "Pset_ManufacturerTypeInformation", "Manufacturer", maker);
  addText(c, "Pset_ManufacturerTypeInformation", "ModelLabel", model);
}

// Class, types, name and property sets of a component from its design.
void describe(Component& c, const Design& d) {
  const auto& p = d.p;
  switch (d.kind) {
    case Kind::Pipe: {
      c.ifc_class = "IfcPipeSegment";
      c.predefined_type = "RIGIDSEGMENT";
      c.type_name = "Steel Pipe " + dnLabel(d.option);
      addReal(c, "Pset_PipeSegmentTypeCommon", "NominalDiameter", d.option / 1000.0, "m");
      addReal(c, "Pset_PipeSegmentTypeCommon", "OuterDiameter", 2 * p[0], "m");
      addReal(c, "Pset_PipeSegmentTypeCommon", "InnerDiameter", 2 * (p[0] - pipeWall(d.option)), "m");
      addText(c, "Pset_PipeSegmentTypeCommon", "Reference", dnLabel(d.option));
      addReal(c, "Qto_PipeSegmentBaseQuantities", "Length", p[1], "m");
      addReal(c, "Qto_PipeSegmentBaseQuantities", "GrossWeight", p[1] * (d.option <= 50 ? 4.1 : 11.0), "kg");
      manufacturer(c, "Tenaris", "EN 10255 Medium " + dnLabel(d.option));
      break;
    }
    case Kind::Elbow: {
      c.ifc_class = "IfcPipeFitting";
      c.predefined_type = "BEND";
      c.type_name = "Elbow 90 LR " + dnLabel(d.option);
      addReal(c, "Pset_PipeFittingTypeCommon", "NominalDiameter", d.option / 1000.0, "m");
      addReal(c, "Pset_PipeFittingTypeBend", "BendAngle", p[2] * kPi / 180, "rad");
      addReal(c, "Pset_PipeFittingTypeBend", "BendRadius", p[1], "m");
      manufacturer(c, "Victaulic", "No. 10 " + dnLabel(d.option));
      break;
    }
    case Kind::Tee: {
      int run = d.option / 1000, branch = d.option % 1000;
      c.ifc_class = "IfcPipeFitting";
      c.predefined_type = "JUNCTION";
      c.type_name = run == branch ? "Equal Tee " + dnLabel(run) : "Reducing Tee " + dnLabel(run) + "x" + dnLabel(branch);
      addReal(c, "Pset_PipeFittingTypeCommon", "NominalDiameter", run / 1000.0, "m");
      addText(c, "Pset_PipeFittingTypeJunction", "JunctionType", "TEE");
      addReal(c, "Pset_PipeFittingTypeJunction", "JunctionLeftAngle", kPi / 2, "rad");
      addReal(c, "Pset_PipeFittingTypeJunction", "JunctionLeftRadius", p[2], "m");
      manufacturer(c, "Victaulic", "No. 20 " + dnLabel(run) + "x" + dnLabel(branch));
      break;
    }
    case Kind::Reducer: {
      int a = d.option / 1000, b = d.option % 1000;
      c.ifc_class = "IfcPipeFitting";
      c.predefined_type = "TRANSITION";
      c.type_name = "Concentric Reducer " + dnLabel(a) + "x" + dnLabel(b);
      addReal(c, "Pset_PipeFittingTypeCommon", "NominalDiameter", a / 1000.0, "m");
      addReal(c, "Pset_PipeFittingTypeTransition", "NominalLength", p[2], "m");
      addReal(c, "Pset_PipeFittingTypeTransition", "EndDiameter", 2 * p[1], "m");
      manufacturer(c, "Victaulic", "No. 50 " + dnLabel(a) + "x" + dnLabel(b));
      break;
    }
    case Kind::Flange: {
      c.ifc_class = "IfcPipeFitting";
      c.predefined_type = "CONNECTOR";
      c.type_name = "Weld Neck Flange PN16 " + dnLabel(d.option);
      addReal(c, "Pset_PipeFittingTypeCommon", "NominalDiameter", d.option / 1000.0, "m");
      addReal(c, "Pset_PipeFittingTypeCommon", "PressureClass", 1.6e6, "Pa");
      addInt(c, "Pset_PipeConnectionFlanged", "NumberOfBoltholes", int(p[3]));
      addReal(c, "Pset_PipeConnectionFlanged", "FlangeThickness", p[2], "m");
      addReal(c, "Pset_PipeConnectionFlanged", "FlangeDiameter", 2 * p[0], "m");
      manufacturer(c, "Schuck", "EN 1092-1 Type 11 " + dnLabel(d.option));
      break;
    }
    case Kind::Valve: {
      bool ball = d.option == 1;
      int od = int(std::lround(p[0] * 2 * 1000));
      c.ifc_class = "IfcValve";
      c.predefined_type = "ISOLATING";
      c.type_name = std::string(ball ? "Ball Valve " : "Gate Valve ") + "OD" + std::to_string(od);
      addText(c, "Pset_ValveTypeCommon", "ValvePattern", "SINGLEPORT");
      addText(c, "Pset_ValveTypeCommon", "ValveOperation", ball ? "LEVER" : "WHEEL");
      addText(c, "Pset_ValveTypeCommon", "ValveMechanism", ball ? "BALL" : "GATE");
      addReal(c, "Pset_ValveTypeCommon", "Size", 2 * p[0], "m");
      addReal(c, "Pset_ValveTypeCommon", "WorkingPressure", 1.6e6, "Pa");
      addReal(c, "Pset_ValveTypeCommon", "FaceToFaceLength", p[1], "m");
      manufacturer(c, ball ? "Belimo" : "KSB", ball ? "BV-" + std::to_string(od) : "BOA-" + std::to_string(od));
      break;
    }
    case Kind::Pump: {
      c.ifc_class = "IfcPump";
      c.predefined_type = "ENDSUCTION";
      c.type_name = d.option ? "End Suction Pump 80-250" : "End Suction Pump 65-200";
      addReal(c, "Pset_PumpTypeCommon", "ConnectionSize", 2 * p[4], "m");
      addReal(c, "Pset_PumpTypeCommon", "NominalRotationSpeed", 24.2, "1/s");
      addReal(c, "Pset_PumpTypeCommon", "FlowRateRange", d.option ? 0.028 : 0.014, "m3/s");
      addReal(c, "Pset_ElectricalDeviceCommon", "RatedPowerOutput", d.option ? 15000 : 7500, "W");
      manufacturer(c, "Grundfos", d.option ? "NK 80-250" : "NK 65-200");
      break;
    }
    case Kind::Duct: {
      c.ifc_class = "IfcDuctSegment";
      c.predefined_type = "RIGIDSEGMENT";
      c.type_name = "Rectangular Duct " + mm(p[0]) + "x" + mm(p[1]);
      addText(c, "Pset_DuctSegmentTypeCommon", "Shape", "RECTANGULAR");
      addReal(c, "Pset_DuctSegmentTypeCommon", "NominalDiameterOrWidth", p[0], "m");
      addReal(c, "Pset_DuctSegmentTypeCommon", "NominalHeight", p[1], "m");
      addText(c, "Pset_DuctSegmentTypeCommon", "PressureClass", "Low");
      addReal(c, "Qto_DuctSegmentBaseQuantities", "Length", p[2], "m");
      manufacturer(c, "Lindab", "LKR " + mm(p[0]) + "x" + mm(p[1]));
      break;
    }
    case Kind::DuctBend: {
      c.ifc_class = "IfcDuctFitting";
      c.predefined_type = "BEND";
      c.type_name = "Rectangular Bend " + mm(p[0]) + "x" + mm(p[1]);
      addReal(c, "Pset_DuctFittingTypeCommon", "NominalDiameterOrWidth", p[0], "m");
      addReal(c, "Pset_DuctFittingTypeCommon", "NominalHeight", p[1], "m");
      addReal(c, "Pset_DuctFittingTypeBend", "BendAngle", p[3] * kPi / 180, "rad");
      addReal(c, "Pset_DuctFittingTypeBend", "BendRadius", p[2], "m");
      manufacturer(c, "Lindab", "LBR " + mm(p[0]) + "x" + mm(p[1]));
      break;
    }
    case Kind::CableTray: {
      c.ifc_class = "IfcCableCarrierSegment";
      c.predefined_type = "CABLETRAYSEGMENT";
      c.type_name = "Cable Tray " + mm(p[0]) + "x" + mm(p[1]);
      addReal(c, "Pset_CableCarrierSegmentTypeCableTraySegment", "Width", p[0], "m");
      addReal(c, "Pset_CableCarrierSegmentTypeCableTraySegment", "Height", p[1], "m");
      addBool(c, "Pset_CableCarrierSegmentTypeCableTraySegment", "HasCover", false);
      addReal(c, "Qto_CableCarrierSegmentBaseQuantities", "Length", p[2], "m");
      manufacturer(c, "OBO Bettermann", "MKS " + mm(p[1]) + "/" + mm(p[0]));
      break;
    }
    case Kind::LightFixture: {
      c.ifc_class = "IfcLightFixture";
      c.predefined_type = "DIRECTIONSOURCE";
      c.type_name = d.option ? "Linear Luminaire 1200x300" : "Recessed Panel 600x600";
      addInt(c, "Pset_LightFixtureTypeCommon", "NumberOfSources", 1);
      addReal(c, "Pset_LightFixtureTypeCommon", "TotalWattage", d.option ? 36 : 40, "W");
      addText(c, "Pset_LightFixtureTypeCommon", "LightFixtureMountingType", "RECESSED");
      addText(c, "Pset_LightFixtureTypeCommon", "LightFixturePlacingType", "CEILING");
      manufacturer(c, "Zumtobel", d.option ? "SLOTLIGHT 1200" : "MELLOW LIGHT 600");
      break;
    }
    case Kind::PipeHanger: {
      c.ifc_class = "IfcDiscreteAccessory";
      c.predefined_type = "USERDEFINED";
      c.object_type = "PIPEHANGER";
      c.type_name = "Clevis Hanger " + dnLabel(d.option);
      addReal(c, "Pset_DiscreteAccessoryTypeCommon", "NominalDiameter", d.option / 1000.0, "m");
      addReal(c, "Pset_DiscreteAccessoryTypeCommon", "RodLength", p[1], "m");
      manufacturer(c, "Hilti", "MP-MI " + dnLabel(d.option));
      break;
    }
    case Kind::TrapezeHanger: {
      c.ifc_class = "IfcMechanicalFastener";
      c.predefined_type = "USERDEFINED";
      c.object_type = "TRAPEZEHANGER";
      c.type_name = "Trapeze Hanger " + mm(p[0]);
      addReal(c, "Pset_MechanicalFastenerCommon", "NominalLength", p[0], "m");
      addReal(c, "Pset_MechanicalFastenerCommon", "RodLength", p[1], "m");
      manufacturer(c, "Hilti", "MQ-41 " + mm(p[0]));
      break;
    }
    case Kind::AirTerminal: {
      c.ifc_class = "IfcAirTerminal";
      c.predefined_type = "DIFFUSER";
      c.type_name = "Square Diffuser " + mm(p[0]);
      addText(c, "Pset_AirTerminalTypeCommon", "Shape", "SQUARE");
      addReal(c, "Pset_AirTerminalTypeCommon", "FaceArea", p[0] * p[0], "m2");
      addReal(c, "Pset_AirTerminalTypeCommon", "AirFlowrateRange", 0.12, "m3/s");
      manufacturer(c, "TROX", "ADLR " + mm(p[0]));
      break;
    }
    case Kind::SprinklerHead: {
      c.ifc_class = "IfcFireSuppressionTerminal";
      c.predefined_type = "SPRINKLER";
      c.type_name = "Pendent Sprinkler K80 68C";
      addText(c, "Pset_FireSuppressionTerminalTypeSprinkler", "Activation", "BULB");
      addReal(c, "Pset_FireSuppressionTerminalTypeSprinkler", "ActivationTemperature", 341.15, "K");
      addReal(c, "Pset_FireSuppressionTerminalTypeSprinkler", "DischargeCoefficient", 80, "l/min/bar^0.5");
      manufacturer(c, "Tyco", "TY3251");
      break;
    }
    case Kind::FanCoil: {
      c.ifc_class = "IfcUnitaryEquipment";
      c.predefined_type = "USERDEFINED";
      c.object_type = "FANCOILUNIT";
      c.type_name = "Ceiling Fan Coil 1000";
      addReal(c, "Pset_UnitaryEquipmentTypeCommon", "NominalCoolingCapacity", 4200, "W");
      addReal(c, "Pset_UnitaryEquipmentTypeCommon", "NominalAirFlowRate", 0.19, "m3/s");
      manufacturer(c, "Carrier", "42N 1000");
      break;
    }
  }
}

// ---- presets ----------------------------------------------------------------------------------
struct Plan {
  PresetParams params;
  std::vector<ZoneSpec> zones;
  std::vector<std::string> storeys;
  std::string project;
};

Plan makePlan(const GeneratorOptions& o) {
  Plan plan;
  Rng rng(hash64(o.seed, 0x5eed));
  // Adds a zone; the returned pointer is valid until the next call.
  auto zone = [&](uint16_t storey, Vec3 origin, double angle, double length, double width) {
    ZoneSpec z;
    z.index = int(plan.zones.size());
    z.storey = storey;
    z.origin = origin;
    z.angle_degrees = angle;
    z.length = length;
    z.width = width;
    z.light_type = rng.chance(0.3) ? 1 : 0;
    z.ceiling = 0.2 * (14 + rng.below(3));  // 2.8, 3.0 or 3.2 m
    z.slab = z.ceiling + 0.05 * (22 + rng.below(5));  // a 1.1-1.3 m ceiling void
    z.trays = plan.params.trays;
    z.seed = hash64(o.seed, uint64_t(z.index) + 1);
    plan.zones.push_back(z);
    return &plan.zones.back();
  };
  switch (o.preset) {
    case GeneratorPreset::Tiny: {
      plan.project = "mepack synthetic tiny";
      plan.storeys = {"Level 1"};
      plan.params.trays = 1;
      plan.params.pumps = 1;
      ZoneSpec* z = zone(0, {0, 0, 0}, 0, 6.6, 5.0);
      z->plant = true;
      break;
    }
    case GeneratorPreset::Checkin: {
      // An island of counters turned in the terminal's grid: four service zones, two of them
      // at an arbitrary plan angle, and a small plant corner.
      plan.project = "mepack synthetic check-in island";
      plan.storeys = {"Departures Level"};
      plan.params.pumps = 3;
      double angle = 17.0 + 6.0 * rng.uniform();
      double x = 0, z = 4.0;
      for (int k = 0; k < 4; ++k) {
        // Counter bays of different lengths and depths, set out to 100 mm; the second pair
        // turned in plan, one after the other along the turned axis.
        double length = 0.1 * (220 + rng.below(40)), width = 0.1 * (110 + rng.below(20));
        if (k < 2) {
          zone(0, {x, 0, 0}, 0, length, width);
          x += length;
          if (k == 1) x += 6;
        } else {
          zone(0, {x, 0, z}, angle, length, width);
          x += length * std::cos(angle * kPi / 180);
          z -= length * std::sin(angle * kPi / 180);
        }
      }
      for (ZoneSpec& z : plan.zones) z.slab_slope = 0.01 + 0.005 * rng.below(3);  // the hall roof rises
      ZoneSpec* p = zone(0, {0, 0, -10}, 0, 8, 6);
      p->services = false;
      p->plant = true;
      break;
    }
    case GeneratorPreset::Station: {
      // Storeys of a long underground station; the platform level follows a gentle curve.
      plan.project = "mepack synthetic metro station";
      plan.storeys = {"B1 Concourse", "B2 Platform", "B3 Plant"};
      plan.params.light_step = 2.4;
      plan.params.trays = 3;
      plan.params.coarse_supports = true;
      int columns = std::max(1, int(std::lround(26 * o.scale)));
      const double zone_length = 24, zone_width = 12;
      for (uint16_t storey = 0; storey < 3; ++storey) {
        double floor_y = -6.0 * (storey + 1);
        int rows = storey == 2 ? 2 : 4;
        for (int c = 0; c < columns; ++c)
          for (int r = 0; r < rows; ++r) {
            double angle = storey == 1 ? 0.35 * (c - columns / 2.0) : 0.0;  // degrees along the curve
            ZoneSpec* z = zone(storey, {c * zone_length, floor_y, r * zone_width}, angle, zone_length, zone_width);
            z->plant = storey == 2 && r == 0 && c % 2 == 0;
          }
      }
      plan.params.pumps = 4;
      break;
    }
  }
  return plan;
}

double orDefault(double value, double fallback) { return value < 0 ? fallback : std::min(1.0, value); }

bool isQuarterTurn(const Transform& t) {
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) {
      double v = t[c * 4 + r];
      if (std::fabs(v) > 1e-9 && std::fabs(std::fabs(v) - 1) > 1e-9) return false;
    }
  return true;
}

bool hasRotation(const Transform& t) {
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r)
      if (std::fabs(t[c * 4 + r] - (c == r ? 1.0 : 0.0)) > 1e-12) return true;
  return false;
}

// Per-component variation, drawn from the component's own hash so any layout order gives it.
struct Variation {
  bool retessellated = false;
  bool baked = false;
  double jitter = 0;  // metres; 0 = exact
  uint64_t jitter_seed = 0;
};

// Moves coincident vertices together (the offset hashes the position), so closed parts stay closed.
void jitter(Primitive& p, double amplitude, uint64_t seed) {
  for (size_t v = 0; v < p.vertexCount(); ++v) {
    uint32_t bits[3];
    std::memcpy(bits, &p.positions[v * 3], 12);
    uint64_t state = hash64(seed, (uint64_t(bits[0]) << 32) ^ (uint64_t(bits[1]) << 16) ^ bits[2]);
    for (int k = 0; k < 3; ++k) {
      double u = double(splitmix64(state) >> 11) * (1.0 / 9007199254740992.0) * 2 - 1;
      p.positions[v * 3 + k] = float(p.positions[v * 3 + k] + u * amplitude) + 0.0f;
    }
  }
}

Primitive bake(const Primitive& source, const Transform& rotation) {
  Primitive out;
  out.material = source.material;
  appendPrimitive(out, source, rotation);
  return out;
}

}  // namespace

bool parseGeneratorPreset(const std::string& name, GeneratorPreset& preset) {
  if (name == "tiny") preset = GeneratorPreset::Tiny;
  else if (name == "checkin") preset = GeneratorPreset::Checkin;
  else if (name == "station") preset = GeneratorPreset::Station;
  else return false;
  return true;
}

const char* generatorPresetName(GeneratorPreset preset) {
  switch (preset) {
    case GeneratorPreset::Tiny: return "tiny";
    case GeneratorPreset::Checkin: return "checkin";
    case GeneratorPreset::Station: return "station";
  }
  return "tiny";
}

std::string ifcGlobalId(uint64_t high, uint64_t low) {
  // 128 bits: 2 in the first character, then 21 characters of 6 bits (IFC's base64 alphabet).
  static const char kAlphabet[] = "0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz_$";
  std::string id(22, '0');
  id[0] = kAlphabet[high >> 62];
  for (int i = 1; i < 22; ++i) {
    int bit = 126 - 6 * i;  // lowest bit of character i, counted from the low end of the 128
    uint64_t six;
    if (bit >= 64) six = high >> (bit - 64);
    else if (bit + 6 <= 64) six = low >> bit;
    else six = (low >> bit) | (high << (64 - bit));
    id[i] = kAlphabet[six & 63];
  }
  return id;
}

Model generateMepModel(const GeneratorOptions& options, GeneratorTruth* truth_out) {
  Plan plan = makePlan(options);
  const PresetParams& params = plan.params;
  unsigned threads = resolveThreadCount(options.threads);

  // 1. Lay out each zone from its own random stream, in parallel, then concatenate in order.
  std::vector<std::vector<Placement>> per_zone(plan.zones.size());
  parallelFor(plan.zones.size(), threads, [&](size_t z) { ZoneBuilder(plan.zones[z], params, per_zone[z]).build(); });
  std::vector<Placement> placements;
  {
    size_t total = 0;
    for (const auto& v : per_zone) total += v.size();
    placements.reserve(total);
    for (auto& v : per_zone) {
      placements.insert(placements.end(), v.begin(), v.end());
      std::vector<Placement>().swap(v);
    }
  }
  const size_t n = placements.size();

  // 2. Number the designs in order of first use (the ground truth of similarity mapping).
  std::map<std::array<int64_t, 8>, int32_t> design_index;
  std::vector<Design> designs;
  std::vector<int32_t> component_design(n);
  for (size_t i = 0; i < n; ++i) {
    auto [it, inserted] = design_index.emplace(designKey(placements[i].design), int32_t(designs.size()));
    if (inserted) designs.push_back(placements[i].design);
    component_design[i] = it->second;
  }

  // 3. Variations: re-tessellation, baked rotation, perturbation, from each component's hash.
  double f_tess = orDefault(options.retessellated_fraction, params.retessellated);
  double f_noise = orDefault(options.perturbed_fraction, params.perturbed);
  double f_bake = orDefault(options.baked_rotation_fraction, params.baked);
  GeneratorTruth truth;
  truth.components = n;
  truth.part_designs = designs.size();
  {
    std::vector<std::pair<int32_t, uint8_t>> pairs(n);
    for (size_t i = 0; i < n; ++i) pairs[i] = {component_design[i], placements[i].material};
    std::sort(pairs.begin(), pairs.end());
    truth.design_materials = size_t(std::unique(pairs.begin(), pairs.end()) - pairs.begin());
  }
  std::vector<Variation> variation(n);
  for (size_t i = 0; i < n; ++i) {
    Rng r(hash64(options.seed ^ 0xA5A5A5A5ull, i));
    Variation& v = variation[i];
    v.retessellated = r.chance(f_tess);
    bool rotated = hasRotation(placements[i].transform);
    v.baked = rotated && r.chance(f_bake);
    if (r.chance(f_noise)) {
      v.jitter = r.range(0.0001, 0.0005);
      v.jitter_seed = r.next();
    }
    truth.retessellated += v.retessellated;
    truth.baked_rotations += v.baked;
    truth.perturbed += v.jitter > 0;
    truth.arbitrary_rotations += !isQuarterTurn(placements[i].transform);
  }

  // 4. Distinct exact geometries: design x tessellation x baked rotation (noise makes its own).
  struct GeometryKey {
    int32_t design;
    bool alternative;
    bool baked;
    std::array<double, 9> rotation;  // zero unless baked
    bool operator<(const GeometryKey& o) const {
      if (design != o.design) return design < o.design;
      if (alternative != o.alternative) return alternative < o.alternative;
      if (baked != o.baked) return baked < o.baked;
      return rotation < o.rotation;
    }
  };
  std::map<GeometryKey, int32_t> geometry_index;
  std::vector<GeometryKey> geometries;
  std::vector<int32_t> component_geometry(n);
  for (size_t i = 0; i < n; ++i) {
    GeometryKey key{component_design[i], variation[i].retessellated, variation[i].baked, {}};
    if (key.baked)
      for (int c = 0; c < 3; ++c)
        for (int r = 0; r < 3; ++r) key.rotation[c * 3 + r] = placements[i].transform[c * 4 + r];
    auto [it, inserted] = geometry_index.emplace(key, int32_t(geometries.size()));
    if (inserted) geometries.push_back(key);
    component_geometry[i] = it->second;
  }
  {
    // A perturbed component is a geometry of its own; the others share by key.
    std::vector<bool> used(geometries.size(), false);
    for (size_t i = 0; i < n; ++i)
      if (variation[i].jitter == 0) used[size_t(component_geometry[i])] = true;
    truth.exact_geometries = size_t(std::count(used.begin(), used.end(), true)) + truth.perturbed;
  }

  // 5. Build each distinct geometry once (in parallel), in its local (or baked) frame.
  std::vector<Primitive> built(geometries.size());
  parallelFor(geometries.size(), threads, [&](size_t g) {
    const GeometryKey& key = geometries[g];
    const Design& d = designs[size_t(key.design)];
    Primitive p = buildDesign(d, shapeOptionsFor(d, key.alternative, params.coarse_supports, options.sharing, options.normals));
    if (key.baked) {
      Transform t = kIdentityTransform;
      for (int c = 0; c < 3; ++c)
        for (int r = 0; r < 3; ++r) t[c * 4 + r] = key.rotation[c * 3 + r];
      p = bake(p, t);
    }
    built[g] = std::move(p);
  });

  // 6. Meshes: one per component, or one per exact geometry and material when sharing.
  Model model;
  model.materials = makeMaterials();
  std::vector<int32_t> component_mesh(n);
  std::map<std::pair<int32_t, int>, int32_t> shared;
  std::vector<size_t> mesh_source;  // the component whose geometry each mesh holds
  for (size_t i = 0; i < n; ++i) {
    if (options.share_exact_repeats && variation[i].jitter == 0) {
      auto [it, inserted] = shared.emplace(std::make_pair(component_geometry[i], int(placements[i].material)),
                                           int32_t(mesh_source.size()));
      if (inserted) mesh_source.push_back(i);
      component_mesh[i] = it->second;
    } else {
      component_mesh[i] = int32_t(mesh_source.size());
      mesh_source.push_back(i);
    }
  }
  model.meshes.resize(mesh_source.size());
  model.components.resize(n);

  // 7. Components: class, type, ids, storey, system, property sets; the transform loses any
  // rotation that was baked into the vertices.
  parallelFor(n, threads, [&](size_t i) {
    const Placement& pl = placements[i];
    Component& c = model.components[i];
    describe(c, designs[size_t(component_design[i])]);
    uint64_t element_id = 300000 + i;
    c.name = c.type_name + ":" + std::to_string(element_id);
    c.id = ifcGlobalId(hash64(options.seed, i * 2 + 1), hash64(options.seed, i * 2 + 2));
    if (c.object_type.empty()) c.object_type = c.type_name;
    c.storey = plan.storeys[pl.storey];
    if (pl.system != kSupports) c.systems = {kSystems[pl.system].name};
    c.transform = pl.transform;
    if (variation[i].baked) c.transform = translation(pl.transform[12], pl.transform[13], pl.transform[14]);
    c.mesh = component_mesh[i];
    addText(c, "Pset_ProductRequirements", "Category", c.ifc_class.substr(3));
    addText(c, "Identity Data", "Mark", std::to_string(element_id));
    if (options.ground_truth_properties) addInt(c, "MepackGroundTruth", "DesignId", component_design[i]);
  });

  parallelFor(mesh_source.size(), threads, [&](size_t m) {
    size_t i = mesh_source[m];
    Mesh& mesh = model.meshes[m];
    mesh.name = model.components[i].type_name;
    if (!options.share_exact_repeats || variation[i].jitter > 0) mesh.name += " #" + std::to_string(i + 1);
    Primitive p = built[size_t(component_geometry[i])];
    if (variation[i].jitter > 0) jitter(p, variation[i].jitter, variation[i].jitter_seed);
    p.material = int32_t(placements[i].material);
    mesh.primitives.push_back(std::move(p));
  });
  std::vector<Primitive>().swap(built);

  // Model metadata, including the ground truth for the similarity stage.
  auto meta = [&](const char* set, const char* name, std::string value, PropertyType type) {
    model.properties.push_back({set, name, std::move(value), "", type});
  };
  meta("IfcProject", "Name", plan.project, PropertyType::String);
  meta("IfcApplication", "ApplicationFullName", "mepack generate", PropertyType::String);
  meta("MepackGenerator", "Preset", generatorPresetName(options.preset), PropertyType::String);
  meta("MepackGenerator", "Seed", std::to_string(options.seed), PropertyType::Integer);
  meta("MepackGenerator", "Scale", formatReal(options.scale), PropertyType::Real);
  meta("MepackGenerator", "Components", std::to_string(truth.components), PropertyType::Integer);
  meta("MepackGenerator", "DistinctPartDesigns", std::to_string(truth.part_designs), PropertyType::Integer);
  meta("MepackGenerator", "DistinctDesignMaterialPairs", std::to_string(truth.design_materials), PropertyType::Integer);
  meta("MepackGenerator", "ExactGeometries", std::to_string(truth.exact_geometries), PropertyType::Integer);
  meta("MepackGenerator", "Retessellated", std::to_string(truth.retessellated), PropertyType::Integer);
  meta("MepackGenerator", "Perturbed", std::to_string(truth.perturbed), PropertyType::Integer);
  meta("MepackGenerator", "BakedRotations", std::to_string(truth.baked_rotations), PropertyType::Integer);
  meta("MepackGenerator", "ArbitraryRotations", std::to_string(truth.arbitrary_rotations), PropertyType::Integer);
  if (truth_out) *truth_out = truth;
  return model;
}

}  // namespace mepack
