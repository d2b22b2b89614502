#!/usr/bin/env bash
# Regenerates the bundled example meshes with `fair scene` (deterministic: seeded).
set -euo pipefail
cd "$(dirname "$0")"
fair=(cargo run --quiet --release --)
"${fair[@]}" scene icosphere --level 4 -o icosphere-4.obj
"${fair[@]}" scene icosphere --level 4 --noise 0.01 --seed 1 -o noisy-sphere-4.obj
"${fair[@]}" scene torus --nu 64 --nv 32 -o torus-64x32.obj
"${fair[@]}" scene torus --nu 64 --nv 32 --jitter 0.4 --noise 0.15 --noise-kind normal --seed 2 -o noisy-torus-64x32.obj
"${fair[@]}" scene sphere-cap --level 4 --cap 0.7 -o sphere-cap-4.obj
"${fair[@]}" scene torus-hole --nu 64 --nv 32 --hole-radius 0.6 -o torus-hole-64x32.obj
