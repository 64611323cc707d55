#!/usr/bin/env bash
# docs/btcpp.md's example as a BehaviorTree.CPP user builds it (issue 31):
# its files (the ```LANG FILE blocks) extracted from the doc into a fresh
# CMake project, built against the installed ilbert_btcpp
# (find_package(ilbert_btcpp 1), nothing of the ilbert build on its paths),
# and run on the trees `ilbert run` learns (and refines) of four shipped pipelines: each
# must end in SUCCESS in the example's tiny world. Then the package from the
# build tree, add_subdirectory(framework/btcpp) and framework/btcpp alone
# must configure too.
# Usage: doc_example.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$(cd "$1" && pwd)
src=$(cd "$2" && pwd)
# A fixed folder (not mktemp): the same paths every run, so ccache hits.
work="$build/test-output/btcpp_doc_example"
rm -rf "$work"
mkdir -p "$work/app"
launcher=()
command -v ccache >/dev/null 2>&1 && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)

cmake --install "$build" --prefix "$work/prefix" > "$work/install.log"
awk -v dir="$work/app" '
  /^```[a-z]+ [A-Za-z_.]+$/ { file = dir "/" $2; printf "" > file; next }
  /^```/ { if (file != "") close(file); file = ""; next }
  file != "" { print > file }
' "$src/docs/btcpp.md"
for f in CMakeLists.txt app.cpp tiny_world.hpp; do
  [ -s "$work/app/$f" ] || { echo "docs/btcpp.md has no \`\`\`LANG $f block"; exit 1; }
done

cmake -S "$work/app" -B "$work/app-build" -DCMAKE_PREFIX_PATH="$work/prefix" \
  -DCMAKE_BUILD_TYPE=Release "${launcher[@]}" > "$work/configure.log" ||
  { cat "$work/configure.log"; exit 1; }
cmake --build "$work/app-build" > "$work/build.log" 2>&1 || { cat "$work/build.log"; exit 1; }

for p in trash_disposal tower sort clear_table; do
  # The tree as `ilbert run` leaves it in the model folder: learned, and
  # refined in the simulator with the pipeline's simulated teacher.
  "$build/bin/ilbert" run "$src/pipelines/$p.yaml" --out "$work/$p" \
    > "$work/$p.log" 2>&1 ||
    { cat "$work/$p.log"; exit 1; }
  out=$("$work/app-build/app" "$src/pipelines/$p.yaml" "$work/$p/model/bt.xml") ||
    { echo "$p: the example did not succeed: $out"; exit 1; }
  echo "$p: $out"
  case "$out" in SUCCESS*) ;; *) echo "$p: expected SUCCESS"; exit 1 ;; esac
done

# The build tree's package (ilbert_btcpp_DIR=BUILD/framework/btcpp).
cmake -S "$work/app" -B "$work/app-buildtree" -Dilbert_btcpp_DIR="$build/framework/btcpp" \
  "${launcher[@]}" > "$work/configure-buildtree.log" ||
  { cat "$work/configure-buildtree.log"; exit 1; }
# add_subdirectory(framework/btcpp) from a project of the user's.
btcpp_dir=$(sed -n 's/^behaviortree_cpp_DIR:[A-Z]*=//p' "$build/CMakeCache.txt")
mkdir -p "$work/sub"
cat > "$work/sub/CMakeLists.txt" <<CMAKE
cmake_minimum_required(VERSION 3.22)
project(uses_ilbert_btcpp LANGUAGES CXX)
add_subdirectory("$src/framework/btcpp" ilbert_btcpp)
if(NOT TARGET ilbert_btcpp::ilbert_btcpp)
  message(FATAL_ERROR "add_subdirectory(framework/btcpp) made no ilbert_btcpp::ilbert_btcpp")
endif()
CMAKE
cmake -S "$work/sub" -B "$work/sub-build" -Dbehaviortree_cpp_DIR="$btcpp_dir" \
  > "$work/configure-sub.log" || { cat "$work/configure-sub.log"; exit 1; }
# framework/btcpp configured alone (cmake -S framework/btcpp).
cmake -S "$src/framework/btcpp" -B "$work/alone-build" -Dbehaviortree_cpp_DIR="$btcpp_dir" \
  > "$work/configure-alone.log" || { cat "$work/configure-alone.log"; exit 1; }
echo "docs/btcpp.md's example: built against the installed package, SUCCESS on 4 trees"
