#!/usr/bin/env python3
"""Where the geometry bytes of a MEPACK output go: per model, the stream parts of every stored
geometry stream (versions 3, 5 and 6: header, connectivity symbols / operands / extra triangles, position
copies, the position byte planes per axis, other attributes), each part's raw bytes, its LZMA size
on its own, and its marginal LZMA size in the block (the block's LZMA size minus that of the block
without the part), LZMA with the writer's settings (raw LZMA1, preset 9e, lc 2 lp 0 pb 0, the
block as the dictionary).

  python3 compare/bench_codecs_parts.py out1.mepack.glb [out2.mepack.glb ...]

Input: default `mepack optimize` outputs (required mode, stream table). Prints a Markdown table.
Part-major blocks (session 8, formats/mesh_block_layout.h) are put back together first, so the
"block" measured is always the streams back to back (the file's own block is part-major).
"""
import json
import lzma
import os
import struct
import sys
import zlib

PARTS = ['header', 'symbols', 'operands', 'extras', 'copies', 'pos x', 'pos y', 'pos z', 'other']


def lzma_size(data):
    """Bytes of the writer's LZMA block for data (one properties byte + raw LZMA1)."""
    if not data:
        return 0
    filters = [{"id": lzma.FILTER_LZMA1, "preset": 9 | lzma.PRESET_EXTREME, "lc": 2, "lp": 0, "pb": 0,
                "dict_size": max(4096, len(data))}]
    return len(lzma.compress(bytes(data), format=lzma.FORMAT_RAW, filters=filters)) + 1


