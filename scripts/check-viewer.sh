#!/usr/bin/env bash
# Real-browser check of `qpdw animate`: headless Chromium (Debian's package, installed if
# missing; needs root for that) takes screenshots of the HTML viewer at two instants (the
# viewer honours `#t=SECONDS`) and of the animated SVG, then checks that no image is blank
# and that the two instants differ. Usage: scripts/check-viewer.sh [OUT_DIR]
# (default docs/figures). TAU overrides the control vector (default: the learned τ̄ named
# in docs/results.md).
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
OUT=${1:-$ROOT/docs/figures}
mkdir -p "$OUT"
if ! command -v chromium >/dev/null 2>&1; then
  if [ "$(id -u)" -ne 0 ]; then
    echo "check-viewer: chromium is missing and installing it needs root" >&2
    exit 1
  fi
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null
fi
TAU=${TAU:-$(grep -o -- '--tau [0-9.,-]*' "$ROOT/docs/results.md" 2>/dev/null | head -1 | cut -d' ' -f2 || true)}
TAU=${TAU:-2.17,0.126,0.90,0.158}
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
cd "$ROOT"
cargo build --release -q -p qpdw-cli --bin qpdw
QPDW=$ROOT/target/release/qpdw
"$QPDW" animate --tau "$TAU" --disturb-steps 4,8 --max-steps 12 --out "$WORK/walk.html"
"$QPDW" animate --tau "$TAU" --max-steps 12 --out "$WORK/walk.svg"

shot() { # URL PNG WIDTH,HEIGHT
  chromium --headless --no-sandbox --disable-gpu --disable-quic --no-first-run \
    --disable-background-networking --disable-component-update --disable-sync \
    --user-data-dir="$(mktemp -d -p "$WORK")" --hide-scrollbars --window-size="$3" \
    --virtual-time-budget=2000 --screenshot="$2" "$1" >"$WORK/chromium.log" 2>&1 || {
    cat "$WORK/chromium.log" >&2
    return 1
  }
}
shot "file://$WORK/walk.html#t=0.5" "$OUT/viewer_t0.5.png" 1240,780
shot "file://$WORK/walk.html#t=4.0" "$OUT/viewer_t4.png" 1240,780
# The SVG plays for 2 s of virtual time before the screenshot.
shot "file://$WORK/walk.svg" "$OUT/animation_svg.png" 800,360
# Inside an <img> (as Markdown shows it) the SVG animates: two instants differ.
echo '<!DOCTYPE html><html><body style="margin:0"><img src="walk.svg"></body></html>' >"$WORK/img.html"
for budget in 300 2500; do
  chromium --headless --no-sandbox --disable-gpu --disable-quic --no-first-run \
    --disable-background-networking --disable-component-update --disable-sync \
    --user-data-dir="$(mktemp -d -p "$WORK")" --hide-scrollbars --window-size=800,360 \
    --virtual-time-budget=$budget --screenshot="$WORK/img_$budget.png" \
    "file://$WORK/img.html" >"$WORK/chromium.log" 2>&1
done

# The viewer's script ran: it filled in the readout for the instant of the URL hash.
chromium --headless --no-sandbox --disable-gpu --disable-quic --no-first-run \
  --disable-background-networking --disable-component-update --disable-sync \
  --user-data-dir="$(mktemp -d -p "$WORK")" --virtual-time-budget=2000 \
  --dump-dom "file://$WORK/walk.html#t=4.0" >"$WORK/dom.html" 2>"$WORK/chromium.log"
grep -o '<p id="readout">[^<]*' "$WORK/dom.html" | sed 's/<p id="readout">/viewer readout at t=4 s: /'
grep -q '<p id="readout">step [0-9]' "$WORK/dom.html" || {
  echo "check-viewer: the viewer's script did not run" >&2
  exit 1
}

python3 - "$OUT/viewer_t0.5.png" "$OUT/viewer_t4.png" "$OUT/animation_svg.png" \
  "$WORK/img_300.png" "$WORK/img_2500.png" <<'PY'
import struct, sys, zlib

def decode(path):
    """8-bit RGB/RGBA PNG → (width, height, rows of RGB tuples)."""
    data = open(path, "rb").read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", f"{path}: not a PNG"
    pos, idat, hdr = 8, b"", None
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            hdr = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    w, h, depth, colour = hdr[0], hdr[1], hdr[2], hdr[3]
    assert depth == 8 and colour in (2, 6), f"{path}: unsupported PNG ({depth}, {colour})"
    bpp = 3 if colour == 2 else 4
    raw, stride, prev, rows, i = zlib.decompress(idat), w * bpp, bytearray(w * bpp), [], 0
    for _ in range(h):
        f, line = raw[i], bytearray(raw[i + 1:i + 1 + stride])
        i += 1 + stride
        for x in range(stride):
            a = line[x - bpp] if x >= bpp else 0
            b = prev[x]
            c = prev[x - bpp] if x >= bpp else 0
            if f == 1: line[x] = (line[x] + a) & 255
            elif f == 2: line[x] = (line[x] + b) & 255
            elif f == 3: line[x] = (line[x] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                pr = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
                line[x] = (line[x] + pr) & 255
        rows.append([tuple(line[x:x + 3]) for x in range(0, stride, bpp)])
        prev = line
    return w, h, rows

images = [decode(p) for p in sys.argv[1:]]
for path, (w, h, rows) in zip(sys.argv[1:], images):
    pixels = [p for r in rows for p in r]
    colours = len(set(pixels))
    dark = sum(1 for p in pixels if sum(p) < 600) / len(pixels)
    print(f"{path}: {w}x{h}, {colours} colours, {100 * dark:.1f} % non-light pixels")
    assert colours >= 20 and dark >= 0.01, f"{path} looks blank"
def changed(a, b):
    return sum(1 for ra, rb in zip(a[2], b[2]) for pa, pb in zip(ra, rb) if pa != pb)

n = changed(images[0], images[1])
print(f"viewer at t=0.5 s and t=4 s differ in {n} pixels")
assert n >= 500, "the viewer's two instants look the same"
n = changed(images[3], images[4])
print(f"the SVG in an <img> after 0.3 s and 2.5 s differs in {n} pixels")
assert n >= 500, "the SVG does not animate inside an <img>"
print("check-viewer: ok")
PY
