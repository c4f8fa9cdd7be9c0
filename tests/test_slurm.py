"""The SLURM profile for real: a single-node SLURM (munge, slurmctld, slurmd) started by the test, a
smoke workflow submitted through ``profiles/slurm``, its jobs in SLURM's records, outputs like a
local run's.

Needs Debian's ``slurm-wlm`` and ``munge`` and the Snakemake SLURM plugin (``bash setup.sh
cluster``), and root (the daemons run as root). Without them the tests skip, saying which part is
missing; a daemon that does not start skips with the call and the last lines of its log. Accounting
storage (slurmdbd and a database) is not set up: ``sacct`` then answers "accounting storage is
disabled", so the jobs are read from the job-completion records (``JobCompType=jobcomp/filetxt``,
``sacct --completion``) and the plugin polls ``squeue`` (``MinJobAge`` keeps finished jobs listed).
"""

import importlib.util
import json
import os
import re
import shutil
import socket
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from tests.conftest import copy_project

pytestmark = [pytest.mark.slurm, pytest.mark.workflow, pytest.mark.liggghts]

DAEMONS = ("munged", "slurmctld", "slurmd", "sbatch", "squeue", "sacct", "sinfo", "scontrol")
TARGETS = ["results/smoke/restitution/calibration/sand-calibrated.csv",
           "results/smoke/restitution/calibration/rubber-calibrated.csv"]
#: A smoke heap on the smoke scale's 2 MPI ranks (rubber: no calibration heaps before it, about 10 s).
HEAP = "results/smoke/repose/heaps/rubber/seed0.json"


def _conf(root: Path) -> str:
    host = socket.gethostname().split(".")[0]
    mem_mb = int(Path("/proc/meminfo").read_text().split()[1]) // 1024 - 1024
    return f"""ClusterName=projecttest
SlurmctldHost={host}
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
ReturnToService=2
MinJobAge=900
StateSaveLocation={root}/state
SlurmdSpoolDir={root}/spool
SlurmctldPidFile={root}/slurmctld.pid
SlurmdPidFile={root}/slurmd.pid
SlurmctldLogFile={root}/slurmctld.log
SlurmdLogFile={root}/slurmd.log
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/filetxt
JobCompLoc={root}/jobcomp.txt
MpiDefault=none
NodeName={host} CPUs={os.cpu_count()} RealMemory={mem_mb} State=UNKNOWN
PartitionName=main Nodes={host} Default=YES MaxTime=INFINITE State=UP
"""


def _tail(path: Path, n: int = 8) -> str:
    try:
        return "\n".join(path.read_text(errors="replace").splitlines()[-n:])
    except OSError:
        return "(no log)"


@pytest.fixture(scope="module")
def slurm(tmp_path_factory, request):
    missing = [d for d in DAEMONS if shutil.which(d) is None]
    if missing:
        pytest.skip(f"SLURM not installed ({', '.join(missing)} missing): bash setup.sh cluster")
    if importlib.util.find_spec("snakemake_executor_plugin_slurm") is None:
        pytest.skip("snakemake-executor-plugin-slurm not installed: bash setup.sh cluster")
    if os.geteuid() != 0:
        pytest.skip("the test starts slurmctld and slurmd as root; not root here")
    for daemon in ("slurmctld", "slurmd"):
        if subprocess.run(["pgrep", "-x", daemon], capture_output=True).returncode == 0:
            pytest.skip(f"a {daemon} is already running on this machine: not starting a second")
    # Snakemake's job step removes SLURM_CONF (it keeps only the job's identity among the SLURM
    # variables), so srun inside a job reads the default path, as on a real cluster
    system_conf = Path("/etc/slurm/slurm.conf")
    if system_conf.exists():
        pytest.skip(f"{system_conf} exists: this machine has its own SLURM, not starting a test one")
    root = tmp_path_factory.mktemp("slurm")
    (root / "state").mkdir()
    (root / "spool").mkdir()
    conf = root / "slurm.conf"
    conf.write_text(_conf(root))
    system_conf.parent.mkdir(parents=True, exist_ok=True)
    system_conf.write_text(conf.read_text())
    request.addfinalizer(lambda: system_conf.unlink(missing_ok=True))   # also after a skip below
    # single-process steps (a drop calibration) run without PMI; the heap's ranks are wired by PMIx
    # (Debian's Open MPI has no PMI-2 support): what a site sets with DEM_SRUN_MPI
    env = dict(os.environ, SLURM_CONF=str(conf), DEM_SRUN_MPI="pmix")
    started_munge = False
    if subprocess.run("munge -n | unmunge", shell=True, capture_output=True).returncode != 0:
        Path("/run/munge").mkdir(parents=True, exist_ok=True)
        proc = subprocess.run(["munged", "--force"], capture_output=True, text=True)
        if proc.returncode != 0:
            pytest.skip(f"`munged --force` failed ({proc.returncode}): {proc.stderr.strip()[-300:]}")
        started_munge = True
    for daemon in ("slurmctld", "slurmd"):
        proc = subprocess.run([daemon], env=env, capture_output=True, text=True)
        if proc.returncode != 0:
            pytest.skip(f"`{daemon}` failed ({proc.returncode}): {proc.stderr.strip()[-300:]}\n"
                        f"{_tail(root / (daemon + '.log'))}")
    deadline = time.monotonic() + 60
    state = ""
    while time.monotonic() < deadline:
        state = subprocess.run(["sinfo", "-h", "-o", "%T"], env=env, capture_output=True, text=True).stdout.strip()
        if state in ("idle", "mixed", "allocated"):
            break
        time.sleep(1)
    else:
        subprocess.run(["scontrol", "shutdown"], env=env, capture_output=True)
        pytest.skip(f"the node never became idle (sinfo: {state!r}):\n{_tail(root / 'slurmd.log')}")
    try:
        yield env, root
    finally:
        subprocess.run(["scontrol", "shutdown"], env=env, capture_output=True)
        time.sleep(2)
    if started_munge:
        subprocess.run(["pkill", "-x", "munged"], capture_output=True)


