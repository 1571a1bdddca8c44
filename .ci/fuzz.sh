#!/usr/bin/env bash
# Runs the fuzz targets for a bounded time each (default 60 s) when cargo-fuzz is installed;
# otherwise says so and exits 0, so CI can call it unconditionally.
# Usage: .ci/fuzz.sh [seconds]
set -euo pipefail

seconds="${1:-60}"
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"

if ! cargo fuzz --version >/dev/null 2>&1; then
    echo "fuzz.sh: cargo-fuzz is not installed (cargo install cargo-fuzz); skipping"
    exit 0
fi

toolchain=()
sanitizer=()
if rustup toolchain list 2>/dev/null | grep -q '^nightly'; then
    toolchain=(+nightly)
else
    # No nightly here: let the stable compiler take cargo-fuzz's -Z flags, and build without a
    # sanitizer (the stable toolchain ships no sanitizer runtimes). Coverage-guided fuzzing still
    # finds panics, which is what the target asserts on.
    export RUSTC_BOOTSTRAP=1
    sanitizer=(-s none)
fi

mkdir -p fuzz/corpus/gltf_load fuzz/corpus/obj_load fuzz/corpus/render
# Seed the loaders with the shared models when this checkout has them (small files only).
for shared in "$root/shared/models" "$root/../shared/models"; do
    if [ -d "$shared" ]; then
        find "$shared" \( -name '*.gltf' -o -name '*.glb' \) -size -512k -exec cp -n {} fuzz/corpus/gltf_load/ \;
        # OBJ seeds: a patch of each model (its first 64 faces and their vertices, a few KiB:
        # .ci/obj_seed.awk). Whole models (210 KB and more) slowed the OBJ target to some 180
        # runs a second.
        find "$shared" -name '*.obj' -print0 | while IFS= read -r -d '' obj; do
            seed="fuzz/corpus/obj_load/$(basename "$obj" .obj)-patch.obj"
            [ -e "$seed" ] || awk -f .ci/obj_seed.awk "$obj" > "$seed"
        done
        break
    fi
done

# The model patches have positions only: one more OBJ seed with texture coordinates, normals,
# relative indices and groups, the paths where tobj's index checks once overflowed.
[ -e fuzz/corpus/obj_load/attributes.obj ] || printf '%s\n' 'v 0 0 0' 'v 1 0 0' 'v 1 1 0' 'v 0 1 0' \
    'vt 0 0' 'vt 1 0' 'vt 1 1' 'vn 0 0 1' 'f 1/1/1 2/2/1 3/3/1' 'f -4/-3/-1 -2/-1/-1 -1/-2/-1' \
    'o b' 'f 1//1 2//1 3//1 4//1' > fuzz/corpus/obj_load/attributes.obj
# And one with a material library: the target reads the bytes after the first NUL as the .mtl.
[ -e fuzz/corpus/obj_load/materials.obj ] || printf 'mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a\nf 1 2 3\nusemtl b\nf 1 3 2\n\0newmtl a\nKa 0.1 0.1 0.1\nKd 0.5 0.2 0.2\nKs 1 1 1\nNs 64\nnewmtl b\nKd 0.7\n' \
    > fuzz/corpus/obj_load/materials.obj

# Each target for the given time: the glTF and OBJ loaders, then the renderer on scenes built
# from the bytes (every hidden-surface algorithm against the z-buffer's contract).
# The glTF target mutates with a dictionary of glTF's JSON names and values (fuzz/gltf.dict).
for target in gltf_load obj_load render; do
    dict=()
    if [ "$target" = gltf_load ]; then
        dict=(-dict=fuzz/gltf.dict)
    fi
    cargo "${toolchain[@]}" fuzz run "${sanitizer[@]}" --fuzz-dir fuzz "$target" "fuzz/corpus/$target" -- \
        -max_total_time="$seconds" -rss_limit_mb=2048 -timeout=10 "${dict[@]}"
done
