#!/usr/bin/env bash
# Issue 15's "before" cases against today's binary (the closing note's
# before/after table): each case's exit status, wall time, peak resident memory
# and the first line it printed.
#
#   bash benches/hostile.sh OUT      -> OUT/table.md (and the generated inputs in OUT)
#
# Needs `cargo build --release` first (LACUNA overrides the binary); python3;
# reads data/ and tests/regressions/, and /work/shared/data/real/ for the COPC
# sample when it is there.
set -uo pipefail
BIN=${LACUNA:-target/release/lacuna}
OUT=$1
mkdir -p "$OUT"
T="$OUT/table.md"
echo "| case | exit | wall s | peak RSS MB | first line of stderr |" > "$T"
echo "| --- | --- | --- | --- | --- |" >> "$T"
: > "$OUT/all-stderr.txt"

# case NAME ARGS...: runs `lacuna ARGS`, appends a row
case_() {
  local name=$1
  shift
  /usr/bin/time -f "%e %M" -o "$OUT/time.txt" "$BIN" "$@" > "$OUT/stdout.txt" 2> "$OUT/stderr.txt"
  local rc=$?
  cat "$OUT/stderr.txt" >> "$OUT/all-stderr.txt"
  read -r wall rss < <(tail -1 "$OUT/time.txt")
  local line
  line=$(grep -v '^Command exited' "$OUT/stderr.txt" | head -1 | cut -c1-150 | sed 's/|/\\|/g')
  echo "| $name | $rc | $wall | $(( rss / 1024 )) | \`$line\` |" >> "$T"
}

# 1. forged LAS/LAZ (tests/regressions: the issue's aborts, panic and blow-ups)
for f in tests/regressions/las-*.las tests/regressions/laz-*.bin; do
  case_ "$(basename "$f")" detect --no-timings "$f" -o "$OUT/x.ply"
done
# a forged field of the real 4 KB COPC file: chunk 0's first layer size set to 1 GiB
COPC=/work/shared/data/real/lidar_las/las-rs/autzen.copc.laz
if [ -f "$COPC" ]; then
  python3 - "$COPC" "$OUT/copc-layer-1gib.laz" <<'EOF'
import struct, sys
b = bytearray(open(sys.argv[1], 'rb').read())
data = struct.unpack_from('<I', b, 96)[0]
rec = struct.unpack_from('<H', b, 105)[0]
# chunk: table offset (8), first point raw (rec), point count (4), layer sizes
struct.pack_into('<I', b, data + 8 + rec + 4, 1 << 30)
open(sys.argv[2], 'wb').write(b)
EOF
  case_ "COPC layer size 1 GiB" detect --no-timings "$OUT/copc-layer-1gib.laz" -o "$OUT/x.ply"
fi

# 2. one bad file in a batch: the batch goes on
mkdir -p "$OUT/batch"
cp data/bunny/bun000.ply "$OUT/batch/a.ply"
cp tests/regressions/las-02-evlr-length-16-gib.las "$OUT/batch/b.las"
cp data/bunny/bun045.ply "$OUT/batch/c.ply"
rm -rf "$OUT/batch-out"
case_ "batch with a 16 GiB EVLR file in the middle" detect --no-timings "$OUT/batch" -o "$OUT/batch-out" --report "$OUT/batch-report.jsonl"
echo "| (batch outputs) | | | | $(ls "$OUT/batch-out" | tr '\n' ' ') report lines $(wc -l < "$OUT/batch-report.jsonl") |" >> "$T"

