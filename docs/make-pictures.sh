#!/usr/bin/env sh
# Regenerates every picture of README.md and docs/ (docs/img/) with the project's own
# commands. Run from anywhere: sh docs/make-pictures.sh. The bunny needs the real meshes
# (FAIR_TEST_MESHES, default ../shared/meshes); without them that picture is skipped.
set -eu
cd "$(dirname "$0")/.."
cargo build --release --quiet
fair() { target/release/fair "$@"; }
meshes="${FAIR_TEST_MESHES:-../shared/meshes}"
img=docs/img
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$img"

# The README's first command: the noisy sphere faired, its energy plotted, before | after.
fair scenes/noisy-sphere-4.obj -o "$tmp/faired.obj" --log "$tmp/energy.csv" \
    --plot "$img/energy.svg" -q
fair render scenes/noisy-sphere-4.obj --compare "$tmp/faired.obj" -o "$img/sphere-before-after.png" \
    --size 720x360 --view iso -q

# Mean curvature H of the consistent operator on a jittered (irregular) torus whose
# inside is saddle-shaped enough for H < 0 (R = 1.6 < 2ρ).
fair scene torus --major 1.6 --minor 1 --nu 96 --nv 48 --jitter 0.25 -o "$tmp/torus.obj" -q
fair render "$tmp/torus.obj" --color-by curvature -o "$img/torus-curvature.png" \
    --size 560x360 --view 25,30 -q

# The displacement fairing applied to the noisy sphere (the noise it removed).
fair render scenes/noisy-sphere-4.obj --color-by displacement --reference "$tmp/faired.obj" \
    -o "$img/sphere-displacement.png" --size 480x360 --view iso -q

# The Stanford bunny's five holes (underneath) filled, the patches highlighted.
bunny="$meshes/stanford-bunny.obj"
if [ -f "$bunny" ]; then
    fair "$bunny" -o "$tmp/bunny-filled.obj" --fill-holes -q
    fair render "$bunny" --compare "$tmp/bunny-filled.obj" --highlight-new --original "$bunny" \
        -o "$img/bunny-holes-filled.png" --size 720x360 --view 200,-55 -q
else
    echo "make-pictures: $bunny not found; bunny picture not regenerated" >&2
fi
ls -l "$img"
