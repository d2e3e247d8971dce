#!/usr/bin/env bash
# symscan developer entry point. Each command starts from nothing on Debian 12:
#   ./dev.sh demo    install dependencies, build, start symscan-server (embedded SQLite store), upload a
#                    generated scan, run detection on the server and download the results to out/demo/
#   ./dev.sh test    install dependencies, build, run every test and a short fuzz run
#   ./dev.sh serve   install dependencies, build, run symscan-server on 127.0.0.1:50051 (data in ./symscan-data)
#   ./dev.sh bench   install dependencies, build, run the benchmarks (features, detection, service)
#   ./dev.sh fuzz [SECONDS]   libFuzzer run of every parser (default 20 s each)
#   ./dev.sh data    download the public test scans (Debian packages) into build/data
#   ./dev.sh viewers install Debian's CloudCompare and MeshLab, open labels.ply and lines.ply in them
#                    headless (xvfb), check that the labels arrive as scalar fields / quality, and
#                    save a screenshot of CloudCompare with labels.ply (out/viewers/cloudcompare.png)
set -euo pipefail
cd "$(dirname "$0")"
ROOT=$(pwd)
BUILD=${SYMSCAN_BUILD_DIR:-$ROOT/build}
JOBS=${SYMSCAN_JOBS:-$(nproc)}

PACKAGES=(cmake ninja-build g++ clang libclang-rt-14-dev pkg-config ccache git ca-certificates
  libeigen3-dev libtbb-dev libspdlog-dev libnanoflann-dev libcli11-dev zlib1g-dev nlohmann-json3-dev
  libpcl-dev libopenvdb-dev libboost-iostreams-dev
  libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler
  libgtest-dev libgmock-dev libbenchmark-dev libsqlite3-dev libpq-dev libcurl4-openssl-dev libssl-dev libabsl-dev liblzf-dev
  python3 python3-grpcio python3-protobuf python3-jsonschema assimp-utils openssl)

# Only for the tests: a real PostgreSQL server for the shared-store suite and the replica tests.
TEST_PACKAGES=(postgresql-15)

log() { printf '\033[1m== %s\033[0m\n' "$*" >&2; }

deps() {
  local missing=()
  for p in "${PACKAGES[@]}" "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if [ ${#missing[@]} -eq 0 ]; then return; fi
  log "installing ${#missing[@]} Debian packages: ${missing[*]}"
  local SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
}

build() {
  log "building in $BUILD"
  cmake -S "$ROOT" -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
  cmake --build "$BUILD" -j "$JOBS"
}

data() {
  # Real third-party scans from Debian packages (CC0 / BSD / KIT), cached in build/data.
  local dest="$BUILD/data"
  mkdir -p "$dest/debs" "$dest/x"
  (cd "$dest/debs"
   for p in libcgal-demo python3-pcl assimp-testmodels; do
     ls "${p}"_*.deb >/dev/null 2>&1 || apt-get download "$p" >/dev/null 2>&1 || { apt-get update -qq && apt-get download "$p" >/dev/null; }
     [ -d "$dest/x/$p" ] || dpkg-deb -x "${p}"_*.deb "$dest/x/$p"
   done)
  local c="$dest/x/libcgal-demo/usr/share/doc/libcgal-dev"
  if [ ! -d "$dest/cgal/data" ]; then
    mkdir -p "$dest/cgal"
    tar xzf "$c/data.tar.gz" -C "$dest/cgal"
    tar xzf "$c/examples.tar.gz" -C "$dest/cgal" examples/Point_set_processing_3/data
  fi
  ln -sfn "$dest/x/python3-pcl/usr/share/doc/python3-pcl/examples" "$dest/pcl-examples"
  ln -sfn "$dest/x/assimp-testmodels/usr/share/assimp/models" "$dest/assimp-models"
  # Models with exactly repeated parts for `symscan-bench eval --set real`, converted to OBJ
  # with the node transforms applied (docs/evaluation.md, "Real models").
  mkdir -p "$dest/real"
  local m="$dest/assimp-models" name src
  while read -r name src; do
    [ -s "$dest/real/$name.obj" ] || assimp export "$m/$src" "$dest/real/$name.obj" -ptv >/dev/null 2>&1 ||
      { echo "data: assimp could not convert $src" >&2; rm -f "$dest/real/$name.obj"; }
  done <<'MODELS'
fzk-haus IFC/AC14-FZK-Haus.ifc
regr01-house OBJ/regr01.obj
2cylinder-engine glTF2/2CylinderEngine-glTF-Binary/2CylinderEngine.glb
milk-truck glTF/CesiumMilkTruck/CesiumMilkTruck.gltf
jeep MS3D/jeep1.ms3d
at-at Q3D/E-AT-AT.q3o
spider OBJ/spider.obj
teapots Collada/teapot_instancenodes.DAE
mannequin ASE/MotionCaptureROM.ase
phosphoric-acid MDL/MDL7 (3DGS A7)/PhosphoricAcid_MDl7.mdl
MODELS
  echo "$dest"
}

