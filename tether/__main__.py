from tether.cli import app

app(prog_name="tether")
