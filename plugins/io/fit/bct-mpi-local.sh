#!/usr/bin/env bash
# bct-mpi-local N PROGRAM ARGS... - runs PROGRAM on N Open MPI ranks of this
# machine without touching its network: inside a private network namespace
# holding only loopback (as tests/framework/netns-run), with the transports
# restricted to shared memory and loopback. `bct diagnose --cohort DIR
# --ranks N` runs through it (installed as build/bin/bct-mpi-local).
#
# Open MPI 4.1 (Debian 12) names: btl self,vader (vader = shared memory),
# pml ob1 (no UCX/OFI probing), btl_tcp_if_include and oob_tcp_if_include
# lo (the launcher's out-of-band channel on loopback). --oversubscribe: N may
# exceed the cores (this 2-core machine). As root (CI) Open MPI refuses to
# start without --allow-run-as-root. -q: no "the job has been aborted" notice
# when rank 0 exits with 3 (a bad series; every result was written); a
# crashed rank still prints its backtrace and mpirun its signal's code.
#
# On a cluster this script is not used: run the same program under the
# site's launcher, which knows the hosts and the network, e.g.
#   mpirun -n 64 --hostfile hosts build/bin/bct-diagnose-mpi --config C --cohort DIR --out OUT
#   srun -n 64 build/bin/bct-diagnose-mpi --config C --cohort DIR --out OUT
set -euo pipefail
case ${1:-} in -h|--help) sed -n '2,18p' "$0"; exit 0;; esac
if [ $# -lt 2 ] || ! [[ $1 =~ ^[1-9][0-9]*$ ]]; then
  echo "usage: bct-mpi-local N PROGRAM [ARGS...]  (N ranks, private network namespace)" >&2
  exit 2
fi
if [ "${BCT_IN_NETNS:-}" != 1 ]; then
  if [ "$(id -u)" = 0 ]; then
    exec unshare -n env BCT_IN_NETNS=1 "$0" "$@"
  else
    exec unshare -rn env BCT_IN_NETNS=1 "$0" "$@"
  fi
fi
ip link set lo up
n=$1; shift
root=()
[ "$(id -u)" = 0 ] && root=(--allow-run-as-root)
# Each rank runs its ensembles' seeds on OpenMP threads (plugins/io/fit/
# model.c): the cores shared out among the ranks, unless the user says.
cores=$(nproc 2>/dev/null || echo 1)
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-$(( cores / n > 0 ? cores / n : 1 ))}
exec mpirun -q "${root[@]}" -n "$n" --oversubscribe --bind-to none -x OMP_NUM_THREADS \
  --mca pml ob1 --mca btl self,vader --mca btl_tcp_if_include lo --mca oob_tcp_if_include lo \
  "$@"
