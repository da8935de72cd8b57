#!/usr/bin/env bash
# Pinocchio side by side with usde, in the same run: times Pinocchio's crba,
# computeCoriolisMatrix, computeGeneralizedGravity and rnea on the shipped Puma 560 and
# Panda-like arms (bench.cpp), then usde's same calls (cargo bench -p usde-urdf --bench dynamics).
#
#   bench/pinocchio/run.sh                       Pinocchio at its fastest: header-only,
#                                                -O3 -march=native, models via saveToText
#   PINOCCHIO_BUILD=wheel bench/pinocchio/run.sh against the `pin` wheel's compiled libraries
#
# Headers and libraries come from the `pin` wheel on PyPI (under its cmeel.prefix/), with
# `cmeel-eigen` and `cmeel-urdfdom-headers`. The C++ build takes minutes: kept out of CI.
set -euo pipefail
cd "$(dirname "$0")/../.."
VENV=${VENV:-.venv-bench}
BUILD=${PINOCCHIO_BUILD:-native}
if [ ! -x "$VENV/bin/python" ]; then python3 -m venv "$VENV"; fi
"$VENV/bin/pip" install --quiet --disable-pip-version-check pin==4.1.0 cmeel-eigen cmeel-urdfdom-headers
PREFIX=$("$VENV/bin/python" -c "import cmeel, pathlib; print(pathlib.Path(cmeel.__file__).parent.parent / 'cmeel.prefix')")
OUT=target/pinocchio-bench
mkdir -p "$OUT"
FLAGS=(-std=c++17 -O3 -DNDEBUG -w -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30
  -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_FUSION_INVOKE_MAX_ARITY=12
  -I"$PREFIX/include" -I"$PREFIX/include/eigen3")
if [ "$BUILD" = wheel ]; then
  # No -march=native: the bench must use the same Eigen alignment (SSE2) as the wheel's library.
  FLAGS+=(-DUSDE_BENCH_WHEEL -DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION -DPINOCCHIO_WITH_URDFDOM
    -DPINOCCHIO_URDFDOM_HEADERS_MAJOR_VERSION=3 -DPINOCCHIO_URDFDOM_HEADERS_MINOR_VERSION=0
    -DPINOCCHIO_URDFDOM_HEADERS_PATCH_VERSION=0
    -I"$PREFIX/include/urdfdom_headers" -I"$PREFIX/include/urdfdom")
  LIBS=(-lpinocchio_default -lpinocchio_parsers -lboost_filesystem -lboost_serialization
    -lurdfdom_model -lconsole_bridge)
  ARGS=(puma560 models/puma560.urdf panda models/panda-like.urdf)
else
  FLAGS+=(-march=native)
  LIBS=(-lboost_serialization)
  for arm in puma560 panda-like; do
    "$VENV/bin/python" -c "import pinocchio as pin, sys; pin.buildModelFromUrdf(sys.argv[1]).saveToText(sys.argv[2])" \
      "models/$arm.urdf" "$OUT/$arm.txt"
  done
  ARGS=(puma560 "$OUT/puma560.txt" panda "$OUT/panda-like.txt")
fi
BIN="$OUT/bench-$BUILD"
if [ ! -x "$BIN" ] || [ bench/pinocchio/bench.cpp -nt "$BIN" ]; then
  echo "building the Pinocchio bench ($BUILD; a few minutes)..." >&2
  rm -f "$BIN"
  g++ "${FLAGS[@]}" bench/pinocchio/bench.cpp -o "$BIN" -L"$PREFIX/lib" -Wl,-rpath,"$PREFIX/lib" "${LIBS[@]}" \
    2>&1 | grep -E "error" || true
  [ -x "$BIN" ] || { echo "the C++ build failed" >&2; exit 1; }
fi
echo "== Pinocchio $("$VENV/bin/python" -c 'import pinocchio; print(pinocchio.__version__)') ($BUILD build)"
"$BIN" "${ARGS[@]}"
echo "== usde"
cargo bench -p usde-urdf --bench dynamics 2>/dev/null | grep -E "time:" | sed 's/ \+/ /g'
