// Parametric meshes of building-services (MEP) components, the parts the synthetic generator
// lays out: pipes, elbows, tees, reducers, flanges, valves, pumps, ducts, duct bends, cable
// trays, light fixtures, hangers, and the plain box / UV sphere / cone the tests use.
//
// Every function returns one indexed triangle list in metres, in the component's local frame,
// closed (no boundary edges: every directed edge is matched by its reverse once positions are
// welded) and wound counter-clockwise seen from outside (positive signed volume). Composite
// products (tee, flange with bolts, valve, pump, light fixture, hanger) are unions of closed
// solids that overlap where they meet, as IFC exporters write multi-solid representations;
// each part is closed on its own.
//
// Local frames (Y up, as glTF):
//   straight parts (pipe, reducer, tee run, duct, cable tray, flange, valve body) run along +Z
//   from z = 0 to z = length with their section centred on the Z axis;
//   bends (elbow, duct bend) start at the origin heading +Z and turn towards +X about the
//   centre (bend_radius, 0, 0);
//   round sections start at angle 0 on +X and go counter-clockwise about +Z.
//
// Vertex sharing: SplitAtHardEdges gives every smooth patch (a cylinder side, a cap, a box
// face) its own vertices, as IFC/glTF exporters do so that normals can be hard at edges;
// Welded merges every vertex of equal position within one closed part (one vertex per point).
// Normals: None leaves them empty; Smooth gives analytic normals of each patch (exact for
// cylinders, tori, spheres; with Welded they are area-weighted averages across hard edges);
// Faceted writes an unshared triangle soup with one face normal per triangle (overrides sharing).
//
// Triangle counts (a = segments_around, l = segments_along, b = segments_bend,
// s = smallSegments(a) = max(6, a / 2) for thin parts such as bolts, stems, rods, rims):
//   box 12; cone 2a; sphere 2a(k - 1) with k = max(2, a / 2) stacks;
//   pipe solid 2a(l + 1), hollow 4a(l + 1); elbow solid 2ab + 2a, hollow 4ab + 4a;
//   tee 4a(l + 1); reducer 6al + 2a (2al + 2a without straight ends);
//   flange 8a + 24 * bolt_count; duct solid 8l + 4, hollow 16l + 16;
//   duct bend solid 8b + 4, hollow 16b + 16; cable tray 16l + 12; light fixture 24;
//   hanger 2s(l + 1) + 2sa; torus 2 * minor * major.
#pragma once

#include <cstddef>

#include "pipeline/model.h"

