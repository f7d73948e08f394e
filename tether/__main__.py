"""The `tether` command's entry (`python -m tether` and the installed script). The first thing it
does is to make SIGTERM, SIGINT and SIGHUP end it with 128 + N: a signal that comes while the
interpreter still loads the command (a second or more on a loaded machine) ends it as one that
comes later would, before it has started anything. `tether run` and each process put their own
handler in place once they have something to stop."""

import signal
import sys

EARLY = (signal.SIGTERM, signal.SIGINT, signal.SIGHUP)


def _early(signum, frame):
    sys.stderr.write(f"tether: interrupted by {signal.Signals(signum).name}\n")
    raise SystemExit(128 + signum)


def main() -> None:
    for signum in EARLY:
        signal.signal(signum, _early)
    from tether.launch import die_with_launcher

    die_with_launcher()
    from tether.cli import app  # (after: a child of a dead launcher goes before it loads)

    app(prog_name="tether")


if __name__ == "__main__":
    main()
