import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from mcap.reader import make_reader

from tether.launch import free_port

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples" / "scenarios"


def tether(*args, timeout=300, check=True):
    """Run the real `tether` CLI in a fresh interpreter."""
    proc = subprocess.run(
        [sys.executable, "-m", "tether", *map(str, args)], capture_output=True, text=True, timeout=timeout, cwd=ROOT
    )
    if check and proc.returncode != 0:
        raise AssertionError(f"tether {' '.join(map(str, args))} exited {proc.returncode}:\n{proc.stderr[-3000:]}")
    return proc


def spawn(*args, log: Path | None = None, **popen) -> subprocess.Popen:
    """A `tether` process in a fresh interpreter, stdin closed; its stderr goes to `log` if given,
    else where `popen` says (nowhere by default). `popen` (stdout, text, ...) goes to Popen."""
    command = [sys.executable, "-m", "tether", *map(str, args)]
    if log is None:
        popen.setdefault("stderr", subprocess.DEVNULL)
        return subprocess.Popen(command, cwd=ROOT, stdin=subprocess.DEVNULL, **popen)
    with open(log, "w") as err:
        return subprocess.Popen(command, cwd=ROOT, stdin=subprocess.DEVNULL, stderr=err, **popen)


def logged(log: Path, *args, stdout=subprocess.DEVNULL) -> subprocess.Popen:
    """A `tether` process whose stderr (its log) goes to `log`, its stdout to `stdout` (text)."""
    return spawn(*args, log=log, stdout=stdout, text=True)


def reap(*procs) -> None:
    """Kill what still runs, and wait for every one."""
    for p in procs:
        if p.poll() is None:
            p.kill()
        p.wait()


def endpoint() -> str:
    """A loopback endpoint on a port free now."""
    return f"tcp/127.0.0.1:{free_port()}"


def at_tick(proc: subprocess.Popen, tick: int) -> int:
    """Read a world's `--progress` lines (stdout, text) until it is at `tick` or beyond: the tick
    it reported. Fails if the world ends first."""
    for line in proc.stdout:
        parts = line.split()
        if len(parts) == 4 and parts[0] == "progress" and int(parts[1]) >= tick:
            return int(parts[1])
    raise AssertionError(f"the world ended (exit {proc.wait()}) before tick {tick}")


class Run:
    """One run's processes on loopback, started as a user starts them by hand: a world, its
    monitor and its agents, each with its stderr (its log) in `folder`/<name>.log. Used as a `with`
    block, which kills what still runs at its end and waits for every process.

        with Run(tmp_path, "kill1") as r:
            world = r.world("paper", "--ticks", 400, "--monitors", 1, progress=True)
            r.monitor("--out", out)
            agents = r.agents("0-15", "16-31")
    """

    def __init__(self, folder: Path, name: str):
        self.folder, self.name = Path(folder), name
        self.world_at, self.monitor_at = endpoint(), None
        self.procs: list[subprocess.Popen] = []
        self.started_agents = 0

    def start(self, log: str, *args, **popen) -> subprocess.Popen:
        """`tether ARGS` logging to `folder`/`log`.log; its stdout nowhere unless `popen` says."""
        popen.setdefault("stdout", subprocess.DEVNULL)
        proc = spawn(*args, log=self.folder / f"{log}.log", **popen)
        self.procs.append(proc)
        return proc

    def world(self, scenario, *args, progress: bool = False, **popen) -> subprocess.Popen:
        """The run's world on `world_at`; with `progress`, its progress lines on stdout (text),
        for `at_tick`."""
        if progress:
            args, popen = (*args, "--progress"), {"stdout": subprocess.PIPE, "text": True, **popen}
        return self.start("world", "world", scenario, "--run", self.name, "--listen", self.world_at, *args, **popen)

    def monitor(self, *args, log: str = "monitor", **popen) -> subprocess.Popen:
        """A monitor on an endpoint of its own (`monitor_at`, which agents started after connect
        to), connected to the world."""
        self.monitor_at = endpoint()
        common = ("--run", self.name, "--listen", self.monitor_at, "--connect", self.world_at)
        return self.start(log, "monitor", *common, *args, **popen)

    def agent(self, robots: str | None, *args, log: str | None = None, **popen) -> subprocess.Popen:
        """An agent of `robots` (None: every robot, or what its options say) connected to the
        world and to the monitor if one was started."""
        connect = ["--connect", self.world_at] + (["--connect", self.monitor_at] if self.monitor_at else [])
        given = ["--robots", robots] if robots is not None else []
        log, self.started_agents = log or f"agent{self.started_agents}", self.started_agents + 1
        listen = ("--listen", "tcp/127.0.0.1:0")
        return self.start(log, "agent", "--run", self.name, *given, *listen, *connect, *args, **popen)

    def agents(self, *robots: str, extra=()) -> list[subprocess.Popen]:
        return [self.agent(spec, *extra) for spec in robots]

    def log(self, name: str) -> str:
        """The tail of a process's log, for an assertion's message."""
        path = self.folder / f"{name}.log"
        return path.read_text(errors="replace")[-3000:] if path.exists() else ""

    def __enter__(self) -> "Run":
        return self

    def __exit__(self, *exc) -> None:
        reap(*self.procs)


