#!/usr/bin/env bash
# Every variant of every built-in compute shader that src/gl/gl_backend.cpp compiles, the
# 64-bit splat's (KEY64) included, checked offline by glslang's reference compiler as
# OpenGL 4.5 GLSL: the GL tests compile only what the driver can (llvmpipe has no 64-bit
# atomics, so 4 of the 53 variants never reach it there). Each variant's text is made as
# src/gl/program.cpp compile_compute makes it: the #version line, then "#extension X :
# require" for each GL_X and "#define D" for each other name, then the rest of the file.
# One rewrite first: glslang 12 (Debian 12's) does not fold the bit casts, so it refuses
# `const float kInf = uintBitsToFloat(0x7f800000u);` at global scope ("global const
# initializers must be constant"), which GLSL 4.50 allows (a built-in function of constant
# arguments is a constant expression; Mesa takes it; glslang folds them from its pull request
# 4373): such a line is checked as `#define kInf uintBitsToFloat(0x7f800000u)`.
#   glslang_test.sh SHADER_DIR    (ctest "gl.shaders_validate_offline"; needs glslangValidator,
#                                  Debian's glslang-tools, which tools/install-deps.sh installs)
set -u
dir=$1
validator=$(command -v glslangValidator) || {
  echo "FAIL: no glslangValidator (Debian's glslang-tools: tools/install-deps.sh installs it)" >&2
  exit 1
}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0 checked=0

# The variants gl_backend.cpp's init(), gl_prr.cpp's, gpu_lod.cpp's and gpu_motion.cpp's make() compile: NAME DEFINES...
# (in the order the code gives the defines; checked against the code below).
variants=(
  "splat.comp GL_ARB_gpu_shader_int64 GL_NV_shader_atomic_int64 KEY64"
  "resolve.comp GL_ARB_gpu_shader_int64 KEY64"
  "reference.comp GL_ARB_gpu_shader_int64 KEY64"
  "splat.comp DEPTH_PASS"
  "splat.comp COLOR_PASS"
  "splat.comp GL_ARB_gpu_shader_int64 GL_NV_shader_atomic_int64 KEY64 COUNTED"
  "splat.comp DEPTH_PASS COUNTED"
  "splat.comp COLOR_PASS COUNTED"
  "resolve.comp"
  "reference.comp"
  "interleave.comp"
  "warp.comp"
  "holes.comp"
  "holes.comp NO_HOLES"
  "warp_resolve.comp"
  "area_downsample.comp"
  "area_split.comp"
  "area_warp.comp"
  "area_resolve.comp"
  "prepare.comp"
  "prr_bin.comp DEPTH_PASS"
  "prr_bin.comp COLOR_PASS"
  "prr_bin.comp AVERAGE"
  "prr_bin.comp DEPTH_PASS COUNTED"
  "prr_bin.comp COLOR_PASS COUNTED"
  "prr_bin.comp AVERAGE COUNTED"
  "prr_retrace.comp"
  "prr_voxels.comp"
  "prr_voxels.comp AVERAGE"
  "prr_clear.comp"
  "prr_args.comp"
  "lod_keys.comp"
  "lod_keys.comp BOUNDS"
  "lod_keys.comp GRID"
  "lod_sort.comp COUNT"
  "lod_sort.comp SCATTER"
  "lod_scan.comp WHOLE"
  "lod_scan.comp REDUCE COUNTED"
  "lod_scan.comp TOP COUNTED PLAN"
  "lod_scan.comp SPREAD STARTS COUNTED"
  "lod_cells.comp POINT_HEADS"
  "lod_cells.comp FINEST"
  "lod_cells.comp MERGE"
  "lod_cells.comp LEVEL"
  "lod_cells.comp LEVEL HEADS"
  "scene_motion.comp"
  "scene_motion.comp TURN"
  "warp_plan.comp"
  "lod_select.comp TABLES"
  "lod_select.comp SELECT"
  "lod_select.comp LEVELS"
  "lod_select.comp PACK"
  "lod_select.comp EMIT"
)

for v in "${variants[@]}"; do
  read -r name defines <<<"$v"
  src=$dir/$name
  out=$work/$checked.comp
  {
    head -n 1 "$src"
    for d in $defines; do
      case $d in GL_*) echo "#extension $d : require" ;; *) echo "#define $d" ;; esac
    done
    tail -n +2 "$src" | sed -E 's/^const (float|u?int) ([A-Za-z0-9_]+) = ((u?int|float)BitsTo(Float|Uint|Int)\(.*\));/#define \2 \3/'
  } >"$out"
  checked=$((checked + 1))
  if ! log=$("$validator" "$out" 2>&1); then
    echo "FAIL: shaders/$name${defines:+ (with $defines)}: $(echo "$log" | grep -v "^$out\$" | tr '\n' ' ')" >&2
    failures=$((failures + 1))
  fi
done

# Every shader in the folder is in the list (a new one is not left out).
for f in "$dir"/*.comp; do
  base=$(basename "$f")
  printf '%s\n' "${variants[@]}" | grep -q "^$base\b" || {
    echo "FAIL: shaders/$base is not in glslang_test.sh's variants" >&2
    failures=$((failures + 1))
  }
done

# Every variant the code compiles is in the list, and every listed one is compiled somewhere:
# each compile_builtin("NAME.comp"[, {"D", ...} | VAR]) call in src/gl/*.cpp (VAR: a list
# declared in the same file as `VAR = {...}`), read as the code writes it.
if ! calls=$(python3 - "$dir/../src/gl" "${variants[@]}" <<'PY'
import glob, os, re, sys
src, listed = sys.argv[1], set(" ".join(v.split()) for v in sys.argv[2:])
call = re.compile(r'compile_builtin\(\s*"([A-Za-z0-9_]+\.comp)"\s*(?:,\s*(\{[^}]*\}|[A-Za-z_]\w*))?\s*\)')
names = lambda braces: re.findall(r'"([^"]+)"', braces)
found, bad = set(), 0
for path in sorted(glob.glob(os.path.join(src, "*.cpp"))):
    text = open(path).read()
    for m in call.finditer(text):
        line = text.count("\n", 0, m.start()) + 1
        arg = m.group(2) or ""
        if arg and not arg.startswith("{"):
            decl = re.search(r'\b' + re.escape(arg) + r'\s*=\s*(\{[^}]*\})', text)
            if not decl:
                print(f"FAIL: {os.path.basename(path)}:{line}: the defines of {m.group(1)} ({arg}) are not a list in that file", file=sys.stderr)
                bad += 1
                continue
            arg = decl.group(1)
        v = " ".join([m.group(1)] + names(arg))
        found.add(v)
        if v not in listed:
            print(f"FAIL: {os.path.basename(path)}:{line} compiles '{v}', not in glslang_test.sh's variants", file=sys.stderr)
            bad += 1
for v in sorted(listed - found):
    print(f"FAIL: glslang_test.sh lists '{v}', which no compile_builtin call in src/gl compiles", file=sys.stderr)
    bad += 1
if not found:
    print(f"FAIL: no compile_builtin call found in {src}", file=sys.stderr)
    bad += 1
print(len(found))
sys.exit(1 if bad else 0)
PY
); then
  failures=$((failures + 1))
else
  echo "glslang_test: the code compiles $calls variants, each in the list"
fi

echo "glslang_test: $checked variants checked, $failures failed ($("$validator" --version 2>/dev/null | head -n 1))"
[ "$failures" -eq 0 ]
