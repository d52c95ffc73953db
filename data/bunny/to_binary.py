"""Converts a Stanford ascii range-grid PLY (vertex x y z float + range_grid list uchar int)
to binary_little_endian with the same header lines and records (used for data/bunny)."""
import struct, sys
src, dst = sys.argv[1], sys.argv[2]
lines = open(src).read().split('\n')
end = lines.index('end_header')
header = lines[:end + 1]
nv = ng = None
for l in header:
    if l.startswith('element vertex'): nv = int(l.split()[2])
    if l.startswith('element range_grid'): ng = int(l.split()[2])
body = [l for l in lines[end + 1:] if l.strip()]
assert len(body) == nv + ng, (len(body), nv, ng)
out = bytearray()
hdr = [h if not h.startswith('format') else 'format binary_little_endian 1.0' for h in header]
hdr.insert(2, 'comment converted from ascii by lacuna data/bunny/to_binary.py (same records)')
out += ('\n'.join(hdr) + '\n').encode()
for l in body[:nv]:
    x, y, z = map(float, l.split()[:3])
    out += struct.pack('<fff', x, y, z)
for l in body[nv:]:
    f = list(map(int, l.split()))
    assert f[0] == len(f) - 1
    out += struct.pack('<B', f[0]) + b''.join(struct.pack('<i', v) for v in f[1:])
open(dst, 'wb').write(out)
print(dst, len(out))
