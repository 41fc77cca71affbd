"""A one-node SLURM cluster on this machine, for the cluster test (``make test-slurm``).

:func:`ensure_installed` installs Debian's ``slurm-wlm`` and ``munge`` when they are missing
(as root, with apt). :class:`Cluster` writes a minimal ``slurm.conf`` into a temporary folder
(no systemd, no cgroups: ``proctrack/linuxproc``, ``task/none``; no accounting storage, so job
states come from ``squeue``, which keeps finished jobs for ``MinJobAge``), starts ``munged``
(when none runs), ``slurmctld`` and ``slurmd``, and always stops what it started, also when the
test fails. The node runs *configless*: ``slurmd`` fetches the configuration from ``slurmctld``
and caches it under ``/run/slurm/conf``, where the SLURM commands inside a job find it (the
SLURM executor plugin clears ``SLURM_CONF`` for the ``srun`` it starts inside a job).
"""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import time
from pathlib import Path

PACKAGES = ("slurm-wlm", "munge")
COMMANDS = ("slurmctld", "slurmd", "sbatch", "squeue", "munged")
MUNGE_SOCKET_DIR = Path("/run/munge")
CONFIGLESS_CACHE = Path("/run/slurm/conf")

SLURM_CONF = """\
ClusterName=sightline-test
SlurmctldHost={host}
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
SlurmctldParameters=enable_configless
ReturnToService=2
MinJobAge=3600
StateSaveLocation={dir}/state
SlurmdSpoolDir={dir}/spool
SlurmctldPidFile={dir}/slurmctld.pid
SlurmdPidFile={dir}/slurmd.pid
SlurmctldLogFile={dir}/slurmctld.log
SlurmdLogFile={dir}/slurmd.log
SlurmctldPort={ctld_port}
SlurmdPort={slurmd_port}
NodeName={host} CPUs={cpus} RealMemory={memory_mb} State=UNKNOWN
PartitionName=main Nodes=ALL Default=YES MaxTime=INFINITE State=UP
"""


def missing_commands() -> list[str]:
    """The SLURM and munge commands not on PATH (or in /usr/sbin)."""
    path = os.environ.get("PATH", "") + os.pathsep + "/usr/sbin" + os.pathsep + "/sbin"
    return [c for c in COMMANDS if shutil.which(c, path=path) is None]


def ensure_installed() -> None:
    """Install ``slurm-wlm`` and ``munge`` with apt when a command is missing (needs root)."""
    if not missing_commands():
        return
    if os.geteuid() != 0:
        raise RuntimeError(
            f"SLURM is not installed ({', '.join(missing_commands())} missing) and installing "
            f"it needs root: apt-get install {' '.join(PACKAGES)}"
        )
    env = {**os.environ, "DEBIAN_FRONTEND": "noninteractive"}
    subprocess.run(["apt-get", "update", "-qq"], check=True, env=env)
    subprocess.run(["apt-get", "install", "-y", "-qq", *PACKAGES], check=True, env=env)
    if missing_commands():
        raise RuntimeError(f"still missing after apt-get: {missing_commands()}")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _memory_mb() -> int:
    with open("/proc/meminfo", encoding="ascii") as fh:
        total_kb = int(fh.readline().split()[1])
    return int(total_kb / 1024 * 0.8)  # leave the rest to the system


def _sbin(name: str) -> str:
    found = shutil.which(name, path=os.environ.get("PATH", "") + ":/usr/sbin:/sbin")
    if found is None:
        raise RuntimeError(f"{name} not found")
    return found


