#!/usr/bin/env bash
# validate_scenes.sh RADIOSITY WORK_DIR: every shipped scene (scenes/*/*.json, scenes/hard/ among them)
# solved quickly (what is validated is the file, not the light: coarse form factors and a loose
# tolerance; the two big meshes without F), exported with `radiosity export` to .glb, and the
# Cornell box also to .gltf + .bin with every snapshot; then the Khronos glTF validator (sandbox/web's
# pinned gltf-validator, `npm ci` by .ci/install-deps) must report no error and no warning on any.
set -euo pipefail
radiosity=$1
work=$2
here=$(cd "$(dirname "$0")" && pwd)
source_dir=$(cd "$here/../.." && pwd)
web="$source_dir/sandbox/web"
if [ ! -d "$web/node_modules/gltf-validator" ]; then
    echo "validate_scenes: $web/node_modules/gltf-validator is missing (run .ci/install-deps, or npm ci in $web)"
    exit 1
fi
rm -rf "$work"
mkdir -p "$work"
files=()
for scene in "$source_dir"/scenes/*/*.json; do  # scenes/hard/ included
    case "$scene" in *reference.json) continue ;; esac
    name=$(basename "$scene" .json)
    case "$name" in
        lucy_box | teapot_box) pipeline=(--mesher none --solver stochastic_jacobi:rays=20000,tolerance=0.3,max_iterations=3) ;;
        *) pipeline=(--form-factors hemicube:resolution=16 --solver southwell:tolerance=0.01,max_iterations=2000) ;;
    esac
    start=$(date +%s.%N)
    (cd "$work" && "$radiosity" solve "$scene" "${pipeline[@]}" --snapshots --reference none --out "$name" --quiet)
    (cd "$work" && "$radiosity" export "$name" "$name.glb" --quiet)
    files+=("$work/$name.glb")
    printf '%s: solved and exported in %.1f s\n' "$name" "$(echo "$(date +%s.%N) - $start" | bc)"
done
(cd "$work" && "$radiosity" export cornell_box cornell_box_series.gltf --iterations all --quiet)
files+=("$work/cornell_box_series.gltf")
node "$web/validate.js" "${files[@]}"
