# One image for every tether role: router, world, agent, monitor.
FROM python:3.11-slim
WORKDIR /opt/tether
COPY pyproject.toml README.md ./
COPY tether ./tether
COPY agents ./agents
COPY world ./world
COPY monitor ./monitor
RUN pip install --no-cache-dir . && python -m tether.warm
WORKDIR /data
ENTRYPOINT ["tether"]
CMD ["--help"]
