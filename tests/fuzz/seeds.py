#!/usr/bin/env python3
"""Small valid seed files for the LAS and PCD fuzz targets: seeds.py DIR las|pcd."""
import struct
import sys

out, target = sys.argv[1], sys.argv[2]
if target == "las":
    record = {0: 20, 1: 28, 2: 26, 3: 34}  # minimum record length per point format
    for minor in (2, 4):
        for fmt in range(4):
            header_size, n = (227 if minor == 2 else 375), 3
            h = bytearray(header_size)
            h[0:4] = b"LASF"
            h[24], h[25] = 1, minor
            struct.pack_into("<HIIBHI", h, 94, header_size, header_size, 0, fmt, record[fmt], n if minor == 2 else 0)
            struct.pack_into("<3d3d", h, 131, 0.001, 0.001, 0.001, 500000.0, 4000000.0, 0.0)
            if minor == 4:
                struct.pack_into("<Q", h, 247, n)
            body = b""
            for i in range(n):
                r = struct.pack("<3iH", 1000 * i, -500 * i, 20 * i, 100 * i) + bytes(record[fmt] - 14)
                if fmt in (2, 3):  # RGB is the record's last 6 bytes
                    r = r[:-6] + struct.pack("<3H", 65535 * (i == 0), 65535 * (i == 1), 65535 * (i == 2))
                body += r
            open(f"{out}/seed_v1{minor}_f{fmt}.las", "wb").write(bytes(h) + body)
elif target == "pcd":
    head = ("# .PCD v0.7\nVERSION 0.7\nFIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\n"
            "WIDTH 3\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\nDATA %s\n")
    pts = [(0.0, 1.0, 2.0, 0xFF0000), (1.5, -2.0, 3.0, 0x00FF00), (float("nan"), 0.0, 0.0, 0)]
    open(f"{out}/seed_ascii.pcd", "w").write(head % "ascii" + "".join("%g %g %g %d\n" % p for p in pts))
    open(f"{out}/seed_binary.pcd", "wb").write((head % "binary").encode() + b"".join(struct.pack("<3fI", *p) for p in pts))
    # binary_compressed: the data field after field, as LZF literal runs of at most 32 bytes.
    raw = b"".join(struct.pack("<f", p[k]) for k in range(3) for p in pts) + b"".join(struct.pack("<I", p[3]) for p in pts)
    lzf = b"".join(bytes([len(raw[i:i + 32]) - 1]) + raw[i:i + 32] for i in range(0, len(raw), 32))
    open(f"{out}/seed_compressed.pcd", "wb").write(
        (head % "binary_compressed").encode() + struct.pack("<II", len(lzf), len(raw)) + lzf)
