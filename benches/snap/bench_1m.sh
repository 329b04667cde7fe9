#!/bin/bash
# One run, same machine, back to back: Open3D Poisson depth 10 (the file's normals: true normals), pointweave
# snap, Open3D Poisson depth 9, on a 1M-point closed cloud.
#   bench_1m.sh [IN [OUTDIR]]   (default: the synthetic 1M torus; make_1m_real.py makes the real ones)
cd /work/snap-bench
IN=${1:-synth/torus_n1000000_s0.ply}; O=${2:-bench1M}; mkdir -p $O
echo "input $IN; load before: $(cat /proc/loadavg)"
/usr/bin/time -f "o3d_poisson_d10 wall %e s peak %M KB" python3 /work/shared/peers/run_open3d.py poisson $IN $O/o3d_d10.ply --depth 10 > $O/o3d.out 2> $O/o3d.err; tail -1 $O/o3d.err
/usr/bin/time -f "pointweave snap wall %e s peak %M KB" ${PW:-/work/pw-bin/pointweave} mesh $IN -o $O/pw.ply --method snap --json > $O/pw.json 2> $O/pw.err; tail -1 $O/pw.err
[ -n "${NO_D9:-}" ] || { /usr/bin/time -f "o3d_poisson_d9 wall %e s peak %M KB" python3 /work/shared/peers/run_open3d.py poisson $IN $O/o3d_d9.ply --depth 9 > $O/o3d9.out 2> $O/o3d9.err; tail -1 $O/o3d9.err; }
echo "load after: $(cat /proc/loadavg)"
