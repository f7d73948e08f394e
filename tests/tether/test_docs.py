"""Docs that cannot drift: every `tether ...` command README.md and docs/ show parses, every option
of every command is documented somewhere, and the key layout the docs state is the one
tether.wire.keys builds."""

import inspect
import math
import re
import shlex
from pathlib import Path

import pytest
from typer.main import get_command
from typer.testing import CliRunner

from tether.cli import app
from tether.wire import keys

ROOT = Path(__file__).resolve().parents[2]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
COMMAND = re.compile(r"^\s*(?:\$\s*)?(?:\.venv/bin/)?tether\s+(.*)$")
INLINE = re.compile(r"`(?:\.venv/bin/)?tether ([a-z][^`]*)`")


def commands() -> list[tuple[str, int, str]]:
    """(file, line, arguments) of every `tether ...` line in a code block and every inline one."""
    found = []
    for path in DOCS:
        block = False
        for number, line in enumerate(path.read_text().splitlines(), 1):
            if line.lstrip().startswith("```"):
                block = not block
                continue
            if block and (m := COMMAND.match(line)) and not m.group(1).split()[0].endswith(":"):  # (output)
                found.append((path.name, number, m.group(1)))
            elif not block:
                found += [(path.name, number, m.group(1)) for m in INLINE.finditer(line)]
    return found


def arguments(text: str) -> list[str]:
    """A documented command's arguments: without its comment, its `[optional]` brackets and its
    continuation, placeholders kept as they are (they are values, not options)."""
    text = text.split(" #")[0].rstrip().rstrip("\\")
    text = re.sub(r"\.\.\.|…", "", text)
    return [token.strip("[]") for token in shlex.split(text) if token.strip("[]")]


DOCUMENTED = commands()


def test_the_docs_show_commands():
    assert len(DOCUMENTED) > 40 and {a.split()[0] for _, _, a in DOCUMENTED} >= {"run", "world", "agent", "inspect"}


@pytest.mark.parametrize("where, number, text", DOCUMENTED, ids=[f"{w}:{n}" for w, n, _ in DOCUMENTED])
def test_every_documented_command_parses(where, number, text):
    """Its command and every option it names exist (click refuses an unknown option before it
    acts on --help; the values are not checked: the docs' placeholders stand for them)."""
    args = arguments(text)
    if args[0].startswith("-") and args[0] not in ("--version", "--help"):
        pytest.fail(f"{where}:{number}: `tether {text}` names no command")
    command = get_command(app).commands.get(args[0])
    last = command and next((p for p in command.params if args[-1] in p.opts), None)
    if last is not None and not getattr(last, "is_flag", True):  # an inline mention of an option: give it a value
        args.append("VALUE")
    result = CliRunner().invoke(app, [args[0], "--help", *args[1:]])  # (first: no value can take it)
    assert result.exit_code == 0, f"{where}:{number}: `tether {text}`: {result.output[-500:]}"
    assert result.output.startswith("Usage:" if args[0] != "--version" else "tether "), result.output[:500]


def test_every_option_of_every_command_is_documented():
    text = "\n".join(path.read_text() for path in DOCS)
    missing = []
    for name, command in get_command(app).commands.items():
        for param in command.params:
            for opt in [*param.opts, *param.secondary_opts]:
                if (
                    opt.startswith("-")
                    and opt != "--help"
                    and not re.search(rf"(?<![\w-]){re.escape(opt)}(?![\w-])", text)
                ):
                    missing.append(f"tether {name} {opt}")
    assert not missing, f"options no doc mentions: {missing}"


def test_the_key_table_of_the_protocol_is_the_keys_the_wire_builds():
    """docs/protocol.md's table, with its placeholders filled in, against tether.wire.keys."""
    table = re.findall(r"^\| `(tether/[^`]+)` \|", (ROOT / "docs" / "protocol.md").read_text(), re.M)
    run, rid, agent, name = "R", "r300", "A", "M"

    def filled(key: str) -> str:
        return (
            key.replace("<run>", run)
            .replace("<g>", keys.group(rid))
            .replace("<rid>", rid)
            .replace("<agent>", agent)
            .replace("<name>", name)
            .replace("<source>", name)
        )

    built = {
        keys.reading(run, rid),
        keys.command(run, rid),
        keys.claim(run, rid, agent),
        keys.state(run),
        keys.status(run),
        keys.info(run),
        keys.world_alive(run),
        keys.agent_stats(run, agent),
        keys.agent_commands(run, agent),
        keys.adopter(run, agent),
        keys.monitor(run, name),
        keys.target(run, name),
        keys.retargeted(run),
        keys.recorded(run, name),
        keys.request(run, name),
        keys.regrouped(run),
    }
    assert {filled(k) for k in table} == built
    assert (
        keys.group(rid) == f"g{300 // keys.GROUP}"
        and f"`g{5000 // keys.GROUP}` for `r5000`" in (ROOT / "docs" / "protocol.md").read_text()
    )


