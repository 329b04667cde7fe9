#!/bin/bash
# One run, same machine, back to back: Open3D Poisson depth 10 (true normals) and pointweave snap on the 1M torus.
cd /work/snap-bench
IN=synth/torus_n1000000_s0.ply
echo "load before: $(cat /proc/loadavg)"
/usr/bin/time -f "o3d_poisson_d10 wall %e s peak %M KB" python3 /work/shared/peers/run_open3d.py poisson $IN bench1M/o3d_d10.ply --depth 10 > bench1M/o3d.out 2> bench1M/o3d.err; tail -1 bench1M/o3d.err
/usr/bin/time -f "pointweave snap wall %e s peak %M KB" ${PW:-/work/pw-bin/pointweave.v8} mesh $IN -o bench1M/pw.ply --method snap --json > bench1M/pw.json 2> bench1M/pw.err; tail -1 bench1M/pw.err
/usr/bin/time -f "o3d_poisson_d9 wall %e s peak %M KB" python3 /work/shared/peers/run_open3d.py poisson $IN bench1M/o3d_d9.ply --depth 9 > bench1M/o3d9.out 2> bench1M/o3d9.err; tail -1 bench1M/o3d9.err
echo "load after: $(cat /proc/loadavg)"