@pytest.fixture(scope="module")
def submitted(slurm, tmp_path_factory):
    env, root = slurm
    work = copy_project(tmp_path_factory.mktemp("cluster"))
    proc = subprocess.run(
        [sys.executable, "-m", "snakemake", "--profile", "profiles/slurm", *TARGETS, HEAP,
         "--config", "scale=smoke", "--slurm-no-account", "--slurm-status-command", "squeue",
         "--slurm-init-seconds-before-status-checks", "5"],
        cwd=work, env=env, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    local = copy_project(tmp_path_factory.mktemp("local"))
    proc = subprocess.run([sys.executable, "-m", "snakemake", "--cores", "2", *TARGETS, HEAP, "--config", "scale=smoke"],
                          cwd=local, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return env, root, work, local


def test_the_jobs_ran_through_slurm(submitted):
    env, root, _, _ = submitted
    proc = subprocess.run(["sacct", "--completion", "-n", "-P", "-o", "JobID,JobName,State"], env=env,
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    done = [line for line in proc.stdout.splitlines() if line.endswith("|COMPLETED")]
    assert len(done) >= len(TARGETS), proc.stdout
    # the plugin names each job by the rule it runs
    records = (root / "jobcomp.txt").read_text()
    assert records.count("JobState=COMPLETED") >= len(TARGETS)


def test_outputs_are_those_of_a_local_run(submitted):
    _, _, work, local = submitted
    for target in TARGETS:
        cluster, here = pd.read_csv(work / target), pd.read_csv(local / target)
        assert list(cluster.columns) == list(here.columns)
        # the same deck on the same binary: the same calibrated restitution
        assert cluster["e_input"].iloc[0] == pytest.approx(here["e_input"].iloc[0], rel=1e-9)


def test_a_heap_job_is_an_mpi_job_whose_ranks_srun_starts(submitted):
    env, root, work, local = submitted
    cluster, here = json.loads((work / HEAP).read_text()), json.loads((local / HEAP).read_text())
    # inside the SLURM job the runner starts the ranks with srun (the job's tasks), outside with mpirun
    assert cluster["launcher"] == "srun" and here["launcher"] == "mpirun"
    assert cluster["ranks"] == here["ranks"] == 2
    screen = (work / cluster["workdir"] / "screen.txt").read_text()
    assert "2 by 1 by 1 MPI processor grid" in screen or "1 by 2 by 1 MPI processor grid" in screen, screen[:2000]
    assert cluster["n_inserted"] == here["n_inserted"]    # the same packing
    # the job held two tasks: the completion record's processor count
    counts = [int(n) for n in re.findall(r"ProcCnt=(\d+)", (root / "jobcomp.txt").read_text())]
    assert counts and max(counts) >= 2, counts


def test_the_profile_plans_heaps_with_their_resources(slurm, tmp_path):
    env, _ = slurm
    work = copy_project(tmp_path)
    proc = subprocess.run([sys.executable, "-m", "snakemake", "--profile", "profiles/slurm", "-n",
                           "results/smoke/repose/summary.csv", "--config", "scale=smoke", "--slurm-no-account"],
                          cwd=work, env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    heap = proc.stdout.split("rule repose_heap:")[1].split("rule ")[0]
    # the smoke scale's 2 ranks as the job's threads (the plugin's cpus_per_task), and the profile's limits
    assert "threads: 2" in heap and "runtime=60" in heap and "mem_mb=2000" in heap
    # an MPI job: 2 tasks of one CPU each, their ranks started by srun inside the job
    assert "mpi=srun" in heap and "tasks=2" in heap and "cpus_per_task=1" in heap
