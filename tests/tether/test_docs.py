"""Docs that cannot drift: every `tether ...` command README.md and docs/ show parses, every option
of every command is documented somewhere, and the key layout the docs state is the one
tether.wire.keys builds."""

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
    result = CliRunner().invoke(app, [*args, "--help"])
    assert result.exit_code == 0, f"{where}:{number}: `tether {text}`: {result.output[-500:]}"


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
        keys.adopter(run, agent),
        keys.monitor(run, name),
        keys.target(run, name),
        keys.retargeted(run),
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
