from tether.launch import die_with_launcher

die_with_launcher()

from tether.cli import app  # noqa: E402  (after: a child of a dead launcher goes before it loads)

app(prog_name="tether")
