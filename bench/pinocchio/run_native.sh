#!/usr/bin/env bash
# Pinocchio at its fastest, side by side with usde in the same run: a header-only build of
# bench_native.cpp with -O3 -march=native (the `pin` wheel's headers, cmeel-eigen and
# cmeel-boost), the models written by the wheel's Python `pin` with saveToText (the native
# build cannot link the wheel's URDF parser), then `cargo bench -p usde-urdf --bench dynamics`.
# The C++ build takes minutes: this is kept out of CI.
#
#   bench/pinocchio/run_native.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
VENV=${VENV:-.venv-bench}
if [ ! -x "$VENV/bin/python" ]; then python3 -m venv "$VENV"; fi
"$VENV/bin/pip" install --quiet --disable-pip-version-check pin==4.1.0 cmeel-eigen cmeel-urdfdom-headers
PREFIX=$("$VENV/bin/python" -c "import cmeel, pathlib; print(pathlib.Path(cmeel.__file__).parent.parent / 'cmeel.prefix')")
OUT=target/pinocchio-bench
mkdir -p "$OUT"
for arm in puma560 panda-like; do
  "$VENV/bin/python" -c "import pinocchio as pin, sys; pin.buildModelFromUrdf(sys.argv[1]).saveToText(sys.argv[2])" \
    "models/$arm.urdf" "$OUT/$arm.txt"
done
if [ ! -x "$OUT/bench_native" ] || [ bench/pinocchio/bench_native.cpp -nt "$OUT/bench_native" ]; then
  echo "building the native Pinocchio bench (a few minutes)..." >&2
  rm -f "$OUT/bench_native"
  g++ -std=c++17 -O3 -march=native -DNDEBUG -w \
    -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS \
    -DBOOST_FUSION_INVOKE_MAX_ARITY=12 \
    -I"$PREFIX/include" -I"$PREFIX/include/eigen3" \
    bench/pinocchio/bench_native.cpp -o "$OUT/bench_native" \
    -L"$PREFIX/lib" -Wl,-rpath,"$PREFIX/lib" -lboost_serialization 2>&1 | grep -E "error" || true
  [ -x "$OUT/bench_native" ] || { echo "the C++ build failed" >&2; exit 1; }
fi
echo "== Pinocchio $("$VENV/bin/python" -c 'import pinocchio; print(pinocchio.__version__)') (header-only, -O3 -march=native)"
"$OUT/bench_native" puma560 "$OUT/puma560.txt" panda "$OUT/panda-like.txt"
echo "== usde"
cargo bench -p usde-urdf --bench dynamics 2>/dev/null | grep -E "time:" | sed 's/ \+/ /g'
