#!/bin/sh
# Plan every query of every bundled map (seed 0) and draw it into docs/gallery/.
# Run from the repository root: sh docs/make_gallery.sh
set -e
for m in maps/*.yaml; do
    nhplan -q plan --map "$m" --seed 0 --png "docs/gallery/$(basename "$m" .yaml).png" || true
done
