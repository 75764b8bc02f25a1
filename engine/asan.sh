#!/usr/bin/env bash
# Build the compiled engine with AddressSanitizer into a folder of its own and run the engine's
# tests against it: every wrong argument of tests/test_hostile_extension.py, the two-thread
# case, and the cross-check of tests/test_compiled_engine.py, with ASan watching every read and
# write of the C++ loop.
#
#   engine/asan.sh [BUILD_DIR [PYTEST ARGS...]]   (default: a temporary folder, removed after)
#
# Needs the test environment (pip install -e ".[test]") and g++ with libasan; the build takes
# 2-4 minutes and about 2 GB (the Pinocchio unit). The shared venv's engine is not touched: the
# sanitised build is installed with --target and put first on PYTHONPATH. Python itself is not
# built with ASan, so libasan is preloaded (with libstdc++), and leak checking is off (the
# interpreter keeps objects alive at exit on purpose). Exit status: that of pytest (ASan aborts the run at the
# first bad access, with its report on stderr).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-}"
[[ $# -gt 0 ]] && shift
if [[ -z "$build" ]]; then
  build="$(mktemp -d)"
  trap 'rm -rf "$build"' EXIT
fi
# Eigen turns off "malloc is already aligned" under ASan; libpinocchio (not sanitised) was built
# with it on, so without the define the two free each other's matrices differently (a false
# heap-buffer-overflow in Eigen's handmade_aligned_free as soon as a pinocchio::Data is replaced)
flags="-fsanitize=address -fno-omit-frame-pointer -g -DEIGEN_MALLOC_ALREADY_ALIGNED=1"
pip install --quiet --no-deps --upgrade --target "$build" \
  -C cmake.build-type=RelWithDebInfo \
  -C "cmake.define.CMAKE_CXX_FLAGS=$flags" \
  -C "cmake.define.CMAKE_MODULE_LINKER_FLAGS=-fsanitize=address" \
  -C "cmake.define.CMAKE_SHARED_LINKER_FLAGS=-fsanitize=address" \
  -C build-dir="$build/.build" \
  "$root/engine"
export PYTHONPATH="$root/src:$build"
# libstdc++ preloaded after libasan, so that ASan's __cxa_throw interceptor finds the real one
# (without it the first C++ exception of Pinocchio's bindings aborts the interpreter)
export LD_PRELOAD="$(g++ -print-file-name=libasan.so) $(g++ -print-file-name=libstdc++.so)"
export ASAN_OPTIONS="detect_leaks=0:abort_on_error=1:halt_on_error=1"
python -c "import hybrid_impedance_engine, sys; print('ASan engine:', hybrid_impedance_engine.__file__, file=sys.stderr)"
cd "$root"
python -m pytest -q -p no:cacheprovider tests/test_hostile_extension.py tests/test_engine_pieces.py \
  tests/test_compiled_engine.py "$@"