def test_the_architecture_states_the_key_layout_of_the_wire():
    text = (ROOT / "docs" / "architecture.md").read_text()
    for key in re.findall(r"`(tether/<run>/[^`]+)`", text):
        assert key in (ROOT / "docs" / "protocol.md").read_text(), key
    assert "`tether/<run>/robot/<g>/<rid>/reading`" in text and f"{keys.GROUP} robots a group" in text
    from tether.monitor.live.audit import LAG

    assert f"{LAG} ticks later at the latest, `audit.LAG`" in text
    assert "tether.router" in text and "four kinds of process" in text


def test_the_architecture_s_layers_are_the_import_contract_s():
    """The diagram's rows, top to bottom, name every module of pyproject.toml's layers contract,
    each row a run of the contract's layers in their order (a row may draw two layers as one)."""
    import tomllib

    config = tomllib.loads((ROOT / "pyproject.toml").read_text())
    (contract,) = [c for c in config["tool"]["importlinter"]["contracts"] if c["type"] == "layers"]
    layer = {m: k for k, names in enumerate(contract["layers"]) for m in re.split(r"\s*[:|]\s*", names)}
    diagram = (ROOT / "docs" / "architecture.md").read_text().split("```", 2)[1]
    rows: list[list[str]] = []
    for line in diagram.splitlines():
        if re.match(r"  [a-z]", line):  # a row's first line starts with its name
            rows.append([])
        if rows:
            rows[-1] += re.findall(r"\btether\.[a-z_]+(?![\w.'])", line)  # (not `tether.sim's tick`)
    drawn = [m for row in rows for m in row]
    assert sorted(drawn) == sorted(layer), "the diagram's modules are not the contract's"
    spans = [(min(layer[m] for m in row), max(layer[m] for m in row)) for row in rows]
    assert all(hi < lo for (_, hi), (lo, _) in zip(spans, spans[1:])), spans


def test_the_defaults_the_docs_state_are_the_code_s():
    from typer.main import get_command as command_of

    from tether.agents.node import FULL_SCAN
    from tether.monitor.live.audit import LAG as AUDIT_LAG
    from tether.wire import Rejections
    from tether.world.node import LAG, Timing

    protocol = " ".join((ROOT / "docs" / "protocol.md").read_text().split())
    readme = " ".join((ROOT / "README.md").read_text().split())
    options = {
        (name, opt): param.default
        for name, cmd in command_of(app).commands.items()
        for param in cmd.params
        for opt in param.opts
    }
    assert options[("world", "--monitor-lag")] == LAG and f"(`--monitor-lag`, {LAG} ticks by default)" in protocol
    assert f"keeps within `--monitor-lag` ticks ({LAG})" in readme
    assert options[("world", "--start-timeout")] == Timing().start_timeout
    assert f"more than {AUDIT_LAG} ticks ahead" in protocol
    first = inspect.signature(Rejections).parameters["first"].default
    assert f"(the first {first} of each reason, then every 1000th)" in protocol
    assert f"at most {FULL_SCAN * 1e3:g} ms, then it steers what came" in protocol
    assert f"`Timing.join_wait` ({Timing().join_wait:g} s)" in protocol
    (info_timeout,) = {options[(name, "--info-timeout")] for name in ("agent", "monitor")}
    assert f"(`agent`, `monitor`) is how long a part waits for the world to answer ({info_timeout:g} s)" in readme
    assert options[("world", "--deadline")] == "1" and options[("run", "--deadline")] == "none"
    assert "With `--deadline none` (`tether run`'s default; `tether world`'s is 1 s)" in protocol


def test_the_readme_names_every_variant_of_the_bench():
    from bench.sizes import VARIANTS

    readme = " ".join((ROOT / "README.md").read_text().split())
    words = {6: "six", 7: "seven", 8: "eight", 9: "nine"}
    assert f"(32, 256, 1,024 and 10,000 robots) {words[len(VARIANTS)]} ways" in readme


