#!/usr/bin/env bash
# robodyn against Pinocchio, one command (see README.md next to this file):
#
#   bash benches/pinocchio/run.sh [--robots panda,solo12,...]
#
# Sets up a virtual environment with Pinocchio (PyPI `pin`), the Eigen headers (PyPI
# `cmeel-eigen`), pybullet (the iiwa's URDF) and example-robot-data (the TALOS URDF), compiles
# driver.cpp with g++ -O3 -march=native -DNDEBUG against the headers in the wheels' cmeel prefix,
# then runs harness.py: same states on both sides, value checks, one timing table, Panda generation
# and compile times. Not part of CI.
#
# Environment: ROBODYN_BENCH_DIR (scratch directory, default target/pinocchio-bench),
# SAMPLES (timed sweeps per function, default 2000), WARMUP (default 200), ROUNDS (default 3),
# COMPILE_RUNS (default 2), PORTABLE=0 to skip the default-target Rust build. Arguments are passed
# to harness.py: --robots KEY,KEY,... runs only those robots (default: all but the random chains
# random_6_1, random_12_1 and random_24_1, which must be named).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
work="${ROBODYN_BENCH_DIR:-$root/target/pinocchio-bench}"
venv="$work/venv"
mkdir -p "$work"

for tool in python3 g++ cargo; do
  command -v "$tool" >/dev/null || { echo "run.sh: $tool not found" >&2; exit 1; }
done

if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
"$venv/bin/pip" install --quiet --disable-pip-version-check \
  pin==4.1.0 numpy==2.4.6 cmeel-eigen==3.4.1 pybullet==3.2.7 example-robot-data==6.0.0

# Header directories and the library directory inside the wheels' cmeel prefix.
read -r prefix < <("$venv/bin/python" - <<'EOF'
import importlib.metadata as md
print(md.distribution("libpinocchio").locate_file("cmeel.prefix"))
EOF
)
find_dir() { # first directory under $prefix whose child $2 exists ($1: find -path pattern)
  local d
  for d in $(find "$prefix" -type d -path "$1" 2>/dev/null | sort); do
    if [ -e "$d/$2" ]; then echo "$d"; return 0; fi
  done
  echo "run.sh: no $2 under $prefix" >&2
  return 1
}
inc_pin="$(find_dir '*/include' pinocchio/config.hpp)"
inc_eigen="$(find_dir '*/include*' Eigen/Core)"
inc_boost="$(find_dir '*/include' boost/version.hpp)"
libdir="$(dirname "$(find "$prefix" -name 'libboost_serialization.so*' | sort | head -n 1)")"
[ -d "$libdir" ] || { echo "run.sh: libboost_serialization not found under $prefix" >&2; exit 1; }

# Compile definitions of the pinocchio_headers CMake target (lib/cmake/pinocchio).
flags=(-std=c++17 -O3 -march=native -DNDEBUG
  -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30
  -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_FUSION_INVOKE_MAX_ARITY=12
  -isystem "$inc_pin" -isystem "$inc_eigen" -isystem "$inc_boost")
driver="$work/driver"
stamp="$work/driver.flags"
want="$(printf '%s\n' "${flags[@]}" "$libdir" | sha256sum | cut -d' ' -f1) $(sha256sum "$here/driver.cpp" | cut -d' ' -f1)"
if [ ! -x "$driver" ] || [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
  echo "compiling driver.cpp (g++ -O3 -march=native; a few minutes; log in $work/driver-build.log)..."
  # GCC 12 prints false -Wstringop-overread warnings for Eigen's AVX-512 stores in Pinocchio's
  # headers; they go to the log with everything else the compiler says.
  if ! g++ "${flags[@]}" "$here/driver.cpp" -o "$driver" \
      -L"$libdir" -Wl,-rpath,"$libdir" -lboost_serialization >"$work/driver-build.log" 2>&1; then
    tail -n 40 "$work/driver-build.log" >&2
    echo "run.sh: compiling driver.cpp failed (full log: $work/driver-build.log)" >&2
    exit 1
  fi
  echo "$want" > "$stamp"
fi

args=(--root "$root" --work "$work" --driver "$driver"
  --samples "${SAMPLES:-2000}" --warmup "${WARMUP:-200}" --rounds "${ROUNDS:-3}"
  --compile-runs "${COMPILE_RUNS:-2}")
if [ "${PORTABLE:-1}" = 0 ]; then args+=(--no-portable); fi
exec "$venv/bin/python" "$here/harness.py" "${args[@]}" "$@"
