#include "formats/mesh_stream_codec_connectivity.h"

#include <algorithm>
#include <array>
#include <string>
#include <utility>

#include "formats/byte_io.h"
#include "formats/mesh_stream_codec_varint.h"

namespace mepack {
namespace {

constexpr uint32_t kNone = UINT32_MAX;
constexpr uint32_t kDummy = 0x80000000u;  // decoder: vertex id flag of a dummy vertex

inline uint32_t nextCorner(uint32_t c) { return c % 3 == 2 ? c - 2 : c + 1; }
inline uint32_t prevCorner(uint32_t c) { return c % 3 == 0 ? c + 2 : c - 1; }

inline int64_t unzigzag(uint32_t c) { return (c & 1) ? -int64_t((uint64_t(c) + 1) >> 1) : int64_t(c >> 1); }
inline uint32_t zigzag(int64_t s) { return uint32_t(s >= 0 ? uint64_t(s) * 2 : uint64_t(-s) * 2 - 1); }

}  // namespace

Status decodeConnectivity(const uint8_t* symbols, size_t symbol_count, const uint8_t* operands, size_t operand_bytes,
                          const uint8_t* extras, size_t extra_bytes, uint32_t extra_triangles, uint32_t vertex_count,
                          uint32_t index_count, DecodedConnectivity& out, bool known_index_count) {
  out.indices.clear();
  out.predictors.clear();
  // Unknown (version 6): as many as the symbols and extra triangles make, fewer than 2^32.
  if (!known_index_count) index_count = uint32_t(std::min<uint64_t>(0xFFFFFFFCu, 3 * (uint64_t(symbol_count) + extra_triangles)));
  // Every vertex is made by a symbol (at most three each) or by an extra index (one byte at
  // least); every index by a symbol or an extra triangle: check before allocating.
  if (uint64_t(extra_triangles) * 3 > extra_bytes) return Status::error("mesh stream: extra triangle count past the end");
  if (uint64_t(index_count) > 3 * uint64_t(symbol_count) + 3 * uint64_t(extra_triangles)) {
    return Status::error("mesh stream: index count exceeds what the connectivity can make");
  }
  if (uint64_t(vertex_count) > 3 * uint64_t(symbol_count) + extra_bytes) {
    return Status::error("mesh stream: vertex count exceeds what the connectivity can make");
  }
  out.indices.reserve(index_count);
  out.predictors.reserve(vertex_count);
  // Border loops as doubly linked lists of nodes; a node is a vertex occurrence and the loop edge
  // to its successor, with `far` the third vertex of the decoded triangle on that edge.
  std::vector<uint32_t> nv, nnext, nprev, nfar;
  struct Stacked {
    uint32_t gate, length;
  };
  std::vector<Stacked> stack;
  bool active = false;
  uint32_t gate = 0, length = 0;
  uint32_t made = 0;
  uint64_t budget = kConnectivityWorkPerSymbol * uint64_t(symbol_count) + kConnectivityWorkSlack;
  VarintReader ops{operands, operand_bytes};

  auto newVertex = [&](VertexPredictor p) -> uint32_t {
    if (made >= vertex_count) return kNone;
    out.predictors.push_back(p);
    return made++;
  };
  auto lastPredictor = [&]() {
    VertexPredictor p;
    if (made > 0) {
      p.kind = 1;
      p.a = made - 1;
    }
    return p;
  };
  auto emit = [&](uint32_t a, uint32_t b, uint32_t c) -> bool {
    if ((a | b | c) & kDummy) return true;  // a triangle of a filled border: not output
    if (out.indices.size() + 3 > index_count) return false;
    out.indices.insert(out.indices.end(), {a, b, c});
    return true;
  };
  auto newNode = [&](uint32_t v, uint32_t far) {
    nv.push_back(v);
    nnext.push_back(0);
    nprev.push_back(0);
    nfar.push_back(far);
    return uint32_t(nv.size() - 1);
  };
  // An existing vertex d ids back (1 <= d <= made).
  auto copyOf = [&](uint32_t d) -> uint32_t {
    if (ops.failed || d < 1 || d > made) return kNone;
    return made - d;
  };
  const Status bad_copy = Status::error("mesh stream: vertex copy out of range or truncated");
  const Status too_many_vertices = Status::error("mesh stream: connectivity makes more vertices than the header says");
  const Status too_many_indices = Status::error("mesh stream: connectivity makes more indices than the header says");

  for (size_t i = 0; i < symbol_count; ++i) {
    const uint8_t sym = symbols[i];
    if (sym == kSymbolN || sym == kSymbolNCopy) {
      if (active) return Status::error("mesh stream: new component inside a loop");
      const uint32_t mask = sym == kSymbolNCopy ? ops.next() : 0;
      if (ops.failed) return Status::error("mesh stream: truncated connectivity operands");
      if (sym == kSymbolNCopy && (mask < 1 || mask > 7)) return Status::error("mesh stream: bad copy mask");
      uint32_t x[3];
      for (int k = 0; k < 3; ++k) {
        if (mask & (1u << k)) {
          x[k] = copyOf(ops.next());
          if (x[k] == kNone) return bad_copy;
        } else {
          x[k] = newVertex(lastPredictor());
          if (x[k] == kNone) return too_many_vertices;
        }
      }
      if (!emit(x[0], x[1], x[2])) return too_many_indices;
      uint32_t n[3];
      for (int k = 0; k < 3; ++k) n[k] = newNode(x[k], x[(k + 2) % 3]);
      for (int k = 0; k < 3; ++k) {
        nnext[n[k]] = n[(k + 1) % 3];
        nprev[n[k]] = n[(k + 2) % 3];
      }
      gate = n[0];
      length = 3;
      active = true;
      continue;
    }
    if (!active) return Status::error("mesh stream: connectivity symbol outside a loop");
    const uint32_t A = gate, B = nnext[A];
    const uint32_t a = nv[A], b = nv[B];
    switch (sym) {
      case kSymbolC:
      case kSymbolD:
      case kSymbolCCopy: {
        uint32_t x = kDummy;
        if (sym == kSymbolCCopy) {
          x = copyOf(ops.next());
          if (x == kNone) return bad_copy;
        } else if (sym == kSymbolC) {
          const uint32_t f = nfar[A];
          VertexPredictor p;
          if (!((a | b | f) & kDummy)) {
            p = {2, a, b, f};
          } else if (!(a & kDummy)) {
            p = {1, a, 0, 0};
          } else if (!(b & kDummy)) {
            p = {1, b, 0, 0};
          } else {
            p = lastPredictor();
          }
          x = newVertex(p);
          if (x == kNone) return too_many_vertices;
        }
        if (!emit(b, a, x)) return too_many_indices;
        const uint32_t X = newNode(x, a);
        nnext[A] = X;
        nprev[X] = A;
        nnext[X] = B;
        nprev[B] = X;
        nfar[A] = b;
        gate = X;
        ++length;
        break;
      }
      case kSymbolL: {
        if (length < 4) return Status::error("mesh stream: L on a loop of three");
        const uint32_t P = nprev[A];
        if (!emit(b, a, nv[P])) return too_many_indices;
        nnext[P] = B;
        nprev[B] = P;
        nfar[P] = a;
        gate = P;
        --length;
        break;
      }
      case kSymbolR: {
        if (length < 4) return Status::error("mesh stream: R on a loop of three");
        const uint32_t N = nnext[B];
        if (!emit(b, a, nv[N])) return too_many_indices;
        nnext[A] = N;
        nprev[N] = A;
        nfar[A] = b;
        --length;
        break;
      }
      case kSymbolE: {
        if (length != 3) return Status::error("mesh stream: E on a loop longer than three");
        if (!emit(b, a, nv[nprev[A]])) return too_many_indices;
        if (stack.empty()) {
          active = false;
        } else {
          gate = stack.back().gate;
          length = stack.back().length;
          stack.pop_back();
        }
        break;
      }
      case kSymbolS:
      case kSymbolM: {
        uint32_t occ = 0, merged = 0;
        size_t erase = 0;
        uint32_t pos = 0;
        if (sym == kSymbolS) {
          const int64_t off = unzigzag(ops.next());
          if (ops.failed) return Status::error("mesh stream: truncated connectivity operands");
          const uint64_t k = uint64_t(off < 0 ? -off : off);
          if (k < 2 || k + 3 > length) return Status::error("mesh stream: split offset outside the loop");
          if (k > budget) return Status::error("mesh stream: connectivity offsets exceed the work bound");
          budget -= k;
          occ = off > 0 ? B : A;
          for (uint64_t s = 0; s < k; ++s) occ = off > 0 ? nnext[occ] : nprev[occ];
          pos = off > 0 ? uint32_t(k) : uint32_t(length - 1 - k);
        } else {
          const uint32_t depth = ops.next();
          const int64_t off = unzigzag(ops.next());
          if (ops.failed) return Status::error("mesh stream: truncated connectivity operands");
          if (depth >= stack.size()) return Status::error("mesh stream: merge with a loop not on the stack");
          erase = stack.size() - 1 - depth;
          const uint64_t k = uint64_t(off < 0 ? -off : off);
          if (k >= stack[erase].length) return Status::error("mesh stream: merge offset outside the loop");
          if (k > budget) return Status::error("mesh stream: connectivity offsets exceed the work bound");
          budget -= k;
          occ = stack[erase].gate;
          for (uint64_t s = 0; s < k; ++s) occ = off >= 0 ? nnext[occ] : nprev[occ];
          merged = stack[erase].length;
        }
        const uint32_t x = nv[occ];
        if (!emit(b, a, x)) return too_many_indices;
        const uint32_t Y = nprev[occ];
        const uint32_t X = newNode(x, a);
        nnext[A] = occ;
        nprev[occ] = A;
        nfar[A] = b;
        nnext[Y] = X;
        nprev[X] = Y;
        nnext[X] = B;
        nprev[B] = X;
        gate = X;
        if (sym == kSymbolS) {
          stack.push_back({A, length - pos});
          length = pos + 1;
        } else {
          stack.erase(stack.begin() + std::ptrdiff_t(erase));
          length = length + merged + 1;
        }
        break;
      }
      default:
        return Status::error("mesh stream: unknown connectivity symbol " + std::to_string(sym));
    }
  }
  if (active) return Status::error("mesh stream: connectivity ends inside a loop");
  if (ops.pos != operand_bytes) return Status::error("mesh stream: trailing connectivity operands");

  VarintReader ex{extras, extra_bytes};
  for (uint32_t t = 0; t < extra_triangles; ++t) {
    for (int k = 0; k < 3; ++k) {
      const uint32_t d = ex.next();
      if (ex.failed) return Status::error("mesh stream: truncated extra triangles");
      if (d > made) return Status::error("mesh stream: extra triangle index out of range");
      uint32_t idx = made - d;
      if (d == 0) {
        idx = newVertex(lastPredictor());
        if (idx == kNone) return too_many_vertices;
      }
      if (out.indices.size() + 1 > index_count) return too_many_indices;
      out.indices.push_back(idx);
    }
  }
  if (ex.pos != extra_bytes) return Status::error("mesh stream: trailing bytes after the extra triangles");
  if (made != vertex_count) return Status::error("mesh stream: connectivity makes fewer vertices than the header says");
  if (known_index_count && out.indices.size() != index_count) {
    return Status::error("mesh stream: connectivity makes fewer indices than the header says");
  }
  return {};
}

bool encodeConnectivity(const std::vector<uint32_t>& indices, size_t vertex_count, EncodedConnectivity& out) {
  out = EncodedConnectivity();
  // Triangles with a repeated vertex go to the extra list; the others into a corner table.
  // A triangle equal to an earlier one (same vertices in the same cyclic order) is dropped: it
  // adds nothing to the surface and would make its three edges non-manifold.
  std::vector<uint8_t> duplicate(indices.size() / 3, 0);
  {
    std::vector<std::pair<std::array<uint32_t, 3>, uint32_t>> keys;
    keys.reserve(indices.size() / 3);
    for (size_t t = 0; t * 3 + 2 < indices.size(); ++t) {
      std::array<uint32_t, 3> k = {indices[t * 3], indices[t * 3 + 1], indices[t * 3 + 2]};
      while (k[0] > k[1] || k[0] > k[2]) k = {k[1], k[2], k[0]};
      keys.push_back({k, uint32_t(t)});
    }
    std::sort(keys.begin(), keys.end());
    for (size_t i = 1; i < keys.size(); ++i) {
      if (keys[i].first == keys[i - 1].first) duplicate[keys[i].second] = 1;
    }
  }
  std::vector<uint32_t> cv, tri_of, extra_tris;
  for (size_t t = 0; t * 3 + 2 < indices.size(); ++t) {
    const uint32_t a = indices[t * 3], b = indices[t * 3 + 1], c = indices[t * 3 + 2];
    if (duplicate[t]) continue;
    if (a == b || b == c || a == c) {
      extra_tris.push_back(uint32_t(t));
    } else {
      cv.insert(cv.end(), {a, b, c});
      tri_of.push_back(uint32_t(t));
    }
  }
  const uint32_t real_tris = uint32_t(tri_of.size());
  const uint32_t input_corners = uint32_t(cv.size());

  // Opposite corners: the directed edge opposite corner c runs from its next to its previous
  // corner; it pairs with the reverse edge when both directions occur exactly once.
  std::vector<uint32_t> opp(input_corners, kNone);
  {
    std::vector<std::pair<uint64_t, uint32_t>> he(input_corners);
    for (uint32_t c = 0; c < input_corners; ++c) {
      he[c] = {(uint64_t(cv[nextCorner(c)]) << 32) | cv[prevCorner(c)], c};
    }
    std::sort(he.begin(), he.end());
    auto unique = [&](size_t i) {
      return (i == 0 || he[i - 1].first != he[i].first) && (i + 1 == he.size() || he[i + 1].first != he[i].first);
    };
    for (size_t i = 0; i < he.size(); ++i) {
      if (!unique(i)) continue;
      const uint64_t rev = (he[i].first << 32) | (he[i].first >> 32);
      auto it = std::lower_bound(he.begin(), he.end(), std::make_pair(rev, uint32_t(0)));
      if (it == he.end() || it->first != rev || !unique(size_t(it - he.begin()))) continue;
      opp[he[i].second] = it->second;
    }
  }

  // Split vertices into fans: corners around a vertex linked through opposite corners.
  std::vector<uint32_t> fan_source;  // connectivity vertex -> input vertex
  {
    std::vector<uint32_t> fan(input_corners, kNone);
    for (uint32_t c = 0; c < input_corners; ++c) {
      if (fan[c] != kNone) continue;
      uint32_t s = c;
      for (uint32_t steps = 0; steps <= input_corners; ++steps) {
        const uint32_t o = opp[nextCorner(s)];
        if (o == kNone) break;
        const uint32_t s2 = nextCorner(o);
        if (s2 == c) break;
        s = s2;
      }
      const uint32_t f = uint32_t(fan_source.size());
      fan_source.push_back(cv[c]);
      uint32_t e = s;
      for (uint32_t steps = 0; steps <= input_corners; ++steps) {
        if (fan[e] != kNone) {
          if (fan[e] == f) break;
          return false;  // inconsistent pairing: cannot happen
        }
        fan[e] = f;
        const uint32_t o = opp[prevCorner(e)];
        if (o == kNone) break;
        e = prevCorner(o);
      }
    }
    cv = fan;
  }
  std::vector<uint8_t> dummy(fan_source.size(), 0);

  // Close every border loop with a fan of triangles (v, u, d) around a new dummy vertex d.
  {
    std::vector<uint32_t> loop;
    for (uint32_t c = 0; c < input_corners; ++c) {
      if (opp[c] != kNone) continue;
      loop.clear();
      uint32_t e = c;
      do {
        loop.push_back(e);
        if (loop.size() > input_corners) return false;
        uint32_t s = prevCorner(e);  // the corner at the edge's end vertex
        for (uint32_t steps = 0; opp[prevCorner(s)] != kNone; ++steps) {
          if (steps > input_corners) return false;
          s = prevCorner(opp[prevCorner(s)]);
        }
        e = prevCorner(s);
      } while (e != c);
      const uint32_t d = uint32_t(dummy.size());
      dummy.push_back(1);
      const uint32_t first = uint32_t(cv.size());
      for (size_t i = 0; i < loop.size(); ++i) {
        const uint32_t t = uint32_t(cv.size());
        cv.insert(cv.end(), {cv[prevCorner(loop[i])], cv[nextCorner(loop[i])], d});
        tri_of.push_back(kNone);
        opp.insert(opp.end(), {kNone, kNone, loop[i]});
        opp[loop[i]] = t + 2;
      }
      for (size_t i = 0; i < loop.size(); ++i) {
        const uint32_t t = first + uint32_t(i) * 3, u = first + uint32_t((i + 1) % loop.size()) * 3;
        opp[t + 1] = u;
        opp[u] = t + 1;
      }
    }
  }

  // The traversal, mirroring the decoder's loops; nodes also know the corner opposite their
  // loop edge (in the visited triangle).
  const uint32_t corners = uint32_t(cv.size());
  std::vector<uint8_t> visited_t(corners / 3, 0), visited_v(dummy.size(), 0);
  std::vector<uint32_t> nv, nnext, nprev, nout;
  std::vector<int32_t> stack_pos;
  std::vector<uint32_t> node_of_corner(corners, kNone);
  struct Stacked {
    uint32_t gate, length;
  };
  std::vector<Stacked> stack;
  std::vector<uint8_t>& symbols = out.streams.symbols;
  ByteWriter ops;
  uint64_t work = 0, rotation_work = 0;
  const uint64_t rotation_limit = 32 * uint64_t(corners) + (uint64_t(1) << 20);
  auto newNode = [&](uint32_t v, uint32_t out_corner) {
    nv.push_back(v);
    nnext.push_back(0);
    nprev.push_back(0);
    nout.push_back(out_corner);
    stack_pos.push_back(-1);
    node_of_corner[out_corner] = uint32_t(nv.size() - 1);
    return uint32_t(nv.size() - 1);
  };
  auto setOut = [&](uint32_t node, uint32_t corner) {
    nout[node] = corner;
    node_of_corner[corner] = node;
  };
  auto recordCorners = [&](uint32_t t, uint32_t c0, uint32_t c1, uint32_t c2) {
    if (tri_of[t] == kNone) return;
    for (uint32_t c : {c0, c1, c2}) out.corner_source.push_back(tri_of[t] * 3 + c % 3);
  };

  // Decoded ids: a connectivity vertex whose input vertex has an id already is a copy.
  std::vector<uint32_t> decoded_of(vertex_count, kNone);
  auto create = [&](uint32_t v, uint32_t& copy_distance) {
    const uint32_t s = fan_source[v];
    const uint32_t made = uint32_t(out.vertex_source.size());
    if (decoded_of[s] != kNone) {
      copy_distance = made - decoded_of[s];
      return;
    }
    copy_distance = 0;
    decoded_of[s] = made;
    out.vertex_source.push_back(s);
  };
  for (uint32_t t0 = 0; t0 < real_tris; ++t0) {
    if (visited_t[t0]) continue;
    visited_t[t0] = 1;
    uint32_t distance[3], mask = 0;
    for (int k = 0; k < 3; ++k) {
      const uint32_t v = cv[t0 * 3 + k];
      if (visited_v[v] || dummy[v]) return false;
      visited_v[v] = 1;
      create(v, distance[k]);
      if (distance[k]) mask |= 1u << k;
    }
    symbols.push_back(mask ? kSymbolNCopy : kSymbolN);
    if (mask) {
      ops.varint(mask);
      for (int k = 0; k < 3; ++k) {
        if (distance[k]) ops.varint(distance[k]);
      }
    }
    recordCorners(t0, t0 * 3, t0 * 3 + 1, t0 * 3 + 2);
    const uint32_t n0 = newNode(cv[t0 * 3], t0 * 3 + 2), n1 = newNode(cv[t0 * 3 + 1], t0 * 3),
                   n2 = newNode(cv[t0 * 3 + 2], t0 * 3 + 1);
    nnext[n0] = n1, nnext[n1] = n2, nnext[n2] = n0;
    nprev[n0] = n2, nprev[n1] = n0, nprev[n2] = n1;
    uint32_t gate = n0, length = 3;
    for (;;) {
      const uint32_t A = gate, B = nnext[A];
      const uint32_t o = opp[nout[A]];
      const uint32_t t = o / 3;
      if (visited_t[t]) return false;
      const uint32_t x = cv[o];
      const uint32_t cn = nextCorner(o), cp = prevCorner(o);
      recordCorners(t, cn, cp, o);
      if (!visited_v[x]) {
        visited_t[t] = 1;
        visited_v[x] = 1;
        if (dummy[x]) {
          symbols.push_back(kSymbolD);
        } else {
          uint32_t distance = 0;
          create(x, distance);
          symbols.push_back(distance ? kSymbolCCopy : kSymbolC);
          if (distance) ops.varint(distance);
        }
        const uint32_t X = newNode(x, cp);
        nnext[A] = X, nprev[X] = A, nnext[X] = B, nprev[B] = X;
        setOut(A, cn);
        gate = X;
        ++length;
        continue;
      }
      // The loop occurrence of x whose gap holds triangle t: turn around x from t both ways
      // until a visited triangle; the loop edge between is that occurrence's in or out edge.
      uint32_t occ = kNone;
      for (uint32_t cf = o, cb = o;;) {
        uint32_t oo = opp[prevCorner(cf)];
        if (visited_t[oo / 3]) {
          if (node_of_corner[oo] == kNone) return false;
          occ = nnext[node_of_corner[oo]];
          break;
        }
        cf = prevCorner(oo);
        oo = opp[nextCorner(cb)];
        if (visited_t[oo / 3]) {
          occ = node_of_corner[oo];
          break;
        }
        cb = nextCorner(oo);
        if (++rotation_work > rotation_limit) return false;
      }
      if (occ == kNone || nv[occ] != x) return false;
      visited_t[t] = 1;
      const uint32_t P = nprev[A], N = nnext[B];
      if (occ == P && occ == N) {
        if (length != 3) return false;
        symbols.push_back(kSymbolE);
        if (stack.empty()) break;
        gate = stack.back().gate;
        length = stack.back().length;
        stack_pos[gate] = -1;
        stack.pop_back();
        continue;
      }
      if (occ == P) {
        symbols.push_back(kSymbolL);
        nnext[P] = B, nprev[B] = P;
        setOut(P, cp);
        gate = P;
        --length;
        continue;
      }
      if (occ == N) {
        symbols.push_back(kSymbolR);
        nnext[A] = N, nprev[N] = A;
        setOut(A, cn);
        --length;
        continue;
      }
      // Elsewhere: on the current loop (S) or on a stacked one (M); walk from x both ways to
      // the nearer anchor, which gives the shorter offset.
      bool split = false;
      int64_t off = 0;
      uint32_t anchor = occ;
      if (stack_pos[occ] < 0) {
        uint32_t fw = occ, bw = occ;
        for (int64_t k = 1;; ++k) {
          if (uint64_t(k) > nv.size()) return false;
          fw = nnext[fw];
          bw = nprev[bw];
          if (fw == A) {
            split = true, off = -k;
            break;
          }
          if (bw == B) {
            split = true, off = k;
            break;
          }
          if (stack_pos[fw] >= 0) {
            anchor = fw, off = -k;
            break;
          }
          if (stack_pos[bw] >= 0) {
            anchor = bw, off = k;
            break;
          }
        }
      }
      work += uint64_t(off < 0 ? -off : off);
      const uint32_t Y = nprev[occ];
      const uint32_t X = newNode(x, cp);
      nnext[A] = occ, nprev[occ] = A;
      setOut(A, cn);
      nnext[Y] = X, nprev[X] = Y, nnext[X] = B, nprev[B] = X;
      gate = X;
      if (split) {
        const uint64_t k = uint64_t(off < 0 ? -off : off);
        const uint32_t pos = off > 0 ? uint32_t(k) : uint32_t(length - 1 - k);
        if (pos < 2 || pos + 3 > length) return false;
        symbols.push_back(kSymbolS);
        ops.varint(zigzag(off));
        stack_pos[A] = int32_t(stack.size());
        stack.push_back({A, length - pos});
        length = pos + 1;
      } else {
        const size_t i = size_t(stack_pos[anchor]);
        symbols.push_back(kSymbolM);
        ops.varint(stack.size() - 1 - i);
        ops.varint(zigzag(off));
        length += stack[i].length + 1;
        stack_pos[anchor] = -1;
        stack.erase(stack.begin() + std::ptrdiff_t(i));
        for (size_t j = i; j < stack.size(); ++j) stack_pos[stack[j].gate] = int32_t(j);
      }
    }
  }
  if (work > kConnectivityWorkPerSymbol * uint64_t(symbols.size()) + kConnectivityWorkSlack) return false;
  out.streams.operands = std::move(ops.bytes());

  // Then the vertices only the extra triangles use.
  ByteWriter ex;
  for (uint32_t t : extra_tris) {
    for (int k = 0; k < 3; ++k) {
      const uint32_t s = indices[t * 3 + k];
      const uint32_t made = uint32_t(out.vertex_source.size());
      if (decoded_of[s] == kNone) {
        decoded_of[s] = made;
        out.vertex_source.push_back(s);
        ex.varint(0);
      } else {
        ex.varint(made - decoded_of[s]);
      }
      out.corner_source.push_back(t * 3 + k);
    }
  }
  out.streams.extras = std::move(ex.bytes());
  out.streams.extra_triangles = uint32_t(extra_tris.size());

  // Run the decoder on the result: its indices and predictors are what the stream means, and a
  // mismatch with the input (which would be a bug) falls back to version 2 instead of a wrong file.
  const ConnectivityStreams& st = out.streams;
  Status status = decodeConnectivity(st.symbols.data(), st.symbols.size(), st.operands.data(), st.operands.size(),
                                     st.extras.data(), st.extras.size(), st.extra_triangles,
                                     uint32_t(out.vertex_source.size()), uint32_t(out.corner_source.size()), out.decoded);
  if (!status.ok() || out.decoded.indices.size() != out.corner_source.size()) return false;
  for (size_t j = 0; j < out.corner_source.size(); ++j) {
    if (out.vertex_source[out.decoded.indices[j]] != indices[out.corner_source[j]]) return false;
  }
  return true;
}

}  // namespace mepack
