#!/usr/bin/env bash
# Build the Pinocchio benchmark binary (header-only, -O3 -march=native).
#
# Creates (idempotently) a throwaway venv in target/pinocchio-venv, installs the `pin`
# wheels (Pinocchio 4.1, with Boost) and `cmeel-eigen` from PyPI (~100 MB, first run only),
# and compiles tests/pinocchio/bench.cpp into target/pinocchio-bench. Not part of CI.
# The last line printed is the path of the binary.
#
# Environment: PYTHON (default python3), PIN_SPEC (default "pin==4.1.*"), CXX (default g++).
set -euo pipefail

die() { echo "build.sh: error: $*" >&2; exit 1; }

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
venv="$root/target/pinocchio-venv"
out="$root/target/pinocchio-bench"
src="$here/bench.cpp"
python="${PYTHON:-python3}"
pin_spec="${PIN_SPEC:-pin==4.1.*}"
cxx="${CXX:-g++}"

[[ -f "$src" ]] || die "missing $src"
command -v "$python" >/dev/null || die "$python not found"
command -v "$cxx" >/dev/null || die "C++ compiler $cxx not found"
mkdir -p "$root/target"

if [[ ! -x "$venv/bin/python" ]]; then
  echo "creating venv $venv" >&2
  "$python" -m venv "$venv" || die "could not create venv $venv"
fi
vpy="$venv/bin/python"

# Install only when the headers are not there yet (keeps re-runs offline and fast).
prefix_of() {
  "$vpy" - <<'EOF' 2>/dev/null
import os, sysconfig
p = os.path.join(sysconfig.get_paths()["purelib"], "cmeel.prefix")
hdr = os.path.join(p, "include", "pinocchio", "algorithm", "crba.hpp")
eig = os.path.join(p, "include", "eigen3", "Eigen", "Core")
print(p if os.path.isfile(hdr) and os.path.isfile(eig) else "")
EOF
}
P="$(prefix_of || true)"
if [[ -z "$P" ]]; then
  echo "installing $pin_spec cmeel-eigen into $venv" >&2
  "$vpy" -m pip install --quiet "$pin_spec" cmeel-eigen >&2 \
    || die "pip install $pin_spec cmeel-eigen failed (needs PyPI access)"
  P="$(prefix_of || true)"
  [[ -n "$P" ]] || die "cmeel.prefix with pinocchio/ and eigen3/ headers not found in $venv"
fi
echo "cmeel.prefix: $P" >&2
"$vpy" -c 'import importlib.metadata as m; print("pin", m.version("pin"), "cmeel-eigen", m.version("cmeel-eigen"))' >&2 || true

# Header-only: no -lpinocchio_default, no PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION, so no
# 16-byte-alignment defines are needed (see shared pinocchio notes). Nothing to link:
# the algorithms used here are templates, Boost parts used are header-only.
flags=(-std=c++17 -O3 -march=native -DNDEBUG
  -I"$P/include" -I"$P/include/eigen3"
  -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30
  -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_FUSION_INVOKE_MAX_ARITY=12)

# Rebuild only when the source or the compiler flags changed.
stamp="$out.flags"
want="$(printf '%s\n' "$cxx" "${flags[@]}" | sha256sum | cut -d' ' -f1)"
if [[ -x "$out" && -f "$stamp" && "$(cat "$stamp")" == "$want" && "$out" -nt "$src" ]]; then
  echo "up to date: $out" >&2
else
  echo "compiling $src (header-only, takes ~1.5 min)" >&2
  # Pinocchio/Eigen headers trigger many false-positive -Wstringop-overread warnings under
  # AVX-512; keep the compiler output in a log and show it only on failure.
  log="$out.log"
  if ! "$cxx" "${flags[@]}" "$src" -o "$out.tmp" >"$log" 2>&1; then
    grep -E 'error' "$log" | head -40 >&2 || true
    die "compilation of $src failed (full log: $log)"
  fi
  mv "$out.tmp" "$out"
  echo "$want" >"$stamp"
fi
echo "$out"
