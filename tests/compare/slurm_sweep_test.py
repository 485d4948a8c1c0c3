"""docs/slurm_sweep.sh on a real Slurm: a one-node cluster from Debian's
slurm-wlm and munge, started here (its own munge key, sockets, ports, state
and logs in a temporary directory; slurmctld and slurmd as root), runs a
small DEM sweep as a job array of two shards with two MPI ranks each
(srun --mpi=pmix), merges it with a dependent job as the script's header
says, and the merged map must equal the serial map value for value. The
daemons are stopped at the end, whatever happened.

Exit 77 (ctest: skipped, with the reason printed) only where Slurm cannot
start here: not root, a daemon binary missing, or the daemons not coming up;
a failure of the sweep itself is a failure (exit 1).

usage: slurm_sweep_test.py   (SELFCHARGE_BIN, SELFCHARGE_SOURCE set by ctest)
"""
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time

import h5py
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from compare_cli_test import dem_cfg, same_maps  # noqa: E402  (the CLI tests' tiny DEM sweep and map equality)

BIN = os.path.abspath(os.environ.get("SELFCHARGE_BIN", "build/bin/selfcharge"))
SRC = os.path.abspath(os.environ.get("SELFCHARGE_SOURCE", "."))
SKIP = 77


def skip(why):
    print("SKIP: " + why)
    sys.exit(SKIP)


def fail(why):
    print("FAIL: " + why)
    sys.exit(1)


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def pid_of(path):
    try:
        return int(open(path).read().split()[0])
    except (OSError, ValueError, IndexError):
        return None


