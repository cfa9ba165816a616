#!/usr/bin/env bash
# Opens `doorsim report`'s page in a real headless browser and checks the screenshot.
#
#   tests/report/screenshot.sh [path/to/doorsim] [OUT_DIR]
#
# Installs Debian's chromium when it is missing (needs root and apt), runs a small smoke
# run with its failed trials recorded, writes the report, screenshots it at 1400 × 2400,
# and checks the picture: the page loaded (not blank), its tables and plots are drawn
# (enough distinct colours and ink), and every image the page names exists.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
doorsim="$(realpath "${1:-$root/target/release/doorsim}")"
out="${2:-$(mktemp -d)}"
[ -x "$doorsim" ] || { echo "no doorsim binary at $doorsim (cargo build --release)" >&2; exit 2; }

if ! command -v chromium >/dev/null; then
  export DEBIAN_FRONTEND=noninteractive
  apt-get install -y --no-install-recommends chromium >/dev/null ||
    { apt-get update >/dev/null && apt-get install -y --no-install-recommends chromium >/dev/null; }
fi

run="$out/run"
rm -rf "$run"
"$doorsim" run smoke --trials 10 --record-failures --out "$run" >/dev/null
"$doorsim" report "$run" >/dev/null
timeout 120 chromium --headless --no-sandbox --disable-gpu --disable-quic --no-first-run \
  --disable-background-networking --disable-component-update --disable-sync \
  --user-data-dir="$out/chromium" --window-size=1400,2400 \
  --screenshot="$out/report.png" "file://$run/report.html" >/dev/null 2>&1

python3 - "$out/report.png" "$run" <<'PY'
import re, struct, sys, zlib, os

png, run = sys.argv[1], sys.argv[2]
data = open(png, "rb").read()
assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
width, height = struct.unpack(">II", data[16:24])
assert (width, height) == (1400, 2400), (width, height)
# Decode the IDAT stream (8-bit RGB or RGBA) to count ink and colours.
pos, idat, (bit_depth, colour_type) = 8, b"", (data[24], data[25])
while pos < len(data):
    (length,) = struct.unpack(">I", data[pos:pos + 4])
    kind = data[pos + 4:pos + 8]
    if kind == b"IDAT":
        idat += data[pos + 8:pos + 8 + length]
    pos += 12 + length
raw = zlib.decompress(idat)
channels = {2: 3, 6: 4}[colour_type]
stride = width * channels
rows, prev = [], bytearray(stride)
for y in range(height):
    f, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
    for i in range(stride):
        a = line[i - channels] if i >= channels else 0
        b, c = prev[i], prev[i - channels] if i >= channels else 0
        if f == 1: line[i] = (line[i] + a) & 255
        elif f == 2: line[i] = (line[i] + b) & 255
        elif f == 3: line[i] = (line[i] + (a + b) // 2) & 255
        elif f == 4:
            p = a + b - c
            pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
            line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
    rows.append(line)
    prev = line
colours, ink = set(), 0
for line in rows[::4]:
    for x in range(0, stride, channels * 4):
        px = tuple(line[x:x + 3])
        colours.add(px)
        ink += px != (255, 255, 255)
print(f"screenshot {width}×{height}: {len(colours)} colours, {ink} inked samples")
assert ink > 20000, "the page looks blank"
assert len(colours) > 50, "no plots drawn (too few colours)"
html = open(os.path.join(run, "report.html")).read()
images = re.findall(r'<img src="([^"]+)"', html)
assert len(images) >= 12, f"{len(images)} plots"
missing = [i for i in images if not os.path.isfile(os.path.join(run, i))]
assert not missing, f"missing plots: {missing}"
links = re.findall(r'<a href="(recordings/[^"]+)"', html)
assert links and all(os.path.isfile(os.path.join(run, l)) for l in links), "recording links"
print(f"report: {len(images)} plots, {len(links)} recording links, all present")
PY
echo "report screenshot: $out/report.png"