def unlzma(data, size):
    props = data[0]
    filters = [{"id": lzma.FILTER_LZMA1, "lc": props % 9, "lp": (props // 9) % 5, "pb": props // 45,
                "dict_size": 1 << 24}]
    return lzma.LZMADecompressor(format=lzma.FORMAT_RAW, filters=filters).decompress(data[1:], size)


def stored_streams(path):
    """The stored geometry streams of a GLB, in block order."""
    data = open(path, 'rb').read()
    json_length = struct.unpack('<I', data[12:16])[0]
    doc = json.loads(data[20:20 + json_length])
    bin_start = 20 + json_length + 8
    ext = doc['extensions']['MEPACK_mesh_compression']
    out, k = [], 0
    for block in ext['blocks']:
        view = doc['bufferViews'][block['bufferView']]
        start = bin_start + view.get('byteOffset', 0)
        raw = data[start:start + view['byteLength']]
        if 'streams' not in ext:  # session 8: a part-major block, no stream lengths
            inflated = unlzma(raw, block['byteLength']) if ext.get('compression') == 'lzma' else zlib.decompress(raw)
            out += streams_of_part_major(inflated, block['streams'])
            continue
        lengths = ext['streams'][k:k + block['streams']]
        k += block['streams']
        inflated = unlzma(raw, sum(lengths)) if ext.get('compression') == 'lzma' else zlib.decompress(raw)
        offset = 0
        for length in lengths:
            out.append(inflated[offset:offset + length])
            offset += length
    return out


def varint(data, pos):
    """Unsigned LEB128 at pos: (value, position after it)."""
    value = shift = 0
    while True:
        byte = data[pos]
        pos += 1
        value |= (byte & 127) << shift
        shift += 7
        if not byte & 128:
            return value, pos


def header_parts(data, pos):
    """Lengths of the parts (header, symbols, operands, extra bytes, copy bytes, vertex data) of the
    version-5 or -6 stream whose header starts at data[pos] (formats/mesh_block_layout.cpp)."""
    start, version, flags, codec = pos, data[pos + 4], data[pos + 5], data[pos + 6]
    vertices, pos = varint(data, pos + 7)
    if version == 5:
        _, pos = varint(data, pos)
    bit_bytes = list(data[pos:pos + 3])
    bits = [b & 31 for b in bit_bytes] if version == 6 else bit_bytes
    pos += 3
    for axis in range(3):
        centred = version == 6 and bit_bytes[axis] & 128
        for _ in range((3 if bits[axis] else 1) - (1 if centred else 0)):
            _, pos = varint(data, pos)
    pos += 4 if flags & 8 else 0
    if flags & 32:
        pos += 1 if version == 6 and data[pos] in (3, 4) else 10
    counts = [0] * 6
    for n in range(6 if flags & 64 else 4):
        counts[n], pos = varint(data, pos)
    if flags & 128:
        _, pos = varint(data, pos)
    planes = sum((b + 7) // 8 for b in bits)
    other = (2 * (2 if codec == 2 else 1) if flags & 1 else 0) + (8 if flags & 2 else 0) + (16 if flags & 4 else 0)
    return [pos - start, counts[0], counts[1], counts[3], counts[5], (vertices - counts[4]) * planes + vertices * other]


def streams_of_part_major(block, count):
    """The streams of a part-major block (every header, every stream's symbols, operands, extra bytes,
    copy bytes, then each stream's vertex data), each back in one piece."""
    parts, pos = [], 0
    for _ in range(count):
        parts.append(header_parts(block, pos))
        pos += parts[-1][0]
    region = [sum(p[k] for p in parts) for k in range(6)]
    cursor = [sum(region[:k]) for k in range(6)]
    out = []
    for p in parts:
        stream = b''
        for k in range(6):
            stream += block[cursor[k]:cursor[k] + p[k]]
            cursor[k] += p[k]
        out.append(stream)
    return out


def split(stream):
    """Parts of a version-3, -5 or -6 stream (docs/extensions/MEPACK_mesh_compression.md);
    other versions count as 'other'."""
    parts = dict.fromkeys(PARTS, b'')
    version, flags = stream[4], stream[5]
    if version == 3:
        vertices, indices = struct.unpack('<II', stream[8:16])
        bits = list(stream[16:19])
        pos = 44 + (4 if flags & 8 else 0) + (10 if flags & 32 else 0)
        counts = list(struct.unpack('<IIII', stream[pos:pos + 16]))
        pos += 16
        if flags & 64:
            counts += struct.unpack('<II', stream[pos:pos + 8])
            pos += 8
        if flags & 128:
            pos += 2  # predictor modes (u16)
    elif version in (5, 6):
        vertices, pos = varint(stream, 7)
        indices = None
        if version == 5:
            indices, pos = varint(stream, pos)
        bit_bytes = list(stream[pos:pos + 3])
        bits = [b & 31 for b in bit_bytes] if version == 6 else bit_bytes
        pos += 3
        for axis in range(3):  # decimal lower bound (not of a centred v6 axis); with bits, extent and interval gap
            centred = version == 6 and bit_bytes[axis] & 128
            for _ in range((3 if bits[axis] else 1) - (1 if centred else 0)):
                _, pos = varint(stream, pos)
        pos += 4 if flags & 8 else 0
        if flags & 32:  # clustered-normal parameters; version 6: codes 3 and 4 are one-byte presets
            pos += 1 if version == 6 and stream[pos] in (3, 4) else 10
        counts = []
        for _ in range(6 if flags & 64 else 4):
            value, pos = varint(stream, pos)
            counts.append(value)
        if flags & 128:
            _, pos = varint(stream, pos)  # predictor modes
    else:
        parts['other'] = stream
        return parts, 0, 0
    symbols, operands, _, extra_bytes = counts[:4]
    copies, copy_bytes = counts[4:6] if flags & 64 else (0, 0)
    parts['header'] = stream[:pos]
    for name, length in (('symbols', symbols), ('operands', operands), ('extras', extra_bytes), ('copies', copy_bytes)):
        parts[name] = stream[pos:pos + length]
        pos += length
    for axis, name in enumerate(('pos x', 'pos y', 'pos z')):
        length = (vertices - copies) * ((bits[axis] + 7) // 8)
        parts[name] = stream[pos:pos + length]
        pos += length
    codec = stream[6]
    other_planes = (2 * (2 if codec == 2 else 1) if flags & 1 else 0) + (8 if flags & 2 else 0) + (16 if flags & 4 else 0)
    parts['other'] = stream[pos:pos + vertices * other_planes]  # normals, uvs, colours: the stream's end
    if indices is None:  # version 6: the triangles the connectivity makes (symbols that are not D-filled, plus extras)
        return parts, vertices, None
    return parts, vertices, indices // 3


def main(paths):
    print('# command: python3 compare/bench_codecs_parts.py ' + ' '.join(os.path.basename(p) for p in paths))
    print('| model | streams | vertices | triangles | block raw -> LZMA | ' +
          ' | '.join(p + ' (raw / alone / in block)' for p in PARTS) + ' |')
    print('|---|' + '---:|' * (4 + len(PARTS)))
    for path in paths:
        streams = stored_streams(path)
        split_streams = [split(s) for s in streams]
        block = b''.join(streams)
        block_lzma = lzma_size(block)
        row = [os.path.basename(path).replace('.mepack.glb', '').replace('.glb', ''), str(len(streams)),
               str(sum(s[1] for s in split_streams)),
               str(sum(s[2] for s in split_streams)) if all(s[2] is not None for s in split_streams) else '-',
               '%d -> %d' % (len(block), block_lzma)]
        for name in PARTS:
            alone = b''.join(s[0][name] for s in split_streams)
            if not alone:
                row.append('0')
                continue
            without = b''.join(b''.join(s[0][n] for n in PARTS if n != name) for s in split_streams)
            row.append('%d / %d / %d' % (len(alone), lzma_size(alone), block_lzma - lzma_size(without)))
        print('| ' + ' | '.join(row) + ' |')
        sys.stdout.flush()


if __name__ == '__main__':
    main(sys.argv[1:])