class Cluster:
    """A running one-node SLURM cluster (a context manager: started on enter, stopped on exit).

    Parameters
    ----------
    workdir : Path
        Folder for ``slurm.conf``, state, spool and the daemons' logs.
    """

    def __init__(self, workdir: Path) -> None:
        self.dir = Path(workdir)
        self.host = socket.gethostname()
        self.conf = self.dir / "slurm.conf"
        self._started: list[tuple[str, Path | int]] = []

    # -- lifecycle -----------------------------------------------------------------------
    def __enter__(self) -> Cluster:
        try:
            self.start()
        except BaseException:
            self.stop()
            raise
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def start(self) -> None:
        if CONFIGLESS_CACHE.exists() or CONFIGLESS_CACHE.is_symlink():
            raise RuntimeError(
                f"{CONFIGLESS_CACHE} exists: a SLURM node already runs on this machine (or a "
                "previous test run was killed: stop its slurmd and remove the link)"
            )
        for sub in ("state", "spool"):
            (self.dir / sub).mkdir(parents=True, exist_ok=True)
        ctld_port = _free_port()
        self.conf.write_text(
            SLURM_CONF.format(
                host=self.host,
                dir=self.dir,
                ctld_port=ctld_port,
                slurmd_port=_free_port(),
                cpus=os.cpu_count() or 1,
                memory_mb=_memory_mb(),
            )
        )
        self._start_munge()
        env = {**os.environ, "SLURM_CONF": str(self.conf)}
        subprocess.run([_sbin("slurmctld")], check=True, env=env)
        self._started.append(("pidfile", self.dir / "slurmctld.pid"))
        self._wait(lambda: self._sinfo(env) is not None, "slurmctld to answer")
        plain = {k: v for k, v in os.environ.items() if k != "SLURM_CONF"}
        subprocess.run(
            [_sbin("slurmd"), "--conf-server", f"{self.host}:{ctld_port}"], check=True, env=plain
        )
        self._started.append(("pidfile", self.dir / "slurmd.pid"))
        self._started.append(("configless", CONFIGLESS_CACHE))
        self._wait(lambda: "idle" in (self._sinfo(env) or ""), "the node to be idle")

    def _start_munge(self) -> None:
        if subprocess.run(["munge", "-n"], capture_output=True).returncode == 0:
            return  # a munged already runs: use it, leave it alone
        MUNGE_SOCKET_DIR.mkdir(parents=True, exist_ok=True)
        for folder in (MUNGE_SOCKET_DIR, Path("/var/lib/munge"), Path("/var/log/munge")):
            folder.mkdir(parents=True, exist_ok=True)
            shutil.chown(folder, "munge", "munge")
        key = Path("/etc/munge/munge.key")
        if not key.exists():
            subprocess.run([_sbin("mungekey"), "--create"], check=True)
            shutil.chown(key, "munge", "munge")
        subprocess.run(["runuser", "-u", "munge", "--", _sbin("munged")], check=True)
        self._started.append(("pidfile", MUNGE_SOCKET_DIR / "munged.pid"))
        self._wait(
            lambda: subprocess.run(["munge", "-n"], capture_output=True).returncode == 0,
            "munged",
        )

    def stop(self) -> None:
        """Stop every daemon this cluster started (newest first) and remove its config cache."""
        env = {**os.environ, "SLURM_CONF": str(self.conf)}
        if self.conf.exists():
            subprocess.run(["scancel", "--user", str(os.getuid())], env=env, capture_output=True)
        for kind, what in reversed(self._started):
            if kind == "pidfile":
                _kill_pidfile(Path(what))
            elif kind == "configless" and Path(what).is_symlink():
                Path(what).unlink()
        self._started.clear()

    # -- use -----------------------------------------------------------------------------
    @property
    def env(self) -> dict[str, str]:
        """The environment for SLURM commands of the test (``SLURM_CONF`` set)."""
        return {**os.environ, "SLURM_CONF": str(self.conf)}

    def job_states(self) -> dict[str, str]:
        """``{job id: state}`` of every job slurmctld knows (finished ones for MinJobAge)."""
        out = subprocess.run(
            ["squeue", "--states=all", "--noheader", "--format=%i %T"],
            env=self.env,
            capture_output=True,
            text=True,
            check=True,
        ).stdout
        return dict(line.split(None, 1) for line in out.splitlines() if line.strip())

    def _sinfo(self, env: dict[str, str]) -> str | None:
        run = subprocess.run(
            ["sinfo", "--noheader", "--format=%t"], env=env, capture_output=True, text=True
        )
        return run.stdout if run.returncode == 0 else None

    @staticmethod
    def _wait(ready, what: str, timeout_s: float = 60.0) -> None:
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            if ready():
                return
            time.sleep(0.5)
        raise RuntimeError(f"timed out after {timeout_s:.0f} s waiting for {what}")


def _kill_pidfile(pidfile: Path, timeout_s: float = 20.0) -> None:
    """SIGTERM the process named by ``pidfile``, then SIGKILL it if it does not end."""
    try:
        pid = int(pidfile.read_text().split()[0])
    except (OSError, ValueError, IndexError):
        return
    try:
        os.kill(pid, signal.SIGTERM)
    except ProcessLookupError:
        return
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return
        time.sleep(0.2)
    try:
        os.kill(pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