def test_the_travel_figures_the_docs_quote_are_the_sweep_s():
    """README.md and docs/scenarios.md quote the travel sweep (tools/leader_travel.py, every run
    in docs/results/travel.json): the figures they state are computed from it here."""
    import json

    runs = json.loads((ROOT / "docs" / "results" / "travel.json").read_text())

    def ratios(scenario, bound, speed):
        chosen = [
            r
            for r in runs
            if (r["scenario"], r["arena"], r["bound"], r["variant"], r["speed"])
            == (scenario, "course", bound, "", speed)
        ]
        assert len(chosen) == 10
        return [r["path_ratio"] for r in chosen], chosen

    readme = " ".join((ROOT / "README.md").read_text().split())
    scenarios = (ROOT / "docs" / "scenarios.md").read_text()
    corner, _ = ratios("paper", "corner", 0.05)
    said = (
        f"covers {min(corner) * 100:.1f}–{max(corner) * 100:.0f} % of its course ({sum(corner) * 10:.0f} % on average"
    )
    assert said in readme, said
    _, loose = ratios("paper", "corner-all", 0.05)
    split = sum(r["disconnected_ticks"] > 0 for r in loose)
    assert split > len(loose) // 2, split  # most runs: the claim is that corner-all loses the group
    assert f"disconnected in {split} of the 10 runs" in readme, split
    assert (
        min(ratios("paper", "rng", 0.05)[0]) == 1.0 and "keeps the leader's full path in 4633 ticks in 2D" in scenarios
    )
    for text, (scenario, speed, bound) in [
        (f"at least {min(ratios('paper-3d', 'rng', 0.05)[0]):.3f} of it in 3D", ("paper-3d", 0.05, "min")),
        (f"at least {min(ratios('paper', 'rng', 0.1)[0]):.3f} of it", ("paper", 0.1, "min")),
        (f"at 0.3 at most {math.ceil(max(ratios('paper', 'rng', 0.3)[0]) * 1000) / 1000:.3f}", ("paper", 0.3, "max")),
    ]:
        assert text in " ".join(scenarios.split()), (text, scenario, speed, bound)


def test_make_docs_writes_the_readme_s_summary_block_in_place():
    import sys

    sys.path.insert(0, str(ROOT / "tools"))
    import docs

    readme = (ROOT / "README.md").read_text()
    inside = readme.split(docs.BEGIN, 1)[1].split(docs.END, 1)[0].strip().removeprefix("```").removesuffix("```")
    assert docs.block(readme, inside.strip("\n")) == readme
    assert "  robots  new" in docs.block(readme, "  robots  new") and docs.block(readme, "x").count(docs.BEGIN) == 1


def test_the_safe_bound_tables_are_the_committed_measurements():
    """docs/safe-bound.md's marked tables are what tools/measure_bounds.py renders from the JSON it
    wrote (docs/results/bounds.json, and bounds-bus.json for the runs over the bus), so a table
    cannot drift from its data."""
    import json
    import sys

    sys.path.insert(0, str(ROOT / "tools"))
    import measure_bounds

    doc = (ROOT / "docs" / "safe-bound.md").read_text()
    data = json.loads((ROOT / "docs" / "results" / "bounds.json").read_text())
    bus = json.loads(measure_bounds.BUS.read_text())
    assert all(
        doc.count(m) == 1 for m in (measure_bounds.BEGIN, measure_bounds.DEADLOCK_BEGIN, measure_bounds.BUS_BEGIN)
    )
    assert measure_bounds.fill(doc, data, bus) == doc, (
        "rerun: python tools/measure_bounds.py --from docs/results/bounds.json"
    )
    assert data["generated_by"] == "tools/measure_bounds.py" and len(data["paper"]) == 2 * 3 * len(data["seeds"])
    assert [r["bound"] for r in bus] == ["safe", "strict", "corner"] and all(
        r["phase"] == "done" and not r["not_whole"] and r["held_steps"] == 0 for r in bus
    )


def test_the_results_tables_are_their_tools_renderings_of_the_committed_runs():
    """docs/results.md's Fig. 6, Travel, plug-in laws and open-group blocks are what
    tools/paper_curve.py, leader_travel.py, laws_table.py and open_group.py render from
    docs/results/paper-curve.json, travel.json, laws.json and open-group.json."""
    import json
    import sys

    sys.path.insert(0, str(ROOT / "tools"))
    import laws_table
    import leader_travel
    import open_group
    import paper_curve

    doc = (ROOT / "docs" / "results.md").read_text()
    curves = json.loads((ROOT / "docs" / "results" / "paper-curve.json").read_text())
    assert paper_curve.fill(doc, curves) == doc
    assert laws_table.fill(doc, json.loads(laws_table.RESULTS.read_text())) == doc
    travel = doc.split(leader_travel.BEGIN, 1)[1].split(leader_travel.END, 1)[0]
    assert travel.endswith("\n" + leader_travel.table(json.loads(leader_travel.RESULTS.read_text())) + "\n")
    group = doc.split(open_group.BEGIN, 1)[1].split(open_group.END, 1)[0]
    assert group == "\n" + open_group.table(json.loads(open_group.RESULTS.read_text())) + "\n"