def decoder(schema):
    """A message class built from a protobuf schema record alone, as Foxglove builds one."""
    pool = descriptor_pool.DescriptorPool()
    for file in descriptor_pb2.FileDescriptorSet.FromString(schema.data).file:
        pool.Add(file)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(schema.name))


def messages(path, topic):
    """Every message of `topic`, decoded from the log's own schema record."""
    with open(path, "rb") as f:
        found = list(make_reader(f, validate_crcs=True).iter_messages(topics=[topic]))
    return [decoder(schema).FromString(m.data) for schema, _, m in found]


def positions(path):
    states = messages(path, "/world/state")
    return np.array([np.reshape(s.positions, (-1, s.dim)) for s in states]), [s.tick for s in states]


def processes_of(run):
    """PIDs of live processes whose command line names this run."""
    found = []
    for pid in os.listdir("/proc"):
        if not pid.isdigit():
            continue
        try:
            cmd = Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        if run.encode() in cmd and b"tether" in b" ".join(cmd):
            found.append(int(pid))
    return found


@pytest.fixture
def exact():
    return EXAMPLES / "exact.toml"


class PaperRun:
    """One finished `tether run` whose outputs several tests only read: `proc` (its stdout), the
    log `out` (with its processes' logs in `out`.logs/), the summary `summary`, and the options
    it ran with."""

    RUN, TICKS, AGENTS = "e2e3", 40, 3

    def __init__(self, folder: Path):
        self.out, self.summary = folder / "paper.mcap", folder / "paper.json"
        self.proc = tether(
            "run", "paper", "--agents", self.AGENTS, "--ticks", self.TICKS, "--run", self.RUN,
            "--out", self.out, "--summary", self.summary, "--quiet", "--ranges",
        )  # fmt: skip


@pytest.fixture(scope="session")
def paper_run(tmp_path_factory) -> PaperRun:
    """The paper scenario over the bus, 3 agents, 40 ticks, recorded with the sensing ranges on
    /scene: run once for the tests that read its summary, log and processes' logs."""
    return PaperRun(tmp_path_factory.mktemp("paper-run"))


@pytest.fixture
def hosts():
    """Three hosts (network namespaces on a bridge), taken down after the test."""
    from hosts import Hosts

    if os.geteuid() != 0 or shutil.which("ip") is None:
        pytest.fail("network namespaces need root and iproute2")
    made = Hosts(3)
    yield made
    made.close()


@pytest.fixture(scope="session")
def secure_lab(tmp_path_factory):
    """Three hosts with two routers of the secure profile on host 0 (test_secure.Profile), for
    every test that needs one and does not change it: the profile as shipped (TLS, user and
    password) on port 7447 and the same with mutual TLS on 7448. Each test writes the configs it
    varies under names of its own and runs under a run name of its own."""
    from hosts import Hosts
    from test_secure import Profile

    if os.geteuid() != 0 or shutil.which("ip") is None:
        pytest.fail("network namespaces need root and iproute2")
    made = Hosts(3)
    try:
        plain = Profile(made, tmp_path_factory.mktemp("tls"))
        plain.router()
        mutual = Profile(made, tmp_path_factory.mktemp("mtls"))
        mutual.mutual()
        mutual.endpoint = f"tls/{made.address(0)}:7448"
        mutual.router()
        yield plain, mutual
    finally:
        made.close()


WS_PROTOCOL = "@foxglove/ws-protocol@0.8.0"  # the Foxglove WebSocket client library (foxglove.websocket.v1)


@pytest.fixture(scope="session")
def ws_protocol() -> Path:
    """The node_modules folder of the `@foxglove/ws-protocol` client library, installed with npm
    from its registry once into a cache folder (TETHER_NPM_CACHE, default ~/.cache/tether-tests)."""
    import tempfile

    cache = Path(os.environ.get("TETHER_NPM_CACHE") or Path.home() / ".cache" / "tether-tests")
    modules = cache / WS_PROTOCOL.replace("/", "+").replace("@", "") / "node_modules"
    if not (modules / "@foxglove" / "ws-protocol" / "package.json").is_file():
        cache.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(dir=cache) as tmp:
            subprocess.run(
                ["npm", "install", "--prefix", tmp, "--no-audit", "--no-fund", "--loglevel=error", WS_PROTOCOL],
                check=True,
                capture_output=True,
                timeout=300,
            )
            modules.parent.mkdir(parents=True, exist_ok=True)
            shutil.rmtree(modules, ignore_errors=True)
            os.replace(Path(tmp) / "node_modules", modules)
    return modules


# The rows of a run's summary that its seed fixes (the README's example shows them).
SEEDED = (
    "robots",
    "ticks",
    "links_initial",
    "links_final",
    "link_breaks",
    "disconnected_ticks",
    "leader_path",
    "centroid_path",
    "max_leader_lag",
    "held_steps",
    "rejected_messages",
    "violations",
    "unaudited",
)
