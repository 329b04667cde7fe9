#!/bin/bash
# runs pointweave mesh --method snap on every synthetic and real closed cloud; one JSON line each
cd /work/snap-bench; OUT=${OUT:-out}; mkdir -p $OUT; PW=${PW:-/work/pw-bin/pointweave}
for f in synth/sphere_n20000_s0.ply synth/sphere_n20000_sp0.1.ply synth/torus_n20000_s0.ply synth/torus_n20000_sp0.1.ply synth/dtorus_n20000_s0.ply synth/dtorus_n20000_sp0.1.ply synth/genus3_n20000.clean.ply synth/genus3_n20000_sp0.1.ply real/*.ply; do
  b=$(basename $f .ply)
  /usr/bin/time -f "%e %M" -o $OUT/$b.time timeout 300 $PW mesh $f -o $OUT/$b.mesh.ply --method snap --json > $OUT/$b.json 2> $OUT/$b.err
  echo "$b rc=$? $(cat $OUT/$b.time | tail -1) $(python3 -c "
import json,sys
try:
  r=json.load(open('$OUT/$b.json')); t=r['topology']
  print('used %d/%d closed %s em %s vm %s genus %s folds %d res %.2f' % (r['points_used'], r['points'], t['closed'], t['edge_manifold'], t['vertex_manifold'], t['genus'], r['folds'], r['resolution']))
except Exception as e: print('ERR', open('$OUT/$b.err').read().strip()[:200])
")"
done