# 3. outputs that would overwrite an input (each must exit 2, inputs unchanged)
mkdir -p "$OUT/in"
cp data/bunny/bun000.ply "$OUT/in/scan.ply"
sum0=$(sha256sum "$OUT/in/scan.ply" | cut -c1-16)
S="$OUT/in/scan.ply"
case_ "-o input" detect "$S" -o "$S"
case_ "--report input" detect "$S" --report "$S"
case_ "-o X --report X" detect "$S" -o "$OUT/x.out" --report "$OUT/x.out"
case_ "batch -o its own folder" detect "$OUT/in" -o "$OUT/in"
ln -sf "$(realpath "$S")" "$OUT/link.ply"
case_ "-o symlink to the input" detect "$S" -o "$OUT/link.ply"
case_ "-o /dev/stdout --report -" detect "$S" -o /dev/stdout --report -
cp data/autzen_trim.laz "$OUT/in/site.las" 2>/dev/null
cp data/bunny/bun045.ply "$OUT/in/site.source-0.ply"
case_ "--split-by source name collision" detect "$OUT/in/site.las" "$OUT/in/site.source-0.ply" -o "$OUT/split-out" --split-by source
sum1=$(sha256sum "$S" | cut -c1-16)
echo "| (input unchanged) | | | | sha256 $sum0 -> $sum1 |" >> "$T"

# 4. parameter bounds
case_ "--history 4294967296" detect "$S" --history 4294967296 -o "$OUT/x.ply"
case_ "--history 0" detect "$S" --history 0 -o "$OUT/x.ply"

# 5. hostile coordinates, generated from data/
python3 - data/dragonStandRight_48.ply "$OUT" <<'EOF'
import struct, sys
src, out = sys.argv[1], sys.argv[2]
text = open(src).read().split('\n')
end = text.index('end_header')
n = int([l for l in text[:end] if l.startswith('element vertex')][0].split()[-1])
lines = text[:]
for i in range(end + 1, end + 1 + n, 2):  # every second vertex: coordinates of 1e38
    lines[i] = '1e38 1e38 1e38'
open(f'{out}/dragon-1e38.ply', 'w').write('\n'.join(lines))
def points_ply(path, pts, fmt):
    kind = 'float' if fmt == 'f' else 'double'
    head = (f'ply\nformat binary_little_endian 1.0\nelement vertex {len(pts)}\n'
            f'property {kind} x\nproperty {kind} y\nproperty {kind} z\nend_header\n')
    open(path, 'wb').write(head.encode() + b''.join(struct.pack('<3' + fmt, *p) for p in pts))
col = [(0.001 * i, 0.002 * i, 2.0 + 0.003 * i) for i in range(500)]
points_ply(f'{out}/collinear-500-f32.ply', col, 'f')
points_ply(f'{out}/collinear-500-f64.ply', col, 'd')
grid = [(0.01 * (i % 20) * 1e300, 0.01 * (i // 20) * 1e300, 2e300) for i in range(400)]
points_ply(f'{out}/scaled-1e300.ply', grid, 'd')
tiny = [(1e-30 * (i % 20), 1e-30 * (i // 20), 2e-30) for i in range(400)]
points_ply(f'{out}/scaled-1e-30.ply', tiny, 'd')
EOF
case_ "dragon, every 2nd vertex at 1e38" detect --no-timings "$OUT/dragon-1e38.ply" -o "$OUT/x.ply"
case_ "dragon as shipped (reference)" detect --no-timings data/dragonStandRight_48.ply -o "$OUT/x.ply"
case_ "500 collinear points, float32" detect "$OUT/collinear-500-f32.ply" -o "$OUT/x.ply"
case_ "500 collinear points, float64" detect "$OUT/collinear-500-f64.ply" -o "$OUT/x.ply"
case_ "grid scaled to 1e300" detect "$OUT/scaled-1e300.ply" -o "$OUT/x.ply"
case_ "grid scaled to 1e-30 (spade TooSmall before)" detect "$OUT/scaled-1e-30.ply" -o "$OUT/x.ply"
echo "| (spade names in any stderr above) | | | | $(grep -c -E 'TooSmall|TooLarge' "$OUT/all-stderr.txt") lines |" >> "$T"
ls -a "$OUT" "$OUT/in" | grep -c '\.lacuna-.*\.tmp' | sed 's/^/| (temporary files left in OUT) | | | | /; s/$/ |/' >> "$T"
cat "$T"
