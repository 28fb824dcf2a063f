#!/usr/bin/env bash
# Checks that two builds of `skyglow` render the same images, bit for bit: `default` (512x512),
# `hard` (128x128) and `towns-10000` (256x256), each on the CPU and on the GPU (any adapter wgpu
# finds: lavapipe on a machine without one). Use it around a change that must not change a pixel.
#
#   scripts/same_images.sh OLD_SKYGLOW NEW_SKYGLOW [WORK_DIR]
#
# OLD_SKYGLOW and NEW_SKYGLOW are `skyglow` binaries (for example one built from the commit
# before the change and copied aside). The EXR pixel data is compared; the header's text
# attributes may differ (they carry the render's time). Needs Python's OpenEXR and numpy
# (`pip install OpenEXR numpy`). Exits non-zero on any difference.
set -euo pipefail
old=$1 new=$2
work=${3:-$(mktemp -d)}
mkdir -p "$work/old" "$work/new"
cases=("default 512x512" "hard 128x128" "towns-10000 256x256")
status=0
for backend in cpu gpu; do
    for case in "${cases[@]}"; do
        read -r scene size <<<"$case"
        name="$scene-$size-$backend"
        for side in old new; do
            bin=$old
            [ "$side" = new ] && bin=$new
            # The old side's images are kept in WORK_DIR: a second run renders the new side only.
            [ "$side" = old ] && [ -s "$work/old/$name.log" ] && continue
            # Memory-only kernel cache: neither side reads what the other wrote.
            rm -f "$work/$side/$name.exr"
            SKYGLOW_CACHE_DIR=off "$bin" render "$scene" --size "$size" --backend "$backend" \
                -o "$work/$side/$name.exr" >"$work/$side/$name.log" 2>&1 || true
        done
        # A render both builds refuse (lavapipe stops long shader loops) must be refused alike.
        if [ ! -s "$work/old/$name.exr" ] || [ ! -s "$work/new/$name.exr" ]; then
            if [ ! -s "$work/old/$name.exr" ] && [ ! -s "$work/new/$name.exr" ] &&
                [ "$(tail -n 1 "$work/old/$name.log")" = "$(tail -n 1 "$work/new/$name.log")" ]; then
                echo "$name: both refuse alike: $(tail -n 1 "$work/new/$name.log" | cut -c1-100)..."
            else
                echo "$name: only one side rendered (see $work/old/$name.log, $work/new/$name.log)"
                status=1
            fi
            continue
        fi
        # The header's text attributes differ from run to run (the render's time), so compare
        # the decoded channels bit for bit, with OpenEXR's own reader.
        if python3 - "$work/old/$name.exr" "$work/new/$name.exr" <<'PY'
import sys
import OpenEXR
def channels(path):
    with OpenEXR.File(path) as f:
        return {n: c.pixels.tobytes() for n, c in f.channels().items()}
a, b = channels(sys.argv[1]), channels(sys.argv[2])
sys.exit(0 if a == b and a else 1)
PY
        then
            echo "$name: identical pixels"
        else
            echo "$name: PIXELS DIFFER"
            status=1
        fi
    done
done
exit $status