namespace mepack {

enum class VertexSharing : uint8_t { SplitAtHardEdges, Welded };
enum class ShapeNormals : uint8_t { None, Smooth, Faceted };

struct ShapeOptions {
  int segments_around = 16;  // facets around round sections, >= 3
  int segments_along = 1;    // divisions along straight parts, >= 1
  int segments_bend = 8;     // divisions along a bend (elbow, duct bend), whatever its angle, >= 1
  VertexSharing sharing = VertexSharing::SplitAtHardEdges;
  ShapeNormals normals = ShapeNormals::None;
};

// Facets around thin round parts (bolts, stems, rods, handwheel rims): max(6, around / 2).
int smallSegments(int segments_around);

// --- primitives used by tests -----------------------------------------------------------
struct BoxShape {
  double size_x = 1, size_y = 1, size_z = 1;  // metres; centred on the origin
};
Primitive makeBox(const BoxShape& shape, const ShapeOptions& options = {});

struct SphereShape {
  double radius = 0.5;  // centred on the origin; a slices, max(2, a / 2) stacks, poles on +-Y
};
Primitive makeSphere(const SphereShape& shape, const ShapeOptions& options = {});

struct ConeShape {
  double radius = 0.5;  // base disc at z = 0, apex at z = height
  double height = 1;
};
Primitive makeCone(const ConeShape& shape, const ShapeOptions& options = {});

struct TorusShape {
  double major_radius = 0.5;  // ring in the XY plane around the Z axis, centred on the origin
  double minor_radius = 0.05;
  int major_segments = 16;    // >= 3
  int minor_segments = 8;     // >= 3
};
Primitive makeTorus(const TorusShape& shape, const ShapeOptions& options = {});

// --- piping ------------------------------------------------------------------------------
struct PipeShape {
  double outer_radius = 0.05;
  double length = 1;
  double inner_radius = 0;  // > 0 makes a hollow pipe (wall = outer - inner)
};
Primitive makePipe(const PipeShape& shape, const ShapeOptions& options = {});

// A torus section: the pipe axis sweeps an arc of bend_radius through angle_degrees (0..360).
struct ElbowShape {
  double outer_radius = 0.05;
  double bend_radius = 0.075;  // of the axis; > outer_radius
  double angle_degrees = 90;
  double inner_radius = 0;  // > 0 makes it hollow
};
Primitive makeElbow(const ElbowShape& shape, const ShapeOptions& options = {});

// Run along +Z (0..run_length), branch along +X from the run axis at z = run_length / 2.
// Equal tee: branch_radius == run_radius; reducing tee: branch_radius < run_radius.
struct TeeShape {
  double run_radius = 0.05;
  double run_length = 0.3;
  double branch_radius = 0.05;
  double branch_length = 0.15;  // from the run axis to the branch end
};
Primitive makeTee(const TeeShape& shape, const ShapeOptions& options = {});

// Concentric reducer: straight end of radius_start, frustum, straight end of radius_end.
struct ReducerShape {
  double radius_start = 0.05;
  double radius_end = 0.032;
  double length = 0.15;           // overall
  double straight_length = 0.03;  // of each straight end; 0 makes a plain frustum
};
Primitive makeReducer(const ReducerShape& shape, const ShapeOptions& options = {});

// Annulus disc z in [0, thickness]; optional hexagonal bolts through a bolt circle, sticking
// out bolt_protrusion on both faces.
struct FlangeShape {
  double outer_radius = 0.0825;
  double inner_radius = 0.03;
  double thickness = 0.018;
  int bolt_count = 0;  // 0: no bolts
  double bolt_radius = 0.008;
  double bolt_circle_radius = 0.0625;
  double bolt_protrusion = 0.012;
};
Primitive makeFlange(const FlangeShape& shape, const ShapeOptions& options = {});

enum class ValveKind : uint8_t { Gate, Ball };

// Body along +Z (0..face_to_face) with flanged ends; bonnet and stem up +Y. A gate valve has a
// handwheel (rim + spokes + hub), a ball valve a lever along +X.
struct ValveShape {
  ValveKind kind = ValveKind::Gate;
  double pipe_radius = 0.05;    // nominal outer radius of the connecting pipe
  double face_to_face = 0.25;
  double handwheel_radius = 0.1;  // gate: wheel radius; ball: lever length
  double stem_height = 0.25;      // from the pipe axis to the wheel / lever
};
Primitive makeValve(const ValveShape& shape, const ShapeOptions& options = {});

// End-suction pump on a base plate (y from 0): motor cylinder along X, volute, suction nozzle
// along +X, discharge nozzle up +Y, each nozzle with a flange.
struct PumpShape {
  double motor_radius = 0.15;
  double motor_length = 0.45;
  double volute_radius = 0.2;
  double volute_width = 0.12;
  double nozzle_radius = 0.05;
  double base_thickness = 0.04;
};
Primitive makePump(const PumpShape& shape, const ShapeOptions& options = {});

// --- ductwork, cable trays, lighting, supports -------------------------------------------
// Rectangular duct, width along X, height along Y, centred, z in [0, length].
struct DuctShape {
  double width = 0.4;
  double height = 0.25;
  double length = 1;
  double wall = 0;  // > 0 makes a hollow box tube (sheet thickness)
};
Primitive makeDuct(const DuctShape& shape, const ShapeOptions& options = {});

// Rectangular section swept on an arc; turns towards +X (in the width direction).
struct DuctBendShape {
  double width = 0.4;
  double height = 0.25;
  double bend_radius = 0.4;  // of the axis; > width / 2
  double angle_degrees = 90;
  double wall = 0;
};
Primitive makeDuctBend(const DuctBendShape& shape, const ShapeOptions& options = {});

// U channel open at the top: x in [-width/2, width/2], y in [0, height], z in [0, length].
struct CableTrayShape {
  double width = 0.3;
  double height = 0.06;
  double length = 3;
  double thickness = 0.0015;
};
Primitive makeCableTray(const CableTrayShape& shape, const ShapeOptions& options = {});

// Box housing y in [0, depth] centred in X (width) and Z (length), with a diffuser box
// below it (y in [-diffuser_depth, depth / 2], inset by `rim`).
struct LightFixtureShape {
  double width = 0.6;
  double length = 0.6;
  double depth = 0.08;
  double diffuser_depth = 0.01;
  double rim = 0.02;
};
Primitive makeLightFixture(const LightFixtureShape& shape, const ShapeOptions& options = {});

// Clevis ring around the Z axis (a pipe of pipe_radius passes through it) and a threaded rod
// up +Y from the top of the ring to y = pipe_radius + ring_thickness + rod_length.
struct HangerShape {
  double pipe_radius = 0.05;
  double ring_thickness = 0.008;
  double rod_radius = 0.005;
  double rod_length = 0.5;
};
Primitive makeHanger(const HangerShape& shape, const ShapeOptions& options = {});

// Appends `part` to `target` with `transform` applied to positions and normals (which must be
// a rigid transform for the normals to stay unit length). Attributes absent from either side
// are dropped when the two disagree.
void appendPrimitive(Primitive& target, const Primitive& part, const Transform& transform = kIdentityTransform);

}  // namespace mepack