fuzz() {
  local seconds=${1:-20}
  local fb="$BUILD-fuzz"
  log "building libFuzzer targets (clang) in $fb"
  cmake -S "$ROOT" -B "$fb" -G Ninja -DSYMSCAN_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang \
    -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
  cmake --build "$fb" -j "$JOBS"
  local failed=0
  for r in ply pcd las xyz obj off stl config request; do
    local work="$fb/corpus-$r"
    mkdir -p "$work" "$fb/crashes"
    cp -n "$ROOT/tests/fuzz/corpus/$r/"* "$work/" 2>/dev/null || true
    log "fuzzing $r for ${seconds}s"
    if ! "$fb/tests/fuzz/fuzz_$r" -max_total_time="$seconds" -max_len=65536 -rss_limit_mb=2048 -timeout=10 \
         -artifact_prefix="$fb/crashes/$r-" "$work" > "$fb/fuzz-$r.log" 2>&1; then
      echo "fuzz_$r found a failure; see $fb/fuzz-$r.log and $fb/crashes/ (copy the input to tests/fuzz/regressions/$r/)" >&2
      tail -30 "$fb/fuzz-$r.log" >&2
      failed=1
    else
      grep -E "^Done [0-9]+ runs" "$fb/fuzz-$r.log" | tail -1 >&2 || true
    fi
  done
  return $failed
}

demo() {
  deps
  build
  local out="$ROOT/out/demo"
  rm -rf "$out/server-data" "$out/detect" "$out/server.port"
  mkdir -p "$out"
  log "starting symscan-server (embedded SQLite store in $out/server-data)"
  "$BUILD/server/symscan-server" --listen 127.0.0.1:0 --data-dir "$out/server-data" --port-file "$out/server.port" \
    > "$out/server.log" 2>&1 &
  local pid=$!
  trap 'kill -TERM '"$pid"' 2>/dev/null; wait '"$pid"' 2>/dev/null || true' EXIT
  for _ in $(seq 1 300); do [ -s "$out/server.port" ] && break; sleep 0.1; done
  [ -s "$out/server.port" ] || { cat "$out/server.log" >&2; echo "symscan-server did not start" >&2; exit 1; }
  export SYMSCAN_SERVER="127.0.0.1:$(cat "$out/server.port")"
  "$BUILD/client/symscan" health
  log "generating a plate with 8 raised glyphs (2 shapes, mirrored copies, a hole), 190,000 points"
  "$BUILD/tests/bench/symscan-bench" generate glyphs --noise 0.002 --out "$out/glyphs.ply"
  log "symscan submit $out/glyphs.ply --reconstruct   (upload, then detection on the server)"
  local job
  job=$("$BUILD/client/symscan" submit "$out/glyphs.ply" --seed 1 --reconstruct)
  log "symscan watch $job"
  "$BUILD/client/symscan" watch "$job"
  log "symscan results $job --out $out/detect"
  "$BUILD/client/symscan" results "$job" --out "$out/detect"
  "$BUILD/client/symscan" status "$job"
  "$BUILD/client/symscan" render "$out/detect/labels.ply" --color-by instance --view top --out "$out/detect/labels.png"
  log "results: $out/detect (result.json, labels.ply, urshape_*.ply, reconstructed.ply, labels.png); server log $out/server.log"
}

