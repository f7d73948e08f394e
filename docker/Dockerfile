# One image for every tether role: router, world, agent, monitor.
FROM python:3.11-slim
WORKDIR /opt/tether
COPY pyproject.toml README.md ./
COPY tether ./tether
COPY agents ./agents
COPY world ./world
COPY monitor ./monitor
# warm the installed package, from outside the source tree: run here, `python -m tether.warm` would
# import ./tether and fill the source tree's cache, and a process would compile its kernels at start
RUN pip install --no-cache-dir . && cd / && python -m tether.warm
WORKDIR /data
ENTRYPOINT ["tether"]
CMD ["--help"]
