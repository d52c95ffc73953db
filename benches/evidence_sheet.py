#!/usr/bin/env python3
"""Contact sheet for the eye check of cross-view evidence verdicts (issue #11 item 4):
one row per frame, the Kinect colour frame beside the `detect --poses --png` overlay
(hole ids with their verdict :A artifact, :O opening, :? none), both halved, 16 levels a
channel (small enough for docs/images).

usage: benches/evidence_sheet.py OUT.png COLOUR1.png OVERLAY1.png [COLOUR2.png OVERLAY2.png ...]

Pure Python + numpy (PNG read and write with zlib), no imaging library.
"""
import struct
import sys
import zlib

import numpy as np


def read_png(path):
    b = open(path, 'rb').read()
    pos, idat = 8, b''
    while pos < len(b):
        n, = struct.unpack('>I', b[pos:pos + 4])
        t, d = b[pos + 4:pos + 8], b[pos + 8:pos + 8 + n]
        pos += 12 + n
        if t == b'IHDR':
            w, h, depth, ctype = struct.unpack('>IIBB', d[:10])
        elif t == b'IDAT':
            idat += d
    ch = {0: 1, 2: 3, 4: 2, 6: 4}[ctype]
    bpp = ch * depth // 8
    raw = zlib.decompress(idat)
    stride = w * bpp
    out = np.zeros((h, stride), np.uint8)
    prev = np.zeros(stride, np.int64)
    i = 0
    for y in range(h):
        f = raw[i]
        line = np.frombuffer(raw, np.uint8, stride, i + 1).astype(np.int64)
        i += 1 + stride
        if f == 0:
            cur = line
        elif f == 2:
            cur = (line + prev) & 255
        else:
            cur = line.copy()
            for x in range(stride):
                a = cur[x - bpp] if x >= bpp else 0
                up = prev[x]
                if f == 1:
                    cur[x] = (cur[x] + a) & 255
                elif f == 3:
                    cur[x] = (cur[x] + ((a + up) >> 1)) & 255
                else:
                    c = prev[x - bpp] if x >= bpp else 0
                    pa, pb, pc = abs(up - c), abs(a - c), abs(a + up - 2 * c)
                    pr = a if pa <= pb and pa <= pc else (up if pb <= pc else c)
                    cur[x] = (cur[x] + pr) & 255
        out[y] = cur
        prev = cur
    img = out.reshape(h, w, ch * depth // 8)
    if depth == 16:
        img = img.reshape(h, w, ch, 2)[..., 0]
    img = img.reshape(h, w, ch)
    if ch == 4:
        img = img[..., :3]
    if ch == 1:
        img = np.repeat(img, 3, axis=2)
    return img


def halve(img):
    h, w = img.shape[0] // 2 * 2, img.shape[1] // 2 * 2
    a = img[:h, :w].astype(np.uint16)
    return ((a[0::2, 0::2] + a[1::2, 0::2] + a[0::2, 1::2] + a[1::2, 1::2]) // 4).astype(np.uint8)


def write_png(path, img):
    h, w, _ = img.shape
    raw = b''.join(b'\x00' + img[y].tobytes() for y in range(h))

    def chunk(t, d):
        return struct.pack('>I', len(d)) + t + d + struct.pack('>I', zlib.crc32(t + d) & 0xffffffff)

    open(path, 'wb').write(b'\x89PNG\r\n\x1a\n'
                           + chunk(b'IHDR', struct.pack('>IIBBBBB', w, h, 8, 2, 0, 0, 0))
                           + chunk(b'IDAT', zlib.compress(raw, 9)) + chunk(b'IEND', b''))


def main():
    out, files = sys.argv[1], sys.argv[2:]
    rows = []
    for colour, overlay in zip(files[0::2], files[1::2]):
        c, o = halve(read_png(colour)), halve(read_png(overlay))
        h = max(c.shape[0], o.shape[0])
        row = np.full((h, c.shape[1] + o.shape[1] + 4, 3), 255, np.uint8)
        row[:c.shape[0], :c.shape[1]] = c
        row[:o.shape[0], c.shape[1] + 4:] = o
        rows.append(row)
    w = max(r.shape[1] for r in rows)
    sheet = np.full((sum(r.shape[0] + 4 for r in rows), w, 3), 255, np.uint8)
    y = 0
    for r in rows:
        sheet[y:y + r.shape[0], :r.shape[1]] = r
        y += r.shape[0] + 4
    # 16 levels a channel: a third of the bytes, the labels as legible
    write_png(out, (sheet // 16 * 16 + 8).astype(np.uint8))


if __name__ == "__main__":
    main()
