#!/usr/bin/env bash
# Renders a fixed set of scenes (single process and under mpiexec, every compositor) and prints
# each PNG's SHA-256: run before and after a refactor that must not change a pixel, then diff.
set -euo pipefail
usage() {
  echo "usage: scripts/image_digests.sh VL3_BINARY OUT_DIR" >&2
  exit 2
}
[ $# -eq 2 ] || usage
vl3=$1
out=$2
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
data="$root/../shared/data"
[ -x "$vl3" ] || { echo "image_digests: '$vl3' is not an executable" >&2; exit 2; }
mkdir -p "$out"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1

render() {
  local name=$1
  shift
  "$vl3" render "$@" --out "$out/$name.png" >/dev/null
}
render demo "$root/scenes/demo.json"
render effects "$root/scenes/effects.json" --size 384x384
render smoke_vdb --input "$data/vdb/smoke.vdb" --size 256x256
render amrex --input "$data/amr/amrex_plt1_Y" --array 'Y(H2O)' --size 256x256
# A DICOM series: copies of the CT slice stacked 5 mm apart (dcmodify, from Debian's dcmtk).
command -v dcmodify >/dev/null || { echo "image_digests: needs dcmodify (apt-get install dcmtk)" >&2; exit 2; }
mkdir -p "$out/series"
for i in $(seq 0 11); do
  slice="$out/series/slice_$i.dcm"
  cp "$data/dicom/pydicom/CT_small.dcm" "$slice"
  dcmodify -nb -m "(0020,0032)=-158.135803\\-179.035797\\$((i * 5 - 75))" -m "(0020,0013)=$((i + 1))" \
    -m "(0008,0018)=1.3.6.1.4.1.5962.99.$i" "$slice" >/dev/null
done
render dicom --input "$out/series" --size 256x256
# The device backends on the same scenes (dense, effects, sparse, AMR), where they run here.
for backend in opencl glsl; do
  "$vl3" render --input synthetic:marschner-lobb:16 --backend "$backend" --out "$out/probe.png" >/dev/null 2>&1 ||
    continue
  render "${backend}_demo" "$root/scenes/demo.json" --backend "$backend"
  render "${backend}_effects" "$root/scenes/effects.json" --size 384x384 --backend "$backend"
  render "${backend}_smoke_vdb" --input "$data/vdb/smoke.vdb" --size 256x256 --backend "$backend"
  render "${backend}_amrex" --input "$data/amr/amrex_plt1_Y" --array 'Y(H2O)' --size 256x256 --backend "$backend"
done
rm -f "$out/probe.png"
for compositor in serial-direct-send parallel-direct-send binary-swap radix-k; do
  mpiexec --oversubscribe -n 4 "$vl3" render "$root/scenes/demo.json" --size 256x256 --threads 1 \
    --compositor "$compositor" --out "$out/mpi4_$compositor.png" >/dev/null
done
(cd "$out" && sha256sum ./*.png)