def stop(pidfiles):
    for p in pidfiles:
        pid = pid_of(p)
        if pid:
            try:
                os.kill(pid, signal.SIGTERM)
            except ProcessLookupError:
                pass
    deadline = time.time() + 15
    for p in pidfiles:
        pid = pid_of(p)
        while pid and time.time() < deadline:
            try:
                os.kill(pid, 0)
            except ProcessLookupError:
                break
            time.sleep(0.2)
        else:
            if pid:
                try:
                    os.kill(pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass


def wait_gone(job, env, seconds):
    deadline = time.time() + seconds
    while time.time() < deadline:
        q = subprocess.run(["squeue", "-h", "-j", job], capture_output=True, text=True, env=env)
        if q.returncode == 0 and not q.stdout.strip():
            return True
        time.sleep(1)
    return False


def main():
    if os.geteuid() != 0:
        skip("slurmd must run as root to start job steps, and this test is not root")
    for b in ("munged", "slurmctld", "slurmd", "sbatch", "squeue", "sinfo", "srun"):
        if shutil.which(b) is None:
            skip(b + " not found (Debian packages slurm-wlm and munge)")
    tmp = tempfile.mkdtemp(prefix="selfcharge_slurm.")
    pidfiles = [os.path.join(tmp, n) for n in ("slurmd.pid", "slurmctld.pid", "munged.pid")]
    try:
        run_cluster(tmp, pidfiles)
    finally:
        stop(pidfiles)
        shutil.rmtree(tmp, ignore_errors=True)


def run_cluster(tmp, pidfiles):
    host = socket.gethostname().split(".")[0]
    key = os.path.join(tmp, "munge.key")
    with open(key, "wb") as f:
        f.write(os.urandom(1024))
    os.chmod(key, 0o600)
    sock = os.path.join(tmp, "munge.sock")
    for d in ("state", "spool"):
        os.makedirs(os.path.join(tmp, d))
    subprocess.run(["munged", "--force", "--key-file=" + key, "--socket=" + sock,
                    "--pid-file=" + pidfiles[2], "--log-file=" + os.path.join(tmp, "munged.log"),
                    "--seed-file=" + os.path.join(tmp, "munge.seed")], check=False)
    conf = os.path.join(tmp, "slurm.conf")
    ncpu = os.cpu_count() or 2
    with open(conf, "w") as f:
        f.write(f"""ClusterName=selfcharge
SlurmctldHost={host}
SlurmUser=root
SlurmdUser=root
SlurmctldPort={free_port()}
SlurmdPort={free_port()}
StateSaveLocation={tmp}/state
SlurmdSpoolDir={tmp}/spool
SlurmctldPidFile={pidfiles[1]}
SlurmdPidFile={pidfiles[0]}
SlurmctldLogFile={tmp}/slurmctld.log
SlurmdLogFile={tmp}/slurmd.log
AuthType=auth/munge
AuthInfo=socket={sock}
CredType=cred/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
NodeName={host} CPUs={ncpu} State=UNKNOWN
PartitionName=test Nodes={host} Default=YES MaxTime=INFINITE State=UP
""")
    env = dict(os.environ)
    env.update({"SLURM_CONF": conf, "PATH": os.path.dirname(BIN) + os.pathsep + env.get("PATH", ""),
                "OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1",
                "OMPI_MCA_btl": "self,vader", "OMPI_MCA_btl_vader_single_copy_mechanism": "none"})
    for d in ("slurmctld", "slurmd"):
        subprocess.run([d, "-f", conf], env=env, check=False)
    deadline = time.time() + 30
    up = False
    while time.time() < deadline and not up:
        s = subprocess.run(["sinfo", "-h", "-o", "%T"], capture_output=True, text=True, env=env)
        up = s.returncode == 0 and s.stdout.strip() == "idle"
        time.sleep(0.5)
    if not up:
        logs = ""
        for n in ("munged.log", "slurmctld.log", "slurmd.log"):
            p = os.path.join(tmp, n)
            if os.path.exists(p):
                logs += f"\n--- {n}\n" + "".join(open(p).readlines()[-5:])
        skip("the one-node Slurm did not come up within 30 s" + logs)
    print(f"slurm up on {host} ({ncpu} CPUs)")

    cfg = dem_cfg(tmp)
    serial, sharded = os.path.join(tmp, "serial"), os.path.join(tmp, "slurm")
    p = subprocess.run([BIN, "-q", "sweep", "dem", "--config", cfg, "--out", serial], capture_output=True, text=True)
    if p.returncode != 0:
        fail("serial sweep: " + p.stderr)
    # The script as documented, two ranks per shard instead of its 4 (this
    # machine's cores), two array tasks.
    ranks = str(min(2, ncpu))
    sb = subprocess.run(["sbatch", "--parsable", "--array=0-1", "--ntasks=" + ranks, "--chdir=" + tmp,
                         "--export=ALL", os.path.join(SRC, "docs", "slurm_sweep.sh"), cfg, sharded],
                        capture_output=True, text=True, env=env)
    if sb.returncode != 0:
        fail("sbatch: " + sb.stderr)
    job = sb.stdout.strip().split(";")[0]
    if not wait_gone(job, env, 300):
        fail("job array " + job + " did not finish within 300 s")
    mg = subprocess.run(["sbatch", "--parsable", "--dependency=afterany:" + job, "--chdir=" + tmp, "--export=ALL",
                         "--output=" + os.path.join(tmp, "merge.out"),
                         "--wrap", f"selfcharge -q sweep dem --config {cfg} --out {sharded} --merge-only"],
                        capture_output=True, text=True, env=env)
    if mg.returncode != 0:
        fail("sbatch (merge): " + mg.stderr)
    merge = mg.stdout.strip().split(";")[0]
    if not wait_gone(merge, env, 120):
        fail("merge job did not finish within 120 s")
    outs = sorted(n for n in os.listdir(tmp) if n.startswith("slurm-"))
    if len(outs) != 2:
        fail(f"expected the two array tasks' logs, found {outs}")
    got = os.path.join(sharded, "rate_map.h5")
    if not os.path.exists(got):
        fail("no merged map; task logs:\n" + "".join(open(os.path.join(tmp, o)).read()[-2000:] for o in outs))
    if not same_maps(got, os.path.join(serial, "rate_map.h5")):
        fail("the Slurm map differs from the serial one")
    with h5py.File(got) as f:
        nsets = len(f.keys())
        if not np.all(f["done"][()]):
            fail("not every point done in the Slurm map")
    print(f"PASS: job array {job} (2 shards x {ranks} ranks, srun --mpi=pmix) + merge job {merge}: "
          f"the map equals the serial one in all {nsets} datasets")


if __name__ == "__main__":
    main()
