#!/usr/bin/env bash
# Renders every simulated robot in its arena (`horde robots NAME --picture`,
# ray cast, no display) and turns the pictures into the PNGs of
# docs/robots.md with matplotlib. Run after scripts/build.sh.
set -euo pipefail
cd "$(dirname "$0")/.."
mkdir -p docs/images
for r in critterbot kobuki dynamixel lego; do
  ./build/horde robots "$r" --picture "/tmp/horde-$r.ppm" --width 640 --height 480
  /usr/bin/python3 - "$r" <<'PY'
import sys
import numpy as np
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
r = sys.argv[1]
raw = open(f"/tmp/horde-{r}.ppm", "rb").read()
# P6\nW H\n255\n then the pixels
parts = raw.split(b"\n", 3)
w, h = map(int, parts[1].split())
img = np.frombuffer(parts[3], dtype=np.uint8).reshape(h, w, 3)
plt.imsave(f"docs/images/robot-{r}.png", img)
PY
  echo "docs/images/robot-$r.png"
done
