#!/usr/bin/env bash
# Times Pinocchio's crba, computeCoriolisMatrix, computeGeneralizedGravity and rnea on the
# shipped Puma 560 and Panda-like URDFs, then usde's same calls (criterion), in the same run.
# Pinocchio's C++ headers and libraries come from the `pin` wheel on PyPI (under its
# cmeel.prefix/); the wheel lacks Eigen and the urdfdom headers, which `cmeel-eigen` and
# `cmeel-urdfdom-headers` provide. The C++ build takes minutes: this is kept out of CI.
# No -march=native: the bench must use the same Eigen alignment (SSE2) as the wheel's library.
#
#   bench/pinocchio/run.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
VENV=${VENV:-.venv-bench}
if [ ! -x "$VENV/bin/python" ]; then python3 -m venv "$VENV"; fi
"$VENV/bin/pip" install --quiet --disable-pip-version-check pin==4.1.0 cmeel-eigen cmeel-urdfdom-headers
PREFIX=$("$VENV/bin/python" -c "import cmeel, pathlib; print(pathlib.Path(cmeel.__file__).parent.parent / 'cmeel.prefix')")
OUT=target/pinocchio-bench
mkdir -p "$OUT"
if [ ! -x "$OUT/bench" ] || [ bench/pinocchio/bench.cpp -nt "$OUT/bench" ]; then
echo "building the Pinocchio bench (a few minutes)..." >&2
rm -f "$OUT/bench"
g++ -std=c++17 -O3 -DNDEBUG \
  -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS \
  -DBOOST_FUSION_INVOKE_MAX_ARITY=12 -DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION -DPINOCCHIO_WITH_URDFDOM \
  -DPINOCCHIO_URDFDOM_HEADERS_MAJOR_VERSION=3 -DPINOCCHIO_URDFDOM_HEADERS_MINOR_VERSION=0 -DPINOCCHIO_URDFDOM_HEADERS_PATCH_VERSION=0 \
  -I"$PREFIX/include" -I"$PREFIX/include/eigen3" -I"$PREFIX/include/urdfdom_headers" -I"$PREFIX/include/urdfdom" \
  bench/pinocchio/bench.cpp -o "$OUT/bench" \
  -L"$PREFIX/lib" -Wl,-rpath,"$PREFIX/lib" -lpinocchio_default -lpinocchio_parsers \
  -lboost_filesystem -lboost_serialization -lurdfdom_model -lconsole_bridge 2>&1 | grep -E "error" || true
[ -x "$OUT/bench" ] || { echo "the C++ build failed" >&2; exit 1; }
fi
echo "== Pinocchio $("$VENV/bin/python" -c 'import pinocchio; print(pinocchio.__version__)')"
"$OUT/bench" puma560 models/puma560.urdf panda models/panda-like.urdf
echo "== usde"
cargo bench -p usde-urdf --bench dynamics 2>/dev/null | grep -E "time:" | sed 's/ \+/ /g'