serve() {
  deps
  build
  log "symscan-server on ${SYMSCAN_LISTEN:-127.0.0.1:50051}, data in ${SYMSCAN_DATA_DIR:-$ROOT/symscan-data} (Ctrl-C stops it)"
  exec "$BUILD/server/symscan-server" --listen "${SYMSCAN_LISTEN:-127.0.0.1:50051}" --data-dir "${SYMSCAN_DATA_DIR:-$ROOT/symscan-data}"
}

deploy_check() {
  log "checking deploy/ (container, systemd, Helm chart, manifests)"
  "$ROOT/deploy/check.sh"
}

# node and npm (for s3rver in the tests), from Debian when missing; a node that is already
# there (another distribution of it) is kept.
node_tools() {
  local SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  local missing=()
  command -v node >/dev/null || missing+=(nodejs)
  command -v npm >/dev/null || missing+=(npm)
  [ ${#missing[@]} -eq 0 ] && return
  log "installing ${missing[*]}"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
}

run_tests() {
  deps "${TEST_PACKAGES[@]}"
  build
  SYMSCAN_TEST_DATA=$(data) || SYMSCAN_TEST_DATA=""
  export SYMSCAN_TEST_DATA
  # A throwaway PostgreSQL cluster and S3-compatible server (s3rver, from npm) on loopback,
  # stopped when the tests end.
  local pg s3
  pg=$(mktemp -d /tmp/symscan-test-postgres.XXXXXX)
  s3=$(mktemp -d /tmp/symscan-test-s3.XXXXXX)
  SYMSCAN_TEST_POSTGRES=$("$ROOT/tests/support/postgres_cluster.sh" start "$pg")
  trap '"$ROOT/tests/support/postgres_cluster.sh" stop "'"$pg"'"' EXIT
  node_tools
  SYMSCAN_TEST_S3=$("$ROOT/tests/support/s3_server.sh" start "$s3")
  trap '"$ROOT/tests/support/postgres_cluster.sh" stop "'"$pg"'"; "$ROOT/tests/support/s3_server.sh" stop "'"$s3"'"' EXIT
  export SYMSCAN_TEST_POSTGRES SYMSCAN_REQUIRE_POSTGRES=1 SYMSCAN_TEST_S3 SYMSCAN_REQUIRE_S3=1
  log "running tests (real data: ${SYMSCAN_TEST_DATA:-none}; PostgreSQL: $SYMSCAN_TEST_POSTGRES; S3: $SYMSCAN_TEST_S3)"
  (cd "$BUILD" && ctest --output-on-failure -j "$JOBS" --timeout 900)
  deploy_check
  fuzz "${SYMSCAN_FUZZ_SECONDS:-15}"
  log "all tests passed"
}

bench() {
  deps "${TEST_PACKAGES[@]}"
  build
  local d
  d=$(data)
  "$BUILD/tests/bench/symscan-bench" features --points "${SYMSCAN_BENCH_POINTS:-1000000}" --repeat 3 --out "$ROOT/out/bench" \
    "$d/cgal/data/points_3/building.ply" "$d/pcl-examples/pcldata/tutorials/table_scene_lms400.pcd"
  "$BUILD/tests/bench/symscan-bench" detect
  "$BUILD/tests/bench/symscan-bench" keypoints --max-points 150000 "$d/cgal/data/points_3/kitten.xyz" \
    "$d/cgal/data/points_3/hippo1.ply" "$d/cgal/data/points_3/oni.ply" "$d/cgal/data/points_3/building.ply" \
    "$d/pcl-examples/pcldata/tutorials/table_scene_lms400.pcd"
  # The service bench's store rows need a PostgreSQL server: a throwaway loopback cluster.
  local pg
  pg=$(mktemp -d /tmp/symscan-bench-postgres.XXXXXX)
  local url
  url=$("$ROOT/tests/support/postgres_cluster.sh" start "$pg")
  trap '"$ROOT/tests/support/postgres_cluster.sh" stop "'"$pg"'"' EXIT
  "$BUILD/tests/bench/symscan-bench" service --upload-mb 256 --clients 50 --fetch-repeat 10 --postgres "$url"
}

viewers() {
  deps
  build
  local SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  local missing=()
  for p in cloudcompare meshlab xvfb xauth x11-apps netpbm xdotool; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if [ ${#missing[@]} -gt 0 ]; then
    log "installing ${missing[*]}"
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
  fi
  local out="$ROOT/out/viewers"
  rm -rf "$out" && mkdir -p "$out"
  "$BUILD/tests/bench/symscan-bench" generate glyphs --out "$out/glyphs.ply" --points 60000 --seed 1 >/dev/null
  "$BUILD/client/symscan" detect "$out/glyphs.ply" --out "$out/detect" --seed 1 --quiet
  "$BUILD/client/symscan" features "$out/glyphs.ply" --out "$out/features" --quiet
  local failed=0
  check() {  # FILE PATTERN WHAT
    if grep -q -- "$2" "$1"; then log "ok: $3"; else echo "FAILED: $3 ($1 lacks '$2')" >&2; failed=1; fi
  }
  (cd "$out/detect" && xvfb-run -a CloudCompare -SILENT -O labels.ply -C_EXPORT_FMT ASC -ADD_HEADER -SAVE_CLOUDS >"$out/cc-labels.log" 2>&1)
  (cd "$out/features" && xvfb-run -a CloudCompare -SILENT -O lines.ply -C_EXPORT_FMT ASC -ADD_HEADER -SAVE_CLOUDS >"$out/cc-lines.log" 2>&1)
  head -1 "$out"/detect/labels_*.asc > "$out/cc-labels-header.txt" 2>/dev/null || true
  head -1 "$out"/features/lines_*.asc > "$out/cc-lines-header.txt" 2>/dev/null || true
  check "$out/cc-labels-header.txt" "symmetry instance input_index" "CloudCompare loads labels.ply's scalar fields"
  check "$out/cc-lines-header.txt" "cluster" "CloudCompare loads lines.ply's scalar fields"
  xvfb-run -a meshlabserver -i "$out/detect/labels.ply" -o "$out/meshlab-labels.ply" -m vc vq >"$out/meshlab.log" 2>&1 || true
  check "$out/meshlab-labels.ply" "property float quality" "MeshLab reads labels.ply's quality"
  check "$out/meshlab-labels.ply" "property uchar red" "MeshLab reads labels.ply's colours"
  # A screenshot of CloudCompare's window with labels.ply (coloured by its first scalar field,
  # the symmetry): the GUI on a virtual screen; Return accepts the PLY import dialog.
  local display=":$((90 + RANDOM % 9))"
  Xvfb "$display" -screen 0 1280x900x24 >/dev/null 2>&1 &
  local xvfb=$!
  sleep 2
  (cd "$out/detect" && DISPLAY="$display" timeout 60 CloudCompare labels.ply >"$out/cc-gui.log" 2>&1 &)
  sleep 15
  DISPLAY="$display" xdotool key Return 2>/dev/null || true
  sleep 3
  DISPLAY="$display" xdotool key Return 2>/dev/null || true
  sleep 8
  DISPLAY="$display" xwd -root -silent 2>/dev/null | xwdtopnm 2>/dev/null | pnmtopng >"$out/cloudcompare.png" 2>/dev/null || true
  pkill -f "CloudCompare labels.ply" 2>/dev/null || true
  kill "$xvfb" 2>/dev/null || true
  [ -s "$out/cloudcompare.png" ] && log "screenshot: $out/cloudcompare.png"
  [ "$failed" -eq 0 ] || exit 1
  log "the viewers read every label (files in $out)"
}

case "${1:-}" in
  demo) demo ;;
  viewers) viewers ;;
  test) run_tests ;;
  bench) bench ;;
  serve) serve ;;
  fuzz) deps; fuzz "${2:-20}" ;;
  data) deps; data ;;
  *) sed -n '2,12p' "$0"; exit 2 ;;
esac
